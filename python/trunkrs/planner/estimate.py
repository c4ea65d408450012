"""When will a plan end? A forecast of the GA's remaining wall time from its generation reports.

The forecast is the expected number of generations still to run, by the run's stop rules, times
the simulations a generation runs, times the measured wall time of one simulation:

- **cost per simulation**: wall seconds per simulation over the last :data:`TIME_WINDOW`
  generations (generation 0 only while it is all there is). The population concentrates where
  the motions touch obstacles, so later generations can cost several times generation 0 (3.5× on
  ``examples/movable_a.toml``): recent generations predict the next ones, generation 0 does not.
- **simulations per generation**: measured over the same window (population minus elites,
  minus starts inside an obstacle, which are never simulated).
- **the stall rule** (``plan.stall_generations`` = S): the run ends S generations after its last
  significant improvement. That improvement is at least ``generation - stall_count`` and, until
  the run has shown otherwise, expected at generation S (:data:`IMPROVING_PRIOR`; measured: 14,
  21 and 50 on ``examples/fig4.toml``, the fresh two-obstacle scene and
  ``examples/movable_c.toml``), so the stall rule's end is ``max(generation - stall_count, S) +
  S``.
- **the goal rule** (``plan.goal`` = g): once the best cost is within :data:`GOAL_REACH` × g
  (the GA is converging), the best cost's recent rate of decrease, per generation over the last
  :data:`RATE_WINDOW` generations, is extrapolated down to g at 1 / :data:`GOAL_SLOWDOWN` of
  that rate: the fall slows near the optimum, and the goal needs the verified cost within g too
  (on the fresh two-obstacle scene the full rate said generation 7, the goal stopped the run at
  generation 11). Farther away the early drops say little about the end (they come from
  exploration), and the goal only shortens the stall rule's figure without replacing it.
- **the generation cap** bounds both.

Everything here is arithmetic on the reports: deterministic, and tested by feeding it reports
built from given per-simulation costs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["GOAL_REACH", "GOAL_SLOWDOWN", "IMPROVING_PRIOR", "PlanEstimator", "PlanForecast"]

#: Generations whose wall time and simulation count give the cost of the next ones.
TIME_WINDOW = 5
#: Generations over which the best cost's rate of decrease is measured (goal rule).
RATE_WINDOW = 10
#: The goal rule forecasts only once the best cost is within this factor of the goal.
GOAL_REACH = 10.0
#: The goal rule expects the best cost to fall this many times slower than it did lately.
GOAL_SLOWDOWN = 2.0
#: Until the run shows otherwise, its last significant improvement is expected at this
#: multiple of ``stall_generations``.
IMPROVING_PRIOR = 1.0


@dataclass(frozen=True)
class PlanForecast:
    """The forecast after one generation report."""

    generation: int
    """The generation reported (0 = the initial population)."""
    end_generation: int
    """The generation at which the run is expected to stop."""
    rule: str
    """The stop rule expected to end it: ``"stall"``, ``"goal"`` or ``"cap"``."""
    seconds_per_simulation: float
    """Measured wall time of one simulation over the recent generations, s."""
    simulations_per_generation: float
    """Measured simulations per generation over the same generations."""
    elapsed_s: float
    """Wall time of the run so far, s."""
    seconds_left: float
    """Expected wall time still to run, s."""

    @property
    def generations_left(self) -> int:
        """Generations still expected after the one reported."""
        return self.end_generation - self.generation

    @property
    def total_s(self) -> float:
        """Expected wall time of the whole run, s."""
        return self.elapsed_s + self.seconds_left


class PlanEstimator:
    """Feed it each generation report (``generation``, ``elapsed_s``, ``evaluations``,
    ``best_cost``, ``stall_count``, as the planner's callback receives them); :meth:`update`
    returns the forecast. ``max_generations`` is the cap, ``stall_generations`` the stall
    rule's S, ``goal`` the good-enough stop in m (0: off)."""

    def __init__(self, *, max_generations: int, stall_generations: int, goal: float = 0.0):
        self.max_generations = int(max_generations)
        self.stall_generations = int(stall_generations)
        self.goal = float(goal)
        self._elapsed: list[float] = []
        self._evaluations: list[int] = []
        self._best: list[float | None] = []

    def update(self, report: Mapping[str, Any]) -> PlanForecast:
        """Record a generation report (generations in order, starting at 0) and forecast."""
        g = int(report["generation"])
        if g != len(self._elapsed):
            raise ValueError(f"generation {g} reported after {len(self._elapsed)} reports")
        self._elapsed.append(float(report["elapsed_s"]))
        self._evaluations.append(int(report["evaluations"]))
        best = report.get("best_cost")
        self._best.append(None if best is None else float(best))
        per_sim, per_gen = self._cost(g)
        end, rule = self._end(g, int(report["stall_count"]))
        left = (end - g) * per_gen * per_sim
        return PlanForecast(
            generation=g,
            end_generation=end,
            rule=rule,
            seconds_per_simulation=per_sim,
            simulations_per_generation=per_gen,
            elapsed_s=self._elapsed[-1],
            seconds_left=left,
        )

    def _cost(self, g: int) -> tuple[float, float]:
        """(wall s per simulation, simulations per generation) over the recent generations."""
        if g == 0:
            sims = max(1, self._evaluations[0])
            return self._elapsed[0] / sims, float(sims)
        w = min(TIME_WINDOW, g)
        dt = self._elapsed[g] - self._elapsed[g - w]
        sims = self._evaluations[g] - self._evaluations[g - w]
        if sims <= 0:  # nothing simulated lately (every child blocked): time per generation
            return dt / w, 1.0
        return dt / sims, sims / w

    def _end(self, g: int, stall_count: int) -> tuple[int, str]:
        """The expected last generation and the rule that ends the run there."""
        s = self.stall_generations
        last_improvement = max(g - stall_count, math.ceil(IMPROVING_PRIOR * s))
        end, rule = last_improvement + s, "stall"
        goal_end = self._goal_end(g)
        if goal_end is not None and goal_end < end:
            end, rule = goal_end, "goal"
        if end >= self.max_generations:
            end, rule = self.max_generations, "cap"
        return max(end, g), rule

    def _goal_end(self, g: int) -> int | None:
        """The generation at which the best cost's recent trend reaches the goal, when the
        best is within ``GOAL_REACH`` of it and falling; else None."""
        best = self._best[g]
        if self.goal <= 0 or best is None:
            return None
        if best <= self.goal:  # the goal check runs now; a verified miss needs a better best
            return g + 1
        if best > GOAL_REACH * self.goal:
            return None
        w = min(RATE_WINDOW, g)
        earlier = self._best[g - w] if w > 0 else None
        if earlier is None or earlier <= best:
            return None
        rate = math.log(earlier / best) / w / GOAL_SLOWDOWN  # per generation
        return g + max(1, math.ceil(math.log(best / self.goal) / rate))

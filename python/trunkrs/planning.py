"""Planning with the genetic algorithm of the compiled core (paper §4.1 and §4.3).

- :func:`plan` finds the constant base torque and straight start angle that bring the tip closest
  to the scenario's ``[target]`` (obstacles fixed).
- :func:`plan_obstacles` finds positions and radii for the scenario's obstacles (as many as it
  has ``[[obstacle]]`` entries) for its fixed torque and start.
- :func:`cost_map` evaluates the (start angle, torque) landscape of Fig. 4a in one parallel batch.

The GA runs in Rust with the GIL released. After each generation a progress bar (interactive
sessions) and/or ``callback(report)`` are updated; the callback may return ``False`` to stop the
run. Ctrl-C stops at the end of the current generation and raises
:class:`trunkrs.errors.InterruptedRun`, whose ``result`` attribute is the :class:`PlanResult` of
the best point found so far.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs import _core
from trunkrs.errors import InterruptedRun, PlanError

__all__ = ["CostMap", "PlanResult", "cost_map", "plan", "plan_obstacles"]


def _as_scenario(scenario: Any) -> _core.Scenario:
    if isinstance(scenario, _core.Scenario):
        return scenario
    if isinstance(scenario, (str, Path)):
        return _core.Scenario.from_path(Path(scenario))
    inner = getattr(scenario, "inner", None) or getattr(scenario, "_core", None)
    if isinstance(inner, _core.Scenario):
        return inner
    raise PlanError(
        f"scenario must be a path or a trunkrs._core.Scenario, not {type(scenario).__name__}"
    )


def _history(entries: Sequence[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([np.nan if e.get(key) is None else e[key] for e in entries], dtype=float)


@dataclass(frozen=True, eq=False)
class PlanResult:
    """The outcome of :func:`plan` or :func:`plan_obstacles` (design §3).

    ``core`` holds the core's result exactly as the ``trunk-plan --json`` binary prints it; it is
    identical for any thread count with the same seed. Everything else is derived from it, except
    ``wall_time_s`` and ``threads``.
    """

    kind: str
    """``"torque_angle"`` (:func:`plan`) or ``"obstacles"`` (:func:`plan_obstacles`)."""
    variables: dict[str, float]
    """Decision variables of the best point by name, in the GA's order."""
    torque: float | None
    """Planned constant base torque, N·m (``plan`` only)."""
    angle: float | None
    """Planned straight start angle, rad (``plan`` only)."""
    obstacles: np.ndarray | None
    """Planned obstacles, ``(K, 3)`` of x, y, radius in m (``plan_obstacles`` only)."""
    feasible: bool
    cost: float | None
    """Cost of the best point (Eq. 7, plus direction terms if the target has them), m."""
    distance: float | None
    """Minimum tip–target distance of the planned motion, m."""
    t_closest: float | None
    """Time of the closest approach, s."""
    tip_closest: tuple[float, float] | None
    """Tip position at the closest approach, m."""
    velocity_angle: float | None
    orientation_angle: float | None
    target: dict[str, Any]
    generations: int
    evaluations: int
    failed_evaluations: int
    failures: dict[str, int]
    stop_reason: str
    """``generations``, ``stall``, ``target_reached`` or ``observer`` (callback / Ctrl-C)."""
    seed: int
    settings: dict[str, Any]
    """The scenario's ``[plan]`` with this run's overrides."""
    ga_settings: dict[str, Any]
    best_history: np.ndarray
    """Best cost so far after each generation (generation 0 first), m; NaN = none feasible."""
    mean_history: np.ndarray
    """Mean feasible cost of each generation, m."""
    version: str
    wall_time_s: float
    threads: int | None
    core: dict[str, Any] = field(repr=False)

    @classmethod
    def from_core(
        cls, d: dict[str, Any], *, wall_time_s: float = float("nan"), threads: int | None = None
    ) -> PlanResult:
        """Build from the dict returned by ``trunkrs._core.plan``/``plan_obstacles``."""
        closest = d.get("closest") or {}
        obstacles = d.get("obstacles")
        return cls(
            kind=d["kind"],
            variables={v["name"]: float(v["value"]) for v in d["variables"]},
            torque=d.get("torque"),
            angle=d.get("angle"),
            obstacles=None
            if obstacles is None
            else np.array([[o["x"], o["y"], o["radius"]] for o in obstacles], dtype=float),
            feasible=bool(d["feasible"]),
            cost=d.get("cost"),
            distance=closest.get("distance"),
            t_closest=closest.get("t"),
            tip_closest=tuple(closest["tip"]) if "tip" in closest else None,
            velocity_angle=closest.get("velocity_angle"),
            orientation_angle=closest.get("orientation_angle"),
            target=dict(d["target"]),
            generations=int(d["generations"]),
            evaluations=int(d["evaluations"]),
            failed_evaluations=int(d["failed_evaluations"]),
            failures=dict(d.get("failures", {})),
            stop_reason=d["stop_reason"],
            seed=int(d["seed"]),
            settings=dict(d["settings"]),
            ga_settings=dict(d["ga_settings"]),
            best_history=_history(d["history"], "best_cost"),
            mean_history=_history(d["history"], "mean_cost"),
            version=d["version"],
            wall_time_s=float(wall_time_s),
            threads=threads,
            core=d,
        )

    def to_dict(self) -> dict[str, Any]:
        """The core result plus ``wall_time_s`` and ``threads`` (JSON-ready)."""
        out = dict(self.core)
        out["wall_time_s"] = self.wall_time_s
        out["threads"] = self.threads
        return out

    def to_json(self, path: str | Path | None = None, *, indent: int = 2) -> str:
        """JSON text of :meth:`to_dict`; also written to ``path`` if given."""
        text = json.dumps(self.to_dict(), indent=indent)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    def summary(self) -> str:
        """A few human-readable lines."""
        lines = [f"stop reason: {self.stop_reason}"]
        lines += [f"{k:<20} = {v:.6f}" for k, v in self.variables.items()]
        if self.distance is not None:
            lines.append(
                f"closest approach: {self.distance * 1e3:.3f} mm at t = {self.t_closest:.4f} s, "
                f"tip ({self.tip_closest[0]:.4f}, {self.tip_closest[1]:.4f}) m"
            )
            if self.velocity_angle is not None:
                lines.append(f"velocity direction error: {np.degrees(self.velocity_angle):.2f} deg")
            if self.orientation_angle is not None:
                lines.append(f"orientation error: {np.degrees(self.orientation_angle):.2f} deg")
        else:
            lines.append("no feasible plan found")
        lines.append(
            f"{self.generations} generations, {self.evaluations} simulations "
            f"({self.failed_evaluations} failed), seed {self.seed}, {self.wall_time_s:.2f} s wall"
        )
        return "\n".join(lines)


class _Bar:
    """tqdm progress bar over generations: best cost and simulations per second."""

    def __init__(self, enabled: bool, label: str) -> None:
        self._bar = None
        if enabled:
            try:
                from tqdm.auto import tqdm
            except ImportError:  # pragma: no cover - tqdm is a dependency
                return
            self._bar = tqdm(desc=label, unit="gen", leave=True, file=sys.stderr)

    def update(self, r: dict[str, Any]) -> None:
        if self._bar is None:
            return
        if self._bar.total is None:
            self._bar.total = int(r["max_generations"]) + 1
        self._bar.n = int(r["generation"]) + 1
        best = r.get("best_cost")
        self._bar.set_postfix(
            best="none" if best is None else f"{best:.3e} m",
            evals=r["evaluations"],
            evals_s=f"{r['evaluations_per_s']:.1f}",
            stall=r["stall_count"],
            refresh=False,
        )
        self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _run(
    core_fn: Callable[..., dict[str, Any]],
    label: str,
    scenario: Any,
    *,
    threads: int | None,
    progress: bool,
    callback: Callable[[dict[str, Any]], Any] | None,
    **overrides: Any,
) -> PlanResult:
    sc = _as_scenario(scenario)
    if threads is not None and (not isinstance(threads, int) or threads < 1):
        raise PlanError(f"invalid value for `threads`: {threads!r} (must be an integer >= 1)")
    if callback is not None and not callable(callback):
        raise PlanError(f"callback must be callable, not {type(callback).__name__}")
    bar = _Bar(bool(progress) and sys.stderr.isatty(), label)

    def observe(report: dict[str, Any]) -> Any:
        bar.update(report)
        if callback is not None:
            return callback(report)
        return None

    start = time.perf_counter()
    try:
        d = core_fn(sc, threads=threads, progress=observe, **overrides)
    except InterruptedRun as exc:
        partial = getattr(exc, "result", None)
        if isinstance(partial, dict):
            exc.result = PlanResult.from_core(
                partial, wall_time_s=time.perf_counter() - start, threads=threads
            )
        raise
    finally:
        bar.close()
    return PlanResult.from_core(d, wall_time_s=time.perf_counter() - start, threads=threads)


def plan(
    scenario: Any,
    *,
    threads: int | None = None,
    progress: bool = True,
    callback: Callable[[dict[str, Any]], Any] | None = None,
    seed: int | None = None,
    generations: int | None = None,
    population: int | None = None,
    stall_generations: int | None = None,
    direction_weight: float | None = None,
    target_cost: float | None = None,
) -> PlanResult:
    """Plan the constant base torque (N·m) and straight start angle (rad) that bring the tip
    closest to the scenario's target, with the GA settings of its ``[plan]`` table.

    ``scenario`` is a path or a ``trunkrs._core.Scenario``. ``threads``: rayon threads (default:
    all cores; the result does not depend on it). ``progress``: show a tqdm bar on stderr when
    it is a terminal. ``callback(report)`` is called after every generation with a dict
    (generation, max_generations, best_cost, mean_cost, best_x, evaluations, failed_evaluations,
    feasible_count, stall_count, elapsed_s, evaluations_per_s); returning ``False`` stops the run.
    ``seed``, ``generations``, ``population``, ``stall_generations`` override ``[plan]``;
    ``target_cost`` (m) stops as soon as the cost is at most that. ``direction_weight`` (m per
    unit of 1 − cos, default 0.05) weighs the target's velocity/orientation terms, if any.

    Raises ``ScenarioError`` for an invalid scenario file, ``PlanError`` for invalid planner
    settings, ``InterruptedRun`` (with ``.result``) on Ctrl-C.
    """
    return _run(
        _core.plan,
        "plan",
        scenario,
        threads=threads,
        progress=progress,
        callback=callback,
        seed=seed,
        generations=generations,
        population=population,
        stall_generations=stall_generations,
        direction_weight=direction_weight,
        target_cost=target_cost,
    )


def plan_obstacles(
    scenario: Any,
    *,
    threads: int | None = None,
    progress: bool = True,
    callback: Callable[[dict[str, Any]], Any] | None = None,
    seed: int | None = None,
    generations: int | None = None,
    population: int | None = None,
    stall_generations: int | None = None,
    direction_weight: float | None = None,
    target_cost: float | None = None,
) -> PlanResult:
    """Plan positions and radii (m) of the scenario's obstacles (as many as its ``[[obstacle]]``
    entries; their values are ignored) within ``plan.position_bounds`` and
    ``plan.radius_bounds``, for the scenario's fixed torque and start (paper §4.3). The target
    may ask for a tip velocity direction and a last-link orientation; ``direction_weight`` (m per
    unit of 1 − cos, default 0.05) weighs them against distance. Other arguments as :func:`plan`.
    """
    return _run(
        _core.plan_obstacles,
        "plan-obstacles",
        scenario,
        threads=threads,
        progress=progress,
        callback=callback,
        seed=seed,
        generations=generations,
        population=population,
        stall_generations=stall_generations,
        direction_weight=direction_weight,
        target_cost=target_cost,
    )


@dataclass(frozen=True, eq=False)
class CostMap:
    """Minimum tip–target distance over a grid of (start angle, torque) (paper Fig. 4a).

    ``distance[i, j]`` is for ``torques[i]`` and ``angles[j]``; NaN where the straight start pose
    intersects an obstacle (``blocked``) or the simulation failed (``failed``).
    """

    angles: np.ndarray
    torques: np.ndarray
    distance: np.ndarray
    cost: np.ndarray
    t_closest: np.ndarray
    blocked: int
    failed: int
    wall_time_s: float

    def argmin(self) -> tuple[float, float, float]:
        """(torque, angle, distance) of the best grid point."""
        if np.all(np.isnan(self.distance)):
            raise PlanError("the cost map has no finite entry")
        i, j = np.unravel_index(np.nanargmin(self.distance), self.distance.shape)
        return float(self.torques[i]), float(self.angles[j]), float(self.distance[i, j])


def _plan_table(sc: _core.Scenario) -> dict[str, Any]:
    return json.loads(sc.to_json())["plan"]


def cost_map(
    scenario: Any,
    angles: Sequence[float] | np.ndarray | int = 41,
    torques: Sequence[float] | np.ndarray | int = 41,
    *,
    threads: int | None = None,
) -> CostMap:
    """Evaluate the closest approach on the grid ``torques × angles`` in one parallel batch.

    ``angles`` and ``torques`` are sequences of values (rad, N·m) or counts of evenly spaced
    values spanning ``plan.angle_bounds`` and ``plan.torque_bounds``. The ``|τ|`` constraint is
    not applied (the map shows the whole landscape). Not interruptible: size the grid to taste
    (each point is one simulation).
    """
    sc = _as_scenario(scenario)
    p = _plan_table(sc)

    def axis(v: Any, bounds: Sequence[float], name: str) -> list[float]:
        if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
            if v < 1:
                raise PlanError(f"invalid value for `{name}`: {v} (need at least 1 grid point)")
            return [float(x) for x in np.linspace(bounds[0], bounds[1], int(v))]
        return [float(x) for x in np.asarray(v, dtype=float).ravel()]

    a = axis(angles, p["angle_bounds"], "angles")
    t = axis(torques, p["torque_bounds"], "torques")
    start = time.perf_counter()
    d = _core.cost_map(sc, a, t, threads=threads)
    return CostMap(
        angles=np.asarray(d["angles"]),
        torques=np.asarray(d["torques"]),
        distance=np.asarray(d["distance"]),
        cost=np.asarray(d["cost"]),
        t_closest=np.asarray(d["t_closest"]),
        blocked=int(d["blocked"]),
        failed=int(d["failed"]),
        wall_time_s=time.perf_counter() - start,
    )

"""Obstacle-position uncertainty (paper §4.1, Fig. 3): the torque and start angle are exact, and
each obstacle's centre coordinates are scaled by (1 + P/100·U(−1, 1)) independently (radii kept).
The paper's finding is that the spread of the tip paths grows after the contact. The SD is of the
tip's radius by default, as in Table 1 (``quantity="position"``: of the tip position, the words of
Fig. 3b's caption)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from trunkrs.analysis._common import AnalysisError, check_positive, nominal_inputs, obstacles_of
from trunkrs.analysis.ensemble import Ensemble, run_ensemble
from trunkrs.analysis.noise import check_points, check_runs, level_rng
from trunkrs.limits import DEFAULT_MAX_RUNS, check_threads
from trunkrs.simulation import ScenarioLike

OBSTACLE_STREAM = 1
"""Random stream of the obstacle noise (the torque/angle noise uses stream 0)."""


def obstacle_layouts(
    obstacles: np.ndarray, noise_pct: float, runs: int, seed: int
) -> list[np.ndarray]:
    """``runs`` perturbed copies of ``obstacles (K, 3)``: x and y scaled by (1 + P/100·U(−1, 1))."""
    rng = level_rng(seed, noise_pct, OBSTACLE_STREAM)
    k = obstacles.shape[0]
    out = []
    for _ in range(runs):
        o = obstacles.copy()
        o[:, :2] *= 1.0 + noise_pct / 100.0 * rng.uniform(-1.0, 1.0, (k, 2))
        out.append(o)
    return out


@dataclass(frozen=True)
class ObstacleNoiseResult:
    """The Fig. 3 ensemble and its spread before and after the contact (m), of the SD of
    ``ensemble.quantity``."""

    ensemble: Ensemble
    sd_before_m: float
    """SD(S) at the median first-contact S."""
    sd_after_max_m: float
    """Largest SD(S) after the contact."""
    sd_end_m: float
    """SD at S = 1 (the end of the paths)."""

    @property
    def growth(self) -> float:
        """``sd_after_max_m / sd_before_m`` (> 1: the spread grew after the contact); NaN when
        no run touched."""
        if not math.isfinite(self.sd_before_m):
            return float("nan")  # no run touched an obstacle
        return self.sd_after_max_m / self.sd_before_m if self.sd_before_m > 0 else float("inf")

    def to_csv(self) -> str:
        """One-row CSV of the result."""
        e = self.ensemble
        head = (
            "obstacle_noise_pct,quantity,along,runs,touched,contact_s,sd_before_m,sd_after_max_m,"
            "sd_end_m,growth"
        )
        row = (
            f"{e.noise_pct!r},{e.quantity},{e.along},{e.env.runs},{int(e.touched.sum())},"
            f"{e.contact_s!r},"
            f"{self.sd_before_m!r},{self.sd_after_max_m!r},{self.sd_end_m!r},{self.growth!r}"
        )
        return head + "\n" + row + "\n"


def obstacle_noise_study(
    scenario: ScenarioLike,
    noise_pct: float = 1.0,
    *,
    runs: int = 100,
    seed: int = 0,
    points: int = 501,
    along: str = "arc",
    quantity: str = "r",
    threads: int | None = None,
    client: Any = None,
    progress: bool = True,
    max_runs: int = DEFAULT_MAX_RUNS,
) -> ObstacleNoiseResult:
    """Run Fig. 3: ``runs`` simulations with the obstacle centres perturbed by ±``noise_pct`` %;
    S along the arc length or time (``along``) and the SD of ``quantity``, as in
    :func:`trunkrs.analysis.noise_study`, with the same caps (``runs`` at most ``max_runs``,
    default 100 000; ``points``, ``threads``; :mod:`trunkrs.limits`)."""
    p = check_positive("obstacle_noise", noise_pct)
    runs = check_runs(runs, max_runs)
    points = check_points(points)
    threads = check_threads(threads, AnalysisError)
    sc, torque, angle = nominal_inputs(scenario)
    obs = obstacles_of(sc)
    if obs.shape[0] == 0:
        raise AnalysisError("invalid scenario for obstacle noise: it has no [[obstacle]]")
    layouts = obstacle_layouts(obs, p, runs, seed)
    ens = run_ensemble(
        sc,
        torques=np.full(runs, torque),
        angles=np.full(runs, angle),
        layouts=layouts,
        label=f"obstacle position ±{p:g} %",
        noise_pct=p,
        points=points,
        along=along,
        quantity=quantity,
        threads=threads,
        client=client,
        progress=progress,
    )
    sd = ens.sd
    s_c = ens.contact_s
    if not math.isfinite(s_c):
        nan = float("nan")
        return ObstacleNoiseResult(ens, nan, nan, float(sd[-1]))
    before = float(np.interp(s_c, ens.env.S, sd))
    after = float(sd[ens.env.S >= s_c].max())
    return ObstacleNoiseResult(ens, before, after, float(sd[-1]))

"""An ensemble: many runs of one scenario with perturbed inputs, their trajectories on a common
S grid (:mod:`trunkrs.analysis.parametrise`) and where along S they first touched an obstacle."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from trunkrs._args import MAX_INT
from trunkrs.analysis._common import AnalysisError
from trunkrs.analysis.parametrise import (
    Envelope,
    check_along,
    check_quantity,
    envelope,
    normalised_arc_length,
    time_envelope,
)
from trunkrs.analysis.scaleout import flatten, run_sweep
from trunkrs.limits import (
    DEFAULT_MAX_RUNS,
    MAX_ENVELOPE_POINTS,
    cap_error,
    check_count,
    check_threads,
)
from trunkrs.simulation import Scenario
from trunkrs.trajectory import Trajectory


def first_onset(traj: Trajectory) -> float | None:
    """Time (s) of the first contact onset, or ``None`` if the run never touched an obstacle."""
    times = [e.t for e in traj.events if e.kind == "onset"]
    return min(times) if times else None


@dataclass
class Ensemble:
    """Runs of one perturbed sweep. Arrays hold the successful runs only, in input order."""

    label: str
    """What was perturbed, e.g. ``"torque+angle ±50%"``."""
    noise_pct: float
    """Noise amplitude a: inputs were scaled by (1 + a/100·U(−1, 1)), %."""
    torques: np.ndarray
    """Base torque of each run, N·m."""
    angles: np.ndarray
    """Straight start angle of each run, rad."""
    obstacles: list[np.ndarray] | None
    """Obstacle layout of each run (``(K, 3)`` m), when they were perturbed."""
    trajectories: list[Trajectory]
    failed: int
    """Runs the solver could not finish (left out of every statistic)."""
    env: Envelope
    onset_t: np.ndarray
    """First-contact time of each run, s (NaN: no contact)."""
    onset_s: np.ndarray
    """Normalised arc length of the tip at the first contact of each run (NaN: no contact)."""
    index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    """Position of each successful run in the sweep's inputs."""
    errors: list[str] = field(default_factory=list)
    along: str = "arc"
    """How S is defined: ``"arc"`` (normalised arc length) or ``"time"`` (t/T)."""
    quantity: str = "r"
    """What :attr:`sd` is the SD of: ``"r"`` (the tip's radius, Fig. 2c) or ``"position"``."""

    @property
    def sd(self) -> np.ndarray:
        """SD across the runs along S of :attr:`quantity`, ``(G,)`` m."""
        return self.env.sd_of(self.quantity)

    def take(self, rows: np.ndarray, *, label: str | None = None, failed: int = 0) -> Ensemble:
        """The ensemble of the runs ``rows`` (positions among the successful runs), on the same
        S grid: e.g. the first 10 of 100 runs, the paper's count, without simulating again."""
        idx = np.asarray(rows, dtype=int).reshape(-1)
        if idx.size < 2:
            raise AnalysisError(f"invalid ensemble {self.label!r}: fewer than 2 runs to take")
        n = self.env.runs
        if idx.min() < 0 or idx.max() >= n:
            raise AnalysisError(
                f"invalid value for `rows`: {idx.tolist()} (the ensemble has runs 0..{n - 1})"
            )
        e = self.env
        env = Envelope(S=e.S, tips=e.tips[idx], r=e.r[idx], phi=e.phi[idx], t=e.t[idx])
        return Ensemble(
            label=self.label if label is None else label,
            noise_pct=self.noise_pct,
            torques=self.torques[idx],
            angles=self.angles[idx],
            obstacles=None if self.obstacles is None else [self.obstacles[k] for k in idx],
            trajectories=[self.trajectories[k] for k in idx],
            failed=failed,
            env=env,
            onset_t=self.onset_t[idx],
            onset_s=self.onset_s[idx],
            index=self.index[idx],
            errors=[],
            along=self.along,
            quantity=self.quantity,
        )

    @property
    def touched(self) -> np.ndarray:
        """Which runs touched an obstacle, ``(R,)`` bool."""
        return np.isfinite(self.onset_t)

    @property
    def contact_s(self) -> float:
        """Median S of the first contact over the runs that touched (NaN if none did)."""
        s = self.onset_s[self.touched]
        return float(np.median(s)) if s.size else float("nan")


def run_ensemble(
    scenario: Scenario,
    *,
    torques: np.ndarray,
    angles: np.ndarray,
    layouts: list[np.ndarray] | None = None,
    label: str,
    noise_pct: float,
    points: int = 501,
    along: str = "arc",
    quantity: str = "r",
    threads: int | None = None,
    client: Any = None,
    progress: bool = True,
    max_runs: int = DEFAULT_MAX_RUNS,
) -> Ensemble:
    """Simulate every (torque, angle, layout) in one sweep and collect the ensemble; S is
    parametrised ``along`` the arc length or time, and :attr:`Ensemble.sd` is the SD of
    ``quantity`` (:mod:`trunkrs.analysis.parametrise`). Every trajectory is held until the
    ensemble is made, so the runs (the length of ``torques``) are capped by ``max_runs``
    (default 100 000; raise it explicitly), ``points`` and ``threads`` as in
    :func:`trunkrs.analysis.noise_study` (:mod:`trunkrs.limits`)."""
    check_along(along)
    check_quantity(quantity)
    max_runs = check_count("max_runs", max_runs, 1, MAX_INT, AnalysisError)
    if len(torques) > max_runs:
        raise cap_error("torques", f"{len(torques)} runs", max_runs, AnalysisError, "max_runs=")
    points = check_count("points", points, 2, MAX_ENVELOPE_POINTS, AnalysisError)
    threads = check_threads(threads, AnalysisError)
    results = flatten(
        run_sweep(
            scenario,
            torques=list(torques),
            angles=list(angles),
            layouts=layouts,
            threads=threads,
            client=client,
            progress=progress,
            label=label,
        )
    )
    ok = [k for k, r in enumerate(results) if not isinstance(r, Exception)]
    errors = [f"run {k}: {r}" for k, r in enumerate(results) if isinstance(r, Exception)]
    if not ok:
        raise AnalysisError(f"invalid ensemble {label!r}: all {len(results)} runs failed")
    trajs = [results[k] for k in ok]
    onset_t = np.array([np.nan if first_onset(t) is None else first_onset(t) for t in trajs])
    if along == "time":
        env = time_envelope([t.tip for t in trajs], [t.t for t in trajs], points=points)
        onset_s = onset_t / float(env.t[0, -1])
    else:
        env = envelope([t.tip for t in trajs], [t.t for t in trajs], points=points)
        onset_s = np.array(
            [
                np.nan
                if not np.isfinite(ot)
                else float(np.interp(ot, t.t, normalised_arc_length(t.tip)))
                for t, ot in zip(trajs, onset_t, strict=True)
            ]
        )
    return Ensemble(
        label=label,
        noise_pct=float(noise_pct),
        torques=np.asarray(torques, dtype=float)[ok],
        angles=np.asarray(angles, dtype=float)[ok],
        obstacles=None if layouts is None else [layouts[k] for k in ok],
        trajectories=trajs,
        failed=len(results) - len(ok),
        env=env,
        onset_t=onset_t,
        onset_s=onset_s,
        index=np.asarray(ok, dtype=int),
        errors=errors,
        along=along,
        quantity=quantity,
    )

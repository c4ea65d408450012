"""The interaction split of paper §5.2 (Fig. 11): the runs of an ensemble that touched an obstacle
against those that did not, in Cartesian form and in polar form (polar angle of the tip from the
base against its radius). Runs simulated without any obstacle (the paper's five obstacle-free
trials) can be added to the non-touching group."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trunkrs.analysis.ensemble import Ensemble
from trunkrs.trajectory import Trajectory


@dataclass(frozen=True)
class GroupStats:
    """Spread of one group of runs."""

    runs: int
    final_sd_m: float
    """SD of the final tip positions (root of the summed x and y variances), m (NaN if < 2 runs)."""
    final_radius_mean_m: float
    """Mean final distance of the tip from the base, m."""
    final_radius_sd_m: float
    """SD of the final distances of the tip from the base (the quantity of Table 1), m (NaN if
    < 2 runs)."""


@dataclass(frozen=True)
class InteractionSplit:
    """The two groups of Fig. 11."""

    touched: list[Trajectory]
    untouched: list[Trajectory]
    touched_stats: GroupStats
    untouched_stats: GroupStats


def _stats(trajs: list[Trajectory]) -> GroupStats:
    if not trajs:
        nan = float("nan")
        return GroupStats(0, nan, nan, nan)
    ends = np.array([t.tip[-1] for t in trajs])
    radii = np.hypot(ends[:, 0], ends[:, 1])
    many = len(trajs) > 1
    sd = float(np.sqrt(ends.var(axis=0).sum())) if many else float("nan")
    sd_r = float(radii.std()) if many else float("nan")
    return GroupStats(len(trajs), sd, float(radii.mean()), sd_r)


def interaction_split(ens: Ensemble, free_runs: list[Trajectory] | None = None) -> InteractionSplit:
    """Split ``ens`` by whether each run touched an obstacle; ``free_runs`` join the
    non-touching group."""
    touched = [t for t, hit in zip(ens.trajectories, ens.touched, strict=True) if hit]
    untouched = [t for t, hit in zip(ens.trajectories, ens.touched, strict=True) if not hit]
    untouched += list(free_runs or [])
    return InteractionSplit(touched, untouched, _stats(touched), _stats(untouched))

"""The workspace of the flexible arm against a rigid arm (paper §5.2, Fig. 12).

Flexible arm: random motions of the scenario's chain among its obstacles. The motion family is the
paper's own actuation: a constant base torque from a straight start, with

- the torque's magnitude uniform in [``torque_min``, ``torque_max``] and its sign ±1 with equal
  odds (defaults: the scenario's ``plan.min_abs_torque`` and the largest magnitude of
  ``plan.torque_bounds``, i.e. the planner's search space),
- the start angle uniform in ``plan.angle_bounds``,

each run for the scenario's duration. Every tip position along every path (the segments between
output samples are filled in at half a cell) marks its cell of a square grid; the workspace is the
area of the marked cells. Start angles whose straight chain meets an obstacle are not simulated and
are counted as ``blocked``.

Rigid arm: a straight link of the chain's length L pivoting at the base among the same obstacles.
Its workspace is the area its body sweeps over its collision-free angles: the disc of radius L
minus each obstacle's angular shadow (angles at which the segment [0, L] meets the obstacle).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from trunkrs._args import MAX_INT
from trunkrs.analysis._common import AnalysisError, obstacles_of, total_length
from trunkrs.analysis.rigid_arm import in_shadow, rigid_area, rigid_mask
from trunkrs.analysis.scaleout import run_sweep
from trunkrs.limits import DEFAULT_MAX_SAMPLES, MAX_CELLS, check_count, check_threads
from trunkrs.simulation import ScenarioLike, as_scenario

WORKSPACE_STREAM = 2
"""Random stream of the workspace inputs."""


# ---------------------------------------------------------------- flexible arm (sampled)


@dataclass(frozen=True)
class Grid:
    """A square grid of ``n × n`` cells of side ``cell`` (m) covering [−half, half]²."""

    half: float
    n: int

    @property
    def cell(self) -> float:
        """Cell side, m."""
        return 2.0 * self.half / self.n

    @property
    def centres(self) -> np.ndarray:
        """Cell-centre coordinates along one axis, ``(n,)`` m."""
        return -self.half + (np.arange(self.n) + 0.5) * self.cell


def rigid_cells(obstacles: np.ndarray, length: float, grid: Grid) -> np.ndarray:
    """Cells the rigid arm's body touches, ``(n, n)`` bool: a cell counts if its centre or any
    corner is covered, so that cells cut by the rim or a shadow edge are not counted as reached
    by the flexible arm only."""
    xs = grid.centres
    mask = rigid_mask(obstacles, length, xs, xs)
    h = 0.5 * grid.cell
    for dx in (-h, h):
        for dy in (-h, h):
            mask |= rigid_mask(obstacles, length, xs + dx, xs + dy)
    return mask


def occupancy_reducer(results: list[Any], half: float, n: int) -> tuple[np.ndarray, int]:
    """Reduce a chunk to (occupied cells ``(n, n)`` bool indexed [y, x], failed runs)."""
    grid = np.zeros((n, n), dtype=bool)
    cell = 2.0 * half / n
    failed = 0
    for r in results:
        if isinstance(r, Exception):
            failed += 1
            continue
        tip = r.tip
        seg = np.diff(tip, axis=0)
        steps = np.maximum(1, np.ceil(np.hypot(*seg.T) / (0.5 * cell)).astype(int))
        # Fill each segment in at half a cell so fast passes leave no holes.
        rep = np.repeat(np.arange(seg.shape[0]), steps)
        frac = np.concatenate([np.arange(k) / k for k in steps])
        pts = np.vstack([tip[rep] + seg[rep] * frac[:, None], tip[-1:]])
        ij = np.floor((pts + half) / cell).astype(int)
        ok = (ij >= 0).all(axis=1) & (ij < n).all(axis=1)
        grid[ij[ok, 1], ij[ok, 0]] = True
    return grid, failed


def workspace_inputs(
    scenario: Any,
    samples: int,
    seed: int,
    torque_range: tuple[float, float] | None = None,
    angle_range: tuple[float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, tuple[float, float], tuple[float, float]]:
    """The random (torques N·m, start angles rad) of the motion family, and the ranges used."""
    plan = scenario.plan
    if torque_range is None:
        tb = plan["torque_bounds"]
        torque_range = (float(plan["min_abs_torque"]), float(max(abs(tb[0]), abs(tb[1]))))
    if angle_range is None:
        angle_range = (float(plan["angle_bounds"][0]), float(plan["angle_bounds"][1]))
    lo, hi = torque_range
    if not (0.0 <= lo <= hi and math.isfinite(hi) and hi > 0.0):
        raise AnalysisError(
            f"invalid value for `torque_range`: {torque_range} (need 0 <= min <= max, max > 0)"
        )
    if not (angle_range[0] < angle_range[1]):
        raise AnalysisError(f"invalid value for `angle_range`: {angle_range} (need min < max)")
    rng = np.random.default_rng([int(seed), WORKSPACE_STREAM])
    mag = rng.uniform(lo, hi, samples)
    sign = np.where(rng.random(samples) < 0.5, -1.0, 1.0)
    angles = rng.uniform(angle_range[0], angle_range[1], samples)
    return sign * mag, angles, (lo, hi), (float(angle_range[0]), float(angle_range[1]))


@dataclass
class WorkspaceResult:
    """Both workspaces on one grid, and their areas (m²)."""

    grid: Grid
    flexible: np.ndarray
    """Cells the flexible arm's tip reached, ``(n, n)`` bool indexed [y, x]."""
    rigid: np.ndarray
    """Cells the rigid arm's body touches (centre or a corner), ``(n, n)`` bool."""
    obstacles: np.ndarray
    length_m: float
    samples: int
    blocked: int
    failed: int
    seed: int
    torque_range: tuple[float, float]
    angle_range: tuple[float, float]
    wall_time_s: float
    rigid_area_m2: float
    """Analytic rigid-arm area: (2π − shadow) · L² / 2."""

    @property
    def flexible_area_m2(self) -> float:
        """Area of the cells the flexible arm's tip reached."""
        return float(self.flexible.sum()) * self.grid.cell**2

    @property
    def flexible_only(self) -> np.ndarray:
        """Cells only the flexible arm reaches, ``(n, n)`` bool."""
        return self.flexible & ~self.rigid

    @property
    def flexible_only_area_m2(self) -> float:
        """Area the flexible arm's tip reaches and the rigid arm's body does not."""
        return float(self.flexible_only.sum()) * self.grid.cell**2

    def to_dict(self) -> dict[str, Any]:
        """The ``workspace.json`` document."""
        return {
            "flexible_area_m2": self.flexible_area_m2,
            "rigid_area_m2": self.rigid_area_m2,
            "flexible_only_area_m2": self.flexible_only_area_m2,
            "rigid_cells_area_m2": float(self.rigid.sum()) * self.grid.cell**2,
            "length_m": self.length_m,
            "samples": self.samples,
            "blocked_starts": self.blocked,
            "failed": self.failed,
            "seed": self.seed,
            "cell_m": self.grid.cell,
            "grid_cells": self.grid.n,
            "torque_magnitude_range_Nm": list(self.torque_range),
            "angle_range_rad": list(self.angle_range),
            "motion_family": "constant base torque of random sign, |tau| and start angle uniform",
            "obstacles": self.obstacles.tolist(),
            "wall_time_s": self.wall_time_s,
        }


def workspace(
    scenario: ScenarioLike,
    samples: int = 1000,
    *,
    seed: int = 0,
    cells: int = 160,
    torque_range: tuple[float, float] | None = None,
    angle_range: tuple[float, float] | None = None,
    threads: int | None = None,
    client: Any = None,
    chunk_size: int = 32,
    progress: bool = True,
    max_samples: int = DEFAULT_MAX_SAMPLES,
) -> WorkspaceResult:
    """Sample ``samples`` random motions (family in the module docstring) and compare the tip's
    workspace with the rigid arm's on a grid of ``cells × cells`` over [−L, L]².

    Caps (:mod:`trunkrs.limits`, checked before anything is allocated): ``samples`` at most
    ``max_samples`` (default 100 000; raise it explicitly), ``cells`` at most 2000 per side and
    ``threads`` at most 256 (hard)."""
    max_samples = check_count("max_samples", max_samples, 1, MAX_INT, AnalysisError)
    samples = check_count(
        "samples", samples, 1, max_samples, AnalysisError, "max_samples= (--max-samples)"
    )
    cells = check_count("cells", cells, 2, MAX_CELLS, AnalysisError)
    threads = check_threads(threads, AnalysisError)
    chunk_size = check_count("chunk_size", chunk_size, 1, MAX_INT, AnalysisError)
    sc = as_scenario(scenario)
    length = total_length(sc)
    obs = obstacles_of(sc)
    torques, angles, tr, ar = workspace_inputs(sc, int(samples), seed, torque_range, angle_range)
    grid = Grid(half=length * 1.0001, n=int(cells))
    # A straight start that meets an obstacle (radius grown by the link thickness) is not a pose
    # the chain can be in: skip it rather than simulate a chain inside the obstacle.
    thick = obs.copy()
    thick[:, 2] += float(sc.thickness)
    free = ~in_shadow(angles, thick, length)
    blocked = int((~free).sum())
    start = time.perf_counter()
    chunks = run_sweep(
        sc,
        torques=list(torques[free]),
        angles=list(angles[free]),
        reducer=occupancy_reducer,
        reducer_args=(grid.half, grid.n),
        threads=threads,
        client=client,
        chunk_size=chunk_size,
        progress=progress,
        label="workspace",
    )
    wall = time.perf_counter() - start
    occ = np.zeros((grid.n, grid.n), dtype=bool)
    failed = 0
    for g, f in chunks:
        occ |= g
        failed += f
    return WorkspaceResult(
        grid=grid,
        flexible=occ,
        rigid=rigid_cells(obs, length, grid),
        obstacles=obs,
        length_m=length,
        samples=int(samples),
        blocked=blocked,
        failed=failed,
        seed=int(seed),
        torque_range=tr,
        angle_range=ar,
        wall_time_s=wall,
        rigid_area_m2=rigid_area(obs, length),
    )

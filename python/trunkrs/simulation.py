"""Loading scenarios and running simulations (single and batched) through the compiled core."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from trunkrs import _core
from trunkrs.trajectory import Trajectory

Scenario = _core.Scenario

ScenarioLike = Scenario | str | Path


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file (design notes §2).

    Raises ``trunkrs.ScenarioError`` naming the key and the value of anything invalid.
    """
    return Scenario.from_path(Path(path))


def as_scenario(scenario: ScenarioLike) -> Scenario:
    """Accept a ``Scenario`` or a path to a scenario file."""
    if isinstance(scenario, Scenario):
        return scenario
    return load_scenario(scenario)


def link_lengths(scenario: Scenario) -> np.ndarray:
    """Link lengths of the scenario's chain, m."""
    return np.asarray(json.loads(scenario.to_json())["chain"]["lengths"], dtype=float)


def _obstacle_array(obstacles: np.ndarray | Sequence[Sequence[float]] | None) -> np.ndarray | None:
    if obstacles is None:
        return None
    a = np.asarray(obstacles, dtype=float)
    if a.size == 0:
        return np.zeros((0, 3))
    return np.ascontiguousarray(a.reshape(-1, 3) if a.ndim == 1 else a)


def simulate(
    scenario: ScenarioLike,
    *,
    torque: float | None = None,
    angle: float | None = None,
    obstacles: np.ndarray | Sequence[Sequence[float]] | None = None,
) -> Trajectory:
    """Simulate a scenario; optionally override the constant base torque (N·m), the straight
    start angle (rad, from +x) or the obstacles (``(K, 3)``: x, y, radius in m)."""
    sc = as_scenario(scenario)
    d = _core.simulate(sc, torque=torque, angle=angle, obstacles=_obstacle_array(obstacles))
    return Trajectory.from_core(d, link_lengths(sc))


def simulate_batch(
    scenario: ScenarioLike,
    *,
    torques: Sequence[float] | np.ndarray | None = None,
    angles: Sequence[float] | np.ndarray | None = None,
    obstacle_layouts: Sequence[np.ndarray] | None = None,
    threads: int | None = None,
    raise_on_error: bool = True,
) -> list[Trajectory | Exception]:
    """Simulate many (torque, angle, obstacle layout) variants of one scenario in parallel, with
    the GIL released. Sequences given must have equal lengths. With ``raise_on_error=False`` a
    failed simulation appears in the list as its exception instead of aborting the batch."""
    sc = as_scenario(scenario)
    layouts = None
    if obstacle_layouts is not None:
        layouts = [_obstacle_array(o) for o in obstacle_layouts]
    out = _core.simulate_batch(
        sc,
        torques=None if torques is None else [float(x) for x in torques],
        angles=None if angles is None else [float(x) for x in angles],
        obstacle_layouts=layouts,
        threads=threads,
        raise_on_error=raise_on_error,
    )
    lengths = link_lengths(sc)
    return [r if isinstance(r, Exception) else Trajectory.from_core(r, lengths) for r in out]

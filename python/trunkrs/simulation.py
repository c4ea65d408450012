"""Loading scenarios and running simulations (single and batched) through the compiled core.

Every override (``torque``, ``angle``, ``obstacles``, batch arrays) goes through the core's one
validation path, the same as a scenario file: a start pose inside an obstacle, a NaN torque or a
negative radius is a :class:`~trunkrs.errors.ScenarioError` naming the key (and, in a batch, the
item). Ctrl-C stops a run within a fraction of a second and raises
:class:`~trunkrs.errors.InterruptedRun` whose ``result`` holds what was finished."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs import _core
from trunkrs._args import float_arg, int_arg
from trunkrs.errors import InterruptedRun, ScenarioError
from trunkrs.limits import check_threads
from trunkrs.trajectory import Trajectory

Scenario = _core.Scenario

ScenarioLike = Scenario | str | Path


def toml_text(doc: Mapping[str, Any], header: str = "") -> str:
    """TOML text of a scenario document (a dict laid out as the file, docs/scenario.md), written
    by the same TOML library that reads scenario files; ``header`` becomes leading ``#`` lines.
    Only the keys given are written (a template stays short); it is not validated here, so
    validate with ``Scenario.from_dict(doc)`` where the file must load."""
    lines = [f"# {c}" if c else "#" for c in header.splitlines()]
    body = _core.toml_dumps(dict(doc))
    return ("\n".join(lines) + "\n\n" if lines else "") + body


def joint_positions(lengths: Sequence[float] | np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Joint positions ``(..., N+1, 2)`` in m (joint 0 the base at the origin) of absolute link
    angles ``theta`` ``(..., N)`` in rad for link ``lengths`` ``(N,)`` in m: the simulator's own
    kinematics, so ``joint_positions(sc.link_lengths, traj.theta)[:, -1]`` is ``traj.tip``."""
    return _core.joint_positions(
        np.ascontiguousarray(lengths, dtype=float), np.ascontiguousarray(theta, dtype=float)
    )


def closest_approach(
    t: Sequence[float] | np.ndarray,
    tip: np.ndarray,
    target: tuple[float, float],
    window: tuple[float, float] | None = None,
) -> dict[str, Any] | None:
    """The closest approach of a tip path (``tip`` ``(T, 2)`` m at times ``t`` ``(T,)`` s) to
    ``target`` (m): the planner's cost (paper Eq. 7), exact on the straight segments between
    samples, only within ``window`` = (t0, t1) s if given. A dict ``t`` (s), ``tip`` (m),
    ``distance`` (m), or ``None`` when no part of the path lies in the window."""
    return _core.closest_approach(
        np.ascontiguousarray(t, dtype=float),
        np.ascontiguousarray(tip, dtype=float).reshape(-1, 2),
        (float(target[0]), float(target[1])),
        None if window is None else (float(window[0]), float(window[1])),
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file (docs/scenario.md).

    Raises ``trunkrs.ScenarioError`` naming the key and the value of anything invalid.
    """
    from trunkrs.outputs import read_text_input

    # Read here, not in the core: the read is capped (docs/limits.md) and answers Ctrl-C while
    # a FIFO or pipe waits for data.
    text = read_text_input(path, "scenario", ScenarioError)
    return Scenario.from_toml(text, str(path))


def as_scenario(scenario: ScenarioLike) -> Scenario:
    """Accept a ``Scenario`` or a path to a scenario file."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, Path)):
        return load_scenario(scenario)
    raise ScenarioError(
        f"scenario must be a trunkrs Scenario or a path, not {type(scenario).__name__}"
    )


def link_lengths(scenario: Scenario) -> np.ndarray:
    """Link lengths of the scenario's chain, m."""
    return np.asarray(scenario.link_lengths, dtype=float)


def _obstacle_array(
    obstacles: np.ndarray | Sequence[Sequence[float]] | None, name: str = "obstacles"
) -> np.ndarray | None:
    if obstacles is None:
        return None
    try:
        a = np.asarray(obstacles, dtype=float)
    except (TypeError, ValueError):
        raise ScenarioError(
            f"invalid value for `{name}`: {obstacles!r} (must be numbers: x, y, radius in m)"
        ) from None
    if a.size == 0:
        return np.zeros((0, 3))
    if a.ndim == 1 and a.size % 3 == 0:
        a = a.reshape(-1, 3)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ScenarioError(
            f"invalid value for `{name}`: an array of shape {a.shape} (must be (K, 3): "
            "x, y, radius in m)"
        )
    return np.ascontiguousarray(a)


def simulate(
    scenario: ScenarioLike,
    *,
    torque: float | None = None,
    angle: float | None = None,
    obstacles: np.ndarray | Sequence[Sequence[float]] | None = None,
) -> Trajectory:
    """Simulate a scenario; optionally override the constant base torque (N·m), the straight
    start angle (rad, from +x) or the obstacles (``(K, 3)``: x, y, radius in m).

    Raises ``ScenarioError`` for an invalid override, ``SolverError`` when the integrator fails,
    ``InterruptedRun`` on Ctrl-C (``.result``: the :class:`Trajectory` so far)."""
    sc = as_scenario(scenario)
    lengths = link_lengths(sc)
    try:
        d = _core.simulate(
            sc,
            torque=float_arg("torque", torque, ScenarioError),
            angle=float_arg("angle", angle, ScenarioError),
            obstacles=_obstacle_array(obstacles),
        )
    except InterruptedRun as exc:
        if isinstance(exc.result, dict):
            exc.result = Trajectory.from_core(exc.result, lengths)
        raise
    return Trajectory.from_core(d, lengths)


def _floats(name: str, values: Sequence[float] | np.ndarray | None) -> list[float] | None:
    if values is None:
        return None
    try:
        return [float(x) for x in np.asarray(values, dtype=float).ravel()]
    except (TypeError, ValueError):
        raise ScenarioError(
            f"invalid value for `{name}`: {_shown(values)} (must be a sequence of numbers)"
        ) from None


def _shown(value: object) -> str:
    """``repr(value)``, cut to 60 characters, for an error message."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def simulate_batch(
    scenario: ScenarioLike,
    *,
    torques: Sequence[float] | np.ndarray | None = None,
    angles: Sequence[float] | np.ndarray | None = None,
    obstacle_layouts: Sequence[np.ndarray] | None = None,
    threads: int | None = None,
    raise_on_error: bool = True,
    progress: bool | Callable[[int], object] | None = None,
    max_items: int | None = None,
) -> list[Trajectory | Exception]:
    """Simulate many (torque, angle, obstacle layout) variants of one scenario in parallel, with
    the GIL released. Sequences given must have equal lengths; every item is validated before
    anything runs (messages say ``batch item i``). With ``raise_on_error=False`` a failed or
    invalid item appears in the list as its exception instead of aborting the batch.

    ``progress``: True for a progress display on stderr (a tqdm bar on a terminal, a line every
    few seconds otherwise), or a callable ``progress(done)`` called about every 50 ms with the
    number of finished simulations.
    At most ``max_items`` items (default 10 000; raise it explicitly for bigger batches).
    Ctrl-C raises ``InterruptedRun`` whose ``result`` is the list, ``None`` for unfinished
    items."""
    sc = as_scenario(scenario)
    layouts = None
    if obstacle_layouts is not None:
        if isinstance(obstacle_layouts, (str, bytes)) or not hasattr(obstacle_layouts, "__len__"):
            raise ScenarioError(
                f"invalid value for `obstacle_layouts`: {_shown(obstacle_layouts)} (must be a "
                "sequence of (k, 3) arrays of x, y, radius in m)"
            )
        layouts = [
            _obstacle_array(o, f"obstacle_layouts[{i}]") for i, o in enumerate(obstacle_layouts)
        ]
    torque_list, angle_list = _floats("torques", torques), _floats("angles", angles)
    lengths = link_lengths(sc)

    def wrap(r: object) -> object:
        if isinstance(r, dict):
            return Trajectory.from_core(r, lengths)
        return r

    counts = [len(v) for v in (torque_list, angle_list, layouts) if v is not None]
    bar = None
    callback = progress if callable(progress) else None
    if progress is True:
        from trunkrs.progress import Progress

        bar = Progress("simulate_batch", counts[0] if counts else 0, "sim")
        callback = bar.update
    try:
        out = _core.simulate_batch(
            sc,
            torques=torque_list,
            angles=angle_list,
            obstacle_layouts=layouts,
            threads=check_threads(threads, ScenarioError),
            raise_on_error=bool(raise_on_error),
            progress=callback,
            max_items=int_arg("max_items", max_items, 1, ScenarioError),
        )
    except InterruptedRun as exc:
        if isinstance(exc.result, list):
            exc.result = [wrap(r) for r in exc.result]
        raise
    finally:
        if bar is not None:
            bar.close()
    return [wrap(r) for r in out]  # type: ignore[misc]

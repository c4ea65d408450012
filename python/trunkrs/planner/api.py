"""Planning with the genetic algorithm of the compiled core (paper §4.1 and §4.3).

- :func:`plan` finds the constant base torque and straight start angle that bring the tip closest
  to the scenario's ``[target]`` (``kind="torque_angle"``, the default), or positions and radii
  for the scenario's movable obstacles for its fixed torque and start (``kind="obstacles"``;
  :func:`plan_obstacles` is that call).
- :func:`cost_map` evaluates the (start angle, torque) landscape of Fig. 4a in one parallel batch.

The GA runs in Rust with the GIL released. After each generation the progress display (a tqdm
bar on a terminal, a line every few seconds otherwise) and/or ``callback(report)`` are updated;
the callback may return ``False`` to stop the run. Ctrl-C stops within a fraction of a second
(the generation being computed is dropped) and raises :class:`trunkrs.errors.InterruptedRun`,
whose ``result`` attribute is the :class:`PlanResult` of the best point of the completed
generations.

Screening (docs/planner.md, "Screening"): by default (``[plan] screen = true``) the GA's
simulations, which only rank candidates, use the rigid contact model (the penalty law's fast
exact limit) at rtol 1e-4 and atol 1e-6; a scene with gates keeps its own model and
tolerances. ``[plan] rtol`` /
``atol`` (or the ``plan_rtol=`` / ``plan_atol=`` arguments) set their integrator tolerances and
``[plan] contact_model`` (or ``plan_contact_model=``) their contact model (``"rigid"`` or
``"penalty"``) explicitly; ``screen=False`` simulates as ``[sim]`` and ``[contact]`` say. The run
stops early once a verified best cost is within ``[plan] goal`` (default 1e-4 m); near it the
best point is refined locally (``[plan] refine``, or ``refine=``; docs/planner.md). The best point
is then re-simulated at the scenario's ``[sim]`` tolerances with its ``[contact]`` model:
:attr:`PlanResult.cost` and :attr:`PlanResult.distance` come from that verification,
:attr:`PlanResult.screen_cost` is the GA's own cost of the point.

Resource caps (docs/limits.md): a run may need at most ``max_evaluations`` simulations
(population × (generations + 1), default 250 000) and a cost map at most ``max_points`` grid
points (default 10 000); both are checked before anything runs and can be raised explicitly.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trunkrs import _core
from trunkrs._args import float_arg, int_arg, str_arg
from trunkrs.errors import InterruptedRun, PlanError
from trunkrs.planner.estimate import PlanEstimator
from trunkrs.progress import Progress

_log = logging.getLogger("trunkrs.planner")

__all__ = [
    "CostMap",
    "PlanProblem",
    "PlanResult",
    "connect_dask",
    "cost_map",
    "estimate_seconds",
    "plan",
    "plan_obstacles",
]

#: Default caps (the core's; docs/limits.md).
DEFAULT_MAX_EVALUATIONS = 250_000
DEFAULT_MAX_GRID_POINTS = 10_000


def _as_scenario(scenario: Any) -> _core.Scenario:
    if isinstance(scenario, _core.Scenario):
        return scenario
    if isinstance(scenario, (str, Path)):
        from trunkrs.simulation import load_scenario

        return load_scenario(scenario)
    inner = getattr(scenario, "inner", None) or getattr(scenario, "_core", None)
    if isinstance(inner, _core.Scenario):
        return inner
    raise PlanError(
        f"scenario must be a path or a trunkrs._core.Scenario, not {type(scenario).__name__}"
    )


#: The outcome of :func:`plan` (format: docs/model.md): a ``trunkrs._core.PlanResult`` with
#: typed getters over the core's result (identical for any thread count with the same seed),
#: the run's ``wall_time_s`` and ``threads`` and the ``scenario`` planned for; ``to_dict()`` /
#: ``to_json()`` give its JSON form, ``PlanResult.from_dict(d)`` reads it back, ``summary()`` is
#: the text both command-line tools print, ``simulate()`` the planned motion.
PlanResult = _core.PlanResult

#: The problems :func:`plan` solves (``kind=``).
PLAN_KINDS = ("torque_angle", "obstacles")


def _run(
    kind: str,
    scenario: Any,
    *,
    threads: int | None,
    progress: bool,
    callback: Callable[[dict[str, Any]], Any] | None,
    seed: Any,
    generations: Any,
    population: Any,
    stall_generations: Any,
    direction_weight: Any,
    target_cost: Any,
    max_evaluations: Any,
    plan_rtol: Any = None,
    plan_atol: Any = None,
    plan_contact_model: Any = None,
    screen: Any = None,
    goal: Any = None,
    refine: Any = None,
    client: Any = None,
    target_keys: dict[str, Any] | None = None,
) -> PlanResult:
    sc = _as_scenario(scenario)
    keys = {k: v for k, v in (target_keys or {}).items() if v is not None}
    if keys:
        sc = _with_target(sc, keys)
    threads = int_arg("threads", threads, 1, PlanError)
    overrides = {
        "seed": int_arg("plan.seed", seed, 0, PlanError),
        "generations": int_arg("plan.generations", generations, 1, PlanError),
        "population": int_arg("plan.population", population, 2, PlanError),
        "stall_generations": int_arg("plan.stall_generations", stall_generations, 1, PlanError),
        "direction_weight": float_arg("direction_weight", direction_weight, PlanError),
        "target_cost": float_arg("target_cost", target_cost, PlanError),
        "max_evaluations": int_arg("max_evaluations", max_evaluations, 1, PlanError),
        # Ranges are the core's rules (those of sim.rtol / sim.atol), errors naming the key.
        "plan_rtol": float_arg("plan.rtol", plan_rtol, PlanError),
        "plan_atol": float_arg("plan.atol", plan_atol, PlanError),
        # Its values ("penalty", "rigid") are the core's rule, errors naming the key.
        "plan_contact_model": str_arg("plan.contact_model", plan_contact_model, PlanError),
        "screen": _bool_arg("plan.screen", screen),
        # The core checks it (finite, >= 0), naming plan.goal.
        "goal": float_arg("plan.goal", goal, PlanError),
        "refine": _bool_arg("plan.refine", refine),
    }
    if callback is not None and not callable(callback):
        raise PlanError(f"callback must be callable, not {type(callback).__name__}")
    label = "plan-obstacles" if kind == "obstacles" else "plan"
    bar = Progress(label, None, "gen", quiet=not progress)
    evaluator = None if client is None else _dask_evaluator(client, sc, kind, overrides)

    stall = overrides["stall_generations"] or sc.plan["stall_generations"]
    goal = overrides["goal"] if overrides["goal"] is not None else sc.plan["goal"]
    estimator: PlanEstimator | None = None

    def observe(report: dict[str, Any]) -> Any:
        # The expected end and time left by the stall and goal rules, from the measured cost
        # of the recent simulations (trunkrs.planner.estimate); never past the cap.
        nonlocal estimator
        if estimator is None:
            estimator = PlanEstimator(
                max_generations=int(report["max_generations"]),
                stall_generations=stall,
                goal=goal,
            )
        forecast = estimator.update(report)
        report["forecast"] = forecast
        bar.set_total(forecast.end_generation + 1)
        best = report.get("best_cost")
        _log.debug(
            "%s: generation %d, best %s m, %d simulations, about %.1f s left",
            label,
            report["generation"],
            best,
            report["evaluations"],
            forecast.seconds_left,
        )
        bar.update(
            int(report["generation"]) + 1,
            left_s=forecast.seconds_left,
            best="none" if best is None else f"{best:.3e} m",
            evals=report["evaluations"],
            stall=report["stall_count"],
        )
        if callback is not None:
            return callback(report)
        return None

    try:
        return _core.plan(
            sc, kind, threads=threads, progress=observe, evaluator=evaluator, **overrides
        )
    finally:
        bar.close()


def PlanProblem(  # noqa: N802 - it builds the class of that name
    scenario: Any,
    kind: str = "torque_angle",
    *,
    direction_weight: float | None = None,
    plan_rtol: float | None = None,
    plan_atol: float | None = None,
    plan_contact_model: str | None = None,
    screen: bool | None = None,
) -> _core.PlanProblem:
    """The planner's cost of ``scenario`` (a path or a ``Scenario``) as a vectorised function
    for other optimizers: ``kind`` ``"torque_angle"`` or ``"obstacles"`` (the variables of
    :func:`plan` with that ``kind``); the options are :func:`plan`'s.

    ``p.cost(X)`` scores an (n, d) array in parallel with the GIL released (rows repaired as
    the GA repairs them, simulated with the GA's screening settings; ``verified=True``: with
    the scenario's own); ``p.bounds``, ``p.lower``, ``p.upper``, ``p.names``, ``p.repair(X)``,
    ``p.violation(X)`` and ``p.evaluate(X)`` (every part of the score) go with it.
    """
    return _core.PlanProblem(
        _as_scenario(scenario),
        str_arg("kind", kind, PlanError),
        direction_weight=float_arg("direction_weight", direction_weight, PlanError),
        plan_rtol=float_arg("plan.rtol", plan_rtol, PlanError),
        plan_atol=float_arg("plan.atol", plan_atol, PlanError),
        plan_contact_model=str_arg("plan.contact_model", plan_contact_model, PlanError),
        screen=_bool_arg("plan.screen", screen),
    )


def _bool_arg(name: str, value: Any) -> bool | None:
    """``None`` or a bool; a PlanError naming ``name`` otherwise."""
    if value is None or isinstance(value, bool):
        return value
    raise PlanError(f"invalid value for `{name}`: {value!r} (must be True or False)")


#: Points per Dask task of a plan: a generation of 50 is two tasks, one per worker core.
DASK_CHUNK = 25


def _remote_scores(
    toml: str, kind: str, options: dict[str, Any], points: list[list[float]]
) -> tuple[list[float], list[float], list[str | None]]:
    """Score GA points with the screening settings (this runs on a Dask worker)."""
    problem = _core.PlanProblem(_core.Scenario.from_toml(toml, "<plan>"), kind, **options)
    return problem.ga_scores(np.asarray(points, dtype=float).reshape(len(points), -1), threads=1)


def _dask_evaluator(
    client: Any, sc: _core.Scenario, kind: str, overrides: dict[str, Any]
) -> Callable[[list[list[float]]], tuple[list[float], list[float], list[str | None]]]:
    """The GA's evaluator that sends each generation to the Dask ``client``'s workers, in
    chunks, and gathers the scores in order. Each score is the same deterministic simulation
    as a local one, so the plan is bit-identical to the local plan."""
    toml = sc.to_toml()
    options = {
        "direction_weight": overrides["direction_weight"],
        "plan_rtol": overrides["plan_rtol"],
        "plan_atol": overrides["plan_atol"],
        "plan_contact_model": overrides["plan_contact_model"],
        "screen": overrides["screen"],
    }

    def evaluate(points: list[list[float]]) -> tuple[list[float], list[float], list[str | None]]:
        chunks = [points[i : i + DASK_CHUNK] for i in range(0, len(points), DASK_CHUNK)]
        futures = [
            client.submit(_remote_scores, toml, kind, options, c, pure=False) for c in chunks
        ]
        try:
            parts = client.gather(futures)
        except BaseException:
            client.cancel(futures)
            raise
        costs: list[float] = []
        gates: list[float] = []
        failures: list[str | None] = []
        for c, g, f in parts:
            costs += c
            gates += g
            failures += f
        return costs, gates, failures

    return evaluate


def connect_dask(address: str, timeout_s: float = 5.0) -> Any:
    """A Dask ``Client`` for ``address`` (``"local"``: an in-process cluster), or a
    ``PlanError`` within ``timeout_s`` seconds when the scheduler cannot be reached or Dask is
    not installed."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise PlanError(
            "invalid option `--dask`: Dask is not installed (pip install -e '.[dask]' in the "
            "checkout)"
        ) from None
    if address == "local":
        return Client(LocalCluster(processes=False, n_workers=1, threads_per_worker=2))
    try:
        return Client(address, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError) as exc:
        raise PlanError(
            f"invalid value for `--dask`: {address!r} (no Dask scheduler answered within "
            f"{timeout_s:g} s: {exc})"
        ) from None


def _with_target(sc: Any, keys: dict[str, Any]) -> Any:
    """``sc`` with ``[target]`` keys replaced; bad values raise ``ScenarioError``/``PlanError``."""
    pairs = {}
    for k, v in keys.items():
        try:
            a, b = (float(x) for x in v)
        except (TypeError, ValueError) as exc:
            raise PlanError(f"invalid value for `{k}`: {v!r} (expected two numbers)") from exc
        pairs[k] = (a, b)
    return sc.replace(**pairs)


def plan(
    scenario: Any,
    *,
    kind: str = "torque_angle",
    threads: int | None = None,
    progress: bool = False,
    callback: Callable[[dict[str, Any]], Any] | None = None,
    seed: int | None = None,
    generations: int | None = None,
    population: int | None = None,
    stall_generations: int | None = None,
    direction_weight: float | None = None,
    target_cost: float | None = None,
    max_evaluations: int | None = None,
    plan_rtol: float | None = None,
    plan_atol: float | None = None,
    plan_contact_model: str | None = None,
    screen: bool | None = None,
    goal: float | None = None,
    refine: bool | None = None,
    client: Any = None,
    target: tuple[float, float] | None = None,
    velocity: tuple[float, float] | None = None,
    orientation: tuple[float, float] | None = None,
    window: tuple[float, float] | None = None,
) -> PlanResult:
    """Plan for the scenario's target with the GA settings of its ``[plan]`` table.

    ``kind`` is the problem: ``"torque_angle"`` (paper §4.1, the default) plans the constant
    base torque (N·m) and straight start angle (rad) that bring the tip closest to the target;
    ``"obstacles"`` (paper §4.3) plans positions and radii (m) of the scenario's movable
    obstacles (``movable = true``; when none is marked, every obstacle that is not an ``avoid``
    gate; the file's values of those are ignored) within ``plan.position_bounds`` and
    ``plan.radius_bounds``, for the scenario's fixed torque and start.

    ``scenario`` is a path or a ``trunkrs._core.Scenario``. ``threads``: rayon threads (default:
    all cores; the result does not depend on it). ``progress``: show progress on stderr (a tqdm
    bar on a terminal, a line every few seconds otherwise); off by default, the library does not
    print (each generation is logged at DEBUG level on the ``trunkrs.planner`` logger).
    ``callback(report)`` is called after every generation with a dict
    (generation, max_generations, best_cost, mean_cost, best_x, evaluations, failed_evaluations,
    feasible_count, stall_count, verified_cost, elapsed_s, evaluations_per_s, and ``forecast``:
    a :class:`trunkrs.planner.estimate.PlanForecast` of the run's end and time left, from the
    measured cost of the recent simulations and the stall and goal rules); returning ``False``
    stops the run.
    ``seed``, ``generations``, ``population``, ``stall_generations`` override ``[plan]``;
    ``target_cost`` (m) stops as soon as the cost is at most that. ``direction_weight`` (m per
    unit of 1 − cos, default 0.05) weighs the target's velocity/orientation terms, if any.
    ``max_evaluations`` raises the cap on population × (generations + 1) (default 250 000).
    ``plan_rtol`` / ``plan_atol`` override ``[plan] rtol`` / ``atol``: the integrator tolerances
    of the GA's (screening) simulations, and ``plan_contact_model`` (``"penalty"`` or
    ``"rigid"``) overrides ``[plan] contact_model``, their contact model; the best point is
    re-simulated at ``[sim]``'s tolerances with ``[contact]``'s model, which give ``cost`` and
    ``distance``, and the GA's own cost is ``screen_cost``. ``screen`` overrides ``[plan]
    screen`` (the default screening: rtol 1e-4, atol 1e-6 and the rigid contact model, none
    in a scene with gates; ``False``: the GA simulates as ``[sim]`` and ``[contact]`` say).
    ``goal`` (m)
    overrides ``[plan] goal``, the good-enough stop (default 1e-4): the run stops once its best
    plan, verified with the scenario's own model and tolerances, has a cost within it; 0 keeps
    only the stall rule. ``refine`` overrides ``[plan] refine``, the local refinement of the
    best point near the goal (default: on with a goal and a target without direction terms;
    ``False``: the GA alone, ``PlanResult.refinements`` is 0).
    ``client``: a ``distributed.Client``; each generation is then simulated on its workers
    (bit-identical to the local plan; see :func:`connect_dask`).
    ``target`` ((x, y) m), ``velocity`` and ``orientation`` (directions) and ``window``
    ((t0, t1) s) replace the scenario's ``[target]`` keys. Obstacles marked ``movable = true``
    are placed jointly with the torque and angle; ``avoid = true`` obstacles are gates the chain
    must not touch (docs/planner.md, "Movable obstacles and gates").

    Raises ``ScenarioError`` for an invalid scenario file, ``PlanError`` for invalid planner
    settings (wrong types, negative integers, a budget over the cap), ``InterruptedRun`` (with
    ``.result``, the best so far) on Ctrl-C.
    """
    # Only None means the default: an empty string is a wrong kind, refused by the core.
    name = str_arg("kind", kind, PlanError)
    return _run(
        "torque_angle" if name is None else name,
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
        max_evaluations=max_evaluations,
        plan_rtol=plan_rtol,
        plan_atol=plan_atol,
        plan_contact_model=plan_contact_model,
        screen=screen,
        goal=goal,
        refine=refine,
        client=client,
        target_keys={
            "target": target,
            "velocity": velocity,
            "orientation": orientation,
            "window": window,
        },
    )


def plan_obstacles(scenario: Any, **options: Any) -> PlanResult:
    """``plan(scenario, kind="obstacles", **options)``: positions and radii of the movable
    obstacles for the scenario's fixed torque and start (paper §4.3). Kept for callers of the
    name; the options are :func:`plan`'s."""
    return plan(scenario, kind="obstacles", **options)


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
    interrupted: int = 0
    """Grid points not computed because the run was interrupted (NaN in the arrays)."""

    def argmin(self) -> tuple[float, float, float]:
        """(torque, angle, distance) of the best grid point."""
        if np.all(np.isnan(self.distance)):
            raise PlanError("the cost map has no finite entry")
        i, j = np.unravel_index(np.nanargmin(self.distance), self.distance.shape)
        return float(self.torques[i]), float(self.angles[j]), float(self.distance[i, j])


def _plan_table(sc: _core.Scenario) -> dict[str, Any]:
    return dict(sc.plan)


def estimate_seconds(scenario: Any, simulations: int, threads: int | None = None) -> float:
    """Rough wall time of ``simulations`` runs of the scenario, s: one calibration simulation
    timed here, times the count, divided by the threads (all cores by default)."""
    from trunkrs.simulation import simulate

    sc = _as_scenario(scenario)
    t0 = time.perf_counter()
    simulate(sc)
    one = time.perf_counter() - t0
    return one * simulations / max(1, threads or os.cpu_count() or 1)


def cost_map(
    scenario: Any,
    angles: Sequence[float] | np.ndarray | int = 41,
    torques: Sequence[float] | np.ndarray | int = 41,
    *,
    threads: int | None = None,
    progress: bool | Callable[[int], Any] = False,
    max_points: int | None = None,
) -> CostMap:
    """Evaluate the closest approach on the grid ``torques × angles`` in one parallel batch.

    ``angles`` and ``torques`` are sequences of values (rad, N·m) or counts of evenly spaced
    values spanning ``plan.angle_bounds`` and ``plan.torque_bounds``. The ``|τ|`` constraint is
    not applied (the map shows the whole landscape). Each point is one simulation; at most
    ``max_points`` points (default 10 000, checked before anything runs). ``progress``: True for
    a progress display on stderr, or a callable ``f(done)``. Ctrl-C raises ``InterruptedRun``
    whose ``result`` is the partial :class:`CostMap` (NaN where not computed).
    """
    sc = _as_scenario(scenario)
    p = _plan_table(sc)
    threads = int_arg("threads", threads, 1, PlanError)
    max_points = int_arg("max_points", max_points, 1, PlanError)

    def axis(v: Any, bounds: Sequence[float], name: str) -> list[float]:
        if isinstance(v, bool):
            raise PlanError(f"invalid value for `{name}`: {v!r} (a count or a sequence)")
        if isinstance(v, (int, np.integer)):
            if v < 1:
                raise PlanError(f"invalid value for `{name}`: {v} (need at least 1 grid point)")
            cap = max_points or DEFAULT_MAX_GRID_POINTS
            if v > cap:  # one axis alone over the cap: refuse before allocating it
                raise PlanError(
                    f"invalid value for `{name}`: {v} grid points (exceeds the cap of {cap}; "
                    "raise it explicitly with --max-points / max_points= if you mean it)"
                )
            return [float(x) for x in np.linspace(bounds[0], bounds[1], int(v))]
        try:
            return [float(x) for x in np.asarray(v, dtype=float).ravel()]
        except (TypeError, ValueError):
            raise PlanError(f"invalid value for `{name}`: must be a count or numbers") from None

    a = axis(angles, p["angle_bounds"], "angles")
    t = axis(torques, p["torque_bounds"], "torques")
    bar: Progress | None = None
    callback: Callable[[int], Any] | None = None
    if callable(progress):
        callback = progress
    elif progress:
        bar = Progress("map", len(a) * len(t), "sim")
        callback = bar.update
    start = time.perf_counter()

    def build(d: dict[str, Any]) -> CostMap:
        return CostMap(
            angles=np.asarray(d["angles"]),
            torques=np.asarray(d["torques"]),
            distance=np.asarray(d["distance"]),
            cost=np.asarray(d["cost"]),
            t_closest=np.asarray(d["t_closest"]),
            blocked=int(d["blocked"]),
            failed=int(d["failed"]),
            wall_time_s=time.perf_counter() - start,
            interrupted=int(d.get("interrupted", 0)),
        )

    try:
        d = _core.cost_map(sc, a, t, threads=threads, progress=callback, max_points=max_points)
    except InterruptedRun as exc:
        if isinstance(exc.result, dict):
            exc.result = build(exc.result)
        raise
    finally:
        if bar is not None:
            bar.close()
    return build(d)

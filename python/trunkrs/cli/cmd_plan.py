"""``trunkrs plan`` and ``trunkrs plan-obstacles``: one planner command (:func:`execute`) for
both problems of :func:`trunkrs.plan`: the constant base torque and start angle that bring the tip
to the scenario's target (paper §4.1), or the positions and radii of its movable obstacles for a
fixed torque and start (paper §4.3), with the GA settings of its ``[plan]`` table."""

from __future__ import annotations

import argparse
from typing import Any

from trunkrs._args import count_int, seed_int, threads_int


def add_common(p: argparse.ArgumentParser) -> None:
    """Arguments shared by ``plan`` and ``plan-obstacles``."""
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML with a [target] table")
    p.add_argument("--plot", metavar="PNG", help="write snapshots + convergence curve here")
    p.add_argument("--json", metavar="JSON", help="write the plan result as JSON here")
    p.add_argument(
        "--threads", type=threads_int, metavar="N", help="worker threads (default: all cores)"
    )
    p.add_argument("--seed", type=seed_int, metavar="S", help="override plan.seed")
    p.add_argument("--generations", type=count_int, metavar="G", help="override plan.generations")
    p.add_argument("--population", type=count_int, metavar="P", help="override plan.population")
    p.add_argument(
        "--max-evaluations",
        type=count_int,
        default=None,
        metavar="N",
        help="largest population × (generations + 1) accepted (default 250000); raise it "
        "explicitly for longer runs",
    )
    for flag, meta, what in (
        ("--target", "X,Y", "replace target.x, target.y (m)"),
        ("--velocity", "VX,VY", "replace target.velocity (a direction)"),
        ("--orientation", "OX,OY", "replace target.orientation (direction of the last link)"),
        ("--window", "T0,T1", "replace target.window (s)"),
    ):
        p.add_argument(flag, type=_pair, metavar=meta, help=what)
    p.add_argument(
        "--direction-weight",
        type=float,
        metavar="W",
        help="replace target.direction_weight (m per unit of 1 − cos of each angle error)",
    )
    p.add_argument(
        "--plan-rtol",
        type=float,
        metavar="R",
        help="override plan.rtol: relative tolerance of the GA's screening simulations "
        "(the best point is re-simulated at sim.rtol)",
    )
    p.add_argument(
        "--plan-atol",
        type=float,
        metavar="A",
        help="override plan.atol: absolute tolerance of the GA's screening simulations",
    )
    p.add_argument(
        "--plan-contact-model",
        type=_contact_model,
        metavar="{penalty,rigid}",
        help="override plan.contact_model: contact model of the GA's screening simulations "
        "(the best point is re-simulated with contact.model)",
    )
    p.add_argument(
        "--goal",
        type=float,
        metavar="M",
        help="override plan.goal (m): stop once the best plan, verified with the scenario's "
        "own model and tolerances, passes within this (default 1e-4; 0: stall rule only)",
    )
    p.add_argument(
        "--no-screen",
        action="store_true",
        help="plan.screen = false: the GA simulates as [sim] and [contact] say, without the "
        "default screening (rtol 1e-4, atol 1e-6, rigid contact; none in a scene with gates)",
    )
    refine = p.add_mutually_exclusive_group()
    refine.add_argument(
        "--refine",
        dest="refine",
        action="store_const",
        const=True,
        default=None,
        help="plan.refine = true: refine the best point locally near the goal, also for a "
        "target with direction terms (default, neither flag: plan.refine; absent, on with a "
        "goal and a target without direction terms)",
    )
    refine.add_argument(
        "--no-refine",
        dest="refine",
        action="store_const",
        const=False,
        help="plan.refine = false: the GA alone near the goal, no local refinement",
    )
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="simulate each generation on this Dask scheduler ('local': an in-process "
        "cluster); the plan is the same as a local one",
    )
    p.add_argument("--quiet", "-q", action="store_true", help="no progress display")


def _contact_model(text: str) -> str:
    """A contact model name (argparse type); the error names the scenario key."""
    if text not in ("penalty", "rigid"):
        raise argparse.ArgumentTypeError(
            f'invalid value for `plan.contact_model`: "{text}" (must be "penalty" or "rigid")'
        )
    return text


def _pair(text: str) -> tuple[float, float]:
    """``A,B`` as two floats (argparse type)."""
    parts = text.split(",")
    try:
        a, b = (float(x) for x in parts)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected two numbers A,B, got {text!r}") from exc
    return a, b


#: The sub-commands: name, the problem (``kind`` of :func:`trunkrs.plan`), help, description.
COMMANDS = (
    (
        "plan",
        "torque_angle",
        "plan torque and initial angle to pass the tip through the target",
        "Genetic algorithm over (constant torque, straight start angle) minimising the closest "
        "approach of the tip to [target] (paper Eq. 7). Ctrl-C stops at once and reports (and "
        "writes) the best plan of the completed generations; exit status 130.",
    ),
    (
        "plan-obstacles",
        "obstacles",
        "plan the positions and radii of the movable obstacles for a fixed torque and start",
        "Genetic algorithm over the positions and radii of the [[obstacle]] entries marked "
        "movable = true (their values in the file are ignored), within plan.position_bounds "
        "and plan.radius_bounds. Obstacles marked avoid = true are gates the chain must not "
        "touch; the others stay where they are. When none is marked movable, every obstacle "
        "that is not a gate is placed. The torque and start come from the scenario.",
    ),
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plan`` and ``plan-obstacles`` sub-commands."""
    for name, kind, help_text, description in COMMANDS:
        p = subparsers.add_parser(name, help=help_text, description=description)
        add_common(p)
        p.set_defaults(func=execute, plan_kind=kind, plan_command=name)


def execute(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs plan`` and ``trunkrs plan-obstacles`` (``args.plan_kind``);
    returns the exit code."""
    import sys

    from trunkrs.errors import EXIT_INTERRUPTED, InterruptedRun, PlanError
    from trunkrs.outputs import check_all, check_not_input
    from trunkrs.planner.api import DEFAULT_MAX_EVALUATIONS, _as_scenario, connect_dask, plan

    check_all(json=args.json, plot=args.plot)
    check_not_input(args.json, "--json", [("scenario", args.scenario), ("--plot file", args.plot)])
    check_not_input(args.plot, "--plot", [("scenario", args.scenario)])
    sc = _as_scenario(args.scenario)
    name = args.plan_command
    settings = sc.plan
    population = args.population if args.population is not None else settings["population"]
    generations = args.generations if args.generations is not None else settings["generations"]
    budget = population * (generations + 1) if population > 0 and generations > 0 else 0
    cap = args.max_evaluations or DEFAULT_MAX_EVALUATIONS
    if budget > cap:  # the core refuses it too; say it before the calibration run
        raise PlanError(
            f"invalid value for `--population × (--generations + 1)`: {budget} (exceeds the "
            f"cap of {cap}; raise it explicitly with --max-evaluations if you mean it)"
        )
    if not args.quiet and budget > 0:
        print(
            f"trunkrs {name}: up to {budget} simulations; it stops sooner by the goal "
            "(plan.goal) or the stall rule, and estimates its time once a few generations ran",
            file=sys.stderr,
        )
    goal = args.goal if args.goal is not None else settings["goal"]
    announced = False

    def announce(report: dict) -> None:
        # Once: after the first generations, from the measured cost of their simulations and
        # the stall and goal rules (trunkrs.planner.estimate).
        nonlocal announced
        if args.quiet or announced or not should_announce(report, goal):
            return
        announced = True
        print(f"trunkrs {name}: {describe_forecast(report['forecast'], goal)}", file=sys.stderr)

    status = 0
    client = connect_dask(args.dask) if args.dask else None
    try:
        result = plan(
            sc,
            kind=args.plan_kind,
            threads=args.threads,
            progress=not args.quiet,
            seed=args.seed,
            generations=args.generations,
            population=args.population,
            max_evaluations=args.max_evaluations,
            plan_rtol=args.plan_rtol,
            plan_atol=args.plan_atol,
            plan_contact_model=args.plan_contact_model,
            screen=False if args.no_screen else None,
            goal=args.goal,
            refine=args.refine,
            client=client,
            callback=announce,
            direction_weight=args.direction_weight,
            target=args.target,
            velocity=args.velocity,
            orientation=args.orientation,
            window=args.window,
        )
    except InterruptedRun as exc:
        result = getattr(exc, "result", None)
        if result is None:
            raise
        print(f"trunkrs {name}: interrupted; the best plan so far follows", file=sys.stderr)
        status = EXIT_INTERRUPTED
    finally:
        if client is not None:
            client.close()
    print(result.summary())
    if args.json:
        result.to_json(args.json)
        print(f"wrote {args.json}")
    if args.plot:
        from trunkrs.planner.plots import plot_plan

        plot_plan(result.scenario or sc, result, args.plot)
        print(f"wrote {args.plot}")
    return status


def should_announce(report: dict, goal: float) -> bool:
    """Whether the run-time forecast is worth printing after this generation report: after
    generation 3 once 2 s have passed (the first generations are cheaper than the rest: the
    population has not yet found the obstacles), after generation 1 at 5 s, after generation 0
    at 20 s; never on the report of a run the goal is ending."""
    g, t = int(report["generation"]), float(report["elapsed_s"])
    verified = report.get("verified_cost")
    if goal > 0 and verified is not None and verified <= goal:
        return False
    return (g >= 3 and t >= 2.0) or (g >= 1 and t >= 5.0) or t >= 20.0


def describe_forecast(forecast: Any, goal: float) -> str:
    """The forecast of :class:`trunkrs.planner.estimate.PlanEstimator` in words."""
    from trunkrs.progress import format_duration

    f = forecast
    text = (
        f"{f.generation + 1} generations in {format_duration(f.elapsed_s)} "
        f"({f.seconds_per_simulation * 1e3:.1f} ms per simulation lately, "
        f"{f.simulations_per_generation:.0f} per generation); about "
        f"{format_duration(f.seconds_left)} more, "
    )
    if f.rule == "goal":
        return text + (
            "until the best cost, falling at half its recent rate, reaches the goal "
            f"{goal * 1e3:g} mm near generation {f.end_generation}"
        )
    if f.rule == "cap":
        return text + f"to the generation cap ({f.end_generation})"
    sooner = f"; the goal {goal * 1e3:g} mm (plan.goal) may end it sooner" if goal > 0 else ""
    return text + f"until the stall rule ends it near generation {f.end_generation}{sooner}"

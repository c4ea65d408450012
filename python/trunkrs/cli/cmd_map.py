"""``trunkrs map``: the cost landscape of paper Fig. 4a — minimum tip–target distance over a grid
of (initial angle, torque) — as a heat map, optionally with a GA solution marked."""

from __future__ import annotations

import argparse

from trunkrs._args import count_int, threads_int


def parse_grid(text: str) -> tuple[int, int]:
    """``"41x41"`` → (angles, torques)."""
    try:
        a, t = text.lower().split("x")
        na, nt = int(a), int(t)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid grid {text!r} (expected ANGLESxTORQUES, e.g. 41x41)"
        ) from None
    if na < 1 or nt < 1:
        raise argparse.ArgumentTypeError(f"invalid grid {text!r} (counts must be >= 1)")
    return na, nt


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``map`` sub-command."""
    p = subparsers.add_parser(
        "map",
        help="heat map of the minimum distance over (initial angle, torque)",
        description=(
            "Simulates every grid point in one parallel batch (each point is one simulation). "
            "The axes span plan.angle_bounds and plan.torque_bounds."
        ),
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML with a [target] table")
    p.add_argument("--plot", required=True, metavar="PNG", help="heat map file to write")
    p.add_argument(
        "--grid",
        type=parse_grid,
        default=(41, 41),
        metavar="AxT",
        help="start angles × torques (default 41x41, the paper's Fig. 4a)",
    )
    p.add_argument("--threads", type=threads_int, metavar="N", help="worker threads (default: all)")
    p.add_argument("--plan", metavar="JSON", help="mark this plan result (from `trunkrs plan`)")
    p.add_argument("--solve", action="store_true", help="also run the GA and mark its solution")
    p.add_argument("--npz", metavar="NPZ", help="also save the grid arrays here")
    p.add_argument(
        "--max-points",
        type=count_int,
        default=10_000,
        metavar="N",
        help="largest grid accepted (angles × torques, default 10000); raise it explicitly",
    )
    p.add_argument("--quiet", "-q", action="store_true", help="no progress display")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs map``."""
    import json
    import sys

    import numpy as np

    from trunkrs.errors import PlanError
    from trunkrs.outputs import atomic_path, check_all, check_not_input
    from trunkrs.planner.api import (
        PlanResult,
        _as_scenario,
        _plan_table,
        cost_map,
        estimate_seconds,
    )
    from trunkrs.planner.api import plan as plan_fn
    from trunkrs.planner.plots import plot_cost_map
    from trunkrs.progress import format_duration

    check_all(plot=args.plot, npz=args.npz)
    check_not_input(args.plot, "--plot", [("scenario", args.scenario), ("--plan file", args.plan)])
    check_not_input(
        args.npz,
        "--npz",
        [("scenario", args.scenario), ("--plan file", args.plan), ("--plot file", args.plot)],
    )
    na, nt = args.grid
    if na * nt > args.max_points:
        raise PlanError(
            f"invalid value for `--grid`: {na}x{nt} = {na * nt} grid points (exceeds the cap of "
            f"{args.max_points}; raise it explicitly with --max-points if you mean it)"
        )
    sc = _as_scenario(args.scenario)
    result = None
    if args.plan:
        from trunkrs.outputs import read_text_input

        text = read_text_input(args.plan, "--plan", PlanError)
        try:
            result = PlanResult.from_dict(json.loads(text))
        except (OSError, ValueError, KeyError, TypeError, PlanError) as exc:
            raise PlanError(f"--plan {args.plan!r}: not a plan result JSON ({exc})") from None
    if not args.quiet:
        eta = estimate_seconds(sc, na * nt, args.threads)
        print(
            f"trunkrs map: {na}x{nt} = {na * nt} simulations, estimated {format_duration(eta)}",
            file=sys.stderr,
        )
    m = cost_map(
        sc,
        na,
        nt,
        threads=args.threads,
        progress=not args.quiet,
        max_points=args.max_points,
    )
    if args.solve:
        result = plan_fn(sc, threads=args.threads, progress=not args.quiet)
    torque, angle, best = m.argmin()
    print(
        f"{na}x{nt} grid in {m.wall_time_s:.1f} s ({m.blocked} blocked, {m.failed} failed); "
        f"best grid point: torque {torque:.4f} N·m, angle {angle:.4f} rad, {best * 1e3:.2f} mm"
    )
    if args.npz:
        with atomic_path(args.npz) as tmp, open(tmp, "wb") as fh:
            np.savez(
                fh,
                angles=m.angles,
                torques=m.torques,
                distance=m.distance,
                cost=m.cost,
                t_closest=m.t_closest,
            )
    plot_cost_map(m, args.plot, result=result, min_abs_torque=_plan_table(sc)["min_abs_torque"])
    print(f"wrote {args.plot}")
    return 0

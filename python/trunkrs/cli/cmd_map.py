"""``trunkrs map``: the cost landscape of paper Fig. 4a — minimum tip–target distance over a grid
of (initial angle, torque) — as a heat map, optionally with a GA solution marked."""

from __future__ import annotations

import argparse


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
    p.add_argument("--grid", type=parse_grid, default=(41, 41), metavar="AxT")
    p.add_argument("--threads", type=int, metavar="N", help="worker threads (default: all)")
    p.add_argument("--plan", metavar="JSON", help="mark this plan result (from `trunkrs plan`)")
    p.add_argument("--solve", action="store_true", help="also run the GA and mark its solution")
    p.add_argument("--npz", metavar="NPZ", help="also save the grid arrays here")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs map``."""
    import json
    from pathlib import Path

    import numpy as np

    from trunkrs.plan_plots import plot_cost_map
    from trunkrs.planning import PlanResult, _as_scenario, _plan_table, cost_map, plan

    sc = _as_scenario(args.scenario)
    na, nt = args.grid
    m = cost_map(sc, na, nt, threads=args.threads)
    result = None
    if args.plan:
        result = PlanResult.from_core(json.loads(Path(args.plan).read_text()))
    elif args.solve:
        result = plan(sc, threads=args.threads)
    torque, angle, best = m.argmin()
    print(
        f"{na}x{nt} grid in {m.wall_time_s:.1f} s ({m.blocked} blocked, {m.failed} failed); "
        f"best grid point: torque {torque:.4f} N·m, angle {angle:.4f} rad, {best * 1e3:.2f} mm"
    )
    if args.npz:
        np.savez(
            args.npz,
            angles=m.angles,
            torques=m.torques,
            distance=m.distance,
            cost=m.cost,
            t_closest=m.t_closest,
        )
    plot_cost_map(m, args.plot, result=result, min_abs_torque=_plan_table(sc)["min_abs_torque"])
    print(f"wrote {args.plot}")
    return 0

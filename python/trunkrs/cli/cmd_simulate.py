"""``trunkrs simulate SCENARIO [--out traj.csv] [--plot fig.png]``."""

from __future__ import annotations

import argparse
import time

from trunkrs._args import cli_int


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` sub-command."""
    p = sub.add_parser(
        "simulate",
        help="simulate a scenario; write the trajectory CSV and a plot",
        description="Simulate a scenario file. --torque/--angle go through the same validation "
        "as the file (a start pose inside an obstacle is refused). Ctrl-C stops at once; "
        "nothing is written then.",
    )
    p.add_argument("scenario", help="scenario TOML file (docs/scenario.md)")
    p.add_argument("--out", help="trajectory CSV to write (format: docs/model.md)")
    p.add_argument("--plot", help="PNG of chain snapshots, obstacles and tip path")
    p.add_argument(
        "--snapshots", type=cli_int(1), default=8, help="chain poses drawn (1..200, default 8)"
    )
    p.add_argument("--torque", type=float, help="override the constant base torque, N·m")
    p.add_argument("--angle", type=float, help="override the straight start angle, rad")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the simulation and write the requested outputs."""
    from trunkrs.outputs import check_all, check_writable
    from trunkrs.plots import check_snapshots, plot_trajectory
    from trunkrs.simulation import load_scenario, simulate

    check_all(out=args.out, plot=args.plot)
    check_writable(args.out, "--out", [("scenario", args.scenario)])
    check_writable(args.plot, "--plot", [("scenario", args.scenario), ("--out file", args.out)])
    check_snapshots(args.snapshots)
    sc = load_scenario(args.scenario)
    t0 = time.perf_counter()
    traj = simulate(sc, torque=args.torque, angle=args.angle)
    wall = time.perf_counter() - t0
    tip = traj.tip[-1]
    onsets = sum(1 for e in traj.events if e.kind == "onset")
    print(
        f"simulated {traj.t[-1]:.3f} s of a {traj.n_links}-link chain in {wall * 1e3:.1f} ms: "
        f"final tip ({tip[0]:.4f}, {tip[1]:.4f}) m, {onsets} contact onsets, "
        f"{traj.stats['steps']} steps; "
        + "; ".join(s for s in (traj.contact_summary(), traj.graze_summary()) if s)
    )
    if args.out:
        traj.to_csv(args.out)
        print(f"wrote {args.out}")
    if args.plot:
        # The plotted obstacles are the simulated ones (the scenario's).
        target = sc.target
        plot_trajectory(
            traj,
            sc.obstacles,
            args.plot,
            snapshots=args.snapshots,
            target=(target["x"], target["y"]) if target else None,
        )
        print(f"wrote {args.plot}")
    return 0

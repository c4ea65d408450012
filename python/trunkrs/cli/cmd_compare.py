"""``trunkrs compare TRACK.csv TRAJ.csv``: a tracked tip path against a simulated one (paper
Fig. 13): start alignment, RMS deviation at equal time and at equal arc length, closest
approaches to the target, and the overlay plot."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``compare`` sub-command."""
    p = subparsers.add_parser(
        "compare",
        help="compare a tracked tip path (from `track`) with a simulated one (from `simulate`)",
        description=(
            "Aligns the experiment with the simulation at the start of motion (the first sample "
            "that moved more than --threshold from its start), then reports the RMS deviation "
            "at equal time and at equal normalised arc length over the common time span. With "
            "--scenario, the target and obstacles are drawn and the closest approaches reported."
        ),
    )
    p.add_argument("track", metavar="TRACK.csv", help="tip trajectory from `trunkrs track`")
    p.add_argument("traj", metavar="TRAJ.csv", help="trajectory CSV from `trunkrs simulate`")
    p.add_argument("--plot", metavar="PNG", help="write the overlay plot (Fig. 13) here")
    p.add_argument("--scenario", metavar="TOML", help="scenario for the target and obstacles")
    p.add_argument(
        "--threshold",
        type=float,
        default=0.003,
        metavar="METRES",
        help="movement that marks the start of motion (default 0.003 m)",
    )
    p.set_defaults(func=run)


def simulated_joints(theta: object, tip: object) -> object:
    """Joint positions (T, N+1, 2), m, from the absolute link angles (T, N) of a trajectory CSV.
    The CSV has no link lengths: the tip path is linear in them (tip = sum L_i u_i), so a least-
    squares fit over all samples recovers them exactly for any chain."""
    import numpy as np

    theta, tip = np.asarray(theta, dtype=float), np.asarray(tip, dtype=float)
    u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)  # (T, N, 2)
    design = u.transpose(0, 2, 1).reshape(-1, theta.shape[1])  # rows: x then y of each sample
    lengths = np.linalg.lstsq(design, tip.reshape(-1), rcond=None)[0]
    steps = u * lengths[None, :, None]
    return np.concatenate([np.zeros((len(theta), 1, 2)), np.cumsum(steps, axis=1)], axis=1)


def read_simulated_theta(path: str) -> object:
    """The absolute link angles (T, N), rad, of a trajectory CSV written by ``simulate``."""
    import io

    import numpy as np

    from trunkrs.outputs import read_text_input
    from trunkrs.vision.errors import TrackingError

    text = read_text_input(path, "trajectory file", TrackingError)
    header = text.partition("\n")[0].strip().split(",")
    cols = [i for i, c in enumerate(header) if c.startswith("theta_")]
    return np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2, usecols=cols)


def read_simulated_tip(path: str) -> tuple[object, object]:
    """(t s, tip xy m) from a trajectory CSV written by ``simulate`` (docs/model.md)."""
    import numpy as np

    from trunkrs.outputs import read_text_input
    from trunkrs.vision.errors import TrackingError
    from trunkrs.vision.paths import require_file

    p = require_file(path, "trajectory file", TrackingError)
    lines = read_text_input(p, "trajectory file", TrackingError).splitlines()
    header = lines[0].strip().split(",") if lines else []
    for col in ("t", "tip_x", "tip_y"):
        if col not in header:
            found = ",".join(header)[:200] if header else "(empty file)"
            raise TrackingError(
                f"{p} is not a trunkrs simulation CSV (no column {col!r}; header {found!r})"
            )
    body = [ln for ln in lines[1:] if ln.strip()]
    if not body:
        raise TrackingError(f"{p} has a header but no data rows (an empty trajectory)")
    try:
        data = np.loadtxt(body, delimiter=",", ndmin=2)
    except ValueError as exc:
        raise TrackingError(f"{p}: not a table of numbers ({exc})") from None
    if data.shape[1] != len(header):
        raise TrackingError(
            f"{p}: {data.shape[1]} columns in the rows, {len(header)} in the header"
        )
    idx = [header.index(c) for c in ("t", "tip_x", "tip_y")]
    return data[:, idx[0]], data[:, idx[1:]]


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs compare``."""
    import numpy as np

    from trunkrs.outputs import check_plot, check_writable
    from trunkrs.vision.compare import compare_trajectories
    from trunkrs.vision.errors import VisionError
    from trunkrs.vision.video_track import TipTrajectory

    check_plot(args.plot, "--plot")
    check_writable(
        args.plot,
        "--plot",
        [("track", args.track), ("trajectory", args.traj), ("--scenario", args.scenario)],
    )
    if not (np.isfinite(args.threshold) and args.threshold > 0):
        raise VisionError(f"invalid value for `--threshold`: {args.threshold} (must be > 0, m)")
    exp = TipTrajectory.from_csv(args.track)
    t_sim, xy_sim = read_simulated_tip(args.traj)
    target = None
    obstacles: list[tuple[float, float, float]] = []
    if args.scenario:
        from trunkrs.simulation import load_scenario

        sc = load_scenario(args.scenario)
        if sc.target is not None:
            target = (float(sc.target["x"]), float(sc.target["y"]))
        obstacles = [tuple(map(float, o)) for o in sc.obstacles]  # type: ignore[misc]
    xy_exp = np.column_stack([exp.x_m, exp.y_m])
    c = compare_trajectories(
        exp.time_s, xy_exp, t_sim, xy_sim, target_xy_m=target, threshold_m=args.threshold
    )
    print(
        f"time offset {c.time_offset_s:+.4f} s; RMS deviation {c.rms_time_m * 1e3:.2f} mm at "
        f"equal time, {c.rms_arclength_m * 1e3:.2f} mm at equal arc length"
    )
    for name, ca in (("experiment", c.closest_exp), ("simulation", c.closest_sim)):
        if ca is not None:
            print(f"{name}: closest approach {ca.distance_m * 1e3:.2f} mm at t = {ca.time_s:.4f} s")
    if args.plot:
        from trunkrs.vision.plots import plot_comparison

        joints = simulated_joints(read_simulated_theta(args.traj), xy_sim)
        plot_comparison(
            xy_exp,
            xy_sim,
            args.plot,
            target_xy_m=target,
            obstacles=obstacles,
            t_exp_s=exp.time_s + c.time_offset_s,
            t_sim_s=t_sim,
            joints_sim_m=joints,
        )
        print(f"wrote {args.plot}")
    return 0

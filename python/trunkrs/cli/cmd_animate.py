"""``trunkrs animate TRAJ.csv --out fig1.gif|mp4``: the chain in motion with its obstacles."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``animate`` sub-command."""
    p = subparsers.add_parser(
        "animate",
        help="the chain in motion with its obstacles, as a GIF or an MP4",
        description=(
            "Renders a trajectory CSV from `trunkrs simulate --out` frame by frame with "
            "matplotlib's animation writers: a .gif through Pillow (no system program needed), an "
            ".mp4 through ffmpeg (refused before any work when ffmpeg is missing). The chain turns "
            "red while it touches an obstacle. The obstacles and target come from --scenario; "
            "without it only the chain is drawn."
        ),
    )
    p.add_argument("traj", metavar="TRAJ.csv", help="trajectory CSV from `trunkrs simulate`")
    p.add_argument("--out", required=True, metavar="FILE", help="animation to write: .gif or .mp4")
    p.add_argument(
        "--scenario", metavar="TOML", help="the scenario simulated: obstacles, target, link lengths"
    )
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    p.add_argument(
        "--speed",
        type=float,
        default=0.25,
        help="seconds of motion per second of video (default 0.25: four times slower)",
    )
    p.add_argument("--dpi", type=int, default=90, help="resolution, dots per inch (default 90)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs animate``."""
    import sys

    import numpy as np

    from trunkrs.cli.cmd_compare import read_simulated_theta, read_simulated_tip, simulated_joints
    from trunkrs.errors import ScenarioError
    from trunkrs.outputs import check_writable
    from trunkrs.plots import animate_trajectory, animation_writer
    from trunkrs.vision.paths import require_file

    check_writable(args.out, "--out")
    animation_writer(args.out, args.fps if args.fps > 0 else 1.0)  # suffix, ffmpeg: before work
    if not (args.dpi >= 10):
        raise ScenarioError(f"invalid value for `--dpi`: {args.dpi} (must be >= 10)")
    from trunkrs.limits import MAX_DPI, check_cap

    check_cap("--dpi", args.dpi, MAX_DPI, ScenarioError)
    traj = str(require_file(args.traj, "trajectory file", ScenarioError))
    t, tip = read_simulated_tip(traj)
    theta = read_simulated_theta(traj)
    obstacles = np.zeros((0, 3))
    target = None
    if args.scenario:
        from trunkrs.simulation import load_scenario

        sc = load_scenario(args.scenario)
        obstacles = np.asarray(sc.obstacles, dtype=float).reshape(-1, 3)
        if sc.target is not None:
            target = (float(sc.target["x"]), float(sc.target["y"]))
        lengths = np.asarray(sc.link_lengths, dtype=float)
        if lengths.size != theta.shape[1]:
            raise ScenarioError(
                f"{args.scenario} has {lengths.size} links, {args.traj} has {theta.shape[1]}"
            )
        steps = np.stack([np.cos(theta), np.sin(theta)], axis=-1) * lengths[None, :, None]
        joints = np.concatenate([np.zeros((len(t), 1, 2)), np.cumsum(steps, axis=1)], axis=1)
    else:
        joints = simulated_joints(theta, tip)
    with open(traj) as fh:
        header = fh.readline().strip().split(",")
    contacts = None
    if "n_contacts" in header:
        contacts = np.loadtxt(
            traj, delimiter=",", skiprows=1, ndmin=1, usecols=header.index("n_contacts")
        )

    def say(done: int, total: int) -> None:
        if done == total or done % 50 == 0:
            print(f"  frame {done}/{total}", file=sys.stderr)

    out = animate_trajectory(
        t,
        joints,
        obstacles,
        args.out,
        n_contacts=contacts,
        fps=args.fps,
        speed=args.speed,
        dpi=args.dpi,
        target=target,
        progress=None if args.quiet else say,
    )
    print(f"wrote {out}")
    return 0

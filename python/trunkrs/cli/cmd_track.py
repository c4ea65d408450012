"""``trunkrs track``: track the tip marker through a video into world metres."""

from __future__ import annotations

import argparse
from pathlib import Path

from trunkrs._args import cli_float, cli_int


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``track`` sub-command."""
    p = subparsers.add_parser(
        "track",
        help="track the tip (blue) marker through a video; write a CSV in world metres",
        description=(
            "Track the end-effector marker frame by frame. Columns: frame, time_s, x_m, y_m, "
            "u_px, v_px, area_px, status (ok / missing / gated); x_m, y_m are nan when missing."
        ),
    )
    p.add_argument("video", metavar="VIDEO", help="video file or camera device index")
    p.add_argument("--calib", required=True, metavar="JSON", help="file from `trunkrs calibrate`")
    p.add_argument("--out", required=True, metavar="CSV", help="trajectory file to write")
    p.add_argument(
        "--plot",
        nargs="?",
        const="",
        default=None,
        metavar="PNG",
        help="also draw the path over the first frame (default name: OUT with .png)",
    )
    p.add_argument(
        "--fps",
        type=cli_float(0.0, strict=True),
        metavar="HZ",
        help="recording frame rate (default: the container's)",
    )
    p.add_argument(
        "--container-time",
        action="store_true",
        help="use the container's timestamps instead of frame / fps",
    )
    p.add_argument(
        "--max-speed",
        type=cli_float(0.0, strict=True),
        metavar="M_PER_S",
        help="gate jumps faster than this (marks them 'gated')",
    )
    p.add_argument("--markers", metavar="JSON", help="marker configuration (HSV ranges)")
    p.add_argument("--max-frames", type=cli_int(1), metavar="N", help="stop after N frames (>= 1)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress display")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Track, write the CSV (and the plot); returns the exit code."""
    from trunkrs.outputs import check_plot, check_writable
    from trunkrs.vision.calibration import Calibration
    from trunkrs.vision.markers import MarkerConfig
    from trunkrs.vision.video_track import track_video

    png = None
    if args.plot is not None:
        png = Path(args.plot) if args.plot else Path(args.out).with_suffix(".png")
    inputs = [("video", args.video), ("--calib file", args.calib), ("--markers file", args.markers)]
    check_writable(args.out, "--out", inputs)
    check_plot(png, "--plot")
    check_writable(png, "--plot", inputs + [("--out file", args.out)])
    calib = Calibration.load(args.calib)
    markers = MarkerConfig.load(args.markers) if args.markers else None
    traj = track_video(
        args.video,
        calib,
        markers=markers,
        fps=args.fps,
        time_source="container" if args.container_time else "fps",
        max_speed_m_s=args.max_speed,
        max_frames=args.max_frames,
        progress=False if args.quiet else None,
    )
    traj.to_csv(args.out)
    n = len(traj)
    n_ok = int(traj.valid.sum())
    msg = (
        f"tracked {n_ok}/{n} frames ({n - n_ok} missing or gated) at {traj.fps:g} fps -> {args.out}"
    )
    if args.plot is not None:
        from trunkrs.vision.plots import plot_track

        assert png is not None
        plot_track(traj, png, calib=calib)
        msg += f", plot -> {png}"
    print(msg)
    return 0

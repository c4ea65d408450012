"""``trunkrs calibrate``: camera and motion-plane calibration from checkerboard images."""

from __future__ import annotations

import argparse

from trunkrs._args import cli_float
from trunkrs.cli._vision_args import parse_board, parse_pair


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``calibrate`` sub-command."""
    p = subparsers.add_parser(
        "calibrate",
        help="calibrate the camera and the plane of motion from checkerboard images",
        description=(
            "Compute intrinsics and lens distortion from several checkerboard views, and the "
            "mapping from the image to the plane of motion from a view of the board lying in "
            "that plane (the last image, or --plane). The world origin is the green marker "
            "(or --origin-offset); x runs along the board's columns; see docs/vision.md."
        ),
    )
    p.add_argument("images", nargs="+", metavar="IMAGE", help="checkerboard images")
    p.add_argument(
        "--board",
        required=True,
        type=parse_board,
        metavar="COLSxROWS",
        help="inner corners per row and column, e.g. 9x6",
    )
    p.add_argument(
        "--square",
        required=True,
        type=cli_float(0.0, strict=True),
        metavar="METRES",
        help="side of one square in metres, e.g. 0.025",
    )
    p.add_argument("--out", required=True, metavar="JSON", help="calibration file to write")
    p.add_argument(
        "--plane",
        metavar="IMAGE",
        help="the board lying in the plane of motion (default: the last IMAGE)",
    )
    p.add_argument(
        "--origin-offset",
        type=parse_pair,
        metavar="X,Y",
        help="world coordinates in metres of board corner 0, when the green origin "
        "marker is not in the plane image",
    )
    p.add_argument("--markers", metavar="JSON", help="marker configuration (HSV ranges)")
    p.add_argument(
        "--max-rms",
        type=cli_float(0.0, strict=True),
        default=None,
        metavar="PX",
        help="refuse a calibration whose reprojection RMS exceeds this (default 1.0)",
    )
    p.add_argument("--force", action="store_true", help="save even above --max-rms")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the calibration and write the JSON file; returns the exit code."""
    import sys

    from trunkrs.outputs import check_writable
    from trunkrs.progress import interruptible
    from trunkrs.vision.calibration import DEFAULT_MAX_RMS_PX, calibrate
    from trunkrs.vision.markers import MarkerConfig

    inputs = [("image", im) for im in args.images] + [("--plane image", args.plane)]
    check_writable(args.out, "--out", inputs + [("--markers file", args.markers)])
    cols, rows = args.board
    if cols < rows:
        # OpenCV finds a 9x6 board as 6x9 too, with x and y swapped: say which axis is x.
        print(
            f"trunkrs calibrate: warning: --board {cols}x{rows} has fewer columns than rows; "
            f"x will run along the {cols}-corner rows. If your board is {rows}x{cols} (the "
            f"usual way to name it), pass --board {rows}x{cols}, or x and y are swapped",
            file=sys.stderr,
        )
    markers = MarkerConfig.load(args.markers) if args.markers else None
    # In a worker thread: OpenCV holds the main thread for seconds on a huge image, and Ctrl-C
    # or SIGTERM must still be answered within a fraction of a second.
    cal = interruptible(
        calibrate,
        args.images,
        args.board,
        args.square,
        plane_image=args.plane,
        origin_offset_m=args.origin_offset,
        markers=markers,
        max_rms_px=args.max_rms if args.max_rms is not None else DEFAULT_MAX_RMS_PX,
        force=args.force,
    )
    cal.save(args.out)
    n_in = len(args.images) + (1 if args.plane else 0)
    print(
        f"calibrated from {len(cal.images)}/{n_in} images: reprojection RMS {cal.rms_px:.3f} px, "
        f"plane RMS {cal.plane_rms_px:.3f} px, origin from {cal.origin_source.replace('_', ' ')}, "
        f"{1e3 * cal.metres_per_pixel((cal.image_size[0] / 2, cal.image_size[1] / 2)):.2f} mm/px "
        f"at the image centre -> {args.out}"
    )
    return 0

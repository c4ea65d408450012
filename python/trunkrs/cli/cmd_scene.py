"""``trunkrs scene``: turn a workspace snapshot into a scenario TOML for ``trunkrs plan``."""

from __future__ import annotations

import argparse
import math

from trunkrs._args import cli_float
from trunkrs.cli._vision_args import parse_pair


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``scene`` sub-command."""
    p = subparsers.add_parser(
        "scene",
        help="extract obstacles, target and initial angle from a snapshot into a scenario TOML",
        description=(
            "Red discs -> obstacles, yellow -> target, green -> motor origin, blue -> tip at rest "
            "(initial angle = angle of the origin->tip line). Chain, torque, contact, sim and "
            "plan settings come from --template (a scenario TOML) or the defaults."
        ),
    )
    p.add_argument("image", metavar="IMAGE", help="snapshot of the workspace")
    p.add_argument("--calib", required=True, metavar="JSON", help="file from `trunkrs calibrate`")
    p.add_argument("--out", required=True, metavar="TOML", help="scenario file to write")
    p.add_argument("--template", metavar="TOML", help="scenario whose other settings to keep")
    p.add_argument(
        "--obstacle-radius",
        type=cli_float(0.0, strict=True),
        metavar="METRES",
        help="known obstacle radius (default: measured from each red disc)",
    )
    p.add_argument(
        "--target",
        type=parse_pair,
        metavar="X,Y",
        help="target position in metres (default: the yellow marker)",
    )
    p.add_argument(
        "--start-angle",
        type=cli_float(),
        metavar="RAD",
        help="initial chain angle in radians (default: measured from the tip)",
    )
    p.add_argument(
        "--no-recentre",
        action="store_true",
        help="keep the calibrated origin even if the green marker is seen elsewhere",
    )
    p.add_argument("--markers", metavar="JSON", help="marker configuration (HSV ranges)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Extract the scene and write the scenario; returns the exit code."""
    import sys

    from trunkrs.cli._vision_args import read_template
    from trunkrs.outputs import check_writable
    from trunkrs.vision.calibration import Calibration
    from trunkrs.vision.markers import MarkerConfig
    from trunkrs.vision.scene import DEFAULT_SCENARIO, extract_scene, write_scenario

    check_writable(
        args.out,
        "--out",
        [
            ("image", args.image),
            ("--calib file", args.calib),
            ("--template", args.template),
            ("--markers file", args.markers),
        ],
    )
    calib = Calibration.load(args.calib)
    markers = MarkerConfig.load(args.markers) if args.markers else None
    defaults = read_template(args.template) if args.template else DEFAULT_SCENARIO
    chain = defaults.get("chain", {})
    length = chain.get("length") if isinstance(chain, dict) else None
    scene = extract_scene(
        args.image,
        calib,
        markers=markers,
        obstacle_radius_m=args.obstacle_radius,
        target_xy_m=args.target,
        start_angle_rad=args.start_angle,
        recentre=not args.no_recentre,
        chain_length_m=float(length) if isinstance(length, (int, float)) else None,
    )
    write_scenario(args.out, scene, defaults)
    for w in scene.warnings:
        print(f"trunkrs scene: warning: {w}", file=sys.stderr)
    print(
        f"{len(scene.obstacles)} obstacle(s), target ({scene.target_xy_m[0]:.4f}, "
        f"{scene.target_xy_m[1]:.4f}) m, start angle {scene.start_angle_rad:.4f} rad "
        f"({math.degrees(scene.start_angle_rad):.2f} deg) -> {args.out}"
    )
    return 0

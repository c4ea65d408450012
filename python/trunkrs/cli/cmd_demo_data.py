"""``trunkrs demo-data DIR``: render sample data for the vision workflow (calibration images, a
snapshot, a short tip video) so that ``calibrate``, ``scene``, ``track`` and ``compare`` can be
tried without a camera."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo-data`` sub-command."""
    p = subparsers.add_parser(
        "demo-data",
        help="render sample calibration images, a snapshot and a tip video into DIR",
        description="Renders a synthetic camera view (known lens, oblique pose, noise): 9x6 "
        "checkerboard views (30 mm squares), a workspace snapshot with obstacles and a target, "
        "and a 120 fps tip video; DIR/README.txt lists the commands to try next.",
    )
    p.add_argument("folder", metavar="DIR", help="folder to write (created if missing)")
    p.add_argument("--frames", type=int, default=None, help="video frames (default 36)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs demo-data``."""
    from trunkrs.vision.demo import write_demo_data

    d = write_demo_data(args.folder, frames=args.frames)
    print(
        f"wrote {len(d.calibration_images)} calibration images, {d.snapshot.name}, "
        f"{d.video.name} and {d.truth.name} to {d.folder}"
    )
    print(d.readme.read_text())
    return 0

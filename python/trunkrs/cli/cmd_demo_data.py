"""``trunkrs demo-data DIR``: render sample data for the vision workflow (calibration images, a
snapshot, a short tip video) so that ``calibrate``, ``scene``, ``track`` and ``compare`` can be
tried without a camera."""

from __future__ import annotations

import argparse

from trunkrs._args import cli_int
from trunkrs.limits import MAX_DEMO_FRAMES as MAX_FRAMES


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo-data`` sub-command."""
    p = subparsers.add_parser(
        "demo-data",
        help="render sample calibration images, a snapshot and a tip video into DIR",
        description="Renders a synthetic camera view (known lens, oblique pose, noise): 9x6 "
        "checkerboard views (30 mm squares), a workspace snapshot with obstacles and a target, "
        "and a 120 fps tip video; DIR/README.txt lists the commands to try next. Files already "
        "in DIR are not overwritten unless --force is given.",
    )
    p.add_argument("folder", metavar="DIR", help="folder to write (created if missing)")
    p.add_argument(
        "--frames",
        type=cli_int(2, MAX_FRAMES, cap="frames"),
        default=None,
        help=f"video frames (default 36, 2 to {MAX_FRAMES})",
    )
    p.add_argument("--force", action="store_true", help="overwrite files already in DIR")
    p.set_defaults(func=run)


def demo_file_names() -> list[str]:
    """The names ``demo-data`` writes into its folder."""
    from trunkrs.vision import render as vr

    boards = [f"board_{k}.png" for k in range(len(vr.TILTED_POSES))]
    return [*boards, "board_plane.png", "snapshot.png", "tip.avi", "truth.json", "README.txt"]


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs demo-data``."""
    from pathlib import Path

    from trunkrs.errors import OutputPathError
    from trunkrs.vision.demo import write_demo_data

    root = Path(args.folder)
    if not args.force and root.is_dir():
        present = [n for n in demo_file_names() if (root / n).exists() or (root / n).is_symlink()]
        if present:
            raise OutputPathError(
                f"{str(root)!r} already holds {', '.join(present[:4])}"
                f"{' ...' if len(present) > 4 else ''}: pass --force to overwrite them, or "
                "choose a new folder"
            )
    d = write_demo_data(args.folder, frames=args.frames)
    print(
        f"wrote {len(d.calibration_images)} calibration images, {d.snapshot.name}, "
        f"{d.video.name} and {d.truth.name} to {d.folder}"
    )
    print(d.readme.read_text())
    return 0

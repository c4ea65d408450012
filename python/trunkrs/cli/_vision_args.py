"""Options shared by the vision sub-commands (calibrate, scene) and identify: board sizes, number
pairs, scenario templates."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from trunkrs.limits import MAX_BOARD_CORNERS
from trunkrs.vision.errors import VisionError


def parse_board(text: str) -> tuple[int, int]:
    """Parse ``COLSxROWS`` inner-corner counts, e.g. ``9x6`` (each 2 to
    :data:`MAX_BOARD_CORNERS`)."""
    try:
        a, b = text.lower().split("x")
        cols, rows = int(a), int(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected COLSxROWS such as 9x6, got {text!r}") from None
    if cols < 2 or rows < 2:
        raise argparse.ArgumentTypeError(f"a board needs at least 2x2 inner corners, got {text!r}")
    if cols > MAX_BOARD_CORNERS or rows > MAX_BOARD_CORNERS:
        raise argparse.ArgumentTypeError(
            f"{text!r} exceeds the cap of {MAX_BOARD_CORNERS} inner corners per side "
            "(a hard limit, docs/limits.md)"
        )
    return cols, rows


def parse_pair(text: str) -> tuple[float, float]:
    """Parse ``X,Y`` (metres): two finite numbers."""
    try:
        a, b = text.split(",")
        x, y = float(a), float(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y such as 0.1,-0.2, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"expected two finite numbers X,Y, got {text!r}")
    return x, y


def read_template(path: str | Path) -> dict:
    """Read a scenario TOML whose settings the extracted scene keeps."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        raise VisionError("--template needs Python >= 3.11 (tomllib)") from None
    from trunkrs.outputs import read_text_input
    from trunkrs.vision.paths import require_file

    p = require_file(path, "template", VisionError)
    try:
        return tomllib.loads(read_text_input(p, "template", VisionError))
    except tomllib.TOMLDecodeError as exc:
        raise VisionError(f"template {p} is not valid TOML: {exc}") from None

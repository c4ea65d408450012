"""Input-file checks with messages that name the real problem (missing vs. a directory)."""

from __future__ import annotations

from pathlib import Path

from trunkrs.errors import VisionError


def require_file(path: str | Path, kind: str, error: type[VisionError], hint: str = "") -> Path:
    """``path`` as a Path if it is an existing file; otherwise ``error`` saying whether it is
    missing or a directory. ``kind`` names the file (``"video"``), ``hint`` is appended."""
    p = Path(path)
    if p.is_file():
        return p
    tail = f" ({hint})" if hint else ""
    if p.is_dir():
        raise error(f"{kind} {p} is a directory, not a file{tail}")
    if p.exists():
        raise error(f"{kind} {p} is not a regular file (a device, FIFO or socket){tail}")
    raise error(f"{kind} {p} does not exist{tail}")

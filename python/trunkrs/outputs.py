"""Output files done safely: every path is checked writable before the work starts, and every
file is written to a temporary file in the same folder, then renamed into place — a reader
never sees half a file, and a failed or interrupted run leaves an older file untouched."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from trunkrs.errors import OutputPathError


def _temp_path(path: Path) -> Path:
    # Keep the suffix: matplotlib and numpy choose the format from it.
    return path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")


def check_writable(path: str | os.PathLike[str] | None, flag: str = "output") -> None:
    """Raise :class:`OutputPathError` naming ``flag`` unless ``path`` can be written now: its
    folder exists, it is not a folder itself, and a file can be created next to it. ``None``
    (the output was not asked for) passes."""
    if path is None or path == "":
        return
    p = Path(path)
    if p.is_dir():
        raise OutputPathError(f"{flag} {str(p)!r}: is a directory, not a file")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.exists():
        raise OutputPathError(f"{flag} {str(p)!r}: folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise OutputPathError(f"{flag} {str(p)!r}: {str(folder)!r} is not a folder")
    probe = _temp_path(p)
    try:
        with open(probe, "w"):
            pass
    except OSError as exc:
        raise OutputPathError(
            f"{flag} {str(p)!r}: cannot write in {str(folder)!r} ({exc.strerror})"
        ) from None
    probe.unlink(missing_ok=True)


def check_all(**paths: str | os.PathLike[str] | None) -> None:
    """:func:`check_writable` for each ``flag=path`` (underscores become dashes: ``--npz``)."""
    for flag, path in paths.items():
        check_writable(path, "--" + flag.replace("_", "-"))


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path in ``path``'s folder (same suffix); on success it is renamed to
    ``path``, on an exception it is removed."""
    target = Path(path)
    tmp = _temp_path(target)
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)

"""Safe output folders for the analyses: each is created and checked writable before the work
starts; files are written through :func:`trunkrs.outputs.atomic_path` (temporary file in the same
folder, then renamed into place)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from trunkrs.analysis._common import AnalysisError
from trunkrs.outputs import atomic_path


def ensure_writable_dir(path: str | Path) -> Path:
    """Create ``path`` if needed and prove it is writable by creating and removing a temp file."""
    d = Path(path)
    try:
        d.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=d, prefix=".probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise AnalysisError(f"invalid output folder {str(d)!r}: not writable ({exc})") from None
    return d


def ensure_writable_file(path: str | Path) -> Path:
    """Check the folder of output file ``path`` is writable (creating it if needed)."""
    p = Path(path)
    if p.is_dir():
        raise AnalysisError(f"invalid output file {str(p)!r}: it is a folder")
    ensure_writable_dir(p.parent if str(p.parent) else Path("."))
    return p


def _atomic(path: Path, write: Any) -> Path:
    # The package-wide temp-file-and-rename writer (trunkrs.outputs), with a writer callback.
    with atomic_path(path) as tmp:
        write(tmp)
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    p = Path(path)
    return _atomic(p, lambda tmp: Path(tmp).write_text(text))


def save_figure(fig: Any, path: str | Path, **kwargs: Any) -> Path:
    """Save a matplotlib figure as a PNG at ``path`` atomically."""
    p = Path(path)
    return _atomic(p, lambda tmp: fig.savefig(tmp, format="png", **kwargs))


def finish_figure(fig: Any, path: str | Path, **kwargs: Any) -> Path:
    """Lay ``fig`` out tightly, save it (:func:`save_figure`) and close it; returns ``path``."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    out = save_figure(fig, path, **kwargs)
    plt.close(fig)
    return out

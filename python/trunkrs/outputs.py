"""Output files done safely: every path is checked writable before the work starts, and every
file is written to a temporary file in the same folder, then renamed into place — a reader
never sees half a file, and a failed or interrupted run leaves an older file untouched.

The temporary file has a random name and is created with ``O_EXCL`` (``tempfile.mkstemp``), so a
file or symlink planted in the folder is never opened or truncated. An output that exists and is
not a regular file (``/dev/null``, a FIFO) is written directly, never renamed over; a symlink
named as the output is replaced by the new file (its target is left as it was). An output that
is one of the command's inputs is refused. Files get the mode of any new file (0666 less the
umask, usually 0644), not ``mkstemp``'s 0600."""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TextIO

from trunkrs import limits
from trunkrs.errors import OutputPathError, TrunkrsError

PathLike = str | os.PathLike[str]

#: Largest text input (scenario, profile, template, CSV, JSON) read, bytes (:mod:`trunkrs.limits`).
MAX_INPUT_BYTES = limits.MAX_INPUT_BYTES

#: Figure formats ``--plot`` accepts (matplotlib's raster and vector writers).
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")


def _folder(p: Path) -> Path:
    return p.parent if str(p.parent) else Path(".")


def _is_special(p: Path) -> bool:
    """True if ``p`` exists (following symlinks) and is not a regular file or a folder: a
    device or a FIFO, which is written in place."""
    try:
        mode = os.stat(p).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _new_file_mode() -> int:
    # The mode open() would give a new file: 0666 less the umask. Read from /proc where it is
    # (no race with other threads); else set and restore it.
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _mkstemp(target: Path) -> Path:
    """A new, empty temporary file next to ``target`` with a random name (O_EXCL: never an
    existing file or symlink), keeping the suffix for writers that choose the format by it."""
    fd, name = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=_folder(target)
    )
    os.close(fd)
    return Path(name)


def same_file(a: PathLike, b: PathLike) -> bool:
    """True if ``a`` and ``b`` name the same file (through symlinks and hard links), or the
    same path where neither exists yet."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_not_input(
    path: PathLike | None, flag: str, inputs: Iterable[tuple[str, PathLike | None]]
) -> None:
    """Raise :class:`OutputPathError` if output ``path`` is one of ``inputs`` (``(name, path)``
    pairs): writing it would destroy what the command reads."""
    if path is None or str(path) == "":
        return
    for name, src in inputs:
        if src is None or str(src) == "":
            continue
        if same_file(path, src):
            raise OutputPathError(
                f"{flag} {str(path)!r}: is the same file as the {name} {str(src)!r} "
                "(choose another output; the input would be overwritten)"
            )


def check_writable(
    path: PathLike | None,
    flag: str = "output",
    inputs: Iterable[tuple[str, PathLike | None]] = (),
) -> None:
    """Raise :class:`OutputPathError` naming ``flag`` unless ``path`` can be written now: its
    folder exists, it is not a folder itself nor one of ``inputs``, and a file can be created
    next to it (a device or FIFO must be writable in place). ``None`` (the output was not
    asked for) passes."""
    if path is None or str(path) == "":
        return
    p = Path(path)
    check_not_input(p, flag, inputs)
    if p.is_dir():
        raise OutputPathError(f"{flag} {str(p)!r}: is a directory, not a file")
    folder = _folder(p)
    if not folder.exists():
        raise OutputPathError(f"{flag} {str(p)!r}: folder {str(folder)!r} does not exist")
    if not folder.is_dir():
        raise OutputPathError(f"{flag} {str(p)!r}: {str(folder)!r} is not a folder")
    if _is_special(p):
        # Written in place: opening a FIFO here would block until a reader comes.
        if not os.access(p, os.W_OK):
            raise OutputPathError(f"{flag} {str(p)!r}: not writable (permission denied)")
        return
    try:
        _mkstemp(p).unlink()
    except OSError as exc:
        raise OutputPathError(
            f"{flag} {str(p)!r}: cannot write in {str(folder)!r} ({exc.strerror})"
        ) from None


def check_plot(path: PathLike | None, flag: str = "--plot") -> None:
    """:func:`check_writable`, and the suffix must name a figure format (checked before the
    work, so a typo does not lose the result)."""
    if path is None or str(path) == "":
        return
    suffix = Path(path).suffix.lower()
    if suffix not in PLOT_SUFFIXES:
        why = f"unknown figure format {suffix!r}" if suffix else "no file extension"
        raise OutputPathError(
            f"{flag} {str(path)!r}: {why} (use one of {', '.join(PLOT_SUFFIXES)})"
        )
    check_writable(path, flag)


def check_all(**paths: PathLike | None) -> None:
    """:func:`check_writable` for each ``flag=path`` (underscores become dashes: ``--npz``);
    ``plot=`` also gets :func:`check_plot`."""
    for flag, path in paths.items():
        name = "--" + flag.replace("_", "-")
        if flag == "plot":
            check_plot(path, name)
        else:
            check_writable(path, name)


def _write_error(target: Path, exc: OSError) -> OutputPathError:
    return OutputPathError(f"cannot write {str(target)!r}: {exc.strerror or exc}")


@contextlib.contextmanager
def atomic_path(path: PathLike) -> Iterator[Path]:
    """Yield a temporary path in ``path``'s folder (same suffix); on success it is renamed to
    ``path``, on an exception it is removed. An existing device or FIFO is yielded itself
    (written in place). An ``OSError`` while writing (a full disk) becomes
    :class:`OutputPathError`."""
    target = Path(path)
    if _is_special(target):
        try:
            yield target
        except OSError as exc:
            raise _write_error(target, exc) from None
        return
    try:
        tmp = _mkstemp(target)
    except OSError as exc:
        raise _write_error(target, exc) from None
    try:
        yield tmp
        os.chmod(tmp, _new_file_mode())
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise _write_error(target, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


class StreamingOutput:
    """A text output written piece by piece while the work runs (the drive log), under the
    same rules as :func:`atomic_path`: the rows go to a temporary file with a random name,
    created ``O_EXCL`` in the target's folder (a file or symlink planted there is never opened),
    and :meth:`close` renames it to ``path``, so an existing file or symlink at ``path`` is
    replaced, never written through (a symlink's target is left as it was). An existing FIFO or
    device is written in place; a FIFO without a reader is refused at once (the writer never
    blocks). Until :meth:`close`, the rows are in :attr:`temp_path` (``None`` when written in
    place): that is where they are after SIGKILL or a power cut. ``OSError`` (a full disk)
    becomes :class:`OutputPathError` naming ``path``."""

    def __init__(self, path: PathLike, flag: str = "output") -> None:
        self.path = Path(path)
        self.temp_path: Path | None = None
        try:
            if _is_special(self.path):
                fd = os.open(self.path, os.O_WRONLY | os.O_NONBLOCK | os.O_CLOEXEC)
                os.set_blocking(fd, True)
            else:
                fd, name = tempfile.mkstemp(
                    prefix=f".{self.path.stem}.",
                    suffix=f".tmp{self.path.suffix}",
                    dir=_folder(self.path),
                )
                self.temp_path = Path(name)
                os.fchmod(fd, _new_file_mode())
        except OSError as exc:
            why = "a FIFO with no reader" if exc.errno == errno.ENXIO else exc.strerror or exc
            raise OutputPathError(f"{flag} {str(self.path)!r}: cannot write ({why})") from None
        self.file: TextIO = os.fdopen(fd, "w", encoding="utf-8", newline="")

    def write(self, text: str, flush: bool = True) -> None:
        """Write ``text`` (and flush it to the operating system)."""
        try:
            self.file.write(text)
            if flush:
                self.file.flush()
        except OSError as exc:
            raise _write_error(self.path, exc) from None

    def sync(self) -> None:
        """fsync a regular file (a FIFO or device has nothing to sync)."""
        if self.temp_path is None:
            return
        try:
            os.fsync(self.file.fileno())
        except OSError as exc:
            raise _write_error(self.path, exc) from None

    def close(self) -> None:
        """Flush, fsync, close and rename into place (idempotent). Called after a failed or
        interrupted run too, and after a failed write (a full disk): the rows that reached the
        file are kept at ``path``; the first ``OSError`` is then raised as
        :class:`OutputPathError`."""
        if self.file.closed:
            return
        err: OSError | None = None
        try:
            self.file.flush()
            if self.temp_path is not None:
                os.fsync(self.file.fileno())
        except OSError as exc:
            err = exc
        try:
            self.file.close()  # closes the descriptor even when its last flush fails
        except OSError as exc:
            err = err or exc
        if self.temp_path is not None:
            try:
                os.replace(self.temp_path, self.path)
            except OSError as exc:
                self.temp_path.unlink(missing_ok=True)
                err = err or exc
            self.temp_path = None
        if err is not None:
            raise _write_error(self.path, err) from None

    def __enter__(self) -> StreamingOutput:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_text(path: PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as fh:
            fh.write(text)


def write_bytes(path: PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)


def _size(n: int) -> str:
    return f"{n >> 20} MiB" if n >= 1 << 20 and n % (1 << 20) == 0 else f"{n} bytes"


def read_text_input(
    path: PathLike,
    what: str,
    error: type[TrunkrsError],
    max_bytes: int = MAX_INPUT_BYTES,
) -> str:
    """Read a text input (UTF-8) of at most ``max_bytes``. A missing file, a folder, an
    oversized or endless input (``/dev/zero``) and bytes that are not UTF-8 become ``error``
    naming ``what`` and the path. The read is in chunks, so Ctrl-C is answered while a FIFO or
    pipe waits for data."""
    p = Path(path)
    if p.is_dir():
        raise error(f"{what} {str(p)!r} is a directory, not a {what} file")
    if not p.exists():
        raise error(f"{what} {str(p)!r} does not exist")
    chunks: list[bytes] = []
    size = 0
    try:
        with open(p, "rb") as fh:
            while True:
                chunk = fh.read(1 << 20)
                if not chunk:
                    break
                size += len(chunk)
                if size > max_bytes:
                    raise error(
                        f"{what} {str(p)!r}: larger than the input cap of "
                        f"{_size(max_bytes)} (a hard limit, docs/limits.md)"
                    )
                chunks.append(chunk)
    except OSError as exc:
        raise error(f"{what} {str(p)!r}: cannot read ({exc.strerror or exc})") from None
    data = b"".join(chunks)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"{what} {str(p)!r} is not UTF-8 text (byte {data[exc.start]:#04x} at offset "
            f"{exc.start})"
        ) from None

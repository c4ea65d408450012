"""The drive log: one CSV row per control-loop sample, written crash-safe, and its replay as a
piecewise-linear torque profile for the simulator.

Columns (SI units, named in the header)::

    t_s, torque_request_nm, current_command_a, current_measured_a, torque_command_nm,
    torque_measured_nm, position_counts, velocity_counts_per_s, angle_rad, omega_rad_per_s,
    tc_acked_s

``t_s`` is when the cycle began, just before its ``TC`` was sent, and ``tc_acked_s`` when the
drive acknowledged that ``TC``: the drive applied the new current in between. Logs written before
``tc_acked_s`` existed (ten columns) are still read; their ``tc_acked_s`` is NaN.

Every row is flushed to the operating system as soon as it is written (a crash or an exception
never loses the rows written so far) and the file is fsync'ed every ``fsync_every_s`` and on close
(against power loss). The rows go to a temporary file with a random name next to the log, renamed
to the log's name when the run ends (after a fault, a lost line or a signal too), so an existing
file or symlink there is replaced, never written through; after SIGKILL or a power cut the rows
are in that ``.NAME.*.tmp.csv`` file. A torn last line, if any, is skipped when reading."""

from __future__ import annotations

import csv
import io
import time
from pathlib import Path

import numpy as np

from trunkrs.hardware.errors import ProfileError
from trunkrs.hardware.session import Sample
from trunkrs.outputs import StreamingOutput, read_text_input

COLUMNS = (
    "t_s",
    "torque_request_nm",
    "current_command_a",
    "current_measured_a",
    "torque_command_nm",
    "torque_measured_nm",
    "position_counts",
    "velocity_counts_per_s",
    "angle_rad",
    "omega_rad_per_s",
    "tc_acked_s",
)
LEGACY_COLUMNS = COLUMNS[:-1]
SOURCES = {"measured": "torque_measured_nm", "commanded": "torque_command_nm"}


class DriveLogWriter:
    """Append samples to a CSV file; a context manager that closes (and fsyncs) it.

    The file is written under the package's output rules (:class:`trunkrs.outputs.
    StreamingOutput`): the rows go to a temporary file with a random name in the log's folder,
    renamed to ``path`` on :meth:`close` (after a fault or a signal too), so a file or symlink
    at ``path`` is replaced, never written through; a FIFO or device is written in place. After
    SIGKILL or a power cut the rows are in :attr:`temp_path`."""

    def __init__(self, path: str | Path, fsync_every_s: float = 0.5) -> None:
        self.path = Path(path)
        self.rows = 0
        self._fsync_every_s = fsync_every_s
        self._last_sync = time.monotonic()
        self._out = StreamingOutput(self.path, "drive log")
        self._out.write(",".join(COLUMNS) + "\n")

    @property
    def temp_path(self) -> Path | None:
        """Where the rows are until :meth:`close` (``None`` for a FIFO or device)."""
        return self._out.temp_path

    def write(self, sample: Sample) -> None:
        """Write one row and flush it."""
        s = sample
        self._out.write(
            f"{s.t_s:.6f},{s.torque_request_nm!r},{s.current_command_a!r},"
            f"{s.current_measured_a!r},{s.torque_command_nm!r},{s.torque_measured_nm!r},"
            f"{s.position_counts},{s.velocity_counts_per_s},{s.angle_rad!r},{s.omega_rad_per_s!r},"
            f"{s.tc_acked_s:.6f}\n"
        )
        self.rows += 1
        now = time.monotonic()
        if now - self._last_sync >= self._fsync_every_s:
            self._out.sync()
            self._last_sync = now

    def close(self) -> None:
        """Flush, fsync, close and rename into place (idempotent). Signals are held while it
        runs, so that a second signal (``timeout`` sends SIGCONT after its signal, also to the
        process group) cannot leave the rows in the temporary file; one held at a normal close
        is raised after it."""
        self._close(raise_held=True)

    def _close(self, raise_held: bool) -> None:
        from trunkrs.hardware.signals import deferred_signals, exception_for_signal

        held: list[int] = []
        with deferred_signals(held):
            self._out.close()
        if held and raise_held:
            raise exception_for_signal(held[0])

    def __enter__(self) -> DriveLogWriter:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        # After an exception the run is already ending: a signal held meanwhile adds nothing.
        self._close(raise_held=exc_type is None)


def read_drive_log(path: str | Path) -> dict[str, np.ndarray]:
    """Read a drive log into one float array per column. Rows that are incomplete or unparsable
    (a torn last line after a crash) are skipped."""
    text = read_text_input(path, "drive log", ProfileError)
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None or tuple(header) not in (COLUMNS, LEGACY_COLUMNS):
        raise ProfileError(f"{path} is not a trunkrs drive log (header {header!r})")
    width = len(header)
    rows = []
    for row in reader:
        if len(row) != width:
            continue
        try:
            rows.append([float(x) for x in row])
        except ValueError:
            continue
    data = np.array(rows, dtype=float).reshape(-1, width)
    out = {name: data[:, i] for i, name in enumerate(header)}
    out.setdefault("tc_acked_s", np.full(len(data), np.nan))
    return out


def profile_from_log(path: str | Path, source: str = "measured") -> tuple[np.ndarray, np.ndarray]:
    """Turn a drive log into a piecewise-linear torque profile ``(times_s, torques_nm)``.

    ``source="measured"`` (default) uses the torque from the measured current ``IQ`` (what the
    chain actually received); ``"commanded"`` the torque of the clamped current command. Rows with
    non-increasing time are dropped so the times are strictly increasing, as the simulator's
    ``[torque] kind = "piecewise"`` requires."""
    if source not in SOURCES:
        raise ProfileError(f"source must be one of {sorted(SOURCES)}, got {source!r}")
    log = read_drive_log(path)
    times, torques = log["t_s"], log[SOURCES[source]]
    if len(times) == 0:
        raise ProfileError(f"drive log {path} has no samples")
    keep = np.ones(len(times), dtype=bool)
    last = -np.inf
    for i, t in enumerate(times):
        keep[i] = t > last
        last = max(last, t)
    return times[keep].copy(), torques[keep].copy()


__all__ = ["COLUMNS", "DriveLogWriter", "profile_from_log", "read_drive_log"]

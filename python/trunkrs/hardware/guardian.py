"""The drive guardian: a watchdog that lives outside the host process.

The Elmo RS-232 interface has no communication watchdog of its own (its only heartbeat fault,
MF 0x800, belongs to CANopen), so nothing on the drive stops the motor when the host goes silent.
The host watchdog thread (:mod:`trunkrs.hardware.watchdog`) covers a stalled control loop, but
not a process that is frozen (SIGSTOP, or a debugger) or killed (SIGKILL, a crash of the
interpreter): every thread of the process stops with it.

The guardian is a small separate Python process in its own session (so Ctrl-Z and Ctrl-C on the
terminal do not reach it) that holds a duplicate of the serial port's descriptor. The host sends
it a heartbeat byte after every successful transaction through a pipe. While armed (motor on),
when no heartbeat has come for ``interval_s``, or when the pipe closes because the host process
died, it writes the raw bytes ``TC=0\\rMO=0\\r`` to the port and says so on stderr. It ends when the
host disarms and closes the pipe.

What it cannot cover: a power loss of the host (the guardian dies too), a cut cable, or a killed
guardian. The drive's own current limits (``PL``/``CL``, set at start) still hold then."""

from __future__ import annotations

import contextlib
import os
import select
import subprocess
import sys
import time

from trunkrs.hardware.drive import EMERGENCY_STOP_BYTES
from trunkrs.hardware.errors import DriveConnectionError

_READY = b"R"
_ARM, _BEAT, _DISARM = b"A", b"h", b"D"

# The guardian's program: only the standard library, no trunkrs import (fast start, and nothing
# that a broken installation could break).
_PROGRAM = r"""
import os, select, sys, time
fd, interval, label = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
stop = bytes.fromhex(sys.argv[4])
def say(msg):
    try:
        os.write(2, (label + ": " + msg + "\n").encode())
    except OSError:
        pass
def trip(why):
    for _ in range(2):
        try:
            os.write(fd, stop)
        except OSError:
            pass
        time.sleep(0.005)
    say(why + "; TC=0 and MO=0 written to the drive")
armed = False
last = time.monotonic()
os.set_blocking(0, False)
os.write(1, b"R")
while True:
    # Disarmed: sleep until the host writes. Armed: wake ten times per interval and drain the
    # heartbeats (not once per byte, which would cost the host a context switch per command).
    if armed:
        time.sleep(interval / 10.0)
    else:
        try:
            select.select([0], [], [])
        except InterruptedError:
            continue
    try:
        data = os.read(0, 65536)
    except BlockingIOError:
        data = None
    except OSError:
        data = b""
    now = time.monotonic()
    if data == b"":
        if armed:
            trip("the host process ended with the motor on")
        break
    for b in data or b"":
        if b == 0x41:
            armed, last = True, now
        elif b == 0x68:
            last = now
        elif b == 0x44:
            armed = False
    if armed and now - last > interval:
        trip("no sign of life from the host for %.3f s (limit %g s)" % (now - last, interval))
        armed = False
"""


class DriveGuardian:
    """The guardian process for one open serial port (see the module docstring).

    Use :meth:`start` before the motor goes on, :meth:`arm` once it is on, :meth:`beat` after
    every successful transaction, and :meth:`close` after the stop sequence."""

    def __init__(self, port_fd: int, interval_s: float, label: str = "trunkrs guardian") -> None:
        if not interval_s > 0:
            raise ValueError(f"guardian interval_s must be positive, got {interval_s!r}")
        self.port_fd = port_fd
        self.interval_s = interval_s
        self.label = label
        self._proc: subprocess.Popen[bytes] | None = None
        self._pipe = -1

    @property
    def running(self) -> bool:
        """True while the guardian process is alive."""
        return self._proc is not None and self._proc.poll() is None

    def start(self, timeout_s: float = 10.0) -> None:
        """Start the process and wait until it is ready; raises :class:`DriveConnectionError`
        if it cannot start (then the motor must not go on)."""
        read_end, write_end = os.pipe()
        try:
            self._proc = subprocess.Popen(
                [
                    sys.executable,
                    "-I",
                    "-S",
                    "-c",
                    _PROGRAM,
                    str(self.port_fd),
                    repr(self.interval_s),
                    self.label,
                    EMERGENCY_STOP_BYTES.hex(),
                ],
                stdin=read_end,
                stdout=subprocess.PIPE,
                pass_fds=(self.port_fd,),
                start_new_session=True,  # Ctrl-Z / Ctrl-C on the terminal must not reach it
                close_fds=True,
            )
        except OSError as exc:
            os.close(read_end)
            os.close(write_end)
            raise DriveConnectionError(f"cannot start the drive guardian process: {exc}") from None
        os.close(read_end)
        self._pipe = write_end
        os.set_blocking(write_end, False)  # a stalled guardian must never block the host
        assert self._proc.stdout is not None
        out = self._proc.stdout.fileno()
        deadline = time.monotonic() + timeout_s
        while True:
            left = deadline - time.monotonic()
            ready = select.select([out], [], [], max(0.0, left))[0] if left > 0 else []
            if ready:
                if os.read(out, 1) == _READY:
                    return
                break
            if left <= 0:
                break
        self.close()
        raise DriveConnectionError("the drive guardian process did not start")

    def _send(self, byte: bytes) -> None:
        if self._pipe < 0:
            return
        with contextlib.suppress(BlockingIOError, BrokenPipeError, OSError):
            os.write(self._pipe, byte)

    def arm(self) -> None:
        """From now on, silence for ``interval_s`` or the end of the host stops the motor."""
        self._send(_ARM)

    def beat(self) -> None:
        """A sign of life (called after every successful transaction)."""
        self._send(_BEAT)

    def disarm(self) -> None:
        """The motor is off: silence is fine again."""
        self._send(_DISARM)

    def close(self) -> None:
        """Disarm and end the process (idempotent)."""
        self.disarm()
        if self._pipe >= 0:
            with contextlib.suppress(OSError):
                os.close(self._pipe)
            self._pipe = -1
        if self._proc is not None:
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
            if self._proc.stdout is not None:
                self._proc.stdout.close()
            self._proc = None


__all__ = ["DriveGuardian"]

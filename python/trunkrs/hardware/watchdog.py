"""The host watchdog: switches the motor off when no drive transaction succeeds for an interval.

The Elmo RS-232 interface has no communication watchdog of its own, so the host provides one. A
daemon thread compares ``time.monotonic()`` with the drive's last successful transaction; when the
gap exceeds ``interval_s`` it writes ``TC=0`` and ``MO=0`` directly (bypassing a transaction that
may be blocked) and makes every further transaction raise :class:`WatchdogTimeout`."""

from __future__ import annotations

import threading
import time

from trunkrs.hardware.drive import ElmoDrive
from trunkrs.hardware.errors import WatchdogTimeout


class HostWatchdog:
    """Watch ``drive`` while armed; trip after ``interval_s`` seconds without a successful
    transaction. Check :attr:`tripped` (an Event) or catch the raised :class:`WatchdogTimeout`."""

    def __init__(self, drive: ElmoDrive, interval_s: float) -> None:
        if not interval_s > 0:
            raise ValueError(f"watchdog interval_s must be positive, got {interval_s!r}")
        self.drive = drive
        self.interval_s = interval_s
        self.tripped = threading.Event()
        self.trip_error: WatchdogTimeout | None = None
        self._armed = threading.Event()
        self._closing = threading.Event()
        self._thread: threading.Thread | None = None

    def arm(self) -> None:
        """Start watching (from now on a transaction must succeed every ``interval_s``)."""
        self.drive.last_success_s = max(self.drive.last_success_s, time.monotonic())
        self._armed.set()
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="drive-watchdog", daemon=True)
            self._thread.start()

    def disarm(self) -> None:
        """Stop watching (the thread stays idle until :meth:`close`)."""
        self._armed.clear()

    def close(self) -> None:
        """Disarm and end the thread."""
        self._armed.clear()
        self._closing.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5)
        self._thread = None

    def _run(self) -> None:
        period = min(self.interval_s / 5.0, 0.02)
        while not self._closing.wait(period):
            if not self._armed.is_set():
                continue
            silent_s = time.monotonic() - self.drive.last_success_s
            if silent_s > self.interval_s:
                self._trip(silent_s)

    def _trip(self, silent_s: float) -> None:
        self._armed.clear()
        self.drive.emergency_stop()
        error = WatchdogTimeout(
            f"host watchdog: no successful drive transaction for {silent_s:.3f} s "
            f"(limit {self.interval_s:g} s); TC=0 and MO=0 sent"
        )
        self.trip_error = error
        self.tripped.set()
        self.drive.abort(error)


__all__ = ["HostWatchdog"]

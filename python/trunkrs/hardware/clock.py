"""Clocks for the control loop and the drive emulator.

:class:`WallClock` is real time (``time.perf_counter`` and ``time.sleep``): what a run on hardware
uses. :class:`VirtualClock` is a deterministic clock for simulated rigs and tests: it stands still
until someone advances it. The host's control loop advances it when it waits for the next cycle
(:meth:`VirtualClock.sleep`), and the drive emulator advances it by its reply latency for every
command it executes, so the timing of a run (when each ``TC`` reached the drive, how long the
torque was on, which cycles were late) depends only on the sequence of commands, not on the load
of the machine: two runs give the same record. Real-time safety nets (command time-outs, the
host watchdog, the guardian) keep using real time."""

from __future__ import annotations

import threading
import time
from typing import Protocol


class Clock(Protocol):
    """What the control loop needs of a clock (seconds)."""

    def now(self) -> float:
        """The current time, s (any origin; only differences matter)."""
        ...

    def sleep(self, dt_s: float) -> None:
        """Wait ``dt_s`` seconds."""
        ...


class WallClock:
    """Real time: ``time.perf_counter`` and ``time.sleep``."""

    def now(self) -> float:
        """``time.perf_counter()``, s."""
        return time.perf_counter()

    def sleep(self, dt_s: float) -> None:
        """``time.sleep(dt_s)`` (nothing for ``dt_s <= 0``)."""
        if dt_s > 0:
            time.sleep(dt_s)


class VirtualClock:
    """A deterministic clock that moves only when advanced (thread-safe); starts at ``start_s``."""

    def __init__(self, start_s: float = 0.0) -> None:
        self._t = float(start_s)
        self._lock = threading.Lock()

    def now(self) -> float:
        """The virtual time, s."""
        with self._lock:
            return self._t

    def advance(self, dt_s: float) -> float:
        """Move the clock on by ``dt_s`` (>= 0) seconds; returns the new time."""
        with self._lock:
            if dt_s > 0:
                self._t += dt_s
            return self._t

    def sleep(self, dt_s: float) -> None:
        """Advance by ``dt_s`` at once (no real waiting)."""
        self.advance(dt_s)


WALL_CLOCK = WallClock()

__all__ = ["WALL_CLOCK", "Clock", "VirtualClock", "WallClock"]

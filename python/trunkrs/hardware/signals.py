"""Signal handling for drive sessions: SIGTERM/SIGHUP become exceptions (so ``with`` blocks
unwind and switch the motor off), and signals are deferred while the stop sequence runs."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType
from typing import Any

from trunkrs.hardware.errors import SessionTerminated

TERMINATING_SIGNALS = tuple(
    s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s is not None
)


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise SessionTerminated(signal.Signals(signum).name)


class TerminationHandlers:
    """Install handlers that raise :class:`SessionTerminated` on SIGTERM/SIGHUP; restore the
    previous handlers on :meth:`restore`. Does nothing outside the main thread."""

    def __init__(self) -> None:
        self._previous: dict[int, Any] = {}

    def install(self) -> None:
        """Install the handlers (idempotent)."""
        if self._previous or not _in_main_thread():
            return
        for sig in TERMINATING_SIGNALS:
            self._previous[sig] = signal.signal(sig, _raise_terminated)

    def restore(self) -> None:
        """Put the previous handlers back."""
        if not _in_main_thread():
            return
        for sig, handler in self._previous.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
        self._previous.clear()


@contextlib.contextmanager
def deferred_signals(received: list[int]) -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP while the block runs; append any that arrive to
    ``received`` (the caller decides what to raise afterwards). No-op outside the main thread."""
    if not _in_main_thread():
        yield
        return
    sigs = (signal.SIGINT, *TERMINATING_SIGNALS)

    def record(signum: int, frame: FrameType | None) -> None:
        received.append(signum)

    previous = {}
    try:
        for sig in sigs:
            previous[sig] = signal.signal(sig, record)
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def exception_for_signal(signum: int) -> BaseException:
    """The exception a deferred signal stands for."""
    if signum == signal.SIGINT:
        return KeyboardInterrupt()
    return SessionTerminated(signal.Signals(signum).name)


__all__ = ["TerminationHandlers", "deferred_signals", "exception_for_signal"]

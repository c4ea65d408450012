"""Signal handling for drive sessions.

While the motor is on, every signal that can be caught and would otherwise end (or freeze) the
process becomes a :class:`SessionTerminated` exception in the main thread, so ``with`` blocks
unwind and the stop sequence (``TC=0``, ``MO=0``) runs before the process ends:

- ending signals: SIGTERM, SIGHUP, SIGQUIT, SIGABRT, SIGTRAP, SIGALRM, SIGUSR1, SIGUSR2, SIGPIPE,
  SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF, SIGIO, SIGPWR, SIGSYS, SIGSTKFLT and the real-time
  signals (Ctrl-C, SIGINT, stays Python's ``KeyboardInterrupt``);
- stopping signals: SIGTSTP (Ctrl-Z), SIGTTIN, SIGTTOU. The motor is switched off *before* the
  process stops; :func:`suspend_if_asked` then stops the process as asked, and when it continues
  the run is over (it is never resumed);
- SIGCONT while the motor is on: the process was frozen by SIGSTOP (which cannot be caught) and
  continued; the run is not resumed either (the drive guardian has switched the motor off
  meanwhile, see :mod:`trunkrs.hardware.guardian`).

Not catchable by any program: SIGKILL and SIGSTOP. Synchronous crash signals (SIGSEGV, SIGBUS,
SIGILL, SIGFPE) are left to Python's own handling. A signal ignored on purpose (SIG_IGN, as
``nohup`` does for SIGHUP) stays ignored, except SIGPIPE and SIGXFSZ, which Python itself
ignores; a program's own handlers are replaced while the motor is on and restored after (a
handler installed outside Python, such as ``faulthandler``'s, is left alone).
During the stop sequence all these signals are held back (:func:`deferred_signals`) so that they
cannot cut it short."""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator
from types import FrameType
from typing import Any

from trunkrs.hardware.errors import SessionTerminated


def _signals(*names: str) -> tuple[int, ...]:
    return tuple(getattr(signal, n) for n in names if hasattr(signal, n))


_ENDING_NAMES = (
    "SIGTERM",
    "SIGHUP",
    "SIGQUIT",
    "SIGABRT",
    "SIGTRAP",
    "SIGALRM",
    "SIGUSR1",
    "SIGUSR2",
    "SIGPIPE",
    "SIGXCPU",
    "SIGXFSZ",
    "SIGVTALRM",
    "SIGPROF",
    "SIGIO",
    "SIGPWR",
    "SIGSYS",
    "SIGSTKFLT",
)
_REALTIME = (
    tuple(range(signal.SIGRTMIN, signal.SIGRTMAX + 1)) if hasattr(signal, "SIGRTMIN") else ()
)
ENDING_SIGNALS: tuple[int, ...] = tuple(dict.fromkeys(_signals(*_ENDING_NAMES) + _REALTIME))
"""Signals whose default action ends the process (SIGINT aside)."""
STOPPING_SIGNALS: tuple[int, ...] = _signals("SIGTSTP", "SIGTTIN", "SIGTTOU")
"""Signals whose default action stops (freezes) the process."""
CONTINUE_SIGNALS: tuple[int, ...] = _signals("SIGCONT")
ALWAYS_CAUGHT: tuple[int, ...] = _signals("SIGPIPE", "SIGXFSZ")
"""Caught even though Python ignores them: a run must not go on after them unnoticed."""
TERMINATING_SIGNALS: tuple[int, ...] = ENDING_SIGNALS + STOPPING_SIGNALS + CONTINUE_SIGNALS
"""Every signal a session turns into :class:`SessionTerminated` (SIGINT aside)."""


def signal_name(signum: int) -> str:
    """``SIGTERM`` for 15, ``SIGRTMIN+3`` for a real-time signal."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        if _REALTIME and _REALTIME[0] <= signum <= _REALTIME[-1]:
            return f"SIGRTMIN+{signum - _REALTIME[0]}"
        return f"signal {signum}"


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _should_catch(sig: int, handler: Any) -> bool:
    """Default handlers and a program's own handlers (which may end the process without a stop
    sequence, e.g. with ``os._exit``) are replaced; a deliberate SIG_IGN (``nohup``) is kept, and
    so is a handler installed outside Python (``None``: e.g. ``faulthandler``'s SIGABRT), which
    could not be put back afterwards."""
    if handler is None:
        return False
    return sig in ALWAYS_CAUGHT or handler is not signal.SIG_IGN


class TerminationHandlers:
    """Install handlers that raise :class:`SessionTerminated` on the signals listed in the
    module docstring; restore the previous handlers on :meth:`restore`. Does nothing outside the
    main thread.

    Only the first signal (SIGINT included, raised as ``KeyboardInterrupt``) is raised at once.
    Any later one is held in :attr:`held` until :meth:`raise_held` (the control loop calls it
    every cycle): a second signal that comes while the first one's exception unwinds
    (``timeout`` sends SIGCONT right after its signal, twice) would otherwise be raised inside
    that unwinding, in a ``finally`` block or an ``__exit__``, and cut short what it does
    (renaming the log into place, even reaching the stop sequence)."""

    def __init__(self) -> None:
        self._previous: dict[int, Any] = {}
        self.raised = False
        self.held: list[int] = []

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.raised:
            self.held.append(signum)
            return
        self.raised = True
        raise exception_for_signal(signum)

    def raise_held(self) -> None:
        """Raise the first held signal, if any (the run goes on after the first one's exception
        was caught: the next signal must not be lost)."""
        if self.held:
            signum = self.held.pop(0)
            raise exception_for_signal(signum)

    def install(self) -> None:
        """Install the handlers (idempotent)."""
        if self._previous or not _in_main_thread():
            return
        # SIGINT too: it stays a KeyboardInterrupt, raised once like the others.
        for sig in (signal.SIGINT, *TERMINATING_SIGNALS):
            try:
                current = signal.getsignal(sig)
                if not _should_catch(sig, current):
                    continue
                self._previous[sig] = signal.signal(sig, self._handle)
            except (OSError, ValueError, RuntimeError):  # not settable on this platform
                continue

    def restore(self) -> None:
        """Put the previous handlers back."""
        if not _in_main_thread():
            return
        for sig, handler in self._previous.items():
            with contextlib.suppress(OSError, ValueError, RuntimeError):
                signal.signal(sig, handler if handler is not None else signal.SIG_DFL)
        self._previous.clear()
        self.raised = False


@contextlib.contextmanager
def deferred_signals(received: list[int]) -> Iterator[None]:
    """Hold SIGINT and every signal of :data:`TERMINATING_SIGNALS` while the block runs; append
    any that arrive to ``received`` (the caller decides what to raise afterwards). No-op outside
    the main thread."""
    if not _in_main_thread():
        yield
        return

    def record(signum: int, frame: FrameType | None) -> None:
        received.append(signum)

    previous = {}
    try:
        for sig in (signal.SIGINT, *TERMINATING_SIGNALS):
            with contextlib.suppress(OSError, ValueError, RuntimeError):
                previous[sig] = signal.signal(sig, record)
        yield
    finally:
        for sig, handler in previous.items():
            with contextlib.suppress(OSError, ValueError, RuntimeError):
                signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def exception_for_signal(signum: int) -> BaseException:
    """The exception a (deferred) signal stands for."""
    if signum == signal.SIGINT:
        return KeyboardInterrupt()
    return SessionTerminated(signal_name(signum))


def suspend_if_asked(exc: BaseException) -> bool:
    """After the motor is off: if ``exc`` stands for a stop signal (Ctrl-Z), stop the process
    now, as the user asked. Returns True once the process has been continued (the caller then
    ends the run; it is never resumed), False for any other exception."""
    name = getattr(exc, "signal_name", None)
    if name not in {signal_name(s) for s in STOPPING_SIGNALS}:
        return False
    if _in_main_thread() and hasattr(signal, "SIGSTOP"):
        os.kill(os.getpid(), signal.SIGSTOP)
    return True


__all__ = [
    "CONTINUE_SIGNALS",
    "ENDING_SIGNALS",
    "STOPPING_SIGNALS",
    "TERMINATING_SIGNALS",
    "TerminationHandlers",
    "deferred_signals",
    "exception_for_signal",
    "signal_name",
    "suspend_if_asked",
]

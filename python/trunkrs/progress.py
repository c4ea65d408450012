"""Progress of long work: a tqdm bar when stderr is a terminal, otherwise one line every few
seconds (logs stay readable); ``quiet`` silences both."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from types import TracebackType
from typing import Any, TypeVar

T = TypeVar("T")

#: Seconds between progress lines when stderr is not a terminal.
LINE_INTERVAL_S = 5.0


class Progress:
    """Count ``done`` out of ``total`` items (``unit``); use as a context manager or call
    :meth:`close`. :meth:`update` takes the absolute count and optional postfix values."""

    def __init__(self, label: str, total: int | None, unit: str = "it", *, quiet: bool = False):
        self.label = label
        self.total = total
        self.unit = unit
        self.quiet = quiet
        self._bar: Any = None
        self._start = time.monotonic()
        self._last_line = self._start
        self._done = 0
        self._left_s: float | None = None
        if not quiet and sys.stderr.isatty():
            from tqdm.auto import tqdm

            self._bar = tqdm(desc=label, total=total, unit=unit, file=sys.stderr, leave=True)

    def set_total(self, total: int) -> None:
        """Set the total once it is known."""
        self.total = int(total)
        if self._bar is not None:
            self._bar.total = self.total

    def update(self, done: int, *, left_s: float | None = None, **postfix: Any) -> None:
        """Record that ``done`` items are finished; ``left_s``, when given, is the caller's
        forecast of the seconds still to run (instead of the elapsed time scaled by the items
        left)."""
        self._done = int(done)
        self._left_s = left_s
        if self.quiet:
            return
        if self._bar is not None:
            self._bar.n = self._done
            if postfix:
                self._bar.set_postfix(postfix, refresh=False)
            self._bar.refresh()
            return
        now = time.monotonic()
        if now - self._last_line >= LINE_INTERVAL_S:
            self._last_line = now
            print(self._line(now, postfix), file=sys.stderr, flush=True)

    def _line(self, now: float, postfix: dict[str, Any]) -> str:
        elapsed = now - self._start
        of = f"/{self.total}" if self.total else ""
        text = f"{self.label}: {self._done}{of} {self.unit} in {elapsed:.0f} s"
        if self._left_s is not None:
            text += f", about {format_duration(self._left_s)} left"
        elif self.total and self._done:
            left = elapsed * (self.total - self._done) / self._done
            text += f", about {left:.0f} s left"
        if postfix:
            text += " (" + ", ".join(f"{k} {v}" for k, v in postfix.items()) + ")"
        return text

    def close(self) -> None:
        """Finish the bar (no-op without one)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def format_duration(seconds: float) -> str:
    """``95`` → ``"1.6 min"``, ``2.34`` → ``"2.3 s"``; for run-time estimates."""
    if seconds < 10:
        return f"{seconds:.1f} s"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def interruptible(fn: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """``fn(*args, **kwargs)`` run in a worker thread while the main thread waits in short
    slices, so that Ctrl-C (and SIGTERM, which the CLI turns into the same KeyboardInterrupt)
    is answered within 0.1 s even while ``fn`` sits in one long C call that does not check for
    signals (OpenCV on a huge image). On an interrupt the worker is abandoned (it is a daemon
    thread: the process exits without waiting for it) and KeyboardInterrupt propagates.
    ``fn``'s own exception is re-raised in the caller."""
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["value"] = fn(*args, **kwargs)
        except BaseException as exc:  # handed to the caller
            box["error"] = exc

    worker = threading.Thread(target=work, name=getattr(fn, "__name__", "work"), daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.05)
    if "error" in box:
        raise box["error"]
    return box["value"]

"""Progress reporting for long sweeps: a tqdm bar on a terminal, otherwise one line every few
seconds on stderr; ``enabled=False`` (the CLI's ``-q``) silences both."""

from __future__ import annotations

import sys
import time
from typing import Any


class Progress:
    """Count finished simulations out of ``total``; use as a context manager."""

    def __init__(self, total: int, label: str, *, enabled: bool = True, every_s: float = 5.0):
        self.total = int(total)
        self.label = label
        self.done = 0
        self.enabled = enabled
        self.every_s = every_s
        self._bar: Any = None
        self._start = time.perf_counter()
        self._last = self._start
        if enabled and sys.stderr.isatty():
            from tqdm.auto import tqdm

            self._bar = tqdm(total=self.total, desc=label, unit="sim", file=sys.stderr)

    def update(self, n: int) -> None:
        """Record ``n`` more finished simulations."""
        self.done += n
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.update(n)
            return
        now = time.perf_counter()
        if now - self._last >= self.every_s or self.done >= self.total:
            self._last = now
            rate = self.done / max(now - self._start, 1e-9)
            print(
                f"{self.label}: {self.done}/{self.total} simulations ({rate:.1f}/s)",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        """Close the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

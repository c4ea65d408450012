"""Start-up of the ``trunkrs`` command: imported first by ``trunkrs/__init__.py``. When the
package is being started as the command-line tool (the ``trunkrs`` script or ``python -m
trunkrs.cli``), a Ctrl-C, SIGTERM or SIGHUP during the imports (numpy, the compiled core,
matplotlib: up to a second) ends it at once with status 130 and one line on stderr, instead of
a KeyboardInterrupt traceback. ``trunkrs.cli.main`` then installs the handlers of the run
(docs/cli.md, "Signals"). Imported as a library, nothing changes."""

from __future__ import annotations

import os
import signal
import sys

#: Signals that stop the command as Ctrl-C does (docs/cli.md, "Signals").
STOP_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


#: The stop signals that were ignored when the process started (``nohup`` ignores SIGHUP; a
#: shell's background job, SIGINT): they stay ignored.
ignored_at_start: set[int] = {
    sig for sig in STOP_SIGNALS if signal.getsignal(sig) is signal.SIG_IGN
}


def started_as_cli() -> bool:
    """True if this process is the ``trunkrs`` command (not a program importing trunkrs)."""
    argv = list(getattr(sys, "orig_argv", []) or [])
    if "-m" in argv:
        i = argv.index("-m")
        return argv[i + 1 : i + 2] == ["trunkrs.cli"]
    return bool(sys.argv) and os.path.basename(sys.argv[0]) == "trunkrs"


def _stop_during_start_up(signum: int, _frame: object) -> None:
    name = signal.Signals(signum).name
    os.write(2, f"trunkrs: interrupted ({name} during start-up; nothing was run)\n".encode())
    os._exit(130)


def install() -> None:
    """Make a stop signal during start-up end the process with status 130 (CLI only)."""
    if not started_as_cli():
        return
    try:
        for sig in STOP_SIGNALS:
            if sig not in ignored_at_start:
                signal.signal(sig, _stop_during_start_up)
    except ValueError:  # not the main thread: leave the handlers alone
        pass


install()

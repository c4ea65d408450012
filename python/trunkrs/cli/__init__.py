"""The ``trunkrs`` command line. Each sub-command lives in its own ``cmd_*.py`` module of this
package and exposes ``register(subparsers)``; modules are discovered here, so adding a command never
touches this file.

Exit statuses (shared with ``trunk-plan``; docs/cli.md): 0 ok, 1 internal error, 2 invalid input
(bad argument, scenario or output path; nothing was run), 3 solver failure, 4 hardware failure
(``drive``), 130 interrupted (Ctrl-C, SIGTERM)."""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import pkgutil
import signal
import sys


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    from trunkrs import _core

    try:
        pkg = version("trunkrs")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        pkg = "unknown"
    return f"trunkrs {pkg} (core {_core.core_version()})"


class _VersionAction(argparse.Action):
    """``--version`` that imports the compiled core only when asked."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, help="print the version and exit")

    def __call__(self, parser: argparse.ArgumentParser, *args: object, **kwargs: object) -> None:
        print(_version())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every discovered sub-command."""
    parser = argparse.ArgumentParser(
        prog="trunkrs",
        description="Simulate, plan and run flexible underactuated multilink manipulators.",
        epilog="Exit status: 0 ok, 2 invalid input, 3 solver failure, 4 hardware failure, "
        "130 interrupted (see docs/cli.md).",
    )
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("cmd_"):
            module = importlib.import_module(f"{__name__}.{info.name}")
            module.register(sub)
    return parser


def _raise_interrupt(signum: int, _frame: object) -> None:
    # SIGTERM and SIGHUP stop a run exactly as Ctrl-C does: the same clean-up, the same best
    # plan printed and written, exit 130 (docs/cli.md, "Signals").
    raise KeyboardInterrupt(f"{signal.Signals(signum).name} received")


def install_signal_handlers() -> None:
    """SIGINT raises KeyboardInterrupt (Python's default); SIGTERM and SIGHUP do the same. A
    signal the parent ignored (``nohup``, a background job) stays ignored. Commands that need
    more (``drive`` stops the motor first) install their own on top."""
    from trunkrs._cli_start import ignored_at_start

    if signal.SIGINT not in ignored_at_start:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None and sig not in ignored_at_start:
            signal.signal(sig, _raise_interrupt)


def _stdout_closed() -> None:
    # Later writes (and the flush at exit) must not raise again: point stdout at /dev/null.
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


def _for_cli_user(message: str) -> str:
    # The API's InterruptedRun says where the partial result is (".result"); a command-line
    # user has no such attribute: the command wrote nothing.
    head, sep, tail = message.partition("; ")
    if sep and ".result" in tail:
        return f"{head}; nothing was written"
    return message


def _interrupted() -> int:
    """Status 130 for an interrupted command. As the command-line tool the process ends here:
    CPython re-raises SIGINT at exit (status -2, not 130) when the KeyboardInterrupt was raised
    inside code that a C extension ran with ``PyRun_*`` during an import, even though it was
    caught; every clean-up has run by now (``finally`` blocks and context managers)."""
    from trunkrs._cli_start import started_as_cli
    from trunkrs.errors import EXIT_INTERRUPTED

    if started_as_cli():
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(EXIT_INTERRUPTED)
    return EXIT_INTERRUPTED


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``trunkrs`` command. Returns the process exit code."""
    try:
        code = _run(argv)
        _ignore_stop_signals_at_exit()
    except KeyboardInterrupt:
        # Arrived between the command's end and the line above.
        print("trunkrs: interrupted", file=sys.stderr)
        return _interrupted()
    return code


def _ignore_stop_signals_at_exit() -> None:
    # The command has finished and written its outputs. A Ctrl-C that arrives now, while the
    # interpreter shuts down, would surface as an uncaught KeyboardInterrupt, and CPython then
    # ends the process by SIGINT (status -2) instead of with the command's status.
    from trunkrs._cli_start import STOP_SIGNALS, started_as_cli

    if started_as_cli():
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)


def _run(argv: list[str] | None) -> int:
    install_signal_handlers()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("trunkrs: interrupted during start-up; nothing was run", file=sys.stderr)
        return _interrupted()
    from trunkrs.errors import EXIT_INVALID_INPUT, TrunkrsError, exit_code

    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()
        return code
    except KeyboardInterrupt as exc:
        detail = f": {_for_cli_user(str(exc))}" if str(exc) else ""
        print(f"trunkrs {args.command}: interrupted{detail}", file=sys.stderr)
        return _interrupted()
    except TrunkrsError as exc:
        print(f"trunkrs {args.command}: error: {exc}", file=sys.stderr)
        return exit_code(exc)
    except BrokenPipeError:
        _stdout_closed()
        print(
            f"trunkrs {args.command}: error: stdout was closed before the output was written "
            "(broken pipe)",
            file=sys.stderr,
        )
        return EXIT_INVALID_INPUT
    except OSError as exc:
        if exc.errno not in _DISK_ERRORS:
            raise
        where = f" {exc.filename!r}" if exc.filename else ""
        print(
            f"trunkrs {args.command}: error: cannot write{where}: {exc.strerror}", file=sys.stderr
        )
        return EXIT_INVALID_INPUT


#: Write failures of the machine, not of trunkrs: a full disk or quota, a read-only file system.
_DISK_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``trunkrs`` command line. Each sub-command lives in its own ``cmd_*.py`` module of this
package and exposes ``register(subparsers)``; modules are discovered here, so adding a command never
touches this file.

Exit statuses (shared with ``trunk-plan``; docs/cli.md): 0 ok, 1 internal error, 2 invalid input
(bad argument, scenario or output path; nothing was run), 3 solver failure, 4 hardware failure
(``drive``), 130 interrupted (Ctrl-C, SIGTERM)."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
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


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``trunkrs`` command. Returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from trunkrs.errors import TrunkrsError, exit_code

    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt as exc:
        detail = f": {exc}" if str(exc) else ""
        print(f"trunkrs {args.command}: interrupted{detail}", file=sys.stderr)
        return exit_code(exc)
    except TrunkrsError as exc:
        print(f"trunkrs {args.command}: error: {exc}", file=sys.stderr)
        return exit_code(exc)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``trunkrs`` command line. Each sub-command lives in its own ``cmd_*.py`` module of this
package and exposes ``register(subparsers)``; modules are discovered here, so adding a command never
touches this file."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every discovered sub-command."""
    parser = argparse.ArgumentParser(
        prog="trunkrs",
        description="Simulate, plan and run flexible underactuated multilink manipulators.",
    )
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
    from trunkrs.errors import TrunkrsError

    try:
        return int(args.func(args) or 0)
    except TrunkrsError as exc:
        print(f"trunkrs {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"trunkrs {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""Replay a drive log in the simulator: print the scenario ``[torque]`` table of a log.

    python -m trunkrs.hardware.replay run.csv [measured|commanded] >> scenario.toml

(replace the scenario's own ``[torque]`` table with the printed one). ``measured`` (default) uses
the torque from the measured current, ``commanded`` the torque of the clamped command."""

from __future__ import annotations

import sys

from trunkrs.hardware.errors import ProfileError
from trunkrs.hardware.log import profile_from_log
from trunkrs.hardware.profile import piecewise_toml


def torque_table_from_log(path: str, source: str = "measured") -> str:
    """The scenario ``[torque]`` table (``kind = "piecewise"``) that replays the drive log."""
    times, values = profile_from_log(path, source)
    return piecewise_toml(times, values)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status."""
    args = sys.argv[1:] if argv is None else argv
    if not args or len(args) > 2 or args[0] in ("-h", "--help"):
        print(__doc__, file=sys.stderr)
        return 2
    try:
        sys.stdout.write(torque_table_from_log(args[0], args[1] if len(args) > 1 else "measured"))
    except ProfileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""``trunkrs plan-obstacles``: place the scenario's obstacles (positions and radii) so that the
tip passes the target, optionally with a velocity direction and orientation (paper §4.3)."""

from __future__ import annotations

import argparse

from trunkrs.cli.cmd_plan import add_common, execute


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plan-obstacles`` sub-command."""
    p = subparsers.add_parser(
        "plan-obstacles",
        help="plan the positions and radii of the movable obstacles for a fixed torque and start",
        description=(
            "Genetic algorithm over the positions and radii of the [[obstacle]] entries marked "
            "movable = true (their values in the file are ignored), within plan.position_bounds "
            "and plan.radius_bounds. Obstacles marked avoid = true are gates the chain must not "
            "touch; the others stay where they are. When none is marked movable, every obstacle "
            "that is not a gate is placed. The torque and start come from the scenario."
        ),
    )
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs plan-obstacles``."""
    return execute(args, obstacles=True)

"""Reachability with movable obstacles (paper §5.3, Fig. 14): for a few targets that ask for a
tip velocity along -y, compare the best torque/angle plan without obstacles (paper §4.1) with
obstacle planning (one movable obstacle, fixed torque and start, paper §4.3).

    python examples/movable_reach.py [--population 30] [--generations 30] [--out reach.md]

Prints a markdown table: per target and planner, the distance and the velocity-direction error
of the best plan, the generations and the wall time. Seeded (seed 1): the same table for any
thread count.
"""

from __future__ import annotations

import argparse
import math
import time

from trunkrs import _core
from trunkrs.outputs import write_text
from trunkrs.planning import plan, plan_obstacles

# Default 10-link, 40 cm chain; one movable obstacle (used only by obstacle planning).
SCENE = """
[chain]
links = 10
length = 0.4
[torque]
value = 0.085
[start]
angle = -0.2618
{obstacle}
[sim]
duration = 0.5
[target]
x = {x}
y = {y}
velocity = [0.0, -1.0]
direction_weight = 0.05
[plan]
seed = 1
position_bounds = [[-0.3, 0.3], [-0.3, 0.3]]
radius_bounds = [0.005, 0.04]
"""
MOVABLE = "[[obstacle]]\nx = 0.3\ny = -0.3\nradius = 0.01\nmovable = true"
TARGETS = [(0.09, 0.25), (0.2, 0.2), (0.0, 0.3)]


def main() -> None:
    """Run both planners on every target and print (and optionally write) the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--population", type=int, default=30)
    ap.add_argument("--generations", type=int, default=30)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--out", help="also write the table (markdown) here")
    args = ap.parse_args()
    rows = [
        "| target (m) | planner | distance (mm) | velocity error (°) | generations | wall (s) |",
        "|---|---|---|---|---|---|",
    ]
    for x, y in TARGETS:
        for name, fn, obstacle in (
            ("torque/angle, no obstacles", plan, ""),
            ("one movable obstacle", plan_obstacles, MOVABLE),
        ):
            sc = _core.Scenario.from_toml(SCENE.format(x=x, y=y, obstacle=obstacle))
            t0 = time.perf_counter()
            r = fn(
                sc,
                progress=False,
                threads=args.threads,
                population=args.population,
                generations=args.generations,
            )
            wall = time.perf_counter() - t0
            dist = math.nan if r.distance is None else r.distance * 1e3
            ang = math.nan if r.velocity_angle is None else math.degrees(r.velocity_angle)
            row = f"| ({x}, {y}) | {name} | {dist:.1f} | {ang:.1f} | {r.generations} | {wall:.0f} |"
            rows.append(row)
            print(row, flush=True)
    if args.out:
        write_text(args.out, "\n".join(rows) + "\n")


if __name__ == "__main__":
    main()

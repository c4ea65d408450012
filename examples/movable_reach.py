"""Reachability with movable obstacles (paper §5.3, Fig. 14): for a few targets that ask for a
tip velocity along -y, compare the best torque/angle plan without obstacles (paper §4.1) with
obstacle planning (one movable obstacle, fixed torque and start, paper §4.3).

    python examples/movable_reach.py [--population 30] [--generations 30] [--out reach.md]

Prints a markdown table: per target and planner, the distance and the velocity-direction error
of the best plan, the generations and the wall time. Seeded (seed 1): the same table for any
thread count.

    python examples/movable_reach.py --sweep-a [--angles -15,120] [--out sweep_a.md]

runs the outer sweep of case (a) (paper Fig. 7, examples/movable_a.toml): the paper gives
neither the torque nor the start angle, so the obstacle GA is run once per torque sign (±0.085
N·m) and start angle, each with the torque and angle fixed, and one row per run is printed.

    python examples/movable_reach.py --directions b:400

measures what a case (a, b or c) can reach at its target, without a GA: over 400 random layouts
of its movable obstacles (and 400 more with random torques and start angles) the angle between
the last link and the outward radial direction at the tip, and the velocity and orientation
errors wherever the tip is within 1 cm of the target. Case (b) asks for 180° from radial (the
last link pointing at the base).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from trunkrs import _core
from trunkrs.outputs import check_writable, write_text
from trunkrs.planner.api import plan, plan_obstacles

# Default 10-link, 40 cm chain with a sticking contact (mu = 10, as examples/movable_*.toml); one
# movable obstacle (used only by obstacle planning).
SCENE = """
[chain]
links = 10
length = 0.4
[torque]
value = 0.085
[start]
angle = -0.2618
{obstacle}
[contact]
friction = 10.0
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
CASE_A = Path(__file__).resolve().parent / "movable_a.toml"
SWEEP_ANGLES_DEG = [-150, -105, -60, -15, 30, 75, 120, 165]
"""Start angles of the case (a) sweep, degrees: every 45° from -150°, and the files' -15°."""


def _deg(a: float | None) -> float:
    return math.nan if a is None else math.degrees(a)


CASES = {c: Path(__file__).resolve().parent / f"movable_{c}.toml" for c in "abc"}
NEAR_M = 0.01
"""m: samples with the tip this close to the target count as "at the target"."""


def _angle_deg(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Angle between the rows of ``u`` (n, 2) and the vector or rows ``w``, degrees."""
    nu = np.hypot(*u.T)
    nw = np.hypot(*np.atleast_2d(w).T)
    cos = np.sum(u * w, axis=-1) / np.maximum(nu * nw, 1e-12)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def directions_study(case: str, n: int, seed: int = 0) -> list[str]:
    """What the chain of case ``case`` can do at its target: over ``n`` random layouts of its
    movable obstacles with the file's torque and start, and ``n`` more with random torques
    (±[0.02, 0.1] N·m) and start angles, every output sample is measured: the angle between the
    last link and the outward radial direction at the tip, and, at the samples within ``NEAR_M``
    of the target, the velocity and orientation errors. Markdown rows."""
    from trunkrs.simulation import simulate_batch

    sc = _core.Scenario.from_path(str(CASES[case]))
    movable = [i for i, role in enumerate(sc.obstacle_roles) if role["movable"]]
    rng = np.random.default_rng(seed)
    (xb, yb), (r0, r1) = sc.plan["position_bounds"], sc.plan["radius_bounds"]
    tg = sc.target
    target = np.array([tg["x"], tg["y"]])
    lengths = sc.link_lengths
    rows = [
        "| torque and start | motions | samples | last link > 90° from radial | largest "
        f"| samples within {NEAR_M * 1e3:.0f} mm | smallest orientation error there "
        "| smallest velocity error there | smallest max(velocity, orientation) there |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, free in (("the file's", False), ("random", True)):
        layouts = []
        for _ in range(n):
            layout = np.array(sc.obstacles, dtype=float)
            k = len(movable)
            layout[movable] = np.column_stack(
                [rng.uniform(*xb, k), rng.uniform(*yb, k), rng.uniform(r0, r1, k)]
            )
            layouts.append(layout)
        kw = {}
        if free:
            kw["torques"] = rng.choice([-1.0, 1.0], n) * rng.uniform(0.02, 0.1, n)
            kw["angles"] = rng.uniform(-math.pi, math.pi, n)
        runs = simulate_batch(sc, obstacle_layouts=layouts, raise_on_error=False, **kw)
        gammas, ori, vel, ok = [], [], [], 0
        for r in runs:
            if isinstance(r, Exception):  # a layout on the start pose: not simulated
                continue
            ok += 1
            last = np.stack([np.cos(r.theta[:, -1]), np.sin(r.theta[:, -1])], axis=1)
            gammas.append(_angle_deg(last, r.tip))
            near = np.hypot(*(r.tip - target).T) < NEAR_M
            v = np.stack(
                [
                    -(lengths * r.omega * np.sin(r.theta)).sum(axis=1),
                    (lengths * r.omega * np.cos(r.theta)).sum(axis=1),
                ],
                axis=1,
            )
            wv, wo = tg.get("velocity"), tg.get("orientation")
            # An angle the target does not ask for counts as met (0°).
            z = np.zeros(int(near.sum()))
            vel.append(_angle_deg(v[near], np.asarray(wv)) if wv else z)
            ori.append(_angle_deg(last[near], np.asarray(wo)) if wo else z)
        g, o, w = np.concatenate(gammas), np.concatenate(ori), np.concatenate(vel)

        def smallest(x: np.ndarray, asked: object) -> str:
            return "not asked" if not asked else f"{x.min():.1f}°" if x.size else "—"

        both = np.maximum(o, w)
        rows.append(
            f"| {label} | {ok} | {g.size} | {100 * np.mean(g > 90):.3f} % | {g.max():.1f}° | "
            f"{o.size} | {smallest(o, tg.get('orientation'))} | "
            f"{smallest(w, tg.get('velocity'))} | {smallest(both, True)} |"
        )
        print(rows[-1], flush=True)
    return rows


def sweep_case_a(angles_deg: list[float], args: argparse.Namespace) -> list[str]:
    """One obstacle GA per (torque sign, start angle) on case (a); the markdown rows, best first."""
    base = _core.Scenario.from_path(str(CASE_A))
    magnitude = abs(float(base.torque["value"]))
    results = []
    for sign in (1.0, -1.0):
        for a in angles_deg:
            sc = base.replace(torque=sign * magnitude, angle=math.radians(a))
            t0, c0 = time.perf_counter(), time.process_time()
            r = plan_obstacles(
                sc,
                progress=False,
                threads=args.threads,
                population=args.population,
                generations=args.generations,
                stall_generations=max(1, args.generations // 2),
            )
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            (x, y, rad) = r.obstacles[0]
            row = (
                f"| {sign * magnitude:+.3f} | {a:g} | {r.distance * 1e3:.1f} | "
                f"{_deg(r.velocity_angle):.1f} | {_deg(r.orientation_angle):.1f} | "
                f"{r.cost * 1e3:.1f} | ({x:.3f}, {y:.3f}, {rad:.4f}) | {r.t_closest:.3f} | "
                f"{r.evaluations} | {wall:.0f} / {cpu:.0f} |"
            )
            print(row, flush=True)
            results.append((r.cost, row))
    head = [
        "| torque (N·m) | start (°) | distance (mm) | velocity error (°) | orientation error (°) "
        "| cost (mm) | obstacle (x, y, r) m | t (s) | simulations | wall / CPU (s) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    return head + [row for _, row in sorted(results)]


def main() -> None:
    """Run both planners on every target and print (and optionally write) the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--population", type=int, default=30)
    ap.add_argument("--generations", type=int, default=30)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--out", help="also write the table (markdown) here")
    ap.add_argument("--sweep-a", action="store_true", help="run the case (a) sweep instead")
    ap.add_argument(
        "--directions",
        metavar="CASE:N",
        help="instead measure the directions case a, b or c can reach at its target (N layouts)",
    )
    ap.add_argument(
        "--angles",
        default=",".join(str(a) for a in SWEEP_ANGLES_DEG),
        help="start angles of the sweep, degrees, comma-separated",
    )
    args = ap.parse_args()
    if args.out:
        check_writable(args.out, "--out")
    if args.directions:
        case, _, count = args.directions.partition(":")
        rows = directions_study(case, int(count or 400))
        if args.out:
            write_text(args.out, "\n".join(rows) + "\n")
        return
    if args.sweep_a:
        rows = sweep_case_a([float(a) for a in args.angles.split(",")], args)
        if args.out:
            write_text(args.out, "\n".join(rows) + "\n")
        return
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

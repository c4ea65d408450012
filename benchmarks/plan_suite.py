"""Planner suite: the trunkrs GA, SciPy's differential evolution, CMA-ES and random search on
the same reachable targets, at the same budget of simulations, all on the library's cost.

Every method scores its points with ``trunkrs.PlanProblem`` of the target's scene: the GA
through ``trunkrs.plan`` (whose cost that is), the others through the runners of
``examples/plan_with_optimizers.py`` (``PlanProblem.repair``, ``.violation`` for the start-pose
check and the simulation count, ``.cost``). The cost is Eq. 7's closest approach with the GA's
screening settings; each method's best point is then re-simulated with the scene's own model and
tolerances (``verified``).

Targets. Target ``i`` is in layout ``i mod 3`` (1, 2 or 3 fixed obstacles; 10 links, 40 cm,
0.5 s). A random (τ, θ₀) is drawn in the bounds, repaired, kept if its start pose is admissible
(``PlanProblem.violation == 0``) and simulated with the screening settings; a random point of
the last 70 % of its tip path is the target. So each target has an exact solution of cost 0.
A method succeeds when its best cost is at most ``--tol`` (default 0.1 mm, the planner's default
``plan.goal``); it stops there, and is charged the simulations it ran. At 5 mm (the suite's
earlier tolerance) random search succeeded on 50 of 51 targets; at 0.1 mm the basin of a target
is a thin band of (τ, θ₀), and random search mostly fails at these budgets.

- GA: ``trunkrs.plan`` with the scene's ``[plan]`` (population 50 by default), ``generations``
  capped so that population + generations × (population − elites) ≤ budget,
  ``target_cost = tol``, ``goal = 0`` (no verification runs during the search, which the other
  methods do not get either).
- DE: ``scipy.optimize.differential_evolution``, ``vectorized=True`` (30 points a generation).
- CMA-ES: ``cma``'s ask/tell, population 16, restarts from random points.
- Random search: uniform points, repaired, in batches of 50.

Run (about 2 minutes of CPU; wall time depends on the load)::

    .venv/bin/python benchmarks/plan_suite.py --targets 12 --budget 600 --threads 2 \
        --out benchmarks/results_plan_suite.md
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import trunkrs
from trunkrs import _core
from trunkrs.planner.api import plan

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from plan_with_optimizers import RUNNERS, OptimizerResult  # noqa: E402

SCENE = """
[chain]
links = {links}
length = 0.4
mass = 0.03
damping = 5e-3
[start]
angle = 0.0
[torque]
value = 0.05
{contact}
{obstacles}
[sim]
duration = {duration}
{sim_extra}
[target]
x = {tx}
y = {ty}
[plan]
population = {population}
generations = 500
stall_generations = 50
seed = {seed}
min_abs_torque = 0.02
torque_bounds = [-0.1, 0.1]
angle_bounds = [-3.1416, 3.1416]
"""

# Obstacle layouts (x, y, radius), m.
LAYOUTS = [
    [(0.0, 0.2, 0.05)],
    [(-0.158, 0.153, 0.03), (0.1, -0.2, 0.025)],
    [(0.15, 0.15, 0.03), (-0.2, 0.05, 0.04), (0.05, -0.25, 0.03)],
]


def scene_text(
    layout: list[tuple[float, float, float]],
    tx: float,
    ty: float,
    args: argparse.Namespace,
    seed: int = 1,
    screening: dict | None = None,
) -> str:
    """The scene's TOML; with ``screening`` (``PlanProblem.screening``) its ``[sim]`` and
    ``[contact]`` are the GA's screening settings (to draw targets the cost can reach)."""
    obs = "\n".join(f"[[obstacle]]\nx = {x}\ny = {y}\nradius = {r}" for x, y, r in layout)
    contact, sim_extra = "", ""
    if screening is not None:
        contact = f'[contact]\nmodel = "{screening["contact_model"]}"'
        sim_extra = f"rtol = {screening['rtol']}\natol = {screening['atol']}"
    return SCENE.format(
        links=args.links,
        obstacles=obs,
        duration=args.duration,
        tx=tx,
        ty=ty,
        population=args.population,
        seed=seed,
        contact=contact,
        sim_extra=sim_extra,
    )


def make_targets(args: argparse.Namespace) -> list[dict]:
    """Each target: its layout, the (τ, θ₀) whose screening motion passes through it, and the
    point. Start poses are checked by ``PlanProblem.violation``, points repaired by its
    ``repair``."""
    rng = np.random.default_rng(args.seed)
    problems = [
        trunkrs.PlanProblem(_core.Scenario.from_toml(scene_text(lay, 0, 0, args)))
        for lay in LAYOUTS
    ]
    targets: list[dict] = []
    while len(targets) < args.targets:
        li = len(targets) % len(LAYOUTS)
        p = problems[li]
        lo, hi = np.asarray(p.lower), np.asarray(p.upper)
        x = p.repair((lo + rng.random(lo.size) * (hi - lo))[None, :])
        if p.violation(x)[0] != 0.0:
            continue  # the straight start would be inside an obstacle
        screen_sc = _core.Scenario.from_toml(
            scene_text(LAYOUTS[li], 0, 0, args, screening=p.screening)
        )
        try:
            d = _core.simulate(screen_sc, torque=float(x[0, 0]), angle=float(x[0, 1]))
        except Exception:  # noqa: BLE001 - a failed draw is simply redrawn
            continue
        tip = np.asarray(d["tip"])
        k = int(rng.integers(int(0.3 * len(tip)), len(tip)))
        targets.append({"layout": li, "source": x[0].tolist(), "target": tip[k].tolist()})
    return targets


def run_ga(problem: object, sc: _core.Scenario, args: argparse.Namespace, seed: int) -> dict:
    """``trunkrs.plan`` capped at the budget; the same fields as an optimizer result."""
    elite = math.ceil(0.05 * args.population)
    gens = max(1, (args.budget - args.population) // (args.population - elite))
    w0, c0 = time.perf_counter(), time.process_time()
    r = plan(
        sc,
        threads=args.threads,
        seed=seed,
        generations=gens,
        target_cost=args.tol,
        goal=0.0,
    )
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    best = r.screen_cost if r.screen_cost is not None else math.inf
    return {
        "method": "ga",
        "seed": seed,
        "budget": args.budget,
        "best_x": [r.torque, r.angle],
        "best_cost": best,
        "simulations": r.evaluations,
        "success": best <= args.tol,
        "tol": args.tol,
        "wall_s": wall,
        "cpu_s": cpu,
        "verified_cost": r.cost if r.cost is not None else math.nan,
        "generations": r.generations,
        "stop_reason": r.stop_reason,
    }


def run_method(m: str, problem: object, sc: _core.Scenario, args, seed: int) -> dict:
    """One method on one target."""
    if m == "ga":
        return run_ga(problem, sc, args, seed)
    r: OptimizerResult = RUNNERS[m](
        problem, args.budget, seed=seed, tol=args.tol, threads=args.threads
    )
    d = r.__dict__.copy()
    d.pop("history_x"), d.pop("history_cost")
    return d


NAMES = {
    "ga": "GA (trunkrs)",
    "de": "differential evolution (SciPy)",
    "cma": "CMA-ES (cma)",
    "random": "random search",
}


def summary(rows: list[dict], methods: list[str], args: argparse.Namespace) -> str:
    """The Markdown table of the run."""
    tol_mm = args.tol * 1e3
    out = [
        f"| method | success (cost ≤ {tol_mm:g} mm) | verified ≤ {tol_mm:g} mm | "
        "median best cost | mean simulations | median simulations of successes | "
        "wall | CPU | CPU per simulation |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    n = len(rows)
    for m in methods:
        rs = [r[m] for r in rows]
        ok = [o for o in rs if o["success"]]
        ver = sum(1 for o in rs if o["verified_cost"] <= args.tol)
        med_ok = f"{statistics.median(o['simulations'] for o in ok):.0f}" if ok else "—"
        out.append(
            f"| {NAMES.get(m, m)} | {len(ok)}/{n} ({100 * len(ok) / n:.0f} %) | {ver}/{n} | "
            f"{statistics.median(o['best_cost'] for o in rs) * 1e3:.3f} mm | "
            f"{statistics.mean(o['simulations'] for o in rs):.0f} | {med_ok} | "
            f"{sum(o['wall_s'] for o in rs):.1f} s | {sum(o['cpu_s'] for o in rs):.1f} s | "
            f"{sum(o['cpu_s'] for o in rs) / max(1, sum(o['simulations'] for o in rs)) * 1e3:.2f}"
            " ms |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Run the suite, print each target's outcome and the summary; optionally write both."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--targets", type=int, default=12)
    p.add_argument("--budget", type=int, default=600, help="simulations per method and target")
    p.add_argument("--tol", type=float, default=1e-4, help="success cost, m")
    p.add_argument("--links", type=int, default=10)
    p.add_argument("--duration", type=float, default=0.5, help="s")
    p.add_argument("--population", type=int, default=50, help="the GA's")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=2024, help="seed of the target draws")
    p.add_argument("--methods", default="ga,de,cma,random")
    p.add_argument("--out", metavar="PATH", help="write the Markdown report here")
    p.add_argument("--json", metavar="PATH", help="write per-target outcomes here")
    args = p.parse_args(argv)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    bad = [m for m in methods if m != "ga" and m not in RUNNERS]
    if bad:
        p.error(f"--methods: unknown {bad}; choose from ga, {', '.join(RUNNERS)}")

    load0 = os.getloadavg()[0]
    w0, c0 = time.perf_counter(), time.process_time()
    targets = make_targets(args)
    rows, lines = [], []
    for i, t in enumerate(targets):
        seed = 1 + i
        tx, ty = t["target"]
        sc = _core.Scenario.from_toml(scene_text(LAYOUTS[t["layout"]], tx, ty, args, seed=seed))
        problem = trunkrs.PlanProblem(sc)
        row = {**t, "seed": seed}
        for m in methods:
            row[m] = run_method(m, problem, sc, args, seed)
        rows.append(row)
        line = "  ".join(
            f"{m}: {'ok ' if row[m]['success'] else 'MISS'} {row[m]['best_cost'] * 1e3:7.3f} mm "
            f"{row[m]['simulations']:4d} sims"
            for m in methods
        )
        cells = " | ".join(
            f"{'ok' if row[m]['success'] else '**miss**'} {row[m]['best_cost'] * 1e3:.3f} mm "
            f"({row[m]['verified_cost'] * 1e3:.3f}), {row[m]['simulations']}"
            for m in methods
        )
        lines.append(f"| {i + 1} | {t['layout']} | ({tx:.4f}, {ty:.4f}) | {seed} | {cells} |")
        print(f"[{i + 1:3d}/{len(targets)}] layout {t['layout']} seed {seed}  {line}", flush=True)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0

    head = (
        f"Produced by `python benchmarks/plan_suite.py {' '.join(argv or sys.argv[1:])}` on "
        f"{datetime.now(timezone.utc):%Y-%m-%d}: {len(rows)} targets (target draws seeded "
        f"{args.seed}; target i's GA, DE, CMA-ES and random search seeded 1 + i), budget "
        f"{args.budget} simulations per method and target, success at a screening cost ≤ "
        f"{args.tol * 1e3:g} mm; {args.links} links, {args.duration} s, GA population "
        f"{args.population}; {args.threads} threads. Whole run {wall:.0f} s wall, {cpu:.0f} s "
        f"CPU (load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end)."
    )
    table = summary(rows, methods, args)
    print("\n" + head + "\n\n" + table)
    if args.out:
        cols = " | ".join(NAMES.get(m, m) for m in methods)
        per = "\n".join(
            [
                f"| target | layout | point (x, y) m | seed | {cols} |",
                "|---|---|---|---|" + "---|" * len(methods),
                *lines,
            ]
        )
        note = (
            "Per target, each method's best screening cost (its verified cost) and the "
            "simulations it ran:"
        )
        Path(args.out).write_text(f"{head}\n\n{table}\n\n{note}\n\n{per}\n")
    if args.json:
        info = {"args": vars(args), "head": head, "wall_s": wall, "cpu_s": cpu, "rows": rows}
        Path(args.json).write_text(json.dumps(info, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

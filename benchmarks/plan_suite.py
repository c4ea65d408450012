"""Planner suite: reachable targets solved by the trunkrs GA, SciPy differential evolution and
random search at the same budget of simulations.

Each target is made reachable by simulating a random (torque, angle) in one of several obstacle
scenes and taking a random point of its tip path (after the first 30 % of the motion). A method
succeeds when its closest approach is within ``--tol`` (default 5 mm); every method stops as soon
as it succeeds, and is charged the simulations it ran (at most ``--budget``).

- GA: ``trunkrs.plan`` with the scene's ``[plan]`` settings, ``generations`` capped so that
  ``population × (generations + 1) ≤ budget``, ``target_cost = tol``.
- DE: ``scipy.optimize.differential_evolution`` (``vectorized=True``: each generation is one
  parallel ``trunkrs._core.simulate_batch`` call), ``maxiter`` capped to the budget,
  ``polish=False``, stopped by its callback at success. The |τ| band is handled with the same
  mirror repair as the GA (the objective evaluates the repaired point).
- Random search: uniform over the feasible set (torque band excluded), in batches.

All three use the same cost: the closest approach on the continuous tip polyline (Eq. 7).

Run (long; not part of CI)::

    .venv/bin/python benchmarks/plan_suite.py --targets 50 --budget 1500 --threads 2
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass

import numpy as np
from trunkrs import _core
from trunkrs.planning import plan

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
{obstacles}
[sim]
duration = {duration}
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


def scene_text(layout, tx, ty, args, seed=1):
    obs = "\n".join(f"[[obstacle]]\nx = {x}\ny = {y}\nradius = {r}" for x, y, r in layout)
    return SCENE.format(
        links=args.links,
        obstacles=obs,
        duration=args.duration,
        tx=tx,
        ty=ty,
        population=args.population,
        seed=seed,
    )


def polyline_distance(tip: np.ndarray, target: np.ndarray) -> float:
    """Distance from ``target`` to the polyline through ``tip`` (T, 2) (the GA's Eq. 7 cost)."""
    a, b = tip[:-1], tip[1:]
    d = b - a
    len2 = np.einsum("ij,ij->i", d, d)
    s = np.where(len2 > 0, np.einsum("ij,ij->i", target - a, d) / np.where(len2 > 0, len2, 1), 0)
    q = a + np.clip(s, 0, 1)[:, None] * d
    return float(np.min(np.hypot(*(q - target).T)))


def repair(tau: np.ndarray, m: float, lo: float, hi: float) -> np.ndarray:
    """The GA's mirror repair of torques in the band (−m, m) (bounds symmetric here)."""
    tau = np.asarray(tau, dtype=float).copy()
    inside = np.abs(tau) < m
    sign = np.where(tau < 0, -1.0, 1.0)
    tau[inside] = (sign * (2 * m - np.abs(tau)))[inside]
    return np.clip(tau, lo, hi)


@dataclass
class Outcome:
    success: bool
    sims: int
    best: float
    seconds: float


class Evaluator:
    """Batched cost evaluation with a simulation counter."""

    def __init__(self, sc, target, threads):
        self.sc, self.target, self.threads = sc, np.asarray(target), threads
        self.sims = 0
        self.best = math.inf

    def __call__(self, torques, angles) -> np.ndarray:
        out = _core.simulate_batch(
            self.sc,
            torques=[float(t) for t in torques],
            angles=[float(a) for a in angles],
            threads=self.threads,
            raise_on_error=False,
        )
        self.sims += len(out)
        costs = np.array(
            [
                polyline_distance(np.asarray(d["tip"]), self.target) if isinstance(d, dict) else 1e3
                for d in out
            ]
        )
        self.best = min(self.best, float(costs.min()))
        return costs


def blocked(sc_json, angle) -> bool:
    lengths = np.asarray(sc_json["chain"]["lengths"])
    joints = np.concatenate([[0.0], np.cumsum(lengths)])
    u = np.array([math.cos(angle), math.sin(angle)])
    for o in sc_json["obstacles"]:
        c = np.array([o["x"], o["y"]])
        s = np.clip(np.dot(c, u), 0, joints[-1])
        if np.hypot(*(s * u - c)) < o["radius"]:
            return True
    return False


def run_ga(sc, args) -> Outcome:
    t0 = time.perf_counter()
    gens = max(1, args.budget // args.population - 1)
    r = plan(sc, threads=args.threads, progress=False, generations=gens, target_cost=args.tol)
    d = r.distance if r.distance is not None else math.inf
    return Outcome(d <= args.tol, r.evaluations, d, time.perf_counter() - t0)


def run_de(sc, target, args, seed) -> Outcome:
    from scipy.optimize import differential_evolution

    ev = Evaluator(sc, target, args.threads)
    popsize = 15  # SciPy's default: 15 × dim = 30 individuals

    def f(x):  # vectorized: x has shape (2, S)
        tau = repair(x[0], 0.02, -0.1, 0.1)
        return ev(tau, x[1])

    per_gen = popsize * 2
    maxiter = max(1, args.budget // per_gen - 1)
    t0 = time.perf_counter()
    differential_evolution(
        f,
        bounds=[(-0.1, 0.1), (-3.1416, 3.1416)],
        popsize=popsize,
        maxiter=maxiter,
        seed=seed,
        polish=False,
        vectorized=True,
        updating="deferred",
        tol=0,
        callback=lambda *a, **k: ev.best <= args.tol,
    )
    return Outcome(ev.best <= args.tol, ev.sims, ev.best, time.perf_counter() - t0)


def run_random(sc, target, args, seed) -> Outcome:
    rng = np.random.default_rng(seed)
    ev = Evaluator(sc, target, args.threads)
    t0 = time.perf_counter()
    while ev.sims < args.budget and ev.best > args.tol:
        k = min(50, args.budget - ev.sims)
        mag = rng.uniform(0.02, 0.1, k)
        tau = np.where(rng.random(k) < 0.5, -mag, mag)
        ev(tau, rng.uniform(-3.1416, 3.1416, k))
    return Outcome(ev.best <= args.tol, ev.sims, ev.best, time.perf_counter() - t0)


def make_targets(args):
    """(layout index, torque, angle, tip point) for each reachable target."""
    rng = np.random.default_rng(args.seed)
    targets = []
    while len(targets) < args.targets:
        li = len(targets) % len(LAYOUTS)
        sc = _core.Scenario.from_toml(scene_text(LAYOUTS[li], 0.0, 0.0, args))
        info = json.loads(sc.to_json())
        mag = rng.uniform(0.02, 0.1)
        tau = mag if rng.random() < 0.5 else -mag
        angle = rng.uniform(-3.1416, 3.1416)
        if blocked(info, angle):
            continue
        try:
            d = _core.simulate(sc, torque=tau, angle=angle)
        except Exception:  # noqa: BLE001 - a failed draw is simply redrawn
            continue
        tip = np.asarray(d["tip"])
        k = int(rng.integers(int(0.3 * len(tip)), len(tip)))
        targets.append((li, tau, angle, tuple(tip[k])))
    return targets


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--targets", type=int, default=50)
    p.add_argument("--budget", type=int, default=1500, help="simulations per method and target")
    p.add_argument("--tol", type=float, default=0.005, help="success distance, m")
    p.add_argument("--links", type=int, default=10)
    p.add_argument("--duration", type=float, default=0.5)
    p.add_argument("--population", type=int, default=50)
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--seed", type=int, default=2024)
    p.add_argument("--methods", default="ga,de,random")
    p.add_argument("--json", metavar="PATH", help="write per-target outcomes here")
    args = p.parse_args(argv)
    methods = args.methods.split(",")

    targets = make_targets(args)
    rows = []
    for i, (li, tau, angle, (tx, ty)) in enumerate(targets):
        sc = _core.Scenario.from_toml(scene_text(LAYOUTS[li], tx, ty, args, seed=1 + i))
        row = {"layout": li, "target": [tx, ty], "source": [tau, angle]}
        for m in methods:
            if m == "ga":
                o = run_ga(sc, args)
            elif m == "de":
                o = run_de(sc, (tx, ty), args, seed=1 + i)
            else:
                o = run_random(sc, (tx, ty), args, seed=1 + i)
            row[m] = o.__dict__
        rows.append(row)
        line = "  ".join(
            f"{m}: {'ok ' if row[m]['success'] else 'MISS'} {row[m]['best'] * 1e3:7.2f} mm "
            f"{row[m]['sims']:5d} sims"
            for m in methods
        )
        print(f"[{i + 1:3d}/{len(targets)}] layout {li}  {line}", flush=True)

    print(
        f"\n{len(rows)} targets, budget {args.budget} simulations, success <= {args.tol * 1e3} mm"
    )
    print("| method | success | mean simulations | median simulations (successes) | wall s |")
    print("|---|---|---|---|---|")
    for m in methods:
        ok = [r[m] for r in rows if r[m]["success"]]
        sims = [r[m]["sims"] for r in rows]
        med = np.median([o["sims"] for o in ok]) if ok else float("nan")
        wall = sum(r[m]["seconds"] for r in rows)
        print(
            f"| {m} | {len(ok)}/{len(rows)} ({100 * len(ok) / len(rows):.0f} %) | "
            f"{np.mean(sims):.0f} | {med:.0f} | {wall:.0f} |"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"args": vars(args), "rows": rows}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Plan with other optimizers: SciPy's differential evolution and CMA-ES (the ``cma`` package,
an ask/tell optimizer) on the planner's own cost, ``trunkrs.PlanProblem``.

    .venv/bin/python examples/plan_with_optimizers.py [SCENARIO] [--budget 300] [--seed 1]
        [--tol 1e-4] [--methods de,cma] [--threads 2] [--json best.json]

``PlanProblem(scenario).cost(X)`` scores an (n, d) array of points (here d = 2: torque N·m and
start angle rad) in parallel with the GIL released: each row is repaired as the GA repairs its
children (the torque mirrored out of the band ``|τ| < min_abs_torque``, then clamped into the
bounds), checked for an admissible start pose, and simulated with the GA's screening settings;
the cost is Eq. 7's closest approach (m), and an infeasible row costs 10 m plus its violation.
Both optimizers here hand it whole batches: DE with ``vectorized=True`` (one call per
generation), CMA-ES one call per ``ask()``.

Each method gets the same budget of **simulations** (rows whose start pose is admissible; a
blocked start is rejected without simulating, and the GA does not count those either) and stops
early once its best cost is at most ``--tol`` (m). The best point is then re-simulated with the
scenario's own model and tolerances (``verified=True``), as ``trunkrs.plan`` does with its best.

Needs SciPy (DE) and ``cma`` (CMA-ES): ``.venv/bin/pip install -e '.[optimizers]'`` (the
``test`` extra, which ``scripts/setup.sh`` installs, has both). ``benchmarks/plan_suite.py``
uses these runners to compare them with the GA.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import trunkrs


class StopRun(Exception):
    """Raised by :class:`CountedCost` instead of evaluating a batch once the run has succeeded
    or when the batch would take it past its budget."""


@dataclass
class OptimizerResult:
    """What one optimizer run found, with its cost in simulations and time."""

    method: str
    seed: int
    budget: int
    best_x: list[float]
    """The best point, repaired (what was simulated), in the order of ``PlanProblem.names``."""
    best_cost: float
    """Its screening cost, m (as ``PlanProblem.cost`` returned it)."""
    simulations: int
    calls: int
    success: bool
    """``best_cost <= tol``."""
    tol: float
    wall_s: float
    cpu_s: float
    """CPU time of the whole process (all threads) during the run, s."""
    verified_cost: float = math.nan
    """``PlanProblem.cost(best_x, verified=True)``: the scenario's own model and tolerances, m."""
    history_x: list[list[float]] = field(default_factory=list)
    history_cost: list[float] = field(default_factory=list)


class CountedCost:
    """``problem.cost`` on batches of points with a budget of simulations.

    A batch is first repaired (``problem.repair``); its rows whose start pose is admissible
    (``problem.violation == 0``) are the ones ``cost`` simulates, and they are charged. A batch
    that would take the count past ``budget``, or any batch once the best cost is at most
    ``tol`` (m), is not evaluated: :class:`StopRun` is raised.
    Keeps the best point and, with ``keep_history``, every evaluated row and its cost.
    """

    def __init__(
        self,
        problem: Any,
        budget: int,
        *,
        tol: float = 0.0,
        threads: int | None = None,
        keep_history: bool = False,
    ) -> None:
        self.problem = problem
        self.budget = int(budget)
        self.tol = float(tol)
        self.threads = threads
        self.keep_history = keep_history
        self.simulations = 0
        self.calls = 0
        self.best_cost = math.inf
        self.best_x: np.ndarray | None = None
        self.history_x: list[list[float]] = []
        self.history_cost: list[float] = []

    def charge(self, X: np.ndarray) -> tuple[np.ndarray, int]:
        """The repaired rows of ``X`` (n, d) and how many of them would be simulated."""
        Xr = self.problem.repair(np.ascontiguousarray(X, dtype=float))
        return Xr, int(np.count_nonzero(self.problem.violation(Xr) == 0.0))

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Costs (n,) of the rows of ``X`` (n, d), m."""
        if self.best_cost <= self.tol:
            raise StopRun
        Xr, sims = self.charge(X)
        if self.simulations + sims > self.budget:
            raise StopRun
        c = self.problem.cost(Xr, threads=self.threads, repair=False)
        self.simulations += sims
        self.calls += 1
        i = int(np.argmin(c))
        if c[i] < self.best_cost:
            self.best_cost, self.best_x = float(c[i]), Xr[i].copy()
        if self.keep_history:
            self.history_x.extend(Xr.tolist())
            self.history_cost.extend(c.tolist())
        return c

    def result(self, method: str, seed: int, wall_s: float, cpu_s: float) -> OptimizerResult:
        """The run's :class:`OptimizerResult`, its best point verified."""
        if self.best_x is None:
            raise RuntimeError(
                f"{method}: the budget of {self.budget} simulations is smaller than its first "
                "batch; raise --budget"
            )
        verified = float(
            self.problem.cost(
                self.best_x[None, :], threads=self.threads, repair=False, verified=True
            )[0]
        )
        return OptimizerResult(
            method=method,
            seed=seed,
            budget=self.budget,
            best_x=self.best_x.tolist(),
            best_cost=self.best_cost,
            simulations=self.simulations,
            calls=self.calls,
            success=self.best_cost <= self.tol,
            tol=self.tol,
            wall_s=wall_s,
            cpu_s=cpu_s,
            verified_cost=verified,
            history_x=self.history_x,
            history_cost=self.history_cost,
        )


class _Clock:
    """Wall and process CPU time since creation."""

    def __init__(self) -> None:
        self.wall0, self.cpu0 = time.perf_counter(), time.process_time()

    def read(self) -> tuple[float, float]:
        return time.perf_counter() - self.wall0, time.process_time() - self.cpu0


def run_differential_evolution(
    problem: Any,
    budget: int,
    *,
    seed: int = 1,
    tol: float = 1e-4,
    threads: int | None = None,
    popsize: int = 15,
    keep_history: bool = False,
) -> OptimizerResult:
    """SciPy's ``differential_evolution`` (``vectorized=True``, ``updating="deferred"``: each
    generation is one ``problem.cost`` call of ``popsize × d`` rows), no polishing, stopped at
    ``best cost <= tol`` (m) or before a generation that would exceed ``budget`` simulations."""
    from scipy.optimize import differential_evolution

    f = CountedCost(problem, budget, tol=tol, threads=threads, keep_history=keep_history)
    clock = _Clock()

    def objective(x: np.ndarray) -> np.ndarray:  # x: (d, S) when vectorized
        return f(np.atleast_2d(x.T))

    try:
        differential_evolution(
            objective,
            bounds=problem.bounds,
            popsize=popsize,
            maxiter=10**6,
            seed=seed,
            polish=False,
            vectorized=True,
            updating="deferred",
            tol=0.0,
            atol=0.0,
        )
    except StopRun:
        pass
    return f.result("de", seed, *clock.read())


def run_cma(
    problem: Any,
    budget: int,
    *,
    seed: int = 1,
    tol: float = 1e-4,
    threads: int | None = None,
    popsize: int = 16,
    sigma0: float = 0.3,
    keep_history: bool = False,
) -> OptimizerResult:
    """CMA-ES through ``cma``'s ask/tell interface on the bounds scaled to [0, 1]^d, started at
    a random point with step ``sigma0`` (of the scaled box) and restarted from a new random
    point whenever it stops (convergence) while budget is left; stopped at ``best cost <= tol``
    (m) or before an ``ask()`` batch that would exceed ``budget`` simulations."""
    import cma

    lo, hi = np.asarray(problem.lower), np.asarray(problem.upper)
    f = CountedCost(problem, budget, tol=tol, threads=threads, keep_history=keep_history)
    rng = np.random.default_rng(seed)
    clock = _Clock()
    restart = 0
    try:
        while f.best_cost > tol:
            opts = {
                "bounds": [0.0, 1.0],
                "popsize": popsize,
                "seed": int(seed) * 1000 + restart + 1,
                "verbose": -9,
                "tolfun": 1e-12,
                "tolx": 1e-10,
            }
            es = cma.CMAEvolutionStrategy(rng.uniform(0.0, 1.0, lo.size).tolist(), sigma0, opts)
            while not es.stop() and f.best_cost > tol:
                U = np.asarray(es.ask())
                es.tell(list(U), f(lo + np.clip(U, 0.0, 1.0) * (hi - lo)).tolist())
            restart += 1
    except StopRun:
        pass
    return f.result("cma", seed, *clock.read())


def run_random(
    problem: Any,
    budget: int,
    *,
    seed: int = 1,
    tol: float = 1e-4,
    threads: int | None = None,
    batch: int = 50,
    keep_history: bool = False,
) -> OptimizerResult:
    """Random search: batches of points uniform over the bounds (repaired as the GA repairs),
    until ``best cost <= tol`` (m) or ``budget`` simulations; the last batch is cut to fit."""
    lo, hi = np.asarray(problem.lower), np.asarray(problem.upper)
    f = CountedCost(problem, budget, tol=tol, threads=threads, keep_history=keep_history)
    rng = np.random.default_rng(seed)
    clock = _Clock()
    while f.best_cost > tol and f.simulations < budget:
        X = lo + rng.random((batch, lo.size)) * (hi - lo)
        admissible = problem.violation(problem.repair(X)) == 0.0
        room = budget - f.simulations
        if np.count_nonzero(admissible) > room:
            # Every blocked row (free) and as many admissible ones as the budget allows.
            X = X[~admissible | (np.cumsum(admissible) <= room)]
        f(X)
    return f.result("random", seed, *clock.read())


RUNNERS = {"de": run_differential_evolution, "cma": run_cma, "random": run_random}


def main(argv: list[str] | None = None) -> int:
    """Run the chosen optimizers on one scenario and print (and optionally write) their best."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    here = Path(__file__).resolve().parent
    p.add_argument(
        "scenario",
        nargs="?",
        default=os.path.relpath(here / "fig4.toml"),
        help="scenario file (default: examples/fig4.toml)",
    )
    p.add_argument("--budget", type=int, default=300, help="simulations per method")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--tol", type=float, default=1e-4, help="stop at this cost, m")
    p.add_argument("--methods", default="de,cma", help="comma-separated: de, cma, random")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--json", metavar="PATH", help="write each method's result (with history)")
    args = p.parse_args(argv)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in RUNNERS]
    if unknown or args.budget < 1:
        p.error(f"--methods {unknown} not in {sorted(RUNNERS)}" if unknown else "--budget < 1")

    problem = trunkrs.PlanProblem(args.scenario)
    print(f"{args.scenario}: {problem.names}, bounds {problem.bounds}, budget {args.budget}")
    results = {}
    for m in methods:
        try:
            r = RUNNERS[m](
                problem,
                args.budget,
                seed=args.seed,
                tol=args.tol,
                threads=args.threads,
                keep_history=bool(args.json),
            )
        except RuntimeError as exc:  # a budget smaller than the method's first batch
            print(f"plan_with_optimizers: error: {exc}", file=sys.stderr)
            return 2
        results[m] = r
        x = ", ".join(f"{n} = {v:.5g}" for n, v in zip(problem.names, r.best_x, strict=True))
        print(
            f"{m:6s} best {r.best_cost * 1e3:8.3f} mm (verified {r.verified_cost * 1e3:.3f} mm) "
            f"at {x}; {r.simulations} simulations, {r.wall_s:.1f} s wall, {r.cpu_s:.1f} s CPU"
        )
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {"scenario": args.scenario, "results": {m: asdict(r) for m, r in results.items()}},
                indent=1,
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

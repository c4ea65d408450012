"""Simulator benchmarks (issue: simulation core). Prints a markdown table and writes it to
benchmarks/results_simulate.md. Every ratio compares numbers measured in this same run.

    .venv/bin/python benchmarks/simulate_speed.py [--quick]

1. Fig. 1 scene, 0.5 s: the loosest tolerance whose tip path stays within 0.1 mm of a converged
   reference (rtol 1e-8), its wall time per simulation, and the same for the independent SciPy
   solve_ivp(Radau) implementation (tests/reference_model.py) at its loosest passing tolerance.
2. Free chain, N = 10, 50, 200: wall time per simulated second and the growth exponent in N.
3. A batch of simulations from Python (numpy results) vs the same batch timed inside Rust, and
   the speed-up from 1 to 2 threads.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import trunkrs
from trunkrs import _core

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def best_of(fn, repeats: int) -> float:
    """Median wall time of `repeats` calls, s."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def fig1(quick: bool) -> list[str]:
    sc = trunkrs.load_scenario(ROOT / "examples" / "fig1.toml")
    ref = trunkrs.simulate(sc.replace(rtol=1e-8, atol=1e-10)).tip
    rows = []
    chosen = None
    for rtol in (1e-3, 1e-4, 1e-5, 1e-6):
        s = sc.replace(rtol=rtol, atol=rtol * 1e-2)
        err = float(np.linalg.norm(trunkrs.simulate(s).tip - ref, axis=1).max())
        wall = best_of(lambda s=s: trunkrs.simulate(s), 3 if quick else 7)
        rows.append((rtol, err, wall))
        if err <= 1e-4 and (chosen is None or wall < chosen[2]):
            chosen = (rtol, err, wall)
    from reference_model import RefChain, RefContact, simulate_ref

    chain = RefChain.uniform(10, 0.4, 0.03, "center", damping=5e-3)
    th0 = np.full(10, -0.2618)
    scipy_row = None
    for rtol in (1e-4, 1e-5, 1e-6):
        t0 = time.perf_counter()
        r = simulate_ref(
            chain,
            th0,
            np.zeros(10),
            0.085,
            np.array([[0.0, 0.2, 0.05]]),
            RefContact(),
            (0.0, 0.0),
            0.5,
            0.001,
            rtol,
            rtol * 1e-2,
        )
        wall = time.perf_counter() - t0
        err = float(np.linalg.norm(r.tip - ref, axis=1).max())
        scipy_row = (rtol, err, wall)
        if err <= 1e-4:
            break
    out = ["| rtol | max tip error vs converged | wall per simulation |", "|---|---|---|"]
    for rtol, err, wall in rows:
        out.append(f"| trunkrs {rtol:.0e} | {err * 1e3:.4f} mm | {wall * 1e3:.1f} ms |")
    if scipy_row:
        rtol, err, wall = scipy_row
        out.append(f"| SciPy Radau {rtol:.0e} | {err * 1e3:.4f} mm | {wall * 1e3:.0f} ms |")
    if chosen and scipy_row:
        out.append("")
        out.append(
            f"Fig. 1 at ≤ 0.1 mm: trunkrs {chosen[2] * 1e3:.1f} ms (rtol {chosen[0]:.0e}) vs SciPy "
            f"Radau {scipy_row[2] * 1e3:.0f} ms: **{scipy_row[2] / chosen[2]:.0f}× faster**."
        )
    return out


def scaling(quick: bool) -> list[str]:
    out = ["| N (free chain) | wall per simulated second | steps |", "|---|---|---|"]
    ns, costs = [], []
    for n in (10, 50, 200):
        text = f"""
[chain]
links = {n}
length = 0.4
mass = 0.03
damping = 5e-3
[start]
angle = -0.2618
[torque]
kind = "constant"
value = 0.085
[sim]
duration = 0.2
output_dt = 0.001
rtol = 1e-5
atol = 1e-7
"""
        sc = trunkrs.Scenario.from_toml(text, f"free{n}")
        traj = trunkrs.simulate(sc)
        wall = best_of(lambda sc=sc: trunkrs.simulate(sc), 2 if quick else 3)
        ns.append(n)
        costs.append(wall / 0.2)
        out.append(f"| {n} | {wall / 0.2 * 1e3:.1f} ms | {traj.stats['steps']} |")
    slope = float(np.polyfit(np.log(ns), np.log(costs), 1)[0])
    out.append("")
    out.append(f"Growth exponent of cost in N (10 → 200, log-log fit): **N^{slope:.2f}**.")
    return out


def batch(quick: bool) -> list[str]:
    sc = trunkrs.load_scenario(ROOT / "examples" / "free_swing.toml").replace(duration=0.1)
    count = 200 if quick else 1000
    rng = np.random.default_rng(1)
    torques = list(rng.uniform(0.03, 0.09, count))
    angles = list(rng.uniform(-1.0, 1.0, count))
    py1 = best_of(lambda: trunkrs.simulate_batch(sc, torques=torques, angles=angles, threads=1), 3)
    rs1 = best_of(lambda: _core.batch_wall_time(sc, torques, angles, threads=1), 3)
    py2 = best_of(lambda: trunkrs.simulate_batch(sc, torques=torques, angles=angles, threads=2), 3)
    rs2 = best_of(lambda: _core.batch_wall_time(sc, torques, angles, threads=2), 3)
    return [
        f"| batch of {count} (free swing, 0.1 s) | 1 thread | 2 threads |",
        "|---|---|---|",
        f"| Python `simulate_batch` (numpy results) | {py1:.2f} s | {py2:.2f} s |",
        f"| same batch timed inside Rust | {rs1:.2f} s | {rs2:.2f} s |",
        f"| Python overhead | {(py1 / rs1 - 1) * 100:+.1f} % | {(py2 / rs2 - 1) * 100:+.1f} % |",
        "",
        f"Speed-up from 1 to 2 threads (Python batch): **{py1 / py2:.2f}×**.",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer repeats and a smaller batch")
    args = ap.parse_args()
    sections = [
        ("Fig. 1 scene, 0.5 s", fig1(args.quick)),
        ("Scaling in N", scaling(args.quick)),
        ("Batch", batch(args.quick)),
    ]
    text = ""
    for title, lines in sections:
        text += f"### {title}\n\n" + "\n".join(lines) + "\n\n"
    print(text)
    (ROOT / "benchmarks" / "results_simulate.md").write_text(text)


if __name__ == "__main__":
    main()

"""Tolerance study on many motions of one scene: what each integrator tolerance costs and how far
its results are from a converged reference, for the penalty and the rigid contact model.

A planner or a workspace map runs thousands of different motions of one scene, so one motion's
convergence study (simulate_speed.py, section 1) is not enough to choose a tolerance: a few
motions may bifurcate (a contact missed or released spuriously) at a tolerance that is fine for
most. This script draws random constant torques (|τ| in [0.02, 0.1] N·m, either sign) and straight
start angles (uniform in [−π, π]) on the scene, simulates all of them at rtol 1e-2 … 1e-6
(atol = rtol·1e-2) with both contact models, and reports per model and tolerance:

* CPU time per simulation (``time.process_time`` of the batch, all threads, divided by its size);
* the error of the planner's cost, the tip's closest approach to the scenario's target, against
  the reference (median, 90th percentile, largest);
* the largest tip-path error of each motion (median, 90th percentile, largest), and how many
  motions are more than 1 mm off.

The reference is the penalty model at rtol 1e-9, atol 1e-11 (the model of record); the rigid
model is its limit, about 1 µm away at the default stiffness. Motions whose start pose is
refused are left out.

    python benchmarks/tolerance_study.py [SCENARIO] [--motions 150] [--seed 2] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
import trunkrs
from bench_common import check_writable, write_atomic
from trunkrs import _core

HERE = Path(__file__).resolve().parent
FIG4 = HERE.parent / "examples" / "fig4.toml"
RTOLS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)


def _run(sc, torques, angles, model: str, rtol: float, atol: float):
    s = sc.replace(contact_model=model, rtol=rtol, atol=atol)
    c0, t0 = time.process_time(), time.perf_counter()
    out = trunkrs.simulate_batch(
        s, torques=torques, angles=angles, raise_on_error=False, max_items=len(torques)
    )
    return out, time.process_time() - c0, time.perf_counter() - t0


def _closest(traj, target: np.ndarray, window=None) -> float:
    # The planner's own cost (Eq. 7 on the continuous path), not a minimum over the samples.
    c = trunkrs.closest_approach(traj.t, traj.tip, (float(target[0]), float(target[1])), window)
    return float("nan") if c is None else float(c["distance"])


def _pct(v: np.ndarray, q: float) -> float:
    return float(np.percentile(v, q)) if v.size else float("nan")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default=str(FIG4))
    p.add_argument("--motions", type=int, default=150)
    p.add_argument("--seed", type=int, default=2)
    p.add_argument("--out", type=Path, default=None, help="also write the table here (markdown)")
    args = p.parse_args(argv)
    if args.motions < 1:
        p.error(f"--motions must be >= 1 (got {args.motions})")
    if args.out is not None:
        check_writable(args.out)
    sc = _core.Scenario.from_path(Path(args.scenario))
    if sc.target is None:
        p.error("the scenario needs a [target] (the planner's cost is measured to it)")
    target = np.array([sc.target["x"], sc.target["y"]])
    window = sc.target.get("window")
    rng = np.random.default_rng(args.seed)
    m = args.motions
    torques = (rng.uniform(0.02, 0.1, m) * rng.choice([-1.0, 1.0], m)).tolist()
    angles = rng.uniform(-np.pi, np.pi, m).tolist()
    load0 = os.getloadavg()[0]
    try:
        ref, ref_cpu, _ = _run(sc, torques, angles, "penalty", 1e-9, 1e-11)
        ok = [i for i, r in enumerate(ref) if not isinstance(r, Exception)]
        print(
            f"reference: {len(ok)} of {m} motions, {ref_cpu / m * 1e3:.1f} ms CPU each", flush=True
        )
        ref_cost = {i: _closest(ref[i], target, window) for i in ok}
        rows = []
        for model in ("penalty", "rigid"):
            for rtol in RTOLS:
                out, cpu, wall = _run(sc, torques, angles, model, rtol, rtol * 1e-2)
                failed = sum(isinstance(out[i], Exception) for i in ok)
                good = [i for i in ok if not isinstance(out[i], Exception)]
                ce = np.array([abs(_closest(out[i], target, window) - ref_cost[i]) for i in good])
                pe = np.array([np.hypot(*(out[i].tip - ref[i].tip).T).max() for i in good])
                row = (model, rtol, cpu / m, wall / m, ce, pe, failed)
                rows.append(row)
                print(_line(row), flush=True)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    load1 = os.getloadavg()[0]
    report = _report(args, len(ok), rows, load0, load1)
    print(report)
    if args.out is not None:
        write_atomic(args.out, report + "\n")
    return 0


def _line(row) -> str:
    model, rtol, cpu, wall, ce, pe, failed = row
    mm = 1e3
    return (
        f"| {model} | {rtol:.0e} | {cpu * 1e3:.2f} ms | {wall * 1e3:.2f} ms | "
        f"{np.median(ce) * mm:.4f} / {_pct(ce, 90) * mm:.3f} / {ce.max() * mm:.3f} mm | "
        f"{np.median(pe) * mm:.4f} / {_pct(pe, 90) * mm:.3f} / {pe.max() * mm:.3f} mm | "
        f"{int((pe > 1e-3).sum())} | {failed} |"
    )


def _report(args, n_ok: int, rows, load0: float, load1: float) -> str:
    head = (
        f"Produced by `python benchmarks/tolerance_study.py {Path(args.scenario).name} "
        f"--motions {args.motions} --seed {args.seed}`: {n_ok} motions (random constant torque "
        f"and straight start angle), atol = rtol·1e-2, reference penalty rtol 1e-9; load "
        f"average {load0:.1f} at the start, {load1:.1f} at the end.\n\n"
        "| model | rtol | CPU / simulation | wall / simulation (2 threads) | cost error: median / "
        "90 % / max | tip-path error: median / 90 % / max | motions > 1 mm | failed |\n"
        "|---|---|---|---|---|---|---|---|"
    )
    return "\n".join([head, *(_line(r) for r in rows)])


if __name__ == "__main__":
    sys.exit(main())

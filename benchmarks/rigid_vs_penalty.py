"""The rigid contact model against the penalty law on many random motions of one scene: the
tip-path difference (the penalty law is the reference) and the cost of each, in one batch per
model timed in the same run (wall and process CPU time), with the solver counters summed.

    python benchmarks/rigid_vs_penalty.py [SCENARIO] [--runs 300] [--seed 1] [--rtol 1e-6]

Start poses inside an obstacle are refused by both models and skipped. A difference above
0.1 mm is listed with its torque and angle, so that it can be re-run with a tighter tolerance:
`trunkrs simulate` with `--torque/--angle` and `[sim] rtol`.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import trunkrs

HERE = Path(__file__).resolve().parent
FIG4 = HERE.parent / "examples" / "fig4.toml"
KEYS = ("steps_free", "steps_contact", "rhs_evaluations", "newton_iterations", "restarts")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", nargs="?", type=Path, default=FIG4)
    ap.add_argument("--runs", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rtol", type=float, default=None, help="both models (default: scenario's)")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error(f"--runs must be >= 1, got {args.runs}")
    sc = trunkrs.load_scenario(args.scenario)
    if args.rtol is not None:
        sc = sc.replace(rtol=args.rtol, atol=args.rtol * 1e-2)
    rng = np.random.default_rng(args.seed)
    torques = rng.uniform(-0.1, 0.1, args.runs)
    angles = rng.uniform(-np.pi, np.pi, args.runs)
    runs = {}
    print("| model | wall | CPU | failed | " + " | ".join(KEYS) + " |")
    print("|---" * (4 + len(KEYS)) + "|")
    for model in ("penalty", "rigid"):
        s = sc.replace(contact_model=model)
        c0, t0 = time.process_time(), time.perf_counter()
        out = trunkrs.simulate_batch(
            s, torques=torques, angles=angles, raise_on_error=False, max_items=args.runs
        )
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        failed = [o for o in out if isinstance(o, Exception) and "start" not in str(o)]
        ok = [o for o in out if not isinstance(o, Exception)]
        sums = [sum(int(o.stats[k]) for o in ok) for k in KEYS]
        print(
            f"| {model} | {wall:.2f} s | {cpu:.2f} s | {len(failed)} | "
            + " | ".join(str(x) for x in sums)
            + " |"
        )
        runs[model] = out
    diffs = []
    for i, (p, r) in enumerate(zip(runs["penalty"], runs["rigid"], strict=True)):
        if isinstance(p, Exception) or isinstance(r, Exception):
            continue
        d = float(np.hypot(*(p.tip - r.tip).T).max())
        diffs.append(d)
        if d > 1e-4:
            tau, ang = float(torques[i]), float(angles[i])
            print(f"  torque {tau!r} N·m, angle {ang!r} rad: {d * 1e3:.3f} mm")
    if not diffs:
        print("no run finished with both models")
        return 1
    d = np.array(diffs)
    print(
        f"\n{len(d)} motions: largest tip difference {d.max() * 1e3:.4f} mm, median "
        f"{np.median(d) * 1e3:.5f} mm, {(d > 1e-4).sum()} above 0.1 mm"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

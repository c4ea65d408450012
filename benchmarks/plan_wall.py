"""Wall time of a full plan with the paper's GA settings on the Fig. 4 scene, with 1 and 2
threads, and the speed-up (targets: ≤ 10 s on 2 cores, ≥ 1.7× from 1 to 2 threads).

The two runs must give bit-identical results (same seed); the script checks that. Use
``--generations G`` to time a capped run (the speed-up is per generation, so a short run measures
it too). The machine should be otherwise idle: the numbers are wall times.

Run (long; not part of CI)::

    .venv/bin/python benchmarks/plan_wall.py                   # full runs
    .venv/bin/python benchmarks/plan_wall.py --generations 10  # capped runs
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from trunkrs import _core
from trunkrs.planning import plan

HERE = Path(__file__).resolve().parent
FIG4 = HERE.parent / "examples" / "fig4.toml"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default=str(FIG4))
    p.add_argument("--generations", type=int, default=None, help="cap (default: [plan])")
    p.add_argument("--threads", default="1,2", help="thread counts to compare")
    p.add_argument("--repeat", type=int, default=1, help="runs per thread count (best kept)")
    args = p.parse_args(argv)
    sc = _core.Scenario.from_path(Path(args.scenario))

    results = {}
    for k in [int(x) for x in args.threads.split(",")]:
        best = None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            r = plan(sc, threads=k, progress=False, generations=args.generations)
            wall = time.perf_counter() - t0
            best = wall if best is None else min(best, wall)
        results[k] = (best, r)
        d = r.distance * 1e3 if r.distance is not None else float("nan")
        print(
            f"threads {k}: {best:8.2f} s wall  {r.generations} generations  "
            f"{r.evaluations} simulations ({r.evaluations / best:.1f}/s)  "
            f"distance {d:.3f} mm  stop {r.stop_reason}",
            flush=True,
        )
    ks = sorted(results)
    ref = results[ks[0]][1].core
    same = all(results[k][1].core == ref for k in ks)
    print(f"identical results across thread counts: {same}")
    if len(ks) >= 2:
        base = results[ks[0]][0]
        for k in ks[1:]:
            print(f"speed-up {ks[0]} -> {k} threads: {base / results[k][0]:.2f}x")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())

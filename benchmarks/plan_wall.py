"""Wall and CPU time of a full plan with the paper's GA settings on the Fig. 4 scene, with 1 and 2
threads, simulations per second, and the speed-up (targets: ≤ 10 s on 2 cores, ≥ 1.7× from 1 to
2 threads on an idle machine).

The runs must give bit-identical results (same seed) for every thread count; the script checks
that and exits 1 if not. Use ``--generations G`` to time a capped run (the speed-up is per
generation, so a short run measures it too). CPU time (``time.process_time``: the whole process,
all threads) is printed next to wall time: on a shared machine CPU/wall below the thread count
means the process waited for a core.

Run (long; not part of CI)::

    python benchmarks/plan_wall.py                   # full runs
    python benchmarks/plan_wall.py --generations 10  # capped runs
    python benchmarks/plan_wall.py --out benchmarks/results_plan.md
    python benchmarks/plan_wall.py --contact-model rigid   # the rigid limit of the contact law
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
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
    p.add_argument("--out", type=Path, default=None, help="also write the table here (markdown)")
    p.add_argument(
        "--contact-model",
        choices=("penalty", "rigid"),
        default=None,
        help="override [contact] model (default: the scenario's)",
    )
    args = p.parse_args(argv)
    if args.out is not None:  # fail before the long work if the report cannot be written
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=args.out.parent, prefix=".w-"):
            pass
    sc = _core.Scenario.from_path(Path(args.scenario))
    if args.contact_model is not None:
        sc = sc.replace(contact_model=args.contact_model)
    model = sc.contact["model"]
    load0 = os.getloadavg()[0]

    results = {}
    try:
        for k in [int(x) for x in args.threads.split(",")]:
            best = None
            for _ in range(args.repeat):
                c0, t0 = time.process_time(), time.perf_counter()
                r = plan(sc, threads=k, progress=False, generations=args.generations)
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                if best is None or wall < best[0]:
                    best = (wall, cpu)
            results[k] = (best[0], best[1], r)
            d = r.distance * 1e3 if r.distance is not None else float("nan")
            print(
                f"threads {k}: {best[0]:8.2f} s wall  {best[1]:8.2f} s CPU  "
                f"{r.generations} generations  {r.evaluations} simulations "
                f"({r.evaluations / best[0]:.1f}/s)  distance {d:.3f} mm  stop {r.stop_reason}",
                flush=True,
            )
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    ks = sorted(results)
    ref = results[ks[0]][2].core
    same = all(results[k][2].core == ref for k in ks)
    print(f"identical results across thread counts: {same}")
    lines = [
        "Produced by `python benchmarks/plan_wall.py"
        + (f" --generations {args.generations}" if args.generations else "")
        + (f" --contact-model {args.contact_model}" if args.contact_model else "")
        + f"` on {Path(args.scenario).name} (contact model: {model}); "
        f"load average {load0:.1f} at the start, "
        f"{os.getloadavg()[0]:.1f} at the end.",
        "",
        "| threads | wall | CPU | CPU/wall | generations | simulations | simulations/s |",
        "|---|---|---|---|---|---|---|",
    ]
    for k in ks:
        wall, cpu, r = results[k]
        lines.append(
            f"| {k} | {wall:.2f} s | {cpu:.2f} s | {cpu / wall:.2f} | {r.generations} | "
            f"{r.evaluations} | {r.evaluations / wall:.0f} |"
        )
    lines.append("")
    if len(ks) >= 2:
        base = results[ks[0]][0]
        for k in ks[1:]:
            msg = f"speed-up {ks[0]} -> {k} threads: {base / results[k][0]:.2f}x"
            print(msg)
            lines.append(f"Speed-up {ks[0]} → {k} threads: **{base / results[k][0]:.2f}×** wall.")
    lines.append(f"Bit-identical results across thread counts: **{same}**.")
    if args.out is not None:
        fd, tmp = tempfile.mkstemp(dir=args.out.parent, prefix=f".{args.out.name}-")
        with os.fdopen(fd, "w") as f:
            f.write("\n".join(lines) + "\n")
        os.chmod(tmp, 0o644)  # mkstemp makes files private; a report is for everyone
        os.replace(tmp, args.out)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())

"""Fig. 2 under other definitions: does the paper's "contact near S ≈ 0.3, then the SD falls"
depend on how S, the SD and the contact are defined? (Results: docs/paper.md, "Fig. 2: which
definition?")

On the Fig. 2 scene (examples/fig2.toml: 0.028 N·m, −15°, obstacle (0.141, 0.141)) with the
Table 1 noise (±10/25/33/50 %, RUNS runs each, seed SEED) it computes, for two run durations
(0.5 s, the scene's, and 1.25 s; the paper does not give the duration of Fig. 2):

- S along each run's normalised arc length (``along="arc"``, the package's default) and along the
  normalised time t/T (``along="time"``: the SD across runs at the same instant);
- the SD of the tip position and the SD of the tip radius r (Fig. 2b's envelope and Fig. 2c's
  quantity, the package's default), at the median first contact and its minimum after it;
- how many runs touched with the tip link itself (the contact is otherwise any link's);
- a control: the same inputs with the obstacle removed, SD at equal time at the same S.

    python examples/fig2_definitions.py [--runs 100] [--seed 0] [--out docs/paper/fig2_definitions]

Writes ``fig2_definitions.csv`` and ``fig2c_time.png`` / ``fig2c_time_T1.25.png`` (Fig. 2c with S
along time) and prints the table as Markdown.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np
import trunkrs
from trunkrs.analysis import DEFAULT_NOISE, noise_study, run_ensemble
from trunkrs.analysis.noise import noise_inputs
from trunkrs.analysis.outputs import ensure_writable_dir, write_text
from trunkrs.analysis.plots.robustness import plot_sd
from trunkrs.errors import TrunkrsError

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
DURATIONS = (0.5, 1.25)  # s
COLUMNS = (
    "duration_s",
    "along",
    "noise_pct",
    "touched",
    "tip_touched",
    "contact_s",
    "sd_max_m",
    "sd_before_m",
    "sd_after_m",
    "sd_ratio",
    "sd_r_before_m",
    "sd_r_after_m",
    "free_sd_at_contact_m",
    "free_sd_after_min_m",
)


def _at_and_after(S: np.ndarray, sd: np.ndarray, s_c: float) -> tuple[float, float]:
    """SD at S = s_c and its minimum for S ≥ s_c (NaN if s_c is not finite)."""
    if not math.isfinite(s_c):
        return float("nan"), float("nan")
    return float(np.interp(s_c, S, sd)), float(sd[S >= s_c].min())


def study(runs: int, seed: int, threads: int | None, quiet: bool) -> tuple[list[dict], dict]:
    """Every (duration, parametrisation, amplitude) row, and the time-along studies to plot."""
    base = trunkrs.load_scenario(ROOT / "examples" / "fig2.toml")
    rows: list[dict] = []
    plots = {}
    for duration in DURATIONS:
        sc = base.replace(duration=duration)
        free: dict[float, object] = {}
        for along in ("arc", "time"):
            st = noise_study(
                sc,
                DEFAULT_NOISE,
                runs=runs,
                seed=seed,
                along=along,
                quantity="position",  # the r columns are taken from the same ensembles below
                threads=threads,
                progress=not quiet,
            )
            if along == "time":
                plots[duration] = st
            for ens, row in zip(st.ensembles, st.table, strict=True):
                n = ens.trajectories[0].n_links
                tip = sum(
                    any(e.kind == "onset" and e.link == n - 1 for e in t.events)
                    for t in ens.trajectories
                )
                r_b, r_a = _at_and_after(ens.env.S, ens.env.sd_r, ens.contact_s)
                f_b = f_a = float("nan")
                if along == "time":
                    # Control: the same inputs without the obstacle, SD at equal time.
                    tq, an = noise_inputs(
                        st.nominal_torque, st.nominal_angle, ens.noise_pct, runs, seed
                    )
                    fe = run_ensemble(
                        sc,
                        torques=tq,
                        angles=an,
                        layouts=[np.zeros((0, 3))] * runs,
                        label="no obstacle",
                        noise_pct=ens.noise_pct,
                        along="time",
                        threads=threads,
                        progress=False,
                    )
                    free[ens.noise_pct] = fe
                    f_b, f_a = _at_and_after(fe.env.S, fe.env.sd, ens.contact_s)
                rows.append(
                    {
                        "duration_s": duration,
                        "along": along,
                        "noise_pct": ens.noise_pct,
                        "touched": int(ens.touched.sum()),
                        "tip_touched": int(tip),
                        "contact_s": ens.contact_s,
                        "sd_max_m": row.sd_max_m,
                        "sd_before_m": row.sd_before_m,
                        "sd_after_m": row.sd_after_m,
                        "sd_ratio": row.sd_after_m / row.sd_before_m,
                        "sd_r_before_m": r_b,
                        "sd_r_after_m": r_a,
                        "free_sd_at_contact_m": f_b,
                        "free_sd_after_min_m": f_a,
                    }
                )
    return rows, plots


def to_markdown(rows: list[dict]) -> str:
    """The rows as a Markdown table, lengths in cm."""

    def cm(v: float) -> str:
        return "–" if not math.isfinite(v) else f"{v * 100:.2f}"

    lines = [
        "| T [s] | S along | noise | touched (tip) | contact S | SD max | SD before → after "
        "[cm] | after/before | SD of r before → after [cm] | no obstacle: SD at contact S → "
        "min after [cm] |",
        "|---:|:--|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        free = (
            "–"
            if not math.isfinite(r["free_sd_at_contact_m"])
            else f"{cm(r['free_sd_at_contact_m'])} → {cm(r['free_sd_after_min_m'])}"
        )
        lines.append(
            f"| {r['duration_s']:g} | {r['along']} | ±{r['noise_pct']:g} % | "
            f"{r['touched']} ({r['tip_touched']}) | {r['contact_s']:.2f} | {cm(r['sd_max_m'])} | "
            f"{cm(r['sd_before_m'])} → {cm(r['sd_after_m'])} | {r['sd_ratio']:.2f} | "
            f"{cm(r['sd_r_before_m'])} → {cm(r['sd_r_after_m'])} | {free} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; exit code 0 ok, 2 invalid input."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=100, help="runs per amplitude (default 100)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, help="worker threads (default: all cores)")
    p.add_argument("--out", default=str(ROOT / "docs" / "paper" / "fig2_definitions"))
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    args = p.parse_args(argv)
    try:
        out = ensure_writable_dir(Path(args.out))
        t0 = time.perf_counter()
        rows, plots = study(args.runs, args.seed, args.threads, args.quiet)
    except TrunkrsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    write_text(out / "fig2_definitions.csv", buf.getvalue())
    for duration, st in plots.items():
        name = "fig2c_time.png" if duration == DURATIONS[0] else f"fig2c_time_T{duration:g}.png"
        plot_sd(st.ensembles, out / name, title=f"SD at equal time, T = {duration:g} s")
    print(to_markdown(rows), end="")
    print(f"{time.perf_counter() - t0:.1f} s; wrote fig2_definitions.csv and the PNGs to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

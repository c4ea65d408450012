"""Parameter study: which total mass, joint damping, friction and mass model make the paper's
observables come out, each by the paper's own definition? (Results: docs/paper.md, "Parameter
study".) The paper gives no mass and no damping, and no friction coefficient.

For every (mass model, total mass m, damping b, friction μ) of the grid it runs

- Fig. 1 (examples/fig1.toml: 0.085 N·m, −15°, obstacle (0, 0.2) r 0.05, 0.5 s): the first contact
  time; the tip's largest polar angle; whether the tip gets behind the obstacle (inside the
  obstacle's shadow seen from the base, at a radius beyond the obstacle's centre); the share of
  the contact samples in which the contact sticks (material point slower than 1 cm/s);
- Fig. 2 / Table 1 (examples/fig2.toml: 0.028 N·m, −15°, obstacle (0.141, 0.141)): noise ±10, 25,
  33, 50 % on torque and start angle, with the paper's definitions (SD across the runs of the tip's
  radius r, along each run's normalised arc length S): the median contact S, SD max, the SD at
  contact and the lowest after it (Table 1's difference), and the lowest SD within 0.1 s after the
  contact as a share of the SD at contact (§6: 28 %);
- Fig. 3: ±1 % obstacle-position noise, exact inputs: does the spread grow after the contact?

Each ensemble is run once with the largest count of ``--runs``; the smaller counts (the paper's 10)
are the first runs of the same draws.

    python examples/parameter_study.py [--runs 10,100] [--out docs/paper/study.csv]
        [--plot docs/paper/study.png] [--masses 0.01,0.02] [--dampings 1e-3,5e-3]
        [--frictions 1,10] [--mass-models center] [--fig2-durations 0.5] [--seed 0] [--threads N]
        [--from-csv CSV]
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import trunkrs
from trunkrs.analysis import behind_obstacle, noise_study, obstacle_noise_study, sd_metrics
from trunkrs.analysis.noise import PAPER_TABLE1
from trunkrs.analysis.outputs import ensure_writable_file, write_text
from trunkrs.errors import TrunkrsError

ROOT = Path(__file__).resolve().parents[1]
NOISE = (10.0, 25.0, 33.0, 50.0)  # Table 1's amplitudes, %
MASSES = (0.01, 0.02, 0.03, 0.05)  # total, kg
DAMPINGS = (1e-3, 2e-3, 3e-3, 5e-3, 7.5e-3)  # N·m·s/rad
FRICTIONS = (1.0, 10.0)
MASS_MODELS = ("center",)  # the paper's assumption (5): each link's mass at its centre

# The checks and their tolerances. The paper's values come from 10 runs, so a factor is allowed.
CONTACT_S_BAND = (0.2, 0.4)  # §4.1: "the impact moment ... around S = 0.3", at ±50 % (Fig. 2)
SD_MAX_FACTOR = 1.5  # Table 1's SD max within this factor of the paper's, at all four amplitudes
SD_DIFF_FACTOR = 2.0  # Table 1's SD difference within this factor, at all four amplitudes
FALL_RATIO = 0.7  # lowest SD after contact ≤ 0.7 × SD at contact, at all four amplitudes
SHARE_LIMIT = 0.35  # §6: SD within 0.1 s after contact ≤ 28 % (+ a quarter) of the SD at it, ±50 %
STICK_SHARE = 0.9  # the contact sticks in ≥ 90 % of the Fig. 1 contact samples
STICK_SPEED = 0.01  # m/s: a material point slower than this along the surface sticks
GRID_KEYS = ("mass_model", "mass_kg", "damping_Nms", "friction", "fig2_duration_s")
CHECKS = (
    "fig1_far_side",
    "fig1_sticks",
    "fig2_contact_near_0_3",
    "table1_sd_max",
    "table1_sd_difference",
    "table1_sd_falls",
    "s6_share_28",
    "fig3_spread_grows",
)


def set_keys(text: str, table: str, values: dict[str, str]) -> str:
    """Set ``key = value`` lines (values as TOML text) in ``[table]`` of scenario TOML ``text``,
    adding the table if it is missing. (Python 3.10 has no TOML reader; the scenario files are
    plain tables of ``key = value`` lines.)"""
    lines = text.splitlines()
    head = f"[{table}]"
    if head not in (ln.strip() for ln in lines):
        lines += ["", head]
    start = next(i for i, ln in enumerate(lines) if ln.strip() == head) + 1
    end = next(
        (i for i in range(start, len(lines)) if lines[i].lstrip().startswith("[")), len(lines)
    )
    for key, val in values.items():
        for i in range(start, end):
            if lines[i].split("=")[0].strip() == key:
                lines[i] = f"{key} = {val}"
                break
        else:
            lines.insert(end, f"{key} = {val}")
            end += 1
    return "\n".join(lines) + "\n"


def variant(
    path: Path, mass: float, damping: float, friction: float, mass_model: str, **sim: float
) -> trunkrs.Scenario:
    """The example scene ``path`` with the chain's total mass (kg), joint damping (N·m·s/rad),
    mass model and the contact friction μ replaced (and ``sim`` keys such as output_dt)."""
    text = set_keys(
        path.read_text(),
        "chain",
        {"mass": repr(mass), "damping": repr(damping), "mass_model": f'"{mass_model}"'},
    )
    text = set_keys(
        text, "contact", {"friction": '"inf"' if math.isinf(friction) else repr(friction)}
    )
    text = set_keys(text, "sim", {k: repr(v) for k, v in sim.items()})
    return trunkrs.Scenario.from_toml(text, path.name)


def stick_share(traj: trunkrs.Trajectory, obstacle: tuple[float, float, float]) -> float:
    """Share of the samples in contact in which every touching link's material point at the
    contact moves slower than STICK_SPEED along the surface (NaN: no contact)."""
    o = np.array(obstacle[:2])
    radius = obstacle[2]
    J = traj.joints
    L = traj.link_lengths
    perp = np.stack([-np.sin(traj.theta), np.cos(traj.theta)], axis=-1)  # u_i⊥
    step_v = perp * (L[None, :] * traj.omega)[..., None]
    vj = np.concatenate([np.zeros_like(step_v[:, :1]), np.cumsum(step_v, axis=1)], axis=1)
    worst = np.zeros(len(traj))
    touching = np.zeros(len(traj), dtype=bool)
    for i in range(traj.n_links):
        p0, p1 = J[:, i], J[:, i + 1]
        d = p1 - p0
        s = np.clip(np.einsum("tk,tk->t", o - p0, d) / (L[i] ** 2), 0.0, 1.0)
        rel = p0 + s[:, None] * d - o
        dist = np.hypot(*rel.T)
        hit = dist < radius
        n = rel / np.maximum(dist, 1e-12)[:, None]
        tangent = np.stack([-n[:, 1], n[:, 0]], axis=1)
        vq = vj[:, i] + s[:, None] * step_v[:, i]
        vt = np.abs(np.einsum("tk,tk->t", vq, tangent))
        worst = np.where(hit, np.maximum(worst, vt), worst)
        touching |= hit
    if not touching.any():
        return float("nan")
    return float(np.mean(worst[touching] < STICK_SPEED))


def fig1_numbers(sc: trunkrs.Scenario) -> dict[str, Any]:
    """Fig. 1's observables of one chain."""
    traj = trunkrs.simulate(sc)
    obstacle = tuple(float(v) for v in np.asarray(sc.obstacles).reshape(-1, 3)[0])
    onsets = [e.t for e in traj.events if e.kind == "onset"]
    phi = np.degrees(np.unwrap(np.arctan2(traj.tip[:, 1], traj.tip[:, 0])))
    behind = behind_obstacle(traj.tip, obstacle)
    share = stick_share(traj, obstacle)
    return {
        "fig1_contact_t_s": round(min(onsets), 4) if onsets else float("nan"),
        "fig1_max_polar_deg": round(float(phi.max()), 1),
        "fig1_behind_t_s": round(float(traj.t[behind][0]), 4) if behind.any() else float("nan"),
        "fig1_final_tip": f"({traj.tip[-1, 0]:.3f}, {traj.tip[-1, 1]:.3f})",
        "fig1_stick_share": round(share, 3),
        "fig1_far_side": bool(behind.any()),
        "fig1_sticks": bool(math.isfinite(share) and share >= STICK_SHARE),
    }


def table1_numbers(study: Any, runs: int) -> dict[str, Any]:
    """Table 1 and §6 of the first ``runs`` runs of each ensemble of ``study``, with the checks."""
    row: dict[str, Any] = {"runs": runs}
    ok = {"sd_max": True, "sd_difference": True, "falls": True}
    for ens in study.ensembles:
        a = int(ens.noise_pct)
        t = sd_metrics(ens.take(np.arange(min(runs, ens.env.runs))))
        paper_max, paper_diff = PAPER_TABLE1[float(ens.noise_pct)]
        ratio = t.sd_after_m / t.sd_before_m if t.sd_before_m > 0 else float("nan")
        row[f"contact_S_{a}"] = round(t.contact_s, 3)
        row[f"sd_max_{a}_cm"] = round(t.sd_max_m * 100, 3)
        row[f"sd_diff_{a}_cm"] = round(t.sd_difference_m * 100, 3)
        row[f"after_before_{a}"] = round(ratio, 3)
        row[f"share_0_1s_{a}"] = round(t.sd_share_0_1s, 3)
        ok["sd_max"] &= 1 / SD_MAX_FACTOR <= t.sd_max_m / paper_max <= SD_MAX_FACTOR
        ok["sd_difference"] &= (
            1 / SD_DIFF_FACTOR <= t.sd_difference_m / paper_diff <= SD_DIFF_FACTOR
        )
        ok["falls"] &= ratio <= FALL_RATIO
    s50 = row["contact_S_50"]
    row["fig2_contact_near_0_3"] = bool(CONTACT_S_BAND[0] <= s50 <= CONTACT_S_BAND[1])
    row["table1_sd_max"] = bool(ok["sd_max"])
    row["table1_sd_difference"] = bool(ok["sd_difference"])
    row["table1_sd_falls"] = bool(ok["falls"])
    row["s6_share_28"] = bool(row["share_0_1s_50"] <= SHARE_LIMIT)
    return row


def evaluate(
    model: str,
    m: float,
    b: float,
    mu: float,
    runs: list[int],
    seed: int,
    threads: int | None,
    fig2_duration: float = 0.5,
) -> list[dict[str, Any]]:
    """Every observable of one grid point, one row per run count."""
    key = {"mass_model": model, "mass_kg": m, "damping_Nms": b, "friction": mu}
    ex = ROOT / "examples"
    head = {**key, **fig1_numbers(variant(ex / "fig1.toml", m, b, mu, model, output_dt=2e-4))}
    head["fig2_duration_s"] = fig2_duration
    f2 = variant(ex / "fig2.toml", m, b, mu, model, duration=fig2_duration)
    n = max(runs)
    study = noise_study(f2, NOISE, runs=n, seed=seed, threads=threads, progress=False)
    fig3 = obstacle_noise_study(f2, 1.0, runs=n, seed=seed, threads=threads, progress=False)
    rows = []
    for k in runs:
        row = {**head, **table1_numbers(study, k)}
        sub = fig3.ensemble.take(np.arange(min(k, fig3.ensemble.env.runs)))
        sd = sub.sd
        s_c = sub.contact_s
        growth = float("nan")
        if math.isfinite(s_c):
            before = float(np.interp(s_c, sub.env.S, sd))
            after = float(sd[sub.env.S >= s_c].max())
            growth = after / before if before > 0 else float("inf")
        row["fig3_growth"] = round(growth, 3)
        row["fig3_spread_grows"] = bool(
            math.isfinite(growth) and growth > 1.0 or growth == math.inf
        )
        row["holds"] = sum(bool(row[c]) for c in CHECKS)
        rows.append(row)
    return rows


def plot_study(rows: list[dict[str, Any]], path: Path, runs: int, mu: float, model: str) -> None:
    """Six maps over (total mass, damping) at one friction, mass model and run count, one per
    observable, each cell marked ✓ where its check passes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from trunkrs.analysis.outputs import save_figure

    sel = [
        r for r in rows if r["runs"] == runs and r["friction"] == mu and r["mass_model"] == model
    ]
    masses = sorted({r["mass_kg"] for r in sel})
    damps = sorted({r["damping_Nms"] for r in sel})

    def worst_fall(r: dict[str, Any]) -> float:
        return max(r[f"after_before_{a}"] for a in (10, 25, 33, 50))

    def sd_max_50_ok(r: dict[str, Any]) -> bool:
        return 1 / SD_MAX_FACTOR <= r["sd_max_50_cm"] / 2.0 <= SD_MAX_FACTOR

    panels = (  # (value, title, check, colour range)
        (
            lambda r: r["fig1_max_polar_deg"],
            "Fig. 1: tip's largest polar angle [°]\n"
            "(✓ behind the obstacle: shadow 75.5–104.5°, r > 0.2 m)",
            lambda r: r["fig1_far_side"],
            (65, 110),
        ),
        (
            lambda r: r["contact_S_50"],
            "Fig. 2: contact S at ±50 % (paper ≈ 0.3)",
            lambda r: r["fig2_contact_near_0_3"],
            (0.2, 1.0),
        ),
        (
            lambda r: r["sd_max_50_cm"],
            "Table 1: SD max at ±50 % [cm] (paper 2;\n✓ within ×1.5)",
            sd_max_50_ok,
            (0.0, 4.0),
        ),
        (
            lambda r: r["sd_max_50_cm"] / r["sd_max_10_cm"],
            "Table 1: SD max at ±50 % / at ±10 %\n(paper 2; ✓ all four within ×1.5)",
            lambda r: r["table1_sd_max"],
            (1.0, 8.0),
        ),
        (
            worst_fall,
            "Table 1: worst lowest SD after / SD at contact\nover the four amplitudes (✓ ≤ 0.7)",
            lambda r: r["table1_sd_falls"],
            (0.3, 1.0),
        ),
        (
            lambda r: r["share_0_1s_50"],
            "§6: lowest SD within 0.1 s / SD at contact,\n±50 % (paper 0.28; ✓ ≤ 0.35)",
            lambda r: r["s6_share_28"],
            (0.2, 1.0),
        ),
    )
    fig, axes = plt.subplots(2, 3, figsize=(14, 8), dpi=90)
    for ax, (value, title, check, (lo, hi)) in zip(axes.flat, panels, strict=True):
        grid = np.full((len(damps), len(masses)), np.nan)
        passed = np.zeros_like(grid, dtype=bool)
        for r in sel:
            i, j = damps.index(r["damping_Nms"]), masses.index(r["mass_kg"])
            v = value(r)
            grid[i, j] = v if isinstance(v, float) and math.isfinite(v) else np.nan
            passed[i, j] = bool(check(r))
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="cividis", vmin=lo, vmax=hi)
        fig.colorbar(im, ax=ax, shrink=0.85)
        for i, j in itertools.product(range(len(damps)), range(len(masses))):
            v = grid[i, j]
            text = "no contact" if not math.isfinite(v) else f"{v:.3g}"
            bright = math.isfinite(v) and (v - lo) / (hi - lo) > 0.6
            ax.text(
                j,
                i,
                text + (" ✓" if passed[i, j] else ""),
                ha="center",
                va="center",
                fontsize=8,
                fontweight="bold" if passed[i, j] else "normal",
                color="black" if bright else "white",
            )
        ax.set_xticks(range(len(masses)), [f"{m * 1e3:g}" for m in masses])
        ax.set_yticks(range(len(damps)), [f"{b:g}" for b in damps])
        ax.set_xlabel("total mass [g]")
        ax.set_ylabel("joint damping b [N·m·s/rad]")
        ax.set_title(title, fontsize=9)
    fig.suptitle(
        f"Parameter study: μ = {mu:g}, mass model {model}, {runs} runs per amplitude; SD of the "
        "tip's radius along the arc-length S (the paper's definition)",
        fontsize=11,
    )
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of a CSV this script wrote, with numbers and booleans restored."""

    def value(v: str) -> Any:
        if v in ("True", "False"):
            return v == "True"
        try:
            return int(v)
        except ValueError:
            pass
        try:
            return float(v)
        except ValueError:
            return v

    with path.open() as fh:
        return [{k: value(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def markdown(rows: list[dict[str, Any]]) -> str:
    """The study as a Markdown table: one line per grid point, its observables at the largest run
    count and the number of checks held at each run count."""
    counts = sorted({r["runs"] for r in rows})
    big = counts[-1]
    held: dict[tuple[Any, ...], dict[int, int]] = {}
    for r in rows:
        key = tuple(r[k] for k in GRID_KEYS)
        held.setdefault(key, {})[r["runs"]] = r["holds"]
    lines = [
        f"Observables at {big} runs per amplitude; SD of r along the arc-length S, in cm.",
        "",
        "| mass model | m [g] | b [N·m·s/rad] | μ | Fig. 2 T [s] | Fig. 1 contact [s] "
        "| Fig. 1 polar max [°] "
        "| behind | sticks | contact S ±50 % | SD max ±10 / ±50 % | SD difference ±10 / ±50 % "
        "| worst after / at contact | §6 share ±50 % | Fig. 3 growth | checks held "
        + " / ".join(f"({k} runs)" for k in counts)
        + " |",
        "|---|---:|---:|---:|---:|---:|---:|:-:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        if r["runs"] != big:
            continue
        key = tuple(r[k] for k in GRID_KEYS)
        worst = max(r[f"after_before_{a}"] for a in (10, 25, 33, 50))
        lines.append(
            f"| {r['mass_model']} | {r['mass_kg'] * 1e3:g} | {r['damping_Nms']:g} | "
            f"{r['friction']:g} | {r['fig2_duration_s']:g} | {r['fig1_contact_t_s']:.3f} | "
            f"{r['fig1_max_polar_deg']:.1f} | "
            f"{'✓' if r['fig1_far_side'] else '–'} | {r['fig1_stick_share']:.2f} | "
            f"{r['contact_S_50']:.2f} | {r['sd_max_10_cm']:.2f} / {r['sd_max_50_cm']:.2f} | "
            f"{r['sd_diff_10_cm']:.2f} / {r['sd_diff_50_cm']:.2f} | {worst:.2f} | "
            f"{r['share_0_1s_50']:.2f} | {r['fig3_growth']:.2f} | "
            + " / ".join(str(held[key].get(k, "–")) for k in counts)
            + f" of {len(CHECKS)} |"
        )
    return "\n".join(lines) + "\n"


def floats(text: str) -> list[float]:
    """``"1e-3,5e-3"`` → [0.001, 0.005]."""
    return [float(x) for x in text.split(",") if x.strip()]


def main(argv: list[str] | None = None) -> int:
    """Run the grid and write the CSV (and the picture)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default="10,100", help="run counts per amplitude (default 10,100)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "paper" / "study.csv"))
    ap.add_argument("--plot", help="PNG of the (mass, damping) maps at μ = the largest friction")
    ap.add_argument("--masses", default=",".join(map(str, MASSES)), help="total masses, kg")
    ap.add_argument("--dampings", default=",".join(map(str, DAMPINGS)), help="N·m·s/rad")
    ap.add_argument("--frictions", default=",".join(map(str, FRICTIONS)))
    ap.add_argument("--mass-models", default=",".join(MASS_MODELS))
    ap.add_argument(
        "--fig2-durations",
        default="0.5",
        help="durations of the Fig. 2 and 3 runs, s (default 0.5, as Fig. 1; the paper gives none)",
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int)
    ap.add_argument(
        "--from-csv",
        metavar="CSV",
        help="simulate nothing: redraw --plot and reprint the table from a CSV this script wrote",
    )
    args = ap.parse_args(argv)
    if args.from_csv:
        rows = read_rows(Path(args.from_csv))
        if args.plot:
            mus = sorted({r["friction"] for r in rows})
            runs_max = max(r["runs"] for r in rows)
            plot_study(
                rows, ensure_writable_file(args.plot), runs_max, mus[-1], rows[0]["mass_model"]
            )
        print(markdown(rows), end="")
        return 0
    try:
        runs = sorted({int(k) for k in args.runs.split(",")})
        if runs[0] < 2:
            raise TrunkrsError(f"invalid value for `--runs`: {args.runs} (each must be >= 2)")
        out = ensure_writable_file(args.out)
        plot = ensure_writable_file(args.plot) if args.plot else None
        grid = list(
            itertools.product(
                [m.strip() for m in args.mass_models.split(",")],
                floats(args.masses),
                floats(args.dampings),
                floats(args.frictions),
                floats(args.fig2_durations),
            )
        )
        for model, m, b, mu, dur in grid:  # every scene validated before any simulation
            for name in ("fig1.toml", "fig2.toml"):
                variant(ROOT / "examples" / name, m, b, mu, model, duration=dur)
    except (TrunkrsError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    for model, m, b, mu, dur in grid:
        new = evaluate(model, m, b, mu, runs, args.seed, args.threads, dur)
        rows += new
        last = new[-1]
        print(
            f"{model} m={m} b={b} mu={mu} T={dur}: {last['holds']}/{len(CHECKS)} at "
            f"{last['runs']} runs: "
            + " ".join(c for c in CHECKS if last[c])
            + f" ({time.perf_counter() - t0:.0f} s)",
            file=sys.stderr,
            flush=True,
        )
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text(out, buf.getvalue())
    if plot is not None:
        mus = sorted({r["friction"] for r in rows})
        plot_study(rows, plot, max(runs), mus[-1], grid[0][0])
    print(markdown(rows), end="")
    print(f"wrote {out} ({len(grid)} points, {time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

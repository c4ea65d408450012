"""Parameter study: which chain mass, joint damping and friction make the paper's qualitative
statements hold together? (Results: docs/paper.md.)

For every (total mass m, damping b, friction μ) on a small grid it runs

- Fig. 1 (0.085 N·m, −15°, obstacle (0, 0.2) r 0.05, 0.5 s): does the tip pass the obstacle's far
  side (tip polar angle beyond the obstacle's angle + its angular half-width asin(r/d))? Does the
  contact stick (median tangential speed of the contact's material point < 5 mm/s)?
- Fig. 2 / Table 1 (0.028 N·m, −15°, obstacle (0.141, 0.141)): noise ±10 % and ±50 %, RUNS runs
  each: the median S of the first contact, whether the SD falls after it (SD after ≤ 0.7 × SD
  before at ±50 %), and the SD max at both amplitudes;
- Fig. 3: ±1 % obstacle noise, RUNS runs: does the spread grow after the contact?

    python examples/parameter_study.py [--runs 12] [--out docs/paper/study.csv]
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import sys
import time
from pathlib import Path

import numpy as np
import trunkrs
from trunkrs.analysis import noise_study, obstacle_noise_study

ROOT = Path(__file__).resolve().parents[1]
MASSES = (0.015, 0.03, 0.06)  # kg, total
DAMPINGS = (1e-3, 2.5e-3, 5e-3)  # N·m·s/rad
FRICTIONS = (1.0, 10.0)


def scene(path: Path, mass: float, damping: float, mu: float) -> trunkrs.Scenario:
    """The example scene with the chain's mass, damping and the contact friction replaced."""
    text = trunkrs.load_scenario(path).to_toml()
    text = text.replace("mass = 0.03\n", f"mass = {mass!r}\n")
    text = text.replace("damping = 0.005\n", f"damping = {damping!r}\n", 1)
    text = text.replace("friction = 1.0\n", f"friction = {mu!r}\n")
    return trunkrs.Scenario.from_toml(text, path.name)


def contact_slip(traj: trunkrs.Trajectory, obstacle: tuple[float, float, float]) -> float:
    """Median (over samples in contact) of the largest tangential speed, m/s, of the material
    points of the links at their closest points to the obstacle."""
    o = np.array(obstacle[:2])
    R = obstacle[2]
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
        q = p0 + s[:, None] * d
        rel = q - o
        dist = np.hypot(*rel.T)
        hit = dist < R
        n = rel / np.maximum(dist, 1e-12)[:, None]
        t = np.stack([-n[:, 1], n[:, 0]], axis=1)
        vq = vj[:, i] + s[:, None] * step_v[:, i]
        vt = np.abs(np.einsum("tk,tk->t", vq, t))
        worst = np.where(hit, np.maximum(worst, vt), worst)
        touching |= hit
    return float(np.median(worst[touching])) if touching.any() else float("nan")


def far_side(traj: trunkrs.Trajectory, obstacle: tuple[float, float, float]) -> bool:
    """Whether the tip's polar angle passes the obstacle's angle plus its angular half-width."""
    x, y, r = obstacle
    phi = np.unwrap(np.arctan2(traj.tip[:, 1], traj.tip[:, 0]))
    return bool(phi.max() > math.atan2(y, x) + math.asin(r / math.hypot(x, y)))


def main() -> int:
    """Run the grid and write the CSV."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=12)
    ap.add_argument("--out", default=str(ROOT / "docs" / "paper" / "study.csv"))
    ap.add_argument("--masses", default=",".join(map(str, MASSES)), help="total masses, kg")
    args = ap.parse_args()
    rows = []
    t0 = time.perf_counter()
    masses = [float(x) for x in args.masses.split(",")]
    for m, b, mu in itertools.product(masses, DAMPINGS, FRICTIONS):
        f1 = scene(ROOT / "examples" / "fig1.toml", m, b, mu)
        tr = trunkrs.simulate(f1)
        f2 = scene(ROOT / "examples" / "fig2.toml", m, b, mu)
        study = noise_study(f2, [10, 50], runs=args.runs, seed=0, progress=False)
        t10, t50 = study.table
        e50 = study.ensembles[1]
        obs = obstacle_noise_study(f2, 1.0, runs=args.runs, seed=0, progress=False)
        slip = contact_slip(tr, (0.0, 0.2, 0.05))
        row = {
            "mass_kg": m,
            "damping_Nms": b,
            "friction": mu,
            "fig1_far_side": far_side(tr, (0.0, 0.2, 0.05)),
            "fig1_slip_mps": round(slip, 5),
            "fig1_sticks": bool(slip < 5e-3),
            "fig2_contact_S": round(e50.contact_s, 3),
            "fig2_touched": int(e50.touched.sum()),
            "fig2_sd_before_cm": round(t50.sd_before_m * 100, 3),
            "fig2_sd_after_cm": round(t50.sd_after_m * 100, 3),
            "fig2_sd_falls": bool(t50.sd_after_m <= 0.7 * t50.sd_before_m),
            "table1_sd_max_10_cm": round(t10.sd_max_m * 100, 3),
            "table1_sd_max_50_cm": round(t50.sd_max_m * 100, 3),
            "fig3_growth": round(obs.growth, 3),
        }
        row["fig2_contact_near_0_3"] = bool(0.2 <= e50.contact_s <= 0.4)
        row["table1_sd_max_1_2_cm"] = bool(0.5 <= t10.sd_max_m * 100 and t50.sd_max_m * 100 <= 2.5)
        # A NaN growth (no run touched) is not a growth.
        row["fig3_spread_grows"] = bool(math.isfinite(obs.growth) and obs.growth > 1.0)
        checks = (
            "fig1_far_side",
            "fig1_sticks",
            "fig2_contact_near_0_3",
            "fig2_sd_falls",
            "table1_sd_max_1_2_cm",
            "fig3_spread_grows",
        )
        row["holds"] = sum(bool(row[c]) for c in checks)
        rows.append(row)
        print(
            f"m={m} b={b} mu={mu}: {row['holds']}/6 "
            + " ".join(f"{c}={row[c]}" for c in checks)
            + f" ({time.perf_counter() - t0:.0f} s)",
            file=sys.stderr,
            flush=True,
        )
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Figures of the MuJoCo validation (§4.2): both tip paths and their distance over time; the
ensemble with and without the obstacle and its spread."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trunkrs.analysis.mujoco_ensemble import EnsembleValidation  # noqa: E402
from trunkrs.analysis.mujoco_validate import Validation  # noqa: E402
from trunkrs.analysis.outputs import finish_figure  # noqa: E402


def plot_validation(v: Validation, obstacles: np.ndarray, path: str | Path) -> Path:
    """Left: the tip paths of trunkrs and MuJoCo with the obstacles; right: their distance (mm)
    against time, with trunkrs' first contact marked."""
    r = v.result
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.8), dpi=120)
    for x, y, rad in np.asarray(obstacles, dtype=float).reshape(-1, 3):
        ax.add_patch(plt.Circle((x, y), rad, color="tab:red", alpha=0.3, lw=0))
    ax.plot(*v.tip_trunkrs.T, color="tab:blue", lw=2.2, label="trunkrs")
    ax.plot(*v.tip_mujoco.T, color="tab:orange", lw=1.0, ls="--", label="MuJoCo")
    ax.plot([0], [0], "ks", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"tip paths (MuJoCo step {r.mujoco_timestep_s:.3g} s)", fontsize=10)
    dev = np.hypot(*(v.tip_trunkrs - v.tip_mujoco).T)
    bx.semilogy(v.t, np.maximum(dev, 1e-9) * 1e3, color="k", lw=1.2)
    if r.first_contact_s is not None:
        bx.axvline(r.first_contact_s, color="tab:red", ls=":", label="first contact (trunkrs)")
        bx.legend(fontsize=8)
    bx.set_xlabel("t [s]")
    bx.set_ylabel("tip distance [mm]")
    bx.grid(True, which="both", alpha=0.3)
    bx.set_title(
        f"max {r.max_tip_deviation_m * 1e3:.3g} mm, before contact "
        f"{r.max_tip_deviation_before_contact_m * 1e3:.3g} mm",
        fontsize=10,
    )
    return finish_figure(fig, path)


def plot_ensemble_validation(v: EnsembleValidation, path: str | Path) -> Path:
    """The §4.2 ensemble (paper Fig. 6): left, every tip path in trunkrs (solid) and MuJoCo
    (dashed), with the obstacle (blue) and without (grey); right, each group's spread (RMS distance
    of the tips from their mean, mm) against time, with the median first contact marked."""
    r = v.result
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.8), dpi=120)
    for x, y, rad in np.asarray(v.obstacles, dtype=float).reshape(-1, 3):
        ax.add_patch(plt.Circle((x, y), rad, color="tab:red", alpha=0.3, lw=0))
    colours = {"obstacle": "tab:blue", "free": "0.55"}
    for group, colour in colours.items():
        for i, tip in enumerate(v.tips[f"trunkrs {group}"]):
            label = f"trunkrs, {'with' if group == 'obstacle' else 'without'} obstacle"
            ax.plot(*tip.T, color=colour, lw=1.8, label=label if i == 0 else None)
        for i, tip in enumerate(v.tips[f"mujoco {group}"]):
            first = i == 0 and group == "obstacle"
            ax.plot(*tip.T, color="k", lw=0.7, ls="--", label="MuJoCo" if first else None)
    ax.plot([0], [0], "ks", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(
        f"{r.runs} + {r.runs} runs, ±{r.noise_pct:g} % torque and angle, μ = {r.friction:g}",
        fontsize=10,
    )
    styles = {"trunkrs": "-", "mujoco": "--"}
    for key, s in v.spreads.items():
        sim, group = key.split()
        bx.plot(
            v.t,
            s * 1e3,
            color=colours[group] if sim == "trunkrs" else "k",
            ls=styles[sim],
            lw=1.8 if sim == "trunkrs" else 0.9,
            label=f"{'trunkrs' if sim == 'trunkrs' else 'MuJoCo'}, "
            f"{'with' if group == 'obstacle' else 'without'} obstacle",
        )
    bx.axvline(r.contact_time_s, color="tab:red", ls=":", label="median first contact")
    bx.set_xlabel("t [s]")
    bx.set_ylabel("spread of the tip [mm]")
    bx.grid(True, alpha=0.3)
    bx.legend(fontsize=8, loc="upper left")
    dev = r.max_tip_deviation_m
    bx.set_title(
        f"trunkrs vs MuJoCo: ≤ {dev['obstacle'] * 1e3:.2g} mm with, "
        f"{dev['free'] * 1e3:.2g} mm without the obstacle",
        fontsize=10,
    )
    return finish_figure(fig, path)

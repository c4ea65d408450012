"""Figures of the robustness analyses (matplotlib, Agg): Fig. 2a/b/c of the noise study, Fig. 3a/b
of the obstacle-position noise and Fig. 11a/b of the interaction split. Every function writes one
PNG (atomically) and returns its path."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trunkrs.analysis.ensemble import Ensemble  # noqa: E402
from trunkrs.analysis.interaction import InteractionSplit  # noqa: E402
from trunkrs.analysis.outputs import finish_figure  # noqa: E402
from trunkrs.trajectory import Trajectory  # noqa: E402


def _obstacles(ax: plt.Axes, obstacles: np.ndarray, *, dashed: bool = False) -> None:
    for x, y, r in np.asarray(obstacles, dtype=float).reshape(-1, 3):
        if dashed:
            ax.add_patch(plt.Circle((x, y), r, fill=False, color="tab:red", ls="--", lw=0.6))
        else:
            ax.add_patch(plt.Circle((x, y), r, color="tab:red", alpha=0.35, lw=0))
            ax.add_patch(plt.Circle((x, y), r, fill=False, color="tab:red", lw=1.2))


def _snapshots(ax: plt.Axes, traj: Trajectory, count: int) -> None:
    joints = traj.joints
    idx = np.linspace(0, len(traj) - 1, max(2, count)).round().astype(int)
    for k, i in enumerate(idx, start=1):
        p = joints[i]
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:blue", lw=1.0, alpha=0.7)
        ax.annotate(str(k), p[-1], textcoords="offset points", xytext=(3, 3), fontsize=7)


def _finish(ax: plt.Axes, title: str) -> None:
    ax.plot([0], [0], "ks", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(title, fontsize=10)


def _contact_line(ax: plt.Axes, ens: Ensemble) -> None:
    if math.isfinite(ens.contact_s):
        ax.axvline(ens.contact_s, color="tab:red", ls=":", lw=1.2, label="median first contact")


def plot_cartesian(
    ens: Ensemble,
    obstacles: np.ndarray,
    path: str | Path,
    *,
    nominal: Trajectory | None = None,
    max_paths: int = 100,
    snapshots: int = 6,
    title: str | None = None,
) -> Path:
    """Fig. 2a / 3a: the tip paths of the ensemble (black), the nominal run's chain snapshots
    (blue), the obstacles; perturbed obstacle outlines dashed when the ensemble moved them."""
    fig, ax = plt.subplots(figsize=(6.0, 5.6), dpi=120)
    _obstacles(ax, obstacles)
    if ens.obstacles is not None:
        for layout in ens.obstacles[:max_paths]:
            _obstacles(ax, layout, dashed=True)
    if nominal is not None:
        _snapshots(ax, nominal, snapshots)
    for traj in ens.trajectories[:max_paths]:
        ax.plot(traj.tip[:, 0], traj.tip[:, 1], "-", color="black", lw=0.6, alpha=0.6)
    shown = min(max_paths, len(ens.trajectories))
    _finish(ax, title or f"{ens.label}: {shown} tip paths")
    return finish_figure(fig, path)


def plot_radius_envelope(ens: Ensemble, path: str | Path, *, title: str | None = None) -> Path:
    """Fig. 2b: the tip's distance from the base along S, mean and ±1 SD envelope."""
    env = ens.env
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    for r in env.r:
        ax.plot(env.S, r, color="0.6", lw=0.4, alpha=0.5)
    m, s = env.mean_r, env.sd_r
    ax.fill_between(env.S, m - s, m + s, color="tab:cyan", alpha=0.35, lw=0, label="±1 SD")
    ax.plot(env.S, m, color="tab:blue", lw=1.6, label="mean")
    _contact_line(ax, ens)
    ax.set_xlabel(_s_label(ens))
    ax.set_ylabel("r [m] (tip distance from the base)")
    ax.set_xlim(0, 1)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or f"{ens.label}: radius along S ({env.runs} runs)", fontsize=10)
    return finish_figure(fig, path)


def _s_label(ens: Ensemble) -> str:
    if ens.along == "time":
        return "S = t/T (normalised time)"
    return "S (normalised arc length of the tip path)"


SD_LABELS = {"r": "SD of the tip's radius r [cm]", "position": "SD of the tip position [cm]"}


def sd_title(ens: Ensemble, suffix: str = "") -> str:
    """A plot title naming the ensemble's quantity, e.g. "SD of the tip's radius r along S"."""
    what = "the tip's radius r" if ens.quantity == "r" else "the tip position"
    return f"SD of {what} along S{suffix}"


def plot_sd(ensembles: Sequence[Ensemble], path: str | Path, *, title: str | None = None) -> Path:
    """Fig. 2c / 3b: the SD along S of each ensemble's quantity (the tip's radius by default),
    one line per ensemble."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    for ens in ensembles:
        (line,) = ax.plot(ens.env.S, ens.sd * 100, lw=1.4, label=ens.label)
        if math.isfinite(ens.contact_s):
            ax.axvline(ens.contact_s, color=line.get_color(), ls=":", lw=1.0)
    ax.set_xlabel(_s_label(ensembles[0]) if ensembles else "S")
    ax.set_ylabel(SD_LABELS[ensembles[0].quantity] if ensembles else "SD [cm]")
    ax.set_xlim(0, 1)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, title="dotted: median first contact", title_fontsize=7)
    ax.set_title(title or "SD along S", fontsize=10)
    return finish_figure(fig, path)


def plot_interaction(
    split: InteractionSplit,
    obstacles: np.ndarray,
    cartesian_path: str | Path,
    polar_path: str | Path,
) -> tuple[Path, Path]:
    """Fig. 11a (Cartesian) and 11b (polar: tip angle from the base against its radius) of the
    runs that touched an obstacle (blue) and those that did not (red)."""
    groups = (
        (split.touched, "tab:blue", f"touched an obstacle ({len(split.touched)})"),
        (split.untouched, "tab:red", f"no contact ({len(split.untouched)})"),
    )
    fig, ax = plt.subplots(figsize=(6.0, 5.6), dpi=120)
    _obstacles(ax, obstacles)
    for trajs, color, label in groups:
        for k, traj in enumerate(trajs):
            ax.plot(*traj.tip.T, color=color, lw=0.7, alpha=0.7, label=label if k == 0 else None)
    _finish(ax, "Tip paths with and without obstacle contact")
    ax.legend(fontsize=8, loc="lower left")
    finish_figure(fig, cartesian_path)

    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    for trajs, color, label in groups:
        for k, traj in enumerate(trajs):
            phi = np.degrees(np.unwrap(np.arctan2(traj.tip[:, 1], traj.tip[:, 0])))
            r = np.hypot(*traj.tip.T)
            ax.plot(phi, r, color=color, lw=0.7, alpha=0.7, label=label if k == 0 else None)
    ax.set_xlabel("tip angle from the base [deg] (from +x)")
    ax.set_ylabel("tip radius [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Polar form: angle against radius", fontsize=10)
    finish_figure(fig, polar_path)
    return Path(cartesian_path), Path(polar_path)

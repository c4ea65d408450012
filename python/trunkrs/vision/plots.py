"""Plots of tracking results, written to image files (matplotlib, non-interactive backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunkrs.outputs import atomic_path
from trunkrs.vision.calibration import Calibration
from trunkrs.vision.video_track import TipTrajectory


def _figure(**kw):
    from matplotlib.figure import Figure  # no pyplot: no GUI backend, safe in threads/CI

    return Figure(**kw)


def plot_track(
    traj: TipTrajectory,
    out_path: str | Path,
    *,
    calib: Calibration | None = None,
    first_frame: np.ndarray | None = None,
    axis_length_m: float = 0.1,
) -> Path:
    """Draw the tracked tip path over the first video frame and save it to ``out_path``.

    The path is drawn in image pixels (breaks where the tip is missing); gated detections are
    marked with crosses. With ``calib``, the world axes (x red, y green, ``axis_length_m``
    long) are drawn at the origin so the frame convention can be checked at a glance.
    """
    frame = first_frame if first_frame is not None else traj.first_frame
    fig = _figure(figsize=(8, 6), dpi=120)
    ax = fig.add_subplot(1, 1, 1)
    if frame is not None:
        ax.imshow(frame[..., ::-1])  # BGR -> RGB
    u = np.where(traj.valid, traj.u_px, np.nan)
    v = np.where(traj.valid, traj.v_px, np.nan)
    ax.plot(u, v, "-", color="orange", lw=1.5, label="tip")
    if np.any(traj.valid):
        k = int(np.argmax(traj.valid))
        ax.plot(traj.u_px[k], traj.v_px[k], "o", color="orange", ms=6, mfc="none")
    gated = traj.status == "gated"
    if gated.any():
        ax.plot(traj.u_px[gated], traj.v_px[gated], "x", color="magenta", label="gated")
    if calib is not None:
        pts = calib.world_to_pixel(np.array([[0, 0], [axis_length_m, 0], [0, axis_length_m]]))
        for end, colour, name in ((pts[1], "red", "x"), (pts[2], "lime", "y")):
            ax.annotate(
                "", xy=end, xytext=pts[0], arrowprops={"arrowstyle": "->", "color": colour, "lw": 2}
            )
            ax.text(*end, name, color=colour, fontsize=11)
    n_missing = int(np.sum(traj.status == "missing"))
    ax.set_title(f"tracked tip: {len(traj)} frames, {n_missing} missing, {int(gated.sum())} gated")
    if frame is not None:
        ax.set_xlim(0, frame.shape[1])
        ax.set_ylim(frame.shape[0], 0)
    else:
        ax.invert_yaxis()
        ax.set_aspect("equal")
    ax.set_xlabel("u [px]")
    ax.set_ylabel("v [px]")
    ax.legend(loc="upper right")
    out = Path(out_path)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, bbox_inches="tight")
    return out


def _at_times(t: np.ndarray, xy: np.ndarray, when: np.ndarray) -> np.ndarray:
    """Linear interpolation of a path (N×2, NaN where missing) at the times ``when``."""
    ok = np.isfinite(t) & np.all(np.isfinite(xy), axis=1)
    if ok.sum() < 2:
        return np.full((len(when), 2), np.nan)
    t, xy = t[ok], xy[ok]
    out = np.column_stack([np.interp(when, t, xy[:, 0]), np.interp(when, t, xy[:, 1])])
    out[(when < t[0]) | (when > t[-1])] = np.nan
    return out


def plot_comparison(
    xy_exp_m: np.ndarray,
    xy_sim_m: np.ndarray,
    out_path: str | Path,
    *,
    target_xy_m: tuple[float, float] | None = None,
    obstacles: list[tuple[float, float, float]] | None = None,
    t_exp_s: np.ndarray | None = None,
    t_sim_s: np.ndarray | None = None,
    joints_sim_m: np.ndarray | None = None,
    mark_every_s: float = 0.1,
) -> Path:
    """World-frame plot of an experimental (orange) and simulated (black) tip path, as in the
    paper's Fig. 13, with the target and obstacles ``(x, y, radius)`` in metres.

    With the times of both (``t_exp_s`` already aligned to the simulation's clock, as
    :func:`~trunkrs.vision.compare.compare_trajectories`'s offset gives), both paths get a mark
    every ``mark_every_s`` seconds, labelled with the time and joined by a thin line: how far
    apart they are at equal time. With ``joints_sim_m`` (T×(N+1)×2, at ``t_sim_s``), the
    simulated chain is drawn at those times."""
    fig = _figure(figsize=(7, 7), dpi=120)
    ax = fig.add_subplot(1, 1, 1)
    from matplotlib.patches import Circle

    for x, y, r in obstacles or []:
        ax.add_patch(Circle((x, y), r, color="tab:red", alpha=0.5))
    e, s = np.asarray(xy_exp_m, dtype=float), np.asarray(xy_sim_m, dtype=float)
    marks = None
    if t_sim_s is not None:
        ts = np.asarray(t_sim_s, dtype=float)
        marks = np.arange(0.0, ts[-1] + 1e-9, mark_every_s)
        marks = marks[marks >= ts[0]]
    if marks is not None and joints_sim_m is not None:
        joints = np.asarray(joints_sim_m, dtype=float)
        for k, tm in enumerate(marks):
            i = int(np.clip(np.searchsorted(ts, tm), 0, len(ts) - 1))
            ax.plot(
                joints[i, :, 0],
                joints[i, :, 1],
                "-o",
                color="0.55",
                lw=1.0,
                ms=2,
                alpha=0.8,
                label="simulated chain" if k == 0 else None,
                zorder=1,
            )
    ax.plot(s[:, 0], s[:, 1], "-", color="black", lw=1.5, label="simulation", zorder=2)
    ax.plot(e[:, 0], e[:, 1], "-", color="tab:orange", lw=1.5, label="experiment", zorder=3)
    if marks is not None:
        ps = _at_times(ts, s, marks)
        ax.plot(ps[:, 0], ps[:, 1], "o", color="black", ms=4, zorder=4)
        label = f"every {mark_every_s:g} s (labelled)"
        if t_exp_s is not None:
            pe = _at_times(np.asarray(t_exp_s, dtype=float), e, marks)
            ax.plot(pe[:, 0], pe[:, 1], "o", color="tab:orange", mec="k", ms=4, zorder=4)
            for a, b in zip(ps, pe, strict=True):
                ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="0.3", lw=0.7, zorder=3)
            label = f"equal times, every {mark_every_s:g} s"
        ax.plot([], [], "o", color="black", ms=4, label=label)
        for tm, p in zip(marks, ps, strict=True):
            if np.all(np.isfinite(p)):
                ax.annotate(
                    f"{tm:.1f} s", p, textcoords="offset points", xytext=(5, 4), fontsize=7.5
                )
    if target_xy_m is not None:
        ax.plot(*target_xy_m, "*", color="gold", mec="k", ms=14, label="target", zorder=5)
    ax.plot(0, 0, "o", color="tab:green", label="origin")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    # Below the axes: inside, the legend covered the chain.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, fontsize=8, frameon=False)
    out = Path(out_path)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, bbox_inches="tight")
    return out

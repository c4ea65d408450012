"""Plots of tracking results, written to image files (matplotlib, non-interactive backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trunkrs.outputs import atomic_path
from trunkrs.vision.calibration import Calibration
from trunkrs.vision.tracking import TipTrajectory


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


def plot_comparison(
    xy_exp_m: np.ndarray,
    xy_sim_m: np.ndarray,
    out_path: str | Path,
    *,
    target_xy_m: tuple[float, float] | None = None,
    obstacles: list[tuple[float, float, float]] | None = None,
) -> Path:
    """World-frame plot of an experimental (orange) and simulated (black) tip path, as in the
    paper's Fig. 13, with the target and obstacles ``(x, y, radius)`` in metres."""
    fig = _figure(figsize=(6, 6), dpi=120)
    ax = fig.add_subplot(1, 1, 1)
    from matplotlib.patches import Circle

    for x, y, r in obstacles or []:
        ax.add_patch(Circle((x, y), r, color="tab:red", alpha=0.5))
    e, s = np.asarray(xy_exp_m), np.asarray(xy_sim_m)
    ax.plot(s[:, 0], s[:, 1], "-", color="black", lw=1.5, label="simulation")
    ax.plot(e[:, 0], e[:, 1], "-", color="tab:orange", lw=1.5, label="experiment")
    if target_xy_m is not None:
        ax.plot(*target_xy_m, "*", color="gold", mec="k", ms=14, label="target")
    ax.plot(0, 0, "o", color="tab:green", label="origin")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend()
    out = Path(out_path)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, bbox_inches="tight")
    return out

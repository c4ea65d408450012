"""Figures written to disk (matplotlib, Agg backend): chain snapshots numbered in time, the
obstacles and the tip path, like the paper's Fig. 1."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

from trunkrs.outputs import atomic_path

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trunkrs.errors import ScenarioError  # noqa: E402
from trunkrs.trajectory import Trajectory  # noqa: E402

#: Most chain poses one figure draws (more are unreadable and slow to render).
MAX_SNAPSHOTS = 200


def check_snapshots(snapshots: object) -> int:
    """``snapshots`` as an int in [1, MAX_SNAPSHOTS], else a ScenarioError naming it."""
    if isinstance(snapshots, bool) or not isinstance(snapshots, (int, np.integer)):
        raise ScenarioError(f"invalid value for `snapshots`: {snapshots!r} (must be an integer)")
    if not 1 <= snapshots <= MAX_SNAPSHOTS:
        raise ScenarioError(
            f"invalid value for `snapshots`: {snapshots} (must be between 1 and {MAX_SNAPSHOTS})"
        )
    return int(snapshots)


def plot_trajectory(
    traj: Trajectory,
    obstacles: np.ndarray | Sequence[Sequence[float]],
    path: str | Path,
    *,
    snapshots: int = 8,
    target: tuple[float, float] | None = None,
    title: str | None = None,
) -> Path:
    """Draw ``snapshots`` chain poses evenly spaced in time (numbered at their tips), the
    obstacles (x, y, radius in m) and the tip path; save a PNG at ``path`` and return it."""
    snapshots = check_snapshots(snapshots)
    path = Path(path)
    joints = traj.joints
    fig, ax = plt.subplots(figsize=(6.4, 6.0), dpi=120)
    for x, y, r in np.asarray(obstacles, dtype=float).reshape(-1, 3):
        ax.add_patch(plt.Circle((x, y), r, color="tab:red", alpha=0.35, lw=0))
        ax.add_patch(plt.Circle((x, y), r, fill=False, color="tab:red", lw=1.2))
    idx = np.linspace(0, len(traj) - 1, max(2, snapshots)).round().astype(int)
    for k, i in enumerate(idx, start=1):
        p = joints[i]
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:blue", lw=1.4, alpha=0.85)
        ax.plot(p[:, 0], p[:, 1], "o", color="tab:blue", ms=2.2)
        ax.annotate(str(k), p[-1], textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.plot(traj.tip[:, 0], traj.tip[:, 1], ".", color="tab:purple", ms=2.0, label="tip path")
    ax.plot([0], [0], "ks", ms=5, label="base (motor)")
    if target is not None:
        ax.plot([target[0]], [target[1]], "x", color="black", ms=9, mew=2, label="target")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    duration = float(traj.t[-1])
    ax.set_title(
        title or f"{traj.n_links}-link chain, {duration:.2f} s, snapshots numbered in time"
    )
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)
    return path

"""Figure of the MuJoCo validation (§4.2): both tip paths, and their distance over time."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trunkrs.analysis.mujoco_validate import Validation  # noqa: E402
from trunkrs.analysis.outputs import save_figure  # noqa: E402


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
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return Path(path)

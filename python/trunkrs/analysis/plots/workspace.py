"""Figure of the workspace comparison (Fig. 12): the flexible arm's tip workspace, the rigid arm's
swept area and the area only the flexible arm reaches, on one grid (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

from trunkrs.analysis.outputs import finish_figure  # noqa: E402
from trunkrs.analysis.workspace import WorkspaceResult  # noqa: E402


def plot_workspace(ws: WorkspaceResult, path: str | Path) -> Path:
    """Left: both workspaces (rigid grey, flexible blue, flexible only orange); right: the
    flexible-only cells alone. Areas in the titles."""
    code = np.zeros(ws.flexible.shape, dtype=int)
    code[ws.rigid] = 1
    code[ws.flexible & ws.rigid] = 2
    code[ws.flexible_only] = 3
    cmap = ListedColormap(["white", "0.82", "tab:blue", "tab:orange"])
    h = ws.grid.half
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 5.4), dpi=120)
    for ax, data in ((axes[0], code), (axes[1], np.where(code == 3, 3, 0))):
        ax.imshow(
            data,
            origin="lower",
            extent=(-h, h, -h, h),
            cmap=cmap,
            vmin=0,
            vmax=3,
            interpolation="nearest",
        )
        for x, y, r in ws.obstacles:
            ax.add_patch(plt.Circle((x, y), r, fill=False, color="tab:red", lw=1.4))
        ax.add_patch(plt.Circle((0, 0), ws.length_m, fill=False, color="k", lw=0.6, ls="--"))
        ax.plot([0], [0], "ks", ms=4)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    axes[0].set_title(
        f"flexible tip {ws.flexible_area_m2:.3f} m² (blue + orange), "
        f"rigid body {ws.rigid_area_m2:.3f} m² (grey + blue)",
        fontsize=9,
    )
    axes[1].set_title(
        f"only the flexible arm: {ws.flexible_only_area_m2 * 1e4:.0f} cm² "
        f"({ws.samples} motions, {ws.blocked} blocked starts)",
        fontsize=9,
    )
    return finish_figure(fig, path)

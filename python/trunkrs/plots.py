"""Figures written to disk (matplotlib, Agg backend): chain snapshots numbered in time, the
obstacles and the tip path, like the paper's Fig. 1."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib

from trunkrs.outputs import atomic_path

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trunkrs import limits  # noqa: E402
from trunkrs.errors import ScenarioError  # noqa: E402
from trunkrs.trajectory import Trajectory  # noqa: E402

#: Most chain poses one figure draws (more are unreadable and slow to render; trunkrs.limits).
MAX_SNAPSHOTS = limits.MAX_SNAPSHOTS


def check_snapshots(snapshots: object) -> int:
    """``snapshots`` as an int in [1, MAX_SNAPSHOTS], else a ScenarioError naming it."""
    if isinstance(snapshots, bool) or not isinstance(snapshots, (int, np.integer)):
        raise ScenarioError(f"invalid value for `snapshots`: {snapshots!r} (must be an integer)")
    if not 1 <= snapshots <= MAX_SNAPSHOTS:
        raise ScenarioError(
            f"invalid value for `snapshots`: {snapshots} (must be between 1 and {MAX_SNAPSHOTS})"
        )
    return int(snapshots)


def _contact_points(traj: Trajectory) -> list[tuple[float, np.ndarray, int]]:
    """(time s, contact point (x, y) m, link number from 1) of every located contact onset; the
    joint positions are interpolated linearly between output samples to the event's time."""
    out = []
    for e in traj.events:
        if e.kind != "onset":
            continue
        i = int(np.clip(np.searchsorted(traj.t, e.t), 1, len(traj) - 1))
        t0, t1 = traj.t[i - 1], traj.t[i]
        w = 0.0 if t1 <= t0 else float(np.clip((e.t - t0) / (t1 - t0), 0.0, 1.0))
        joints = (1 - w) * traj.joints[i - 1] + w * traj.joints[i]
        a, b = joints[e.link], joints[e.link + 1]
        out.append((float(e.t), a + e.s * (b - a), e.link + 1))
    return out


def _onset_label(onsets: list[tuple[float, np.ndarray, int]]) -> str:
    """Legend text of the contact onsets: their times, the first six."""
    if not onsets:
        return "contact onset (none)"
    times = ", ".join(f"{t:.3f}" for t, _xy, _link in onsets[:6])
    more = f" and {len(onsets) - 6} more" if len(onsets) > 6 else ""
    return f"contact onset at\n{times} s{more}"


def _draw_scene(
    ax: plt.Axes,
    traj: Trajectory,
    obstacles: np.ndarray,
    idx: np.ndarray,
    colours: np.ndarray,
    onsets: list[tuple[float, np.ndarray, int]],
    *,
    numbers: bool,
    target: tuple[float, float] | None,
) -> None:
    for x, y, r in obstacles:
        ax.add_patch(plt.Circle((x, y), r, color="tab:red", alpha=0.25, lw=0))
        ax.add_patch(plt.Circle((x, y), r, fill=False, color="tab:red", lw=1.2))
    ax.plot(traj.tip[:, 0], traj.tip[:, 1], "-", color="tab:purple", lw=1.0, alpha=0.7)
    for k, (i, c) in enumerate(zip(idx, colours, strict=True), start=1):
        p = traj.joints[i]
        ax.plot(p[:, 0], p[:, 1], "-", color=c, lw=1.5, alpha=0.9)
        ax.plot(p[1:, 0], p[1:, 1], "o", color=c, ms=2.4)
        if numbers:
            ax.annotate(
                str(k),
                p[-1],
                textcoords="offset points",
                xytext=(4, 3),
                fontsize=8,
                color=c,
                fontweight="bold",
            )
    for _t, xy, _link in onsets:
        ax.plot([xy[0]], [xy[1]], "*", color="black", mfc="gold", ms=11, mew=0.8, zorder=5)
    ax.plot([0], [0], "ks", ms=5, zorder=6)
    if target is not None:
        ax.plot([target[0]], [target[1]], "x", color="black", ms=9, mew=2)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)


def plot_trajectory(
    traj: Trajectory,
    obstacles: np.ndarray | Sequence[Sequence[float]],
    path: str | Path,
    *,
    snapshots: int = 8,
    target: tuple[float, float] | None = None,
    title: str | None = None,
) -> Path:
    """Draw ``snapshots`` chain poses evenly spaced in time, coloured by time and numbered at their
    tips (the legend gives each number's time), every contact onset as a star at its contact
    point with its time, the obstacles (x, y, radius in m) and the tip path; a second panel
    enlarges the base area, where the links near the motor overlap. Saves a PNG at ``path``."""
    snapshots = check_snapshots(snapshots)
    path = Path(path)
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    idx = np.linspace(0, len(traj) - 1, max(2, snapshots)).round().astype(int)
    cmap = plt.get_cmap("viridis")
    duration = float(traj.t[-1]) or 1.0
    colours = cmap(0.9 * traj.t[idx] / duration)
    onsets = _contact_points(traj)
    fig = plt.figure(figsize=(10.0, 6.0), dpi=110)
    grid = fig.add_gridspec(2, 2, width_ratios=(2.1, 1.0), height_ratios=(1.0, 1.0))
    ax = fig.add_subplot(grid[:, 0])
    _draw_scene(ax, traj, obstacles, idx, colours, onsets, numbers=True, target=target)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or f"{traj.n_links}-link chain, {float(traj.t[-1]):.2f} s")
    # The base area: links near the motor turn little and overlap; enlarge it.
    lengths = np.linalg.norm(np.diff(traj.joints[0], axis=0), axis=1)
    half = 0.2 * float(lengths.sum())
    zoom = fig.add_subplot(grid[0, 1])
    _draw_scene(zoom, traj, obstacles, idx, colours, onsets, numbers=False, target=target)
    zoom.set_xlim(-half, half)
    zoom.set_ylim(-half, half)
    zoom.set_title("base area, enlarged", fontsize=9)
    zoom.tick_params(labelsize=7)
    ax.add_patch(
        plt.Rectangle((-half, -half), 2 * half, 2 * half, fill=False, ls="--", lw=0.8, color="0.4")
    )
    # Legend panel: what each number means, then the symbols.
    key = fig.add_subplot(grid[1, 1])
    key.axis("off")
    handles = []
    from matplotlib.lines import Line2D

    if len(idx) <= 12:
        handles += [
            Line2D([], [], color=c, lw=2, label=f"{k}: t = {traj.t[i]:.3f} s")
            for k, (i, c) in enumerate(zip(idx, colours, strict=True), start=1)
        ]
    else:
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, duration / 0.9))
        fig.colorbar(sm, ax=key, orientation="horizontal", fraction=0.3, label="snapshot time [s]")
    handles += [
        Line2D([], [], color="tab:purple", lw=1, label="tip path"),
        Line2D(
            [],
            [],
            marker="*",
            color="black",
            mfc="gold",
            ms=10,
            ls="",
            label=_onset_label(onsets),
        ),
        Line2D([], [], marker="s", color="black", ms=5, ls="", label="base (motor)"),
    ]
    if target is not None:
        handles.append(
            Line2D([], [], marker="x", color="black", ms=8, mew=2, ls="", label="target")
        )
    key.legend(
        handles=handles,
        loc="upper left",
        fontsize=8,
        frameon=False,
        title="snapshots, numbered in time",
        title_fontsize=8,
        ncol=2 if len(handles) > 9 else 1,
    )
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)
    return path


#: Most frames one animation renders (about a minute of GIF at 30 frames/s; trunkrs.limits).
MAX_FRAMES = limits.MAX_ANIMATION_FRAMES


def animation_writer(path: str | Path, fps: float) -> object:
    """The matplotlib writer for ``path``'s suffix: Pillow for ``.gif`` (no system binary),
    ffmpeg for ``.mp4``. Raises ScenarioError naming the path when the suffix is neither or
    ffmpeg is missing, so that nothing is computed first."""
    from matplotlib import animation

    suffix = Path(path).suffix.lower()
    if suffix == ".gif":
        return animation.PillowWriter(fps=fps)
    if suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise ScenarioError(
                f"invalid value for `--out`: {str(path)!r}: an .mp4 needs the ffmpeg program, "
                "which is not installed (e.g. `apt-get install ffmpeg`); a .gif needs nothing"
            )
        return animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    raise ScenarioError(f"invalid value for `--out`: {str(path)!r} (must end in .gif or .mp4)")


def animate_trajectory(
    t: np.ndarray,
    joints: np.ndarray,
    obstacles: np.ndarray | Sequence[Sequence[float]],
    path: str | Path,
    *,
    n_contacts: np.ndarray | None = None,
    fps: float = 30.0,
    speed: float = 0.25,
    dpi: int = 90,
    target: tuple[float, float] | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> Path:
    """Write the chain in motion as a GIF (Pillow) or an MP4 (ffmpeg), chosen by ``path``'s
    suffix: the chain (red while in contact, from ``n_contacts``), the obstacles (x, y, radius
    in m), the tip path so far and the time. ``t`` (T,) s and ``joints`` (T, N+1, 2) m are
    sampled at ``fps`` frames per second of video, ``speed`` seconds of motion per second of
    video (0.25: four times slower than real time). ``progress(done, total)`` is called after
    each frame. The file appears only when complete."""
    t = np.asarray(t, dtype=float)
    joints = np.asarray(joints, dtype=float)
    if not (np.isfinite(fps) and fps > 0):
        raise ScenarioError(f"invalid value for `fps`: {fps!r} (must be > 0)")
    if not (np.isfinite(speed) and speed > 0):
        raise ScenarioError(f"invalid value for `speed`: {speed!r} (must be > 0)")
    dpi = limits.check_count("dpi", dpi, 10, limits.MAX_DPI, ScenarioError)
    count = float(np.floor((t[-1] - t[0]) / speed * fps)) + 1.0  # a float: may be 1e300
    if not count <= MAX_FRAMES:
        raise ScenarioError(
            f"invalid values for `fps` and `speed`: {count:.4g} frames (more than {MAX_FRAMES}); "
            "lower fps or raise speed"
        )
    frames = int(count)
    writer = animation_writer(path, fps)
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    when = t[0] + np.arange(frames) * speed / fps
    idx = np.clip(np.searchsorted(t, when), 0, len(t) - 1)
    pts = np.concatenate(
        [
            joints.reshape(-1, 2),
            obstacles[:, :2] + obstacles[:, 2:3],
            obstacles[:, :2] - obstacles[:, 2:3],
        ]
    )
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * float((hi - lo).max())
    fig, ax = plt.subplots(figsize=(6.0, 6.0), dpi=dpi)
    for x, y, r in obstacles:
        ax.add_patch(plt.Circle((x, y), r, color="tab:red", alpha=0.3, lw=0))
        ax.add_patch(plt.Circle((x, y), r, fill=False, color="tab:red", lw=1.2))
    ax.plot([0], [0], "ks", ms=6)
    if target is not None:
        ax.plot([target[0]], [target[1]], "x", color="black", ms=9, mew=2)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    (trail,) = ax.plot([], [], "-", color="tab:purple", lw=1.0, alpha=0.8)
    (chain,) = ax.plot([], [], "-o", color="tab:blue", lw=2.0, ms=3.5)
    label = ax.set_title(" ", fontsize=10)  # the time, above the axes: it never covers the chain
    fig.tight_layout()
    with atomic_path(path) as tmp, writer.saving(fig, str(tmp), dpi):
        for k, i in enumerate(idx):
            p = joints[i]
            chain.set_data(p[:, 0], p[:, 1])
            touching = n_contacts is not None and n_contacts[i] > 0
            chain.set_color("tab:red" if touching else "tab:blue")
            trail.set_data(joints[: i + 1, -1, 0], joints[: i + 1, -1, 1])
            label.set_text(f"t = {t[i]:.3f} s" + ("   in contact" if touching else ""))
            writer.grab_frame()
            if progress is not None:
                progress(k + 1, frames)
    plt.close(fig)
    return Path(path)

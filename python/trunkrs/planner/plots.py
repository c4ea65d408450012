"""Plots of planning results (matplotlib, Agg backend, written to files).

- :func:`plot_plan`: snapshots of the planned motion with the target and obstacles (like the
  paper's Fig. 4b) next to the GA's convergence curve (:func:`draw_convergence`: screening and
  verified costs, each named).
- :func:`plot_cost_map`: the Fig. 4a heat map of the minimum tip–target distance over (start
  angle, torque), with the GA's solution marked.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from trunkrs import _core
from trunkrs.outputs import atomic_path
from trunkrs.planner.api import CostMap, PlanResult, _as_scenario

__all__ = ["draw_convergence", "plot_cost_map", "plot_plan", "simulate_plan"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def simulate_plan(scenario: Any, result: PlanResult) -> dict[str, Any]:
    """Simulate the planned motion; returns the core's trajectory dict (t, theta, tip, ...)."""
    sc = _as_scenario(scenario)
    if result.kind == "obstacles":
        return _core.simulate(sc, obstacles=np.ascontiguousarray(result.obstacles))
    obstacles = None if result.obstacles is None else np.ascontiguousarray(result.obstacles)
    return _core.simulate(sc, torque=result.torque, angle=result.angle, obstacles=obstacles)


def _draw_scene(
    ax, obstacles: np.ndarray, target: dict[str, Any], plt, roles: list[dict[str, bool]]
) -> None:
    """Obstacles coloured by role (fixed red, placed orange, gate grey hatched) and the target."""
    seen = set()
    for i, (x, y, r) in enumerate(obstacles):
        role = roles[i] if i < len(roles) else {}
        kind = "placed" if role.get("movable") else "gate" if role.get("avoid") else "fixed"
        style = {
            "fixed": {"color": "tab:red", "alpha": 0.6, "lw": 0},
            "placed": {"color": "tab:orange", "alpha": 0.8, "lw": 0},
            "gate": {"fc": "0.85", "ec": "0.3", "hatch": "///", "lw": 1},
        }[kind]
        label = None if kind in seen else f"{kind} obstacle"
        seen.add(kind)
        ax.add_patch(plt.Circle((x, y), r, label=label, **style))
    ax.plot(target["x"], target["y"], marker="x", color="k", ms=10, mew=2, label="target")
    ax.plot(0.0, 0.0, marker="o", color="tab:green", ms=6, label="base")


def _gate_box(
    obstacles: np.ndarray, roles: list[dict[str, bool]]
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """x and y limits (m) of a square around the gate obstacles (``avoid = true``) and the gap
    between them, with a margin of one gate radius; None without gates."""
    gates = [o for o, r in zip(obstacles, roles, strict=False) if r.get("avoid")]
    if not gates:
        return None
    g = np.asarray(gates, dtype=float)
    lo = (g[:, :2] - g[:, 2:3]).min(axis=0)
    hi = (g[:, :2] + g[:, 2:3]).max(axis=0)
    margin = float(g[:, 2].max())
    centre = (lo + hi) / 2
    half = float((hi - lo).max()) / 2 + margin
    return (centre[0] - half, centre[0] + half), (centre[1] - half, centre[1] + half)


def _unit(v: Any) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = float(np.hypot(*v))
    return v / n if n > 0 else v


def _draw_directions(ax, traj: dict[str, Any], lengths: np.ndarray, result: PlanResult) -> None:
    """Arrows for the desired (at the target, dashed) and achieved (at the closest tip, solid)
    velocity direction (purple) and last-link orientation (green); all of length 3 cm."""
    tg = result.target
    t = np.asarray(traj["t"])
    k = int(np.clip(np.searchsorted(t, result.t_closest), 0, len(t) - 1))
    theta = np.asarray(traj["theta"])[k]
    omega = np.asarray(traj["omega"])[k]
    vel = np.array(
        [-np.sum(lengths * omega * np.sin(theta)), np.sum(lengths * omega * np.cos(theta))]
    )
    ori = np.array([np.cos(theta[-1]), np.sin(theta[-1])])
    scale = 0.03
    for key, got, color in (("velocity", vel, "tab:purple"), ("orientation", ori, "tab:green")):
        if tg.get(key) is None:
            continue
        want = _unit(tg[key]) * scale
        ax.annotate(
            "",
            xy=(tg["x"] + want[0], tg["y"] + want[1]),
            xytext=(tg["x"], tg["y"]),
            arrowprops={"arrowstyle": "->", "color": color, "ls": "--", "lw": 1.5},
        )
        g = _unit(got) * scale
        tip = result.tip_closest
        ax.annotate(
            "",
            xy=(tip[0] + g[0], tip[1] + g[1]),
            xytext=tip,
            arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5},
        )
        ax.plot([], [], color=color, label=f"{key}: wanted (dashed) / got")


def plot_plan(
    scenario: Any,
    result: PlanResult,
    path: str | Path,
    *,
    snapshots: int = 8,
    title: str | None = None,
) -> Path:
    """Chain snapshots of the planned motion (with the tip path, obstacles and target) and the
    convergence curve (:func:`draw_convergence`: the GA's screening costs per generation and the
    verified ones). Returns the written path."""
    plt = _pyplot()
    sc = _as_scenario(scenario)
    lengths = np.asarray(sc.link_lengths, dtype=float)
    traj = simulate_plan(sc, result)
    t = np.asarray(traj["t"])
    tip = np.asarray(traj["tip"])
    joints = _core.joint_positions(
        np.ascontiguousarray(lengths, dtype=float),
        np.ascontiguousarray(traj["theta"], dtype=float),
    )
    if result.obstacles is not None:
        obstacles = np.asarray(result.obstacles).reshape(-1, 3)
        roles = result.obstacle_roles or []
    else:
        obstacles = np.asarray(sc.obstacles, dtype=float).reshape(-1, 3)
        roles = list(sc.obstacle_roles)

    gates = _gate_box(obstacles, roles)
    fig = plt.figure(figsize=(12, 6.5 if gates is not None else 5.8))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.1, 1.0))
    ax = fig.add_subplot(grid[:, 0])
    if gates is not None:
        axz = fig.add_subplot(grid[0, 1])
        axc = fig.add_subplot(grid[1, 1])
    else:
        axz, axc = None, fig.add_subplot(grid[:, 1])
    # Snapshots: evenly spaced up to the closest approach, plus the closest approach itself.
    t_end = result.t_closest if result.t_closest is not None else t[-1]
    k_end = int(np.searchsorted(t, t_end))
    k_end = min(max(k_end, 1), len(t) - 1)
    picks = np.unique(np.linspace(0, k_end, max(2, snapshots)).round().astype(int))
    cmap = plt.get_cmap("Blues")
    for axis in (ax, axz):
        if axis is None:
            continue
        _draw_scene(axis, obstacles, result.target, plt, roles)
        for i, k in enumerate(picks):
            shade = cmap(0.35 + 0.65 * i / max(1, len(picks) - 1))
            axis.plot(joints[k, :, 0], joints[k, :, 1], "-o", color=shade, ms=2.5, lw=1.5)
            if axis is ax:
                axis.annotate(f"{t[k]:.2f}s", joints[k, -1], fontsize=7, color=shade)
        axis.plot(tip[:, 0], tip[:, 1], ".", color="tab:purple", ms=1.5, label="tip path")
        if result.tip_closest is not None:
            axis.plot(*result.tip_closest, "o", mfc="none", mec="tab:orange", ms=9, label="closest")
            _draw_directions(axis, traj, lengths, result)
        axis.set_aspect("equal")
        axis.grid(True, alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if axz is not None:
        (x0, x1), (y0, y1) = gates
        axz.set_xlim(x0, x1)
        axz.set_ylim(y0, y1)
        axz.set_title("the gates, enlarged", fontsize=9)
        axz.tick_params(labelsize=7)
        ax.add_patch(
            plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls="--", lw=0.8, color="0.4")
        )
    # Below the scene, not on it: inside the axes the legend hid parts of the chain.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8, frameon=False)
    var = ", ".join(f"{k} = {v:.4g}" for k, v in result.variables.items())
    dist = "n/a" if result.distance is None else f"{result.distance * 1e3:.2f} mm"
    for name, a in (("velocity", result.velocity_angle), ("orientation", result.orientation_angle)):
        if a is not None:
            dist += f", {name} {np.degrees(a):.1f}°"
    if len(var) > 90:  # many variables (placed obstacles): the summary says them all
        var = ", ".join(f"{k} = {v:.4g}" for k, v in list(result.variables.items())[:2]) + ", ..."
    ax.set_title(title or f"{var}\nmin distance {dist}", fontsize=9)

    draw_convergence(axc, result, sc)
    fig.tight_layout()
    out = Path(path)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight")  # keeps the legend below the scene
    plt.close(fig)
    return out


def draw_convergence(ax: Any, result: PlanResult, scenario: Any = None) -> None:
    """The GA's convergence on ``ax``, each curve named for the simulations behind it: the
    best and mean cost per generation from the GA's **screening** simulations (its tolerances
    and contact model), the costs the good-enough stop **verified** with the scenario's own
    ``[sim]`` tolerances and ``[contact]`` model, and the reported plan's verified cost."""
    sc = None if scenario is None else _as_scenario(scenario)
    screening = "screening"
    if result.screen_rtol is not None:
        screening += f", rtol {result.screen_rtol:g}"
    if result.screen_contact_model is not None:
        screening += f", {result.screen_contact_model}"
    verified = "verified"
    if sc is not None:
        verified += f", rtol {sc.sim['solver']['rtol']:g}, {sc.contact['model']}"
    gens = np.arange(len(result.best_history))
    ax.semilogy(
        gens, result.best_history, "-", color="tab:blue", label=f"GA best so far ({screening})"
    )
    ax.semilogy(
        gens,
        result.mean_history,
        "-",
        color="tab:gray",
        alpha=0.7,
        label=f"GA mean ({screening})",
    )
    checked = result.verified_history
    if checked is not None and np.isfinite(checked).any():
        ax.semilogy(
            gens,
            checked,
            "s",
            mfc="none",
            mec="tab:green",
            ms=6,
            label="best, verified by the goal check",
        )
    if result.cost is not None and result.cost > 0:
        ax.semilogy(
            [result.generations],
            [result.cost],
            "*",
            color="tab:red",
            ms=11,
            label=f"reported plan ({verified}): {result.cost * 1e3:.3g} mm",
        )
    ax.set_xlabel("generation")
    ax.set_ylabel("cost [m]: GA screening (lines), verified (markers)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(
        f"{result.generations} generations, {result.evaluations} simulations, "
        f"stop: {result.stop_reason}",
        fontsize=9,
    )


def plot_cost_map(
    cmap: CostMap,
    path: str | Path,
    *,
    result: PlanResult | None = None,
    min_abs_torque: float | None = None,
    title: str | None = None,
) -> Path:
    """Heat map of the minimum distance over (start angle, torque); the GA solution (if given)
    is marked, and the forbidden torque band |τ| < ``min_abs_torque`` hatched."""
    plt = _pyplot()
    from matplotlib.colors import LogNorm

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    d = np.ma.masked_invalid(cmap.distance)
    positive = d.compressed()
    positive = positive[positive > 0]
    norm = None
    if positive.size:
        norm = LogNorm(vmin=max(positive.min(), 1e-4), vmax=max(positive.max(), 1e-3))
    mesh = ax.pcolormesh(
        cmap.angles, cmap.torques, d, shading="nearest", cmap="coolwarm", norm=norm
    )
    fig.colorbar(mesh, ax=ax, label="minimum distance to target [m]")
    # Grid points without a value (NaN) are not drawn: the grey background shows through.
    ax.set_facecolor("0.75")
    if cmap.blocked or cmap.failed or np.isnan(cmap.distance).any():
        what = f"blocked: start pose inside an obstacle ({cmap.blocked} points)"
        if cmap.failed:
            what += f"; failed ({cmap.failed})"
        ax.fill_between([], [], [], facecolor="0.75", edgecolor="0.5", label=what)
    if min_abs_torque:
        ax.axhspan(
            -min_abs_torque,
            min_abs_torque,
            facecolor="none",
            hatch="//",
            edgecolor="0.4",
            lw=0,
            label=f"|τ| < {min_abs_torque:g} N·m",
        )
    if result is not None and result.angle is not None:
        ax.plot(
            result.angle,
            result.torque,
            marker="*",
            color="gold",
            mec="k",
            ms=16,
            label=f"GA: ({result.torque:.4f} N·m, {result.angle:.4f} rad)",
        )
    ax.set_xlabel("initial angle [rad]")
    ax.set_ylabel("torque [N·m]")
    ax.set_title(
        title or f"minimum distance ({cmap.blocked} blocked, {cmap.failed} failed)", fontsize=9
    )
    if ax.get_legend_handles_labels()[0]:
        # Below the axes: inside, it hid the GA's star and the low basin it sits in.
        fig.legend(loc="lower center", ncol=2, fontsize=8, frameon=False)
        fig.tight_layout(rect=(0.0, 0.06, 1.0, 1.0))
    else:
        fig.tight_layout()
    out = Path(path)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)
    return out

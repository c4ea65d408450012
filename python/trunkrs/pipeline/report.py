"""The compare/report step: planned motion against the tracked one (paper §5.2, Fig. 13).

Reads the run folder's artefacts only — the scenario the plan used, ``plan.json``, the tracked
``track.csv`` and the manifest's step times — so the report is the same whenever it is rewritten
(``trunkrs report RUN_DIR``). The simulated path is the planned torque and angle simulated with
the planner's model; it is aligned with the tracked path at the start of motion
(:func:`trunkrs.vision.compare.compare_trajectories`) and both are compared over the planned
duration."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trunkrs.pipeline.execute import read_plan
from trunkrs.pipeline.rundir import RunFolder, atomic_path, atomic_write_text
from trunkrs.simulation import load_scenario, simulate
from trunkrs.vision.compare import Comparison, compare_trajectories
from trunkrs.vision.plots import plot_comparison
from trunkrs.vision.video_track import TipTrajectory

REPORT = "report.md"
FIGURE = "fig13.png"


@dataclass(frozen=True)
class Report:
    """The numbers of a report (metres, seconds)."""

    comparison: Comparison
    planned_distance_m: float
    tracked_fraction: float
    markdown: str


def _mm(x: float | None) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x * 1e3:.1f} mm"


def write_report(run: RunFolder, steps: tuple[str, ...]) -> Report:
    """Compare and write ``report.md`` and ``fig13.png`` into the run folder."""
    scenario_name = run.step_info("plan").get("scenario", "scenario.toml")
    sc = load_scenario(run.path(scenario_name))
    plan = read_plan(run.path("plan.json"))
    _check_plan(plan, run.path("plan.json"))
    sim = simulate(sc, torque=plan["torque"], angle=plan["angle"])
    tip = TipTrajectory.from_csv(run.path("track.csv"))
    target = tuple(plan["target"][k] for k in ("x", "y"))
    cmp = compare_trajectories(tip.time_s, tip.xy_m, sim.t, sim.tip, target_xy_m=target)
    obstacles = [tuple(float(v) for v in o) for o in sc.obstacles]
    te = tip.time_s + cmp.time_offset_s
    window = (te >= sim.t[0]) & (te <= sim.t[-1])
    with atomic_path(run.path(FIGURE)) as tmp:
        plot_comparison(
            tip.xy_m[window],
            sim.tip,
            tmp,
            target_xy_m=target,
            obstacles=obstacles,
            t_exp_s=te[window],
            t_sim_s=sim.t,
            joints_sim_m=sim.joints,
        )
    planned = float((plan.get("closest") or {}).get("distance", math.nan))
    ok = float(np.mean(tip.valid)) if len(tip) else 0.0
    assert cmp.closest_exp is not None and cmp.closest_sim is not None
    lines = [
        "# Pick-up report",
        "",
        f"Run folder: `{run.root.name}` ({run.settings.get('mode', '?')}).",
        "",
        f"closest approach: {cmp.closest_exp.distance_m * 1e3:.1f} mm",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| planned closest approach (planner's model) | {_mm(planned)} |",
        f"| achieved closest approach (tracked tip) | {_mm(cmp.closest_exp.distance_m)} "
        f"at t = {cmp.closest_exp.time_s:.3f} s |",
        f"| RMS deviation at equal arc length S | {_mm(cmp.rms_arclength_m)} |",
        f"| RMS deviation at equal time | {_mm(cmp.rms_time_m)} |",
        f"| time offset (track → simulation) | {cmp.time_offset_s * 1e3:.1f} ms |",
        f"| planned torque, start angle | {plan['torque']:.5f} N·m, {plan['angle']:.4f} rad |",
        f"| target | ({target[0]:.4f}, {target[1]:.4f}) m |",
        f"| tracked frames | {int(np.sum(tip.valid))}/{len(tip)} ({ok * 100:.0f} %) |",
        "",
        "## Steps",
        "",
        "| step | wall time |",
        "|---|---|",
    ]
    for step in steps:
        info = run.step_info(step)
        if step == "report" or not info.get("done"):
            continue
        lines.append(f"| {step} | {info.get('seconds', float('nan')):.2f} s |")
    twin = run.settings.get("twin")
    if twin:
        lines += [
            "",
            "## Digital twin",
            "",
            "The twin's own parameters (the planner used the scenario's):",
            "",
            f"- joint damping {twin['damping_nm_s_per_rad']:g} N·m·s/rad, friction "
            f"{twin['friction']:g}, obstacle offset ({twin['obstacle_error_m'][0]:g}, "
            f"{twin['obstacle_error_m'][1]:g}) m",
            f"- camera {twin['fps']:g} Hz, noise {twin['noise']:g} grey levels, blur "
            f"{twin['blur']:g} px",
        ]
    lines += ["", f"![simulated and tracked tip paths]({FIGURE})", ""]
    text = "\n".join(lines)
    atomic_write_text(run.path(REPORT), text)
    return Report(cmp, planned, ok, text)


def _check_plan(plan: object, path: object) -> None:
    """The fields of ``plan.json`` the report reads, with their types."""
    from trunkrs.pipeline.errors import PipelineError

    def number(v: object) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    ok = (
        isinstance(plan, dict)
        and number(plan.get("torque"))
        and number(plan.get("angle"))
        and isinstance(plan.get("target"), dict)
        and all(number(plan["target"].get(k)) for k in ("x", "y"))
    )
    if not ok:
        raise PipelineError(
            f"{str(path)!r} is not a plan of a pick-up (needs finite torque, angle and target x, y)"
        )


__all__ = ["FIGURE", "REPORT", "Report", "write_report"]

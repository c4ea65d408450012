"""Simulator benchmarks: one run prints a markdown report and writes benchmarks/results_simulate.md.
Every ratio compares numbers measured in this same run; every speed comes with its tip error
against a converged reference (trunkrs Radau5 at rtol 1e-9, atol 1e-11). Wall times are medians
per simulation; CPU time (``time.process_time``, the whole process) is printed next to them
because the machine may be shared (CPU ≪ wall means the process waited for a core).

    python benchmarks/simulate_speed.py [--quick] [--no-diffsol] [-q]

Sections (docs/benchmarks.md explains each baseline and why it is fair):
1. Fig. 1 scene, 0.5 s: convergence study (tip error, wall, CPU and solver counters for rtol
   1e-2 … 1e-7) and the fastest tolerance at ≤ 0.1 mm; 1b. the same scene with the rigid
   contact model (`contact.model = "rigid"`), its error taken against the penalty reference.
2. Free 10-link chain, 0.5 s: trunkrs against a plain vectorised NumPy/SciPy
   ``solve_ivp(Radau, rtol=1e-6)`` of the same equations (benchmarks/scipy_chain.py) and against
   MuJoCo, each at equal tip accuracy.
3. Resting contact (examples/resting.toml), 20 s and 60 s: steps, steps per simulated second in
   the last 10 s, mean step per time window.
4. Scaling of the free chain in N (10 … 200 links, 0.2 s) and the log-log exponent.
5. Batch: Python ``simulate_batch`` against the same batch timed inside Rust, 1 and 2 threads.
6. diffsol (a Rust crate) against trunkrs-core on the free chain: the output of
   benchmarks/diffsol_compare (skipped with --no-diffsol or without cargo).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import trunkrs
from bench_common import (
    EXAMPLES,
    ROOT,
    check_writable,
    max_tip_error,
    missing_stats_note,
    reference,
    stat,
    timed,
    with_sim_keys,
    write_atomic,
)
from trunkrs import _core

OUT = ROOT / "benchmarks" / "results_simulate.md"
TIP_TOL_M = 1e-4
"""The accuracy target of every headline speed: 0.1 mm largest tip error."""
EQUAL_WITHIN = 1.05
"""Two tip errors count as equal when the baseline's is at most 5 % above trunkrs'."""

ANGLE = -0.2618
TORQUE = 0.085

_quiet = False


def progress(msg: str) -> None:
    """A progress line on stderr (silenced by -q)."""
    if not _quiet:
        print(f"[simulate_speed {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def ms(x: float) -> str:
    """Seconds as milliseconds text with 3 significant digits."""
    return "–" if not math.isfinite(x) else f"{x * 1e3:.3g} ms"


def mm(x: float) -> str:
    """Metres as millimetres text."""
    return "–" if not math.isfinite(x) else f"{x * 1e3:.2e} mm"


def try_simulate(sc: trunkrs.Scenario) -> tuple[Any, str | None]:
    """(trajectory, None) or (None, the error's text) for a run the solver may refuse."""
    try:
        return trunkrs.simulate(sc), None
    except trunkrs.TrunkrsError as e:  # a typed solver failure is a result here
        return None, f"{type(e).__name__}: {e}"


# ---------------------------------------------------------------- 1. Fig. 1 convergence study


@functools.cache
def fig1_reference() -> np.ndarray:
    """The converged penalty-law tip path of Fig. 1 (shared by sections 1 and 1b)."""
    progress("Fig. 1: converged reference (radau5, rtol 1e-9)")
    return reference(trunkrs.load_scenario(EXAMPLES / "fig1.toml")).tip


def _tolerance_sweep(
    label: str,
    sc: trunkrs.Scenario,
    ref: np.ndarray,
    rtols: Sequence[float],
    cols: Sequence[str],
    quick: bool,
) -> tuple[list[str], list[tuple[float, float]], tuple[float, float, float, float] | None, Any]:
    """:func:`trunkrs_sweep` of ``sc`` as table rows (rtol, error, wall, CPU, steps, then the
    counters ``cols``), with the (error, wall) points, the cheapest run within 0.1 mm as
    (rtol, error, wall, CPU), and the last run's counters."""
    progress(f"{label}: rtol {rtols[0]:.0e} … {rtols[-1]:.0e}")
    runs = trunkrs_sweep(sc, ref, rtols, quick)
    rows: list[str] = []
    for r in runs:
        if "failed" in r:
            rows.append(f"| {r['rtol']:.0e} | failed: {r['failed']} |" + " |" * (3 + len(cols)))
            continue
        st = r["stats"]
        rows.append(
            f"| {r['rtol']:.0e} | {mm(r['err'])} | {ms(r['wall'])} | {ms(r['cpu'])} | "
            f"{stat(st, 'steps')} | " + " | ".join(stat(st, c) for c in cols) + " |"
        )
    done = [r for r in runs if "failed" not in r]
    b = cheapest(runs, TIP_TOL_M)
    best = (b["rtol"], b["err"], b["wall"], b["cpu"]) if b else None
    last_stats = done[-1]["stats"] if done else {}
    return rows, [(r["err"], r["wall"]) for r in done], best, last_stats


def _cheapest_text(best: tuple[float, float, float, float]) -> str:
    """``rtol …: … wall (… CPU), tip error …`` of a sweep's cheapest run, ``best`` = (rtol,
    tip error m, wall s, CPU s)."""
    return f"rtol {best[0]:.0e}: {ms(best[2])} wall ({ms(best[3])} CPU), tip error {mm(best[1])}"


def fig1(quick: bool) -> tuple[list[str], dict[str, Any]]:
    """Convergence study of the Fig. 1 scene."""
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml")
    ref = fig1_reference()
    cols = (
        "steps_free",
        "steps_contact",
        "rejected_error",
        "rejected_newton",
        "rhs_evaluations",
        "factorizations",
        "newton_iterations",
        "restarts",
    )
    out = [
        "| rtol (atol = rtol·1e-2) | max tip error | wall | CPU | steps | "
        + " | ".join(cols)
        + " |",
        "|---" * (5 + len(cols)) + "|",
    ]
    rows, points, best, last_stats = _tolerance_sweep(
        "Fig. 1", sc, ref, (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7), cols, quick
    )
    out += rows
    out += missing_stats_note(last_stats)
    out.append("")
    headline: dict[str, Any] = {"plot_fig1": points}
    if best:
        out.append(
            f"Cheapest (by CPU time) at ≤ 0.1 mm: **{_cheapest_text(best)}** (target ≤ 1 ms)."
        )
        headline["fig1"] = best
    else:
        out.append("No tolerance in the sweep reached ≤ 0.1 mm.")
    out += ["", '`method = "auto"` (BDF between contacts, ESDIRK4 in contact):', ""]
    out += [out[0], out[1]]
    rows, points, best_auto, _ = _tolerance_sweep(
        "Fig. 1 auto",
        with_sim_keys(sc, method="auto"),
        ref,
        (1e-3, 1e-4, 1e-5, 1e-6, 1e-7),
        cols,
        quick,
    )
    out += rows
    headline["plot_fig1_auto"] = points
    if best_auto:
        out.append("")
        out.append(f"Cheapest auto run at ≤ 0.1 mm: **{_cheapest_text(best_auto)}**.")
        headline["fig1_auto"] = best_auto
    return out, headline


def fig1_rigid(quick: bool) -> tuple[list[str], dict[str, Any]]:
    """Fig. 1 with the rigid contact model, against the PENALTY reference (the paper's law is
    the reference; the rigid model is its limit). The penalty runs are section 1's."""
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml")
    ref = fig1_reference()
    progress("Fig. 1 rigid: converged rigid reference (radau5, rtol 1e-9)")
    rigid_ref = reference(sc.replace(contact_model="rigid")).tip
    model_gap = max_tip_error(rigid_ref, ref)
    out = [
        f"Converged rigid against converged penalty (both Radau5 rtol 1e-9): {mm(model_gap)} "
        "(the penalty law's compliance).",
        "",
        "| rtol (atol = rtol·1e-2) | max tip error vs penalty reference | wall | CPU | "
        "steps | steps_contact | rhs_evaluations |",
        "|---|---|---|---|---|---|---|",
    ]
    rtols = (1e-2, 1e-3, 1e-4) if quick else (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
    rows, points, best, _ = _tolerance_sweep(
        "Fig. 1 rigid",
        sc.replace(contact_model="rigid"),
        ref,
        rtols,
        ("steps_contact", "rhs_evaluations"),
        quick,
    )
    out += rows
    out.append("")
    headline: dict[str, Any] = {"plot_fig1_rigid": points}
    if best:
        out.append(
            "Cheapest rigid run (by CPU time) at ≤ 0.1 mm from the penalty reference: "
            f"**{_cheapest_text(best)}**."
        )
        headline["fig1_rigid"] = best
    return out, headline


# ---------------------------------------------------------------- 2. free chain vs SciPy, MuJoCo


def trunkrs_sweep(
    sc: trunkrs.Scenario, ref: np.ndarray, rtols: Sequence[float], quick: bool
) -> list[dict[str, Any]]:
    """trunkrs (the scenario's method) over ``rtols``: error, wall, CPU and counters."""
    rows = []
    for rtol in rtols:
        s = sc.replace(rtol=rtol, atol=rtol * 1e-2)
        traj, err_text = try_simulate(s)
        if traj is None:
            rows.append({"rtol": rtol, "failed": err_text})
            continue
        t = timed(lambda s=s: trunkrs.simulate(s), 3, 5 if quick else 25, 0.3 if quick else 1.0)
        rows.append(
            {
                "rtol": rtol,
                "err": max_tip_error(traj.tip, ref),
                "wall": t.wall_s,
                "cpu": t.cpu_s,
                "stats": traj.stats,
            }
        )
    return rows


def cheapest(rows: list[dict[str, Any]], tol: float) -> dict[str, Any] | None:
    """The row of least CPU time among those with error ≤ ``tol`` (CPU: robust to load)."""
    ok = [r for r in rows if "err" in r and r["err"] <= tol]
    return min(ok, key=lambda r: r["cpu"]) if ok else None


def free_chain(quick: bool) -> tuple[list[str], dict[str, Any]]:
    """trunkrs vs the fair SciPy baseline and MuJoCo on the free 10-link chain, 0.5 s."""
    from scipy_chain import FreeChain, simulate_scipy

    sc = trunkrs.load_scenario(EXAMPLES / "free_swing.toml")
    progress("free chain: converged reference (radau5, rtol 1e-9)")
    ref = reference(sc).tip
    progress("free chain: trunkrs tolerance sweep")
    ours = trunkrs_sweep(sc, ref, (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8), quick)
    out = [
        "trunkrs, default method:",
        "",
        "| rtol (atol = rtol·1e-2) | max tip error | wall | CPU | steps | RHS evaluations |",
        "|---|---|---|---|---|---|",
    ]
    for r in ours:
        if "failed" in r:
            out.append(f"| {r['rtol']:.0e} | failed: {r['failed']} | | | | |")
            continue
        out.append(
            f"| {r['rtol']:.0e} | {mm(r['err'])} | {ms(r['wall'])} | {ms(r['cpu'])} | "
            f"{stat(r['stats'], 'steps')} | {stat(r['stats'], 'rhs_evaluations')} |"
        )
    headline: dict[str, Any] = {
        "plot_free": {"trunkrs": [(r["err"], r["wall"]) for r in ours if "err" in r]}
    }
    progress("free chain: trunkrs auto (BDF) tolerance sweep")
    ours_auto = trunkrs_sweep(
        with_sim_keys(sc, method="auto"), ref, (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8), quick
    )
    out += ["", '`method = "auto"` (BDF throughout: the chain never touches anything):', ""]
    out += [out[2], out[3]]
    for r in ours_auto:
        if "failed" in r:
            out.append(f"| {r['rtol']:.0e} | failed: {r['failed']} | | | | |")
            continue
        out.append(
            f"| {r['rtol']:.0e} | {mm(r['err'])} | {ms(r['wall'])} | {ms(r['cpu'])} | "
            f"{stat(r['stats'], 'steps')} | {stat(r['stats'], 'rhs_evaluations')} |"
        )
    headline["plot_free"]["trunkrs auto"] = [(r["err"], r["wall"]) for r in ours_auto if "err" in r]

    chain = FreeChain.uniform(10, 0.4, 0.03, 5e-3, TORQUE)
    check_rtol = 1e-8 if quick else 1e-10
    progress(f"free chain: SciPy model check at rtol {check_rtol:.0e}")
    chk = simulate_scipy(chain, ANGLE, 0.5, 1e-3, check_rtol, check_rtol * 1e-2)
    agree = max_tip_error(chk.tip, ref)
    scipy_rows = []
    for rtol, atol in ((1e-3, 1e-6), (1e-4, 1e-6), (1e-5, 1e-6), (1e-6, 1e-6)):
        progress(f"free chain: SciPy Radau rtol {rtol:.0e}")
        t = timed(
            lambda rtol=rtol, atol=atol: simulate_scipy(chain, ANGLE, 0.5, 1e-3, rtol, atol),
            1,
            1 if quick else 3,
            3.0,
        )
        run = t.result
        scipy_rows.append(
            {
                "rtol": rtol,
                "atol": atol,
                "err": max_tip_error(run.tip, ref),
                "wall": t.wall_s,
                "cpu": t.cpu_s,
                "nfev": run.nfev,
                "nlu": run.nlu,
            }
        )
    out += [
        "",
        "SciPy `solve_ivp(method='Radau', vectorized=True)`, default atol 1e-6, same equations "
        "(benchmarks/scipy_chain.py):",
        "",
        "| rtol | max tip error | wall | CPU | RHS calls | LU factorisations |",
        "|---|---|---|---|---|---|",
    ]
    for r in scipy_rows:
        out.append(
            f"| {r['rtol']:.0e} | {mm(r['err'])} | {ms(r['wall'])} | {ms(r['cpu'])} | "
            f"{r['nfev']} | {r['nlu']} |"
        )
    out += [
        "",
        f"Same model: SciPy at rtol {check_rtol:.0e} agrees with the trunkrs reference to "
        f"**{agree:.1e} m** (largest tip distance).",
    ]
    headline["plot_free"]["SciPy Radau"] = [(r["err"], r["wall"]) for r in scipy_rows]
    base = scipy_rows[-1]  # rtol 1e-6: the baseline the issue names
    match = cheapest(ours, base["err"])
    if match:
        ratio = base["wall"] / match["wall"]
        out.append(
            f"At equal tip accuracy to SciPy rtol 1e-6 ({mm(base['err'])}): trunkrs rtol "
            f"{match['rtol']:.0e} ({mm(match['err'])}) takes {ms(match['wall'])} vs SciPy "
            f"{ms(base['wall'])}: **{ratio:.0f}× faster** (CPU {base['cpu'] / match['cpu']:.0f}×)."
        )
        headline["scipy_equal"] = (ratio, match, base)
    ours_01 = cheapest(ours, TIP_TOL_M)
    scipy_01 = cheapest(scipy_rows, TIP_TOL_M)
    if ours_01 and scipy_01:
        ratio = scipy_01["wall"] / ours_01["wall"]
        out.append(
            f"Both at their cheapest setting within 0.1 mm: trunkrs rtol {ours_01['rtol']:.0e} "
            f"{ms(ours_01['wall'])} ({mm(ours_01['err'])}) vs SciPy rtol {scipy_01['rtol']:.0e} "
            f"{ms(scipy_01['wall'])} ({mm(scipy_01['err'])}): **{ratio:.0f}×**."
        )
        headline["scipy_01"] = (ratio, ours_01, scipy_01)
    auto_equal = cheapest(ours_auto, base["err"])
    auto_01 = cheapest(ours_auto, TIP_TOL_M)
    if auto_equal and auto_01 and scipy_01:
        ratio_eq = base["wall"] / auto_equal["wall"]
        ratio_01 = scipy_01["wall"] / auto_01["wall"]
        out.append(
            f"`auto`: at equal accuracy to SciPy rtol 1e-6, rtol {auto_equal['rtol']:.0e} "
            f"{ms(auto_equal['wall'])} ({mm(auto_equal['err'])}): **{ratio_eq:.0f}×** (CPU "
            f"{base['cpu'] / auto_equal['cpu']:.0f}×); at its cheapest within 0.1 mm, rtol "
            f"{auto_01['rtol']:.0e} {ms(auto_01['wall'])} ({mm(auto_01['err'])}): "
            f"**{ratio_01:.0f}×** (CPU {scipy_01['cpu'] / auto_01['cpu']:.0f}×)."
        )
        headline["scipy_auto"] = (ratio_eq, auto_equal, base, ratio_01, auto_01, scipy_01)
    out += ["", *mujoco_part(sc, ref, ours_01, quick, headline)]
    return out, headline


def mujoco_part(
    sc: trunkrs.Scenario,
    ref: np.ndarray,
    ours: dict[str, Any] | None,
    quick: bool,
    headline: dict[str, Any],
) -> list[str]:
    """MuJoCo on the free chain: the timestep (per integrator) that reaches trunkrs' error."""
    try:
        from mujoco_chain import run_free_chain
    except ImportError as e:
        return [f"MuJoCo: not run ({e}; pip install mujoco)."]
    if ours is None:
        return ["MuJoCo: not run (no trunkrs tolerance reached 0.1 mm)."]
    target = ours["err"]
    out = [
        f"MuJoCo (model of trunkrs.analysis.mujoco_validate; first-order integrators), "
        f"timestep chosen so that its tip error ≤ 1.05 × trunkrs' {mm(target)} (trunkrs rtol "
        f"{ours['rtol']:.0e}, {ms(ours['wall'])}):",
        "",
        "| integrator | timestep | max tip error | wall | CPU |",
        "|---|---|---|---|---|",
    ]
    divisors = (1, 2, 4, 10, 20, 40, 100, 200, 400, 1000)
    best = None
    for integ in ("implicitfast", "Euler"):
        prev = None
        for k in divisors:
            dt = 1e-3 / k
            if prev is not None:
                # First order: predict the step that meets the target; skip the ones that won't.
                need = prev[0] * target / prev[1]
                if dt > need * 1.05 and k != divisors[-1]:
                    continue
            progress(f"MuJoCo {integ} dt {dt:.1e}")
            run = run_free_chain(sc, dt, integ, ANGLE, TORQUE)
            err = max_tip_error(run.tip, ref)
            out.append(f"| {integ} | {dt:.1e} s | {mm(err)} | {ms(run.wall_s)} | {ms(run.cpu_s)} |")
            headline["plot_free"].setdefault(f"MuJoCo {integ}", []).append((err, run.wall_s))
            prev = (dt, err)
            # "Equal" within 5 %: the timestep grid is coarse, and a run 0.3 % above the target
            # would otherwise send MuJoCo to a 2.5x smaller step and overstate the ratio.
            if err <= target * EQUAL_WITHIN:
                if best is None or run.cpu_s < best[4]:
                    best = (integ, dt, err, run.wall_s, run.cpu_s)
                break
            if quick and k >= 40:
                break
        else:
            if prev is not None and prev[1] > target * EQUAL_WITHIN:
                need = prev[0] * target / prev[1]
                out.append(
                    f"| {integ} | (needs ≈ {need:.1e} s: extrapolated, first order) | | "
                    f"≈ {ms(run.wall_s * prev[0] / need)} | |"
                )
    out.append("")
    if best:
        ratio = best[3] / ours["wall"]
        out.append(
            f"At equal tip accuracy: MuJoCo {best[0]} dt {best[1]:.1e} s takes {ms(best[3])} "
            f"({mm(best[2])}) vs trunkrs {ms(ours['wall'])} ({mm(ours['err'])}): "
            f"**trunkrs {ratio:.1f}× faster** (CPU {best[4] / ours['cpu']:.1f}×)."
        )
        headline["mujoco"] = (ratio, best, ours)
    else:
        out.append("MuJoCo did not reach trunkrs' error within the timesteps tried.")
    return out


# ---------------------------------------------------------------- 3. resting contact


def resting(quick: bool) -> tuple[list[str], dict[str, Any]]:
    """The chain pressed against an obstacle at rest: do steps grow?"""
    sc0 = trunkrs.load_scenario(EXAMPLES / "resting.toml")
    ends = (1.0, 2.0, 5.0, 10.0, 20.0) if quick else (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 60.0)
    runs: dict[float, Any] = {}
    out = [
        "| duration | wall | CPU | steps | rejected | final max angular rate | result |",
        "|---|---|---|---|---|---|---|",
    ]
    for d in ends:
        progress(f"resting: {d:g} s")
        s = sc0.replace(duration=d)
        c0, t0 = time.process_time(), time.perf_counter()
        traj, err_text = try_simulate(s)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        runs[d] = traj
        if traj is None:
            out.append(f"| {d:g} s | {ms(wall)} | {ms(cpu)} | | | | {err_text} |")
            continue
        st = traj.stats
        rate = float(np.abs(traj.omega[-1]).max())
        out.append(
            f"| {d:g} s | {ms(wall)} | {ms(cpu)} | {stat(st, 'steps')} | "
            f"{stat(st, 'rejected_steps')} | {rate:.1e} rad/s | ok |"
        )
    progress("resting: 20 s, rigid contact model")
    s = sc0.replace(duration=20.0, contact_model="rigid")
    c0, t0 = time.process_time(), time.perf_counter()
    rig, err_text = try_simulate(s)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if rig is None:
        out.append(f"| 20 s, rigid model | {ms(wall)} | {ms(cpu)} | | | | {err_text} |")
    else:
        rate = float(np.abs(rig.omega[-1]).max())
        out.append(
            f"| 20 s, rigid model | {ms(wall)} | {ms(cpu)} | {stat(rig.stats, 'steps')} | "
            f"{stat(rig.stats, 'rejected_steps')} | {rate:.1e} rad/s | ok |"
        )
    out += ["", "Steps and mean step per window (differences of runs of increasing duration):", ""]
    out += ["| window | steps | steps per simulated second | mean step |", "|---|---|---|---|"]
    prev_d, prev_steps = 0.0, 0
    windows = []
    for d in ends:
        traj = runs[d]
        if traj is None:
            break
        steps = int(traj.stats["steps"])
        n = steps - prev_steps
        span = d - prev_d
        windows.append((prev_d, d, n))
        mean = f"{span / n:.3g} s" if n > 0 else "– (no step began in it)"
        out.append(f"| {prev_d:g}–{d:g} s | {n} | {n / span:.3g} | {mean} |")
        prev_d, prev_steps = d, steps
    headline: dict[str, Any] = {}
    for total in (20.0, 60.0):
        if total in runs and runs[total] is not None and total - 10.0 in runs:
            last = runs[total - 10.0]
            if last is not None:
                n = int(runs[total].stats["steps"]) - int(last.stats["steps"])
                headline[f"rest{total:g}"] = (int(runs[total].stats["steps"]), n / 10.0)
                out.append("")
                out.append(
                    f"{total:g} s run: **{runs[total].stats['steps']} steps**; last 10 s: "
                    f"{n} steps ({n / 10.0:.3g} per simulated second)."
                )
        elif total in runs and runs[total] is None:
            headline[f"rest{total:g}"] = None
    if len(windows) >= 2:
        means = [(b - a) / n for a, b, n in windows if n > 0]
        grows = all(m2 >= m1 * 0.9 for m1, m2 in zip(means, means[1:], strict=False))
        out.append(
            f"Mean step grows from window to window: **{'yes' if grows else 'no'}** "
            f"({means[0]:.2g} s → {means[-1]:.2g} s)."
        )
    longest = max((d for d in runs if runs[d] is not None), default=None)
    if longest is not None:
        st = runs[longest].stats
        out += ["", f"Solver counters of the {longest:g} s run: `{dict(st)}`"]
    return out, headline


# ---------------------------------------------------------------- 4. scaling in N


def free_toml(n: int, duration: float) -> str:
    """The free chain of the Fig. 1 proportions with ``n`` links."""
    return f"""
[chain]
links = {n}
length = 0.4
mass = 0.03
damping = 5e-3
[start]
angle = {ANGLE}
[torque]
kind = "constant"
value = {TORQUE}
[sim]
duration = {duration}
output_dt = 0.001
rtol = 1e-5
atol = 1e-7
"""


def scaling(quick: bool) -> tuple[list[str], dict[str, Any]]:
    """Cost per simulated second of the free chain against N."""
    out = [
        "| N (free chain, rtol 1e-5) | wall per simulated second | CPU per simulated second "
        "| steps | wall per step |",
        "|---|---|---|---|---|",
    ]
    ns, costs = [], []
    for n in (10, 50, 200) if quick else (10, 25, 50, 100, 200):
        progress(f"scaling: N = {n}")
        sc = trunkrs.Scenario.from_toml(free_toml(n, 0.2), f"free{n}")
        t = timed(lambda sc=sc: trunkrs.simulate(sc), 2 if quick else 3, 5, 1.0)
        steps = int(t.result.stats["steps"])
        ns.append(n)
        costs.append(t.wall_s / 0.2)
        out.append(
            f"| {n} | {ms(t.wall_s / 0.2)} | {ms(t.cpu_s / 0.2)} | {steps} | "
            f"{t.wall_s / max(steps, 1) * 1e6:.3g} µs |"
        )
    slope = float(np.polyfit(np.log(ns), np.log(costs), 1)[0])
    out += ["", f"Growth of the cost in N ({ns[0]} → {ns[-1]}, log-log fit): **N^{slope:.2f}**."]
    return out, {"slope": slope}


# ---------------------------------------------------------------- 5. batch


def batch(quick: bool) -> tuple[list[str], dict[str, Any]]:
    """Python batch vs the same work timed in Rust, 1 and 2 threads, with CPU time."""
    sc = trunkrs.load_scenario(EXAMPLES / "free_swing.toml").replace(duration=0.1)
    count = 50 if quick else 200
    rng = np.random.default_rng(1)
    torques = [float(x) for x in rng.uniform(0.03, 0.09, count)]
    angles = [float(x) for x in rng.uniform(-1.0, 1.0, count)]
    res: dict[tuple[str, int], Any] = {}
    for threads in (1, 2):
        progress(f"batch of {count}: {threads} thread(s)")
        res["py", threads] = timed(
            lambda k=threads: trunkrs.simulate_batch(sc, torques=torques, angles=angles, threads=k),
            3,
            3,
        )
        res["rs", threads] = timed(
            lambda k=threads: _core.batch_wall_time(sc, torques, angles, threads=k), 3, 3
        )
    py1, py2, rs1, rs2 = res["py", 1], res["py", 2], res["rs", 1], res["rs", 2]
    # batch_wall_time returns the time Rust measured inside; the Python-side timing of that
    # call is what `timed` measured, so use its result for the in-Rust wall.
    rs1_in, rs2_in = float(rs1.result), float(rs2.result)
    a = trunkrs.simulate_batch(sc, torques=torques, angles=angles, threads=1)
    b = trunkrs.simulate_batch(sc, torques=torques, angles=angles, threads=2)
    same = all(np.array_equal(x.tip, y.tip) for x, y in zip(a, b, strict=True))
    out = [
        f"| batch of {count} (free swing, 0.1 s) | 1 thread: wall | CPU | 2 threads: wall | CPU |",
        "|---|---|---|---|---|",
        f"| Python `simulate_batch` (numpy results) | {py1.wall_s:.3g} s | {py1.cpu_s:.3g} s | "
        f"{py2.wall_s:.3g} s | {py2.cpu_s:.3g} s |",
        f"| same batch timed inside Rust | {rs1_in:.3g} s | | {rs2_in:.3g} s | |",
        f"| Python overhead | {(py1.wall_s / rs1_in - 1) * 100:+.1f} % | | "
        f"{(py2.wall_s / rs2_in - 1) * 100:+.1f} % | |",
        "",
        f"Speed-up from 1 to 2 threads (Python batch): **{py1.wall_s / py2.wall_s:.2f}×** wall, "
        f"CPU/wall at 2 threads {py2.cpu_s / py2.wall_s:.2f} (2.0 = both cores busy); "
        f"{count / py2.wall_s:.0f} simulations/s. Results identical for 1 and 2 threads: "
        f"**{same}**.",
    ]
    return out, {"threads": py1.wall_s / py2.wall_s}


# ---------------------------------------------------------------- 6. diffsol


def diffsol(quick: bool) -> tuple[list[str], dict[str, Any]]:
    """Run benchmarks/diffsol_compare (a separate cargo project) and include its table."""
    cargo = shutil.which("cargo")
    manifest = ROOT / "benchmarks" / "diffsol_compare" / "Cargo.toml"
    if cargo is None:
        return ["Not run: cargo is not on PATH."], {}
    cmd = [cargo, "run", "--release", "--quiet", "--manifest-path", str(manifest)]
    if quick:
        cmd += ["--", "--quick"]
    progress("diffsol: cargo run --release (the first build takes minutes)")
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if proc.returncode != 0:
        fail = f"Not run: `{' '.join(cmd[1:])}` failed:"
        return [fail, "", "```", proc.stderr[-2000:], "```"], {}
    cmd_text = "cargo run --release --manifest-path benchmarks/diffsol_compare/Cargo.toml"
    return [f"Output of `{cmd_text}{' -- --quick' if quick else ''}`:", "", proc.stdout], {}


# ---------------------------------------------------------------- report


def _fig1_row(case: str, best: tuple[float, float, float, float], note: str = "") -> str:
    """The README table row of a Fig. 1 sweep's cheapest run within 0.1 mm, ``best`` =
    (rtol, tip error m, wall s, CPU s); ``note`` follows the tip error."""
    rtol, err, wall, cpu = best
    return (
        f"| {case} | {ms(wall)} wall, {ms(cpu)} CPU at rtol {rtol:.0e}, tip error {mm(err)}"
        f"{note} | ≤ 1 ms at ≤ 0.1 mm |"
    )


def summary(h: dict[str, Any]) -> list[str]:
    """The headline numbers (each with its accuracy) for the README table."""
    out = ["| case | measured | target |", "|---|---|---|"]
    if "fig1" in h:
        out.append(_fig1_row("Fig. 1 scene, 0.5 s", h["fig1"]))
    if "fig1_rigid" in h:
        out.append(
            _fig1_row(
                "Fig. 1 scene, rigid contact model",
                h["fig1_rigid"],
                " against the penalty reference",
            )
        )
    if "scipy_equal" in h:
        ratio, ours, base = h["scipy_equal"]
        out.append(
            f"| free chain vs SciPy Radau rtol 1e-6, equal accuracy | **{ratio:.0f}×** wall, "
            f"{base['cpu'] / ours['cpu']:.0f}× CPU "
            f"(trunkrs {ms(ours['wall'])}, {mm(ours['err'])}; SciPy {ms(base['wall'])}, "
            f"{mm(base['err'])}) | ≥ 1000×, ≤ 0.3 ms |"
        )
    if "scipy_01" in h:
        ratio, ours, theirs = h["scipy_01"]
        out.append(
            f"| free chain vs SciPy, each at its cheapest ≤ 0.1 mm | **{ratio:.0f}×** wall, "
            f"{theirs['cpu'] / ours['cpu']:.0f}× CPU (trunkrs rtol {ours['rtol']:.0e} "
            f"{ms(ours['wall'])}; SciPy rtol {theirs['rtol']:.0e} {ms(theirs['wall'])}) | – |"
        )
    if "fig1_auto" in h:
        out.append(_fig1_row('Fig. 1 scene, `method = "auto"`', h["fig1_auto"]))
    if "scipy_auto" in h:
        ratio_eq, eq, base, ratio_01, best, theirs = h["scipy_auto"]
        out.append(
            f'| free chain vs SciPy, `method = "auto"` (BDF) | equal accuracy **{ratio_eq:.0f}×** '
            f"wall ({ms(eq['wall'])}, {mm(eq['err'])}); each at its cheapest ≤ 0.1 mm "
            f"**{ratio_01:.0f}×** (trunkrs rtol {best['rtol']:.0e} {ms(best['wall'])}, "
            f"{ms(best['cpu'])} CPU) | ≥ 1000×, ≤ 0.3 ms |"
        )
    if "mujoco" in h:
        ratio, best, ours = h["mujoco"]
        out.append(
            f"| free chain vs MuJoCo, equal accuracy | **{ratio:.0f}×** wall, "
            f"{best[4] / ours['cpu']:.0f}× CPU (MuJoCo {best[0]} "
            f"dt {best[1]:.0e} s {ms(best[3])}; trunkrs {ms(ours['wall'])}, {mm(ours['err'])}) "
            "| – |"
        )
    for total, target in (("20", "≤ 3,000 steps"), ("60", "no budget exhaustion")):
        key = f"rest{total}"
        if key in h:
            v = h[key]
            text = "failed" if v is None else f"{v[0]} steps, {v[1]:.3g} steps/s in the last 10 s"
            out.append(f"| resting contact, {total} s | {text} | {target} |")
    if "slope" in h:
        out.append(f"| free chain cost in N | N^{h['slope']:.2f} | O(N) |")
    if "threads" in h:
        out.append(f"| batch 1 → 2 threads | {h['threads']:.2f}× | ≥ 1.7× (idle machine) |")
    return out


def plot(h: dict[str, Any], path: Path) -> None:
    """Work-precision diagrams (wall time against tip error) of Fig. 1 and the free chain."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    panels = (
        (
            "Fig. 1 scene, 0.5 s",
            {"trunkrs": h.get("plot_fig1", []), "trunkrs auto": h.get("plot_fig1_auto", [])},
        ),
        ("free 10-link chain, 0.5 s", h.get("plot_free", {})),
    )
    for ax, (title, series) in zip(axes, panels, strict=True):
        for name, pts in series.items():
            pts = [(e, w) for e, w in pts if math.isfinite(e) and e > 0]
            if pts:
                e, w = zip(*sorted(pts), strict=True)
                ax.loglog(np.array(e) * 1e3, np.array(w) * 1e3, "o-", label=name)
        ax.axvline(TIP_TOL_M * 1e3, color="0.5", ls="--", lw=1, label="0.1 mm")
        ax.set_xlabel("largest tip error vs converged reference, mm")
        ax.set_ylabel("wall time per simulation, ms")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}-", suffix=".png")
    os.close(fd)
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def main(argv: Sequence[str] | None = None) -> int:
    global _quiet
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer tolerances, repeats and sizes")
    ap.add_argument("--no-diffsol", action="store_true", help="skip the cargo diffsol comparison")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    ap.add_argument("--out", type=Path, default=OUT, help="report path (markdown)")
    args = ap.parse_args(argv)
    _quiet = args.quiet
    check_writable(args.out)
    load0 = os.getloadavg()
    c0, t0 = time.process_time(), time.perf_counter()
    sections: list[tuple[str, Callable[[bool], tuple[list[str], dict[str, Any]]]]] = [
        ("1. Fig. 1 scene, 0.5 s: convergence study", fig1),
        ("1b. Fig. 1 with the rigid contact model", fig1_rigid),
        ("2. Free 10-link chain, 0.5 s: trunkrs, SciPy, MuJoCo", free_chain),
        ("3. Resting contact (examples/resting.toml)", resting),
        ("4. Scaling in N (free chain, 0.2 s)", scaling),
        ("5. Batch", batch),
    ]
    if not args.no_diffsol:
        sections.append(("6. diffsol against trunkrs-core (free chain, Rust)", diffsol))
    body = ""
    headline: dict[str, Any] = {}
    try:
        for title, fn in sections:
            lines, h = fn(args.quick)
            headline.update(h)
            body += f"### {title}\n\n" + "\n".join(lines) + "\n\n"
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    load1 = os.getloadavg()
    cmd = "python benchmarks/simulate_speed.py" + (" --quick" if args.quick else "")
    head = (
        f"Produced by `{cmd}` on {time.strftime('%Y-%m-%d')}, trunkrs core "
        f"{_core.core_version()}, Python {platform.python_version()}, {os.cpu_count()} cores; "
        f"load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the end (a shared machine: "
        f"read CPU next to wall). Whole run: {time.perf_counter() - t0:.0f} s wall, "
        f"{time.process_time() - c0:.0f} s CPU.\n\n"
    )
    text = "## Simulator benchmarks\n\n" + head + "### Summary\n\n"
    text += "\n".join(summary(headline)) + "\n\n" + body
    png = args.out.with_suffix(".png")
    text += f"Work-precision picture: `{png.name}`.\n"
    print(text)
    write_atomic(args.out, text)
    plot(headline, png)
    return 0


if __name__ == "__main__":
    sys.exit(main())

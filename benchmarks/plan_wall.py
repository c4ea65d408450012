"""Wall and CPU time of a full plan with the paper's GA settings on the Fig. 4 scene, with 1 and 2
threads, simulations per second, and the speed-up (targets: ≤ 10 s on 2 cores, ≥ 1.7× from 1 to
2 threads on an idle machine); then a plan on a fresh two-obstacle scene
(``benchmarks/fresh_scene.toml``: 10 links, 0.5 s, ``[plan]`` with only seed, population and
stall generations, so every planner default applies and no flag is given) on the largest thread
count (target: ≤ 10 s on 2 cores; the goal is ≤ 1 s). ``--fresh-only`` times only that,
``--no-fresh`` skips it.

The runs must give bit-identical results (same seed) for every thread count; the script checks
that and exits 1 if not. Use ``--generations G`` to time a capped run (the speed-up is per
generation, so a short run measures it too). CPU time (``time.process_time``: the whole process,
all threads) is printed next to wall time: on a shared machine CPU/wall below the thread count
means the process waited for a core.

Run (long; not part of CI)::

    python benchmarks/plan_wall.py                   # full runs
    python benchmarks/plan_wall.py --generations 10  # capped runs
    python benchmarks/plan_wall.py --out benchmarks/results_plan.md
    python benchmarks/plan_wall.py --contact-model rigid   # the rigid limit of the contact law
    python benchmarks/plan_wall.py --plan-rtol 1e-4        # GA screens at rtol 1e-4
    python benchmarks/plan_wall.py --plan-rtol 1e-4 --plan-contact-model rigid  # ... rigid
    python benchmarks/plan_wall.py --ga-seeds 2,3,4,5  # also other GA seeds (2 threads)
    python benchmarks/plan_wall.py --fresh-only --threads 2 --repeat 3  # the fresh scene only

With ``--plan-rtol R`` / ``--plan-atol A`` the GA's simulations run at those (screening)
tolerances and the best point is re-simulated at the scenario's ``[sim]`` tolerances; the table
shows the GA's screening cost next to that verified distance. ``--plan-contact-model M`` makes
the GA simulate with contact model M (``plan.contact_model``) while the verification keeps the
scenario's ``[contact] model``; ``--contact-model`` instead changes the scenario's model, so the
verification too.

``--accuracy N`` measures instead what screening costs in accuracy and gains in CPU time: N
random motions (torque uniform within ``plan.torque_bounds`` with |τ| ≥ ``plan.min_abs_torque``,
straight start uniform within ``plan.angle_bounds``, starts inside an obstacle redrawn) are
scored with the planner's cost at the screening tolerance, at ``[sim]``'s and at a converged
reference (rtol 1e-9, atol 1e-10), one thread. With ``--plan-contact-model`` the screening runs
use that model and the reference the scenario's (the penalty law for fig4), so the error is
that of rigid screening against the penalty reference; a row with the screening model at
``[sim]``'s tolerances separates the model's share from the tolerance's::

    python benchmarks/plan_wall.py --accuracy 150 --contact-model rigid --plan-rtol 1e-4
    python benchmarks/plan_wall.py --accuracy 150 --plan-contact-model rigid --plan-rtol 1e-4
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import trunkrs
from bench_common import check_writable, write_atomic
from trunkrs import _core
from trunkrs.planner.api import cost_map, plan

HERE = Path(__file__).resolve().parent
FIG4 = HERE.parent / "examples" / "fig4.toml"
#: The fresh two-obstacle scene: default [plan] settings (no screening keys), no flags.
FRESH = HERE / "fresh_scene.toml"
#: Converged reference of the accuracy study.
REF_RTOL, REF_ATOL = 1e-9, 1e-10


def _mm(v: float | None) -> float:
    return float("nan") if v is None else v * 1e3


def accuracy(
    sc: _core.Scenario,
    name: str,
    n: int,
    rtol: float,
    atol: float | None,
    seed: int,
    screen_model: str | None = None,
) -> list[str]:
    """Cost errors of ``n`` random motions at the screening tolerance (with the screening
    contact model ``screen_model``, default the scenario's) and at the scenario's tolerance
    against the converged reference of the scenario's model, and the CPU time of each set;
    returns the report lines."""
    p, solver = sc.plan, sc.sim["solver"]
    atol = solver["atol"] if atol is None else atol
    model = sc.contact["model"]
    screen_model = model if screen_model is None else screen_model
    rng = np.random.default_rng(seed)
    motions: list[tuple[float, float]] = []
    probe = sc.replace(duration=sc.sim["output_dt"])  # one sample: is the start blocked?
    while len(motions) < n:
        tau = rng.uniform(*p["torque_bounds"])
        angle = rng.uniform(*p["angle_bounds"])
        if abs(tau) < p["min_abs_torque"]:
            continue
        if math.isnan(cost_map(probe, [angle], [tau]).cost[0, 0]):
            continue  # start pose inside an obstacle (blocked)
        motions.append((tau, angle))
    levels = {
        "screening": sc.replace(rtol=rtol, atol=atol, contact_model=screen_model),
        "scenario": sc,
        "reference": sc.replace(rtol=REF_RTOL, atol=REF_ATOL),
    }
    if screen_model != model:  # the model's own share of the screening error
        levels["screen_model"] = sc.replace(contact_model=screen_model)
    costs, cpu = {}, {}
    for level, s in levels.items():
        c0 = time.process_time()
        costs[level] = np.array([cost_map(s, [a], [t], threads=1).cost[0, 0] for t, a in motions])
        cpu[level] = time.process_time() - c0
    ok = np.all([np.isfinite(c) for c in costs.values()], axis=0)
    lines = [
        f"{n} random motions of {name}, contact model {model} (screening: {screen_model}), "
        f"seed {seed}; {int(np.sum(~ok))} failed at some tolerance and are left out. Cost error "
        f"against the {model} reference (rtol {REF_RTOL:g}, atol {REF_ATOL:g}), mm:",
        "",
        "| tolerances | median | 90th percentile | max | CPU (all motions) |",
        "|---|---|---|---|---|",
    ]
    rows = [("screening", f"screening {screen_model}, rtol {rtol:g}, atol {atol:g}")]
    if "screen_model" in levels:
        rows.append(
            (
                "screen_model",
                f"{screen_model}, [sim] rtol {solver['rtol']:g}, atol {solver['atol']:g}",
            )
        )
    rows.append(("scenario", f"{model}, [sim] rtol {solver['rtol']:g}, atol {solver['atol']:g}"))
    for level, label in rows:
        err = np.abs(costs[level][ok] - costs["reference"][ok]) * 1e3
        lines.append(
            f"| {label} | {np.median(err):.4f} | {np.percentile(err, 90):.4f} | "
            f"{np.max(err):.4f} | {cpu[level]:.2f} s |"
        )
    lines.append(f"| reference | — | — | — | {cpu['reference']:.2f} s |")
    lines += ["", f"CPU ratio [sim] / screening: **{cpu['scenario'] / cpu['screening']:.2f}×**."]
    return lines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default=str(FIG4))
    p.add_argument("--generations", type=int, default=None, help="cap (default: [plan])")
    p.add_argument("--threads", default="1,2", help="thread counts to compare")
    p.add_argument("--repeat", type=int, default=1, help="runs per thread count (best kept)")
    p.add_argument("--out", type=Path, default=None, help="also write the table here (markdown)")
    p.add_argument(
        "--contact-model",
        choices=("penalty", "rigid"),
        default=None,
        help="override [contact] model (default: the scenario's)",
    )
    p.add_argument("--plan-rtol", type=float, default=None, help="screening rtol (plan.rtol)")
    p.add_argument("--plan-atol", type=float, default=None, help="screening atol (plan.atol)")
    p.add_argument(
        "--plan-contact-model",
        choices=("penalty", "rigid"),
        default=None,
        help="screening contact model (plan.contact_model); the best point is verified with "
        "the scenario's [contact] model",
    )
    p.add_argument(
        "--accuracy",
        type=int,
        default=None,
        metavar="N",
        help="measure the screening error on N random motions instead of timing plans",
    )
    p.add_argument("--seed", type=int, default=1, help="seed of --accuracy's motions")
    p.add_argument(
        "--no-screen",
        action="store_true",
        help="plan.screen = false for the timed plans: the GA simulates as [sim] and [contact] "
        "say (the fresh scene keeps its default)",
    )
    p.add_argument(
        "--goal",
        type=float,
        default=None,
        metavar="M",
        help="override plan.goal (m) of the timed plans (0: the paper's stall-only stop); "
        "the fresh scene keeps its default",
    )
    fresh = p.add_mutually_exclusive_group()
    fresh.add_argument(
        "--fresh-only",
        action="store_true",
        help="time only the plan on the fresh scene (benchmarks/fresh_scene.toml, defaults)",
    )
    fresh.add_argument("--no-fresh", action="store_true", help="skip the fresh scene")
    p.add_argument(
        "--ga-seeds",
        default=None,
        metavar="S1,S2,...",
        help="also run the GA with these plan seeds on the largest thread count: how much of "
        "the wall time is the run's luck (generations to stall) rather than simulation speed",
    )
    args = p.parse_args(argv)
    ga_seeds = _int_list(p, "--ga-seeds", args.ga_seeds, 0) if args.ga_seeds else []
    if ga_seeds and args.accuracy is not None:
        p.error("--ga-seeds times full plans; it does not apply to --accuracy")
    ga_seeds = list(dict.fromkeys(ga_seeds))  # each seed once, in the order given
    threads = _int_list(p, "--threads", args.threads, 1)
    if args.out is not None:
        check_writable(args.out)
    sc = _core.Scenario.from_path(Path(args.scenario))
    if args.contact_model is not None:
        sc = sc.replace(contact_model=args.contact_model)
    model = sc.contact["model"]
    load0 = os.getloadavg()[0]
    screen = ""
    if args.plan_rtol is not None:
        screen += f" --plan-rtol {args.plan_rtol:g}"
    if args.plan_atol is not None:
        screen += f" --plan-atol {args.plan_atol:g}"
    if args.plan_contact_model is not None:
        screen += f" --plan-contact-model {args.plan_contact_model}"
    if args.goal is not None:
        screen += f" --goal {args.goal:g}"
    if args.no_screen:
        screen += " --no-screen"
    if args.accuracy is not None:
        lines = accuracy(
            sc,
            Path(args.scenario).name,
            args.accuracy,
            args.plan_rtol if args.plan_rtol is not None else 1e-4,
            args.plan_atol,
            args.seed,
            args.plan_contact_model,
        )
        lines.insert(
            0,
            f"Produced by `python benchmarks/plan_wall.py --accuracy {args.accuracy}"
            + (f" --contact-model {args.contact_model}" if args.contact_model else "")
            + f"{screen}`; load average {load0:.1f} at the start, "
            f"{os.getloadavg()[0]:.1f} at the end.\n",
        )
        print("\n".join(lines))
        _write(args.out, lines)
        return 0

    results = {}
    speed0 = _speed_check(sc)
    print(f"speed check: {speed0:.2f} ms CPU per yardstick simulation", flush=True)
    if args.fresh_only:
        try:
            lines = _fresh(sc, max(threads), args.repeat, speed0, load0)
        except KeyboardInterrupt:
            print("interrupted", file=sys.stderr)
            return 130
        _write(args.out, lines)
        return 0
    try:
        for k in threads:
            best = None
            for _ in range(args.repeat):
                wall, cpu, r = _timed_plan(sc, args, k)
                if best is None or wall < best[0]:
                    best = (wall, cpu)
            results[k] = (best[0], best[1], r)
            print(
                f"threads {k}: {best[0]:8.2f} s wall  {best[1]:8.2f} s CPU  "
                f"{r.generations} generations  {r.evaluations} simulations "
                f"({r.evaluations / best[0]:.1f}/s)  screening cost {_mm(r.screen_cost):.3f} mm  "
                f"verified distance {_mm(r.distance):.3f} mm  stop {r.stop_reason}",
                flush=True,
            )
        by_seed = {}
        own_seed = sc.plan["seed"]
        for seed in ga_seeds:
            if seed == own_seed:
                continue  # the thread-count runs above already used it
            k = max(threads)
            wall, cpu, r = _timed_plan(sc, args, k, seed=seed)
            by_seed[seed] = (k, wall, cpu, r)
            print(
                f"seed {seed} ({k} threads): {wall:8.2f} s wall  {cpu:8.2f} s CPU  "
                f"{r.generations} generations  {r.evaluations} simulations  "
                f"verified distance {_mm(r.distance):.3f} mm",
                flush=True,
            )
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    speed1 = _speed_check(sc)
    print(f"speed check at the end: {speed1:.2f} ms", flush=True)
    ks = sorted(results)
    ref = results[ks[0]][2].core
    same = all(results[k][2].core == ref for k in ks)
    print(f"identical results across thread counts: {same}")
    lines = [
        "Produced by `python benchmarks/plan_wall.py"
        + (f" --generations {args.generations}" if args.generations else "")
        + (f" --threads {args.threads}" if args.threads != "1,2" else "")
        + (f" --repeat {args.repeat}" if args.repeat != 1 else "")
        + (f" --ga-seeds {args.ga_seeds}" if args.ga_seeds else "")
        + (" --no-fresh" if args.no_fresh else "")
        + (f" --contact-model {args.contact_model}" if args.contact_model else "")
        + f"{screen}` on {Path(args.scenario).name} (contact model: {model}; GA simulations "
        f"at rtol {ref['screen_rtol']:g}, atol {ref['screen_atol']:g} with the "
        f"{ref['screen_contact_model']} model, the best point re-simulated at [sim]'s "
        f"tolerances with the {model} model); "
        f"load average {load0:.1f} at the start, "
        f"{os.getloadavg()[0]:.1f} at the end. Machine speed check (the same 60 rigid "
        f"simulations at rtol 1e-4, one thread, CPU per simulation): {speed0:.2f} ms at the "
        f"start, {speed1:.2f} ms at the end; compare it between runs before comparing times.",
        "",
        "| threads | wall | CPU | CPU/wall | generations | simulations | simulations/s "
        "| screening cost | verified distance |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for k in ks:
        wall, cpu, r = results[k]
        lines.append(
            f"| {k} | {wall:.2f} s | {cpu:.2f} s | {cpu / wall:.2f} | {r.generations} | "
            f"{r.evaluations} | {r.evaluations / wall:.0f} | {_mm(r.screen_cost):.3f} mm | "
            f"{_mm(r.distance):.3f} mm |"
        )
    lines.append("")
    if len(ks) >= 2:
        base = results[ks[0]][0]
        for k in ks[1:]:
            msg = f"speed-up {ks[0]} -> {k} threads: {base / results[k][0]:.2f}x"
            print(msg)
            lines.append(f"Speed-up {ks[0]} → {k} threads: **{base / results[k][0]:.2f}×** wall.")
    lines.append(f"Bit-identical results across thread counts: **{same}**.")
    if by_seed:
        lines += [
            "",
            f"The scenario's seed and `--ga-seeds {args.ga_seeds}`: the wall time depends on how "
            "many generations a run needs before it stops (by the goal, or the stall rule).",
            "",
            "| seed | threads | wall | CPU | generations | simulations | CPU per simulation "
            "(the plan's CPU / simulations) | verified distance |",
            "|---|---|---|---|---|---|---|---|",
        ]
        kmax = ks[-1]
        own = results[kmax][2]
        rows = {own.core["seed"]: (kmax, results[kmax][0], results[kmax][1], own)}
        rows.update(by_seed)
        for seed, (k, wall, cpu, r) in rows.items():
            lines.append(
                f"| {seed} | {k} | {wall:.2f} s | {cpu:.2f} s | {r.generations} | "
                f"{r.evaluations} | {cpu / r.evaluations * 1e3:.2f} ms | {_mm(r.distance):.3f} mm |"
            )
        walls = sorted(v[1] for v in rows.values())
        lines.append("")
        lines.append(
            f"Wall over these seeds: median {float(np.median(walls)):.2f} s, "
            f"largest {walls[-1]:.2f} s."
        )
    if not args.no_fresh:
        try:
            lines += [""] + _fresh(sc, max(threads), args.repeat, speed1, os.getloadavg()[0])
        except KeyboardInterrupt:
            print("interrupted", file=sys.stderr)
            return 130
    _write(args.out, lines)
    return 0 if same else 1


def _fresh(
    yardstick: _core.Scenario, threads: int, repeat: int, speed0: float, load0: float
) -> list[str]:
    """Time the plan on the fresh scene with its defaults (``repeat`` runs, all reported);
    returns the report lines. ``speed0``/``load0``: the yardstick (of the scene
    ``yardstick``) and the load before it."""
    sc = _core.Scenario.from_path(FRESH)
    runs = []
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        r = plan(sc, threads=threads, progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        runs.append((wall, cpu, r))
        print(
            f"fresh scene, {threads} threads: {wall:8.2f} s wall  {cpu:8.2f} s CPU  "
            f"{r.generations} generations  {r.evaluations} simulations "
            f"({r.core.get('refinements', 0)} refining)  "
            f"{r.verifications} verifications  screening cost {_mm(r.screen_cost):.4f} mm  "
            f"verified distance {_mm(r.distance):.4f} mm  stop {r.stop_reason}",
            flush=True,
        )
    speed1 = _speed_check(yardstick)
    print(f"speed check after the fresh scene: {speed1:.2f} ms", flush=True)
    same = all(x[2].core == runs[0][2].core for x in runs)
    best = min(x[0] for x in runs)
    r = runs[0][2]
    ratio_cpu = min(x[1] for x in runs) / threads
    lines = [
        f"Fresh two-obstacle scene (`{FRESH.name}`: 10 links, 0.4 m, 30 g, 0.5 s, `[plan]` "
        f"with only seed 1, population 50, stall 50: the default screening at rtol "
        f"{r.screen_rtol:g} with the {r.screen_contact_model} model, the default goal "
        f"{r.settings['goal'] * 1e3:g} mm, friction mu = {sc.contact['friction']:g}), "
        f"{threads} threads, {repeat} run(s); load average {load0:.1f} before, "
        f"{os.getloadavg()[0]:.1f} after. Yardstick (the script's 60 rigid simulations at "
        f"rtol 1e-4, one thread, CPU per simulation): {speed0:.2f} ms before, {speed1:.2f} ms "
        "after.",
        "",
        "| run | wall | CPU | CPU/wall | generations | simulations (refining the best) | "
        "verifications | screening cost | verified distance | stop |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for i, (wall, cpu, x) in enumerate(runs, 1):
        lines.append(
            f"| {i} | {wall:.2f} s | {cpu:.2f} s | {cpu / wall:.2f} | {x.generations} | "
            f"{x.evaluations} ({x.core.get('refinements', 0)}) | {x.verifications} | "
            f"{_mm(x.screen_cost):.4f} mm | {_mm(x.distance):.4f} mm | {x.stop_reason} |"
        )
    if best <= 1:
        goal = f"the ≤ 1 s goal is met ({best:.2f} s)"
    else:
        goal = f"the ≤ 1 s goal is {best:.1f}× away on this machine"
    lines += [
        "",
        f"Identical results over the runs: **{same}**. Best wall **{best:.2f} s** against the "
        f"≤ 10 s target ({'met' if best <= 10 else 'not met'}); {goal}. Its CPU is "
        f"{ratio_cpu:.2f} s per core: with {threads} cores to itself the plan would take about "
        "that. The wall and CPU are the plan's own (the call of `trunkrs.plan`), not the "
        "process's start and imports.",
    ]
    return lines


def _int_list(p: argparse.ArgumentParser, flag: str, text: str, least: int) -> list[int]:
    """Comma-separated integers, each at least ``least``; a usage error naming ``flag``
    otherwise."""
    try:
        values = [int(x) for x in text.split(",")]
    except ValueError:
        p.error(f"{flag}: expected comma-separated integers, got {text!r}")
    if any(v < least for v in values):
        p.error(f"{flag}: each value must be >= {least}, got {text!r}")
    return values


def _speed_check(sc) -> float:
    """CPU time per simulation, ms, of a fixed yardstick: the same 60 motions of the scene
    (rigid model, rtol 1e-4, one thread) in every run. The machine is shared and its speed
    drifts; this number, taken at the start and the end, tells a slow machine from slow code."""
    s = sc.replace(contact_model="rigid", rtol=1e-4)
    torques = np.tile([0.03, 0.05, 0.07, 0.09, -0.04, -0.08], 10)
    angles = np.repeat(np.linspace(-3.0, 3.0, 10), 6)
    c0 = time.process_time()
    trunkrs.simulate_batch(s, torques=torques, angles=angles, threads=1, raise_on_error=False)
    return (time.process_time() - c0) / len(torques) * 1e3


def _timed_plan(sc, args, threads: int, seed: int | None = None):
    """One full plan with the run's options: (wall s, process CPU s, PlanResult)."""
    c0, t0 = time.process_time(), time.perf_counter()
    r = plan(
        sc,
        threads=threads,
        progress=False,
        seed=seed,
        generations=args.generations,
        plan_rtol=args.plan_rtol,
        plan_atol=args.plan_atol,
        plan_contact_model=args.plan_contact_model,
        goal=args.goal,
        screen=False if args.no_screen else None,
    )
    return time.perf_counter() - t0, time.process_time() - c0, r


def _write(out: Path | None, lines: list[str]) -> None:
    """Write the report atomically (nothing when ``out`` is None)."""
    if out is not None:
        write_atomic(out, "\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())

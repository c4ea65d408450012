"""Regenerate our version of every simulation figure and table of the paper in one command.

    python examples/reproduce_paper.py --out docs/paper/figs [--quick] [--seed 0] [-q]
        [--skip fig12,...]

Figures (file names in the output folder; the comparison with the paper is docs/paper.md):

- Fig. 1: ``fig1.png`` (examples/fig1.toml simulated, chain snapshots and tip path);
- Figs. 2a–c and Table 1: ``fig2a.png``, ``fig2b.png``, ``fig2c.png``, ``table1.csv``,
  ``table1.md`` (torque and start-angle noise ±10/25/33/50 %, examples/fig2.toml);
- Fig. 3a–b: ``fig3a.png``, ``fig3b.png`` (±1 % obstacle-position noise, same scene);
- Fig. 4a–b: ``fig4a.png`` (minimum-distance map over angle × torque), ``fig4b.png`` (the GA's
  plan on examples/fig4.toml and its convergence);
- Figs. 7–9: ``fig7.png``, ``fig8.png``, ``fig9.png`` (obstacles placed by the GA,
  examples/movable_a/b/c.toml);
- Fig. 12: ``fig12.png`` (workspace of the flexible arm against a rigid arm, examples/fig1.toml).

``manifest.json`` records what was run, the settings, the numbers and the wall time per figure;
it is rewritten after every figure, so an interrupted run leaves the finished ones recorded.
``--quick`` uses smaller run counts and caps the GA's generations (said in the output and the
manifest). Only the public package API is used (the functions the CLI commands call).
PNGs are written at ``--dpi`` (default 90) to keep the folder small.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import trunkrs
from trunkrs.analysis import (
    behind_obstacle,
    noise_study,
    obstacle_noise_study,
    polar_angle,
    sd_metrics,
    workspace,
)
from trunkrs.analysis.outputs import ensure_writable_dir, write_text
from trunkrs.analysis.plots.robustness import (
    plot_cartesian,
    plot_radius_envelope,
    plot_sd,
    sd_title,
)
from trunkrs.analysis.plots.workspace import plot_workspace
from trunkrs.errors import EXIT_INTERRUPTED, InterruptedRun, TrunkrsError
from trunkrs.planner.api import cost_map, plan, plan_obstacles
from trunkrs.planner.plots import plot_cost_map, plot_plan
from trunkrs.plots import plot_trajectory

matplotlib.use("Agg")

EXAMPLES = Path(__file__).resolve().parent
NOISE = [10.0, 25.0, 33.0, 50.0]  # Table 1's amplitudes, %

# Run counts: (full, quick). The paper's own counts are noted where it gives them.
SETTINGS = {
    "full": {
        "noise_runs": 100,  # the paper shows 10 runs in Fig. 2 and does not say for Table 1
        "obstacle_noise_runs": 100,
        "map_points": 61,  # per axis of the Fig. 4a map
        "plan_generations": None,  # the scenario's [plan] (Fig. 4: 500, stall 50)
        "obstacle_generations": None,  # the scenarios' [plan] (100, stall 25)
        "workspace_samples": 100_000,  # motions (the paper: "over 100,000 data points")
    },
    "quick": {
        "noise_runs": 100,
        "obstacle_noise_runs": 100,
        "map_points": 41,
        "plan_generations": 60,
        "obstacle_generations": 50,
        "workspace_samples": 5000,
    },
}


def log(msg: str, quiet: bool) -> None:
    """One progress line on stderr (silenced by ``-q``)."""
    if not quiet:
        print(msg, file=sys.stderr, flush=True)


def shrink_pngs(folder: Path, names: list[str], dpi: int) -> None:
    """Resample the PNGs that were saved above ``dpi`` (the plan plots save at 120) down to it,
    rewriting each atomically: the committed figures stay small."""
    from PIL import Image

    for name in names:
        if not name.endswith(".png"):
            continue
        path = folder / name
        with Image.open(path) as im:
            have = float(im.info.get("dpi", (dpi, dpi))[0])
            if have <= dpi * 1.05:
                continue
            scale = dpi / have
            small = im.convert("RGB").resize(
                (round(im.width * scale), round(im.height * scale)), Image.Resampling.LANCZOS
            )
        tmp = path.with_name(f".{path.name}.tmp")
        small.save(tmp, format="PNG", optimize=True, dpi=(dpi, dpi))
        tmp.replace(path)


def _cm(v: float) -> float | None:
    return None if not math.isfinite(v) else round(v * 100, 3)


def _contact_time(e: Any) -> float | None:
    """The runs' mean time (s) at the ensemble's median contact S."""
    if not math.isfinite(e.contact_s):
        return None
    return round(float(np.interp(e.contact_s, e.env.S, e.env.mean_t)), 3)


def _ratio(a: float, b: float) -> float | None:
    return None if not (math.isfinite(a) and math.isfinite(b) and b > 0) else round(a / b, 3)


def fig1(out: Path, cfg: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """Fig. 1: one simulation of examples/fig1.toml; does the tip reach the far side?"""
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml")
    traj = trunkrs.simulate(sc)
    plot_trajectory(traj, sc.obstacles, out / "fig1.png", snapshots=8)
    obstacle = tuple(float(v) for v in np.asarray(sc.obstacles, dtype=float).reshape(-1, 3)[0])
    ox, oy, r = obstacle
    d = math.hypot(ox, oy)
    # The far side: behind the obstacle, inside its shadow seen from the base and beyond its
    # centre (trunkrs.analysis.behind_obstacle).
    half = math.degrees(math.asin(r / d))
    centre = math.degrees(math.atan2(oy, ox))
    behind = behind_obstacle(traj.tip, obstacle)
    tip_angle = np.degrees(polar_angle(traj.tip))
    onsets = [e for e in traj.events if e.kind == "onset"]
    return {
        "files": ["fig1.png"],
        "scenario": "examples/fig1.toml",
        "first_contact_s": onsets[0].t if onsets else None,
        "contact_onsets": len(onsets),
        "final_tip_m": [round(float(v), 4) for v in traj.tip[-1]],
        "max_tip_polar_angle_deg": round(float(tip_angle.max()), 1),
        "shadow_deg": [round(centre - half, 1), round(centre + half, 1)],
        "shadow_beyond_radius_m": round(d, 4),
        "reaches_far_side": bool(behind.any()),
        "first_behind_s": float(traj.t[behind][0]) if behind.any() else None,
    }


def fig2_table1(out: Path, cfg: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """Figs. 2a–c and Table 1: torque and start-angle noise on examples/fig2.toml."""
    sc = trunkrs.load_scenario(EXAMPLES / "fig2.toml")
    study = noise_study(
        sc,
        NOISE,
        runs=cfg["noise_runs"],
        seed=args.seed,
        threads=args.threads,
        progress=not args.quiet,
    )
    write_text(out / "table1.csv", study.to_csv())
    write_text(out / "table1.md", study.to_markdown())
    nominal = trunkrs.simulate(sc)
    obstacles = np.asarray(sc.obstacles, dtype=float).reshape(-1, 3)
    ens = study.ensemble(max(NOISE))
    plot_cartesian(ens, obstacles, out / "fig2a.png", nominal=nominal, max_paths=20)
    plot_radius_envelope(ens, out / "fig2b.png")
    plot_sd(study.ensembles, out / "fig2c.png", title=sd_title(ens))
    rows = [
        {
            "noise_pct": row.noise_pct,
            "runs": row.runs,
            "sd_max_cm": _cm(row.sd_max_m),
            "sd_before_cm": _cm(row.sd_before_m),
            "sd_after_cm": _cm(row.sd_after_m),
            "sd_difference_cm": _cm(row.sd_difference_m),
            "after_over_before": _ratio(row.sd_after_m, row.sd_before_m),
            "sd_share_within_0_1s": _ratio(row.sd_share_0_1s, 1.0),
            "window_s": round(row.window_s, 3) if math.isfinite(row.window_s) else None,
            "contact_s": round(float(e.contact_s), 3) if math.isfinite(e.contact_s) else None,
            "contact_t_s": _contact_time(e),
            "touched": int(e.touched.sum()),
        }
        for row, e in zip(study.table, study.ensembles, strict=True)
    ]
    # The paper's own count: the first 10 runs of the same draws.
    first10 = [sd_metrics(e.take(np.arange(min(10, e.env.runs)))) for e in study.ensembles]
    rows10 = [
        {
            "noise_pct": r.noise_pct,
            "sd_max_cm": _cm(r.sd_max_m),
            "sd_difference_cm": _cm(r.sd_difference_m),
            "after_over_before": _ratio(r.sd_after_m, r.sd_before_m),
            "sd_share_within_0_1s": _ratio(r.sd_share_0_1s, 1.0),
            "contact_s": round(r.contact_s, 3) if math.isfinite(r.contact_s) else None,
        }
        for r in first10
    ]
    return {
        "files": ["fig2a.png", "fig2b.png", "fig2c.png", "table1.csv", "table1.md"],
        "scenario": "examples/fig2.toml",
        "definition": "SD across the runs of the tip's radius r, along each run's normalised arc "
        "length S (the paper's Fig. 2b/2c)",
        "runs_per_amplitude": cfg["noise_runs"],
        "table1": rows,
        "table1_first_10_runs": rows10,
    }


def fig3(out: Path, cfg: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """Figs. 3a–b: ±1 % noise on the obstacle position, exact inputs."""
    sc = trunkrs.load_scenario(EXAMPLES / "fig2.toml")
    res = obstacle_noise_study(
        sc,
        1.0,
        runs=cfg["obstacle_noise_runs"],
        seed=args.seed,
        threads=args.threads,
        progress=not args.quiet,
    )
    ens = res.ensemble
    obstacles = np.asarray(sc.obstacles, dtype=float).reshape(-1, 3)
    plot_cartesian(ens, obstacles, out / "fig3a.png", nominal=trunkrs.simulate(sc))
    plot_sd([ens], out / "fig3b.png", title=sd_title(ens, " (obstacle noise)"))
    position = obstacle_noise_study(
        sc,
        1.0,
        runs=cfg["obstacle_noise_runs"],
        seed=args.seed,
        quantity="position",
        threads=args.threads,
        progress=not args.quiet,
    )
    return {
        "files": ["fig3a.png", "fig3b.png"],
        "definition": "SD of the tip's radius r along S (growth_position: of the tip position, "
        "Fig. 3b caption's words)",
        "growth_position": round(float(position.growth), 3)
        if math.isfinite(position.growth)
        else None,
        "scenario": "examples/fig2.toml",
        "obstacle_noise_pct": 1.0,
        "runs": cfg["obstacle_noise_runs"],
        "touched": int(ens.touched.sum()),
        "contact_s": round(float(ens.contact_s), 3) if math.isfinite(ens.contact_s) else None,
        "sd_at_contact_mm": round(res.sd_before_m * 1e3, 3),
        "sd_after_max_mm": round(res.sd_after_max_m * 1e3, 3),
        "sd_end_mm": round(res.sd_end_m * 1e3, 3),
        "growth": round(float(res.growth), 3) if math.isfinite(res.growth) else None,
    }


def _plan_numbers(res: Any) -> dict[str, Any]:
    def deg(a: float | None) -> float | None:
        return None if a is None else round(math.degrees(a), 1)

    return {
        "feasible": bool(res.feasible),
        "distance_mm": None if res.distance is None else float(f"{res.distance * 1e3:.4g}"),
        "t_closest_s": res.t_closest,
        "velocity_angle_error_deg": deg(res.velocity_angle),
        "orientation_angle_error_deg": deg(res.orientation_angle),
        "generations": res.generations,
        "evaluations": res.evaluations,
        "stop_reason": res.stop_reason,
        "plan_wall_time_s": round(res.wall_time_s, 1),
    }


def fig4(out: Path, cfg: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """Figs. 4a–b: the distance map over (angle, torque) and the GA plan on examples/fig4.toml."""
    sc = trunkrs.load_scenario(EXAMPLES / "fig4.toml")
    gens = cfg["plan_generations"]
    if gens is not None:
        log(f"  --quick: GA capped at {gens} generations (the paper's run: up to 500)", args.quiet)
    res = plan(sc, seed=args.seed, generations=gens, threads=args.threads, progress=not args.quiet)
    n = cfg["map_points"]
    cmap = cost_map(sc, n, n, threads=args.threads, progress=not args.quiet)
    min_abs = float(sc.plan["min_abs_torque"])
    plot_cost_map(cmap, out / "fig4a.png", result=res, min_abs_torque=min_abs)
    plot_plan(sc, res, out / "fig4b.png")
    t_best, a_best, d_best = cmap.argmin()
    return {
        "files": ["fig4a.png", "fig4b.png"],
        "scenario": "examples/fig4.toml",
        "generation_cap": gens,
        "torque_Nm": round(res.torque, 4),
        "angle_rad": round(res.angle, 4),
        **_plan_numbers(res),
        "map_points": [n, n],
        "map_best": {
            "torque_Nm": round(t_best, 4),
            "angle_rad": round(a_best, 4),
            "distance_mm": float(f"{d_best * 1e3:.4g}"),
        },
        "map_blocked": cmap.blocked,
    }


def _movable(name: str, fig: str) -> Callable[[Path, dict[str, Any], argparse.Namespace], Any]:
    def run(out: Path, cfg: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
        sc = trunkrs.load_scenario(EXAMPLES / f"{name}.toml")
        gens = cfg["obstacle_generations"]
        if gens is not None:
            log(f"  --quick: GA capped at {gens} generations (file: 100)", args.quiet)
        res = plan_obstacles(
            sc, seed=args.seed, generations=gens, threads=args.threads, progress=not args.quiet
        )
        plot_plan(sc, res, out / f"{fig}.png")
        roles = res.obstacle_roles or [{}] * len(res.obstacles)
        return {
            "files": [f"{fig}.png"],
            "scenario": f"examples/{name}.toml",
            "generation_cap": gens,
            "obstacles_m": [
                {"x": round(float(x), 4), "y": round(float(y), 4), "r": round(float(r), 4), **ro}
                for (x, y, r), ro in zip(res.obstacles, roles, strict=True)
            ],
            **_plan_numbers(res),
        }

    run.__doc__ = f"{fig}: obstacles placed by the GA on examples/{name}.toml."
    return run


def fig12(out: Path, cfg: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """Fig. 12: workspace from random motions against a rigid arm (examples/fig1.toml)."""
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml")
    ws = workspace(
        sc,
        cfg["workspace_samples"],
        seed=args.seed,
        threads=args.threads,
        progress=not args.quiet,
    )
    plot_workspace(ws, out / "fig12.png")
    return {
        "files": ["fig12.png"],
        "scenario": "examples/fig1.toml",
        "samples": ws.samples,
        "blocked_starts": ws.blocked,
        "failed": ws.failed,
        "flexible_area_m2": round(ws.flexible_area_m2, 4),
        "rigid_area_m2": round(ws.rigid_area_m2, 4),
        "flexible_only_area_cm2": round(ws.flexible_only_area_m2 * 1e4, 1),
    }


Step = Callable[[Path, dict[str, Any], argparse.Namespace], dict[str, Any]]
STEPS: list[tuple[str, str, Step]] = [  # (key for --skip, label, step)
    ("fig1", "Fig. 1", fig1),
    ("fig2", "Figs. 2a-c + Table 1", fig2_table1),
    ("fig3", "Figs. 3a-b", fig3),
    ("fig4", "Figs. 4a-b", fig4),
    ("fig7", "Fig. 7", _movable("movable_a", "fig7")),
    ("fig8", "Fig. 8", _movable("movable_b", "fig8")),
    ("fig9", "Fig. 9", _movable("movable_c", "fig9")),
    ("fig12", "Fig. 12", fig12),
]


def parse_skip(text: str | None) -> set[str]:
    """The step keys of ``--skip`` (comma-separated), checked against :data:`STEPS`."""
    if not text:
        return set()
    keys = {k.strip() for k in text.split(",") if k.strip()}
    known = [k for k, _, _ in STEPS]
    bad = sorted(keys - set(known))
    if bad:
        raise TrunkrsError(
            f"invalid value for `--skip`: {','.join(bad)} (expected some of {known})"
        )
    return keys


def main(argv: list[str] | None = None) -> int:
    """Run every step; returns the exit code (0 ok, 2 invalid input, 130 interrupted)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="output folder (created if missing)")
    p.add_argument("--quick", action="store_true", help="small counts, capped GA generations")
    p.add_argument("--seed", type=int, default=0, help="seed of every stochastic step")
    p.add_argument("--threads", type=int, help="worker threads (default: all cores)")
    p.add_argument("--dpi", type=int, default=90, help="PNG resolution (default 90)")
    p.add_argument(
        "--skip",
        metavar="KEYS",
        help="comma-separated steps to leave out: fig1,fig2,fig3,fig4,fig7,fig8,fig9,fig12",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    args = p.parse_args(argv)
    mode = "quick" if args.quick else "full"
    cfg = SETTINGS[mode]
    try:
        if args.dpi < 20 or args.dpi > 600:
            raise TrunkrsError(f"invalid value for `--dpi`: {args.dpi} (expected 20..600)")
        skip = parse_skip(args.skip)
        out = ensure_writable_dir(Path(args.out))  # before any work
    except TrunkrsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    matplotlib.rcParams["savefig.dpi"] = args.dpi  # the plots that do not fix their own dpi
    manifest: dict[str, Any] = {
        "command": "python examples/reproduce_paper.py " + " ".join(sys.argv[1:] or []),
        "mode": mode,
        "seed": args.seed,
        "threads": args.threads,
        "settings": cfg,
        "skipped": sorted(skip),
        "trunkrs_version": trunkrs.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "figures": {},
    }
    if args.quick:
        log(
            "--quick: smaller ensembles and GA generation caps "
            f"({cfg['plan_generations']} for Fig. 4, {cfg['obstacle_generations']} for Figs. 7-9); "
            "the numbers are indicative, not the full run's",
            args.quiet,
        )
    t_all = time.perf_counter()
    for i, (key, label, step) in enumerate(STEPS, 1):
        if key in skip:
            log(f"[{i}/{len(STEPS)}] {label}: skipped (--skip {key})", args.quiet)
            continue
        log(f"[{i}/{len(STEPS)}] {label} ...", args.quiet)
        t0 = time.perf_counter()
        try:
            numbers = step(out, cfg, args)
        except (KeyboardInterrupt, InterruptedRun):
            manifest["interrupted_at"] = label
            write_text(out / "manifest.json", json.dumps(manifest, indent=2) + "\n")
            print(f"interrupted during {label}; finished figures are in the manifest")
            return EXIT_INTERRUPTED
        shrink_pngs(out, numbers["files"], args.dpi)
        numbers["wall_time_s"] = round(time.perf_counter() - t0, 1)
        manifest["figures"][label] = numbers
        manifest["total_wall_time_s"] = round(time.perf_counter() - t_all, 1)
        write_text(out / "manifest.json", json.dumps(manifest, indent=2, default=float) + "\n")
        log(f"[{i}/{len(STEPS)}] {label}: done in {numbers['wall_time_s']:.1f} s", args.quiet)
    print(
        f"wrote {len(manifest['figures'])} figure sets and manifest.json to {out} in "
        f"{manifest['total_wall_time_s']:.1f} s ({mode} mode)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

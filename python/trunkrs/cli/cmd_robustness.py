"""``trunkrs robustness SCENARIO --out DIR``: the noise study of Table 1 and Fig. 2 (torque and
start-angle noise), the interaction split of Fig. 11, or with ``--obstacle-noise P`` the
obstacle-position study of Fig. 3."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from trunkrs._args import cli_int
from trunkrs.cli._analysis_args import add_common, add_sd_definition, dask_client, parse_list
from trunkrs.limits import DEFAULT_MAX_RUNS

#: The files a study writes into ``--out``.
OUTPUT_FILES = (
    "table1.csv",
    "table1.md",
    "fig2a.png",
    "fig2b.png",
    "fig2c.png",
    "fig11a.png",
    "fig11b.png",
    "fig11.json",
    "obstacle_noise.csv",
    "fig3a.png",
    "fig3b.png",
)

if TYPE_CHECKING:
    import numpy as np

    from trunkrs.simulation import Scenario


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``robustness`` sub-command."""
    p = sub.add_parser(
        "robustness",
        help="noise study (Table 1, Figs. 2, 3, 11): how input or obstacle noise spreads the tip",
        description=(
            "Writes DIR/table1.csv, DIR/table1.md, DIR/fig2a.png (tip paths), DIR/fig2b.png "
            "(radius along S with the SD envelope), DIR/fig2c.png (SD along S), DIR/fig11a.png and "
            "DIR/fig11b.png (runs with and without contact). With --obstacle-noise P the obstacle "
            "centres are perturbed by ±P % instead: DIR/obstacle_noise.csv, DIR/fig3a.png, "
            "DIR/fig3b.png."
        ),
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML (constant torque)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--noise",
        type=parse_list,
        default=[10.0, 25.0, 33.0, 50.0],
        metavar="A,B,..",
        help="noise amplitudes in %% of torque and start angle (default 10,25,33,50)",
    )
    p.add_argument("--runs", type=cli_int(1), default=100, help="runs per amplitude (default 100)")
    p.add_argument(
        "--max-runs",
        type=cli_int(1),
        default=DEFAULT_MAX_RUNS,
        metavar="N",
        help=f"largest number of simulations, amplitudes × --runs (default {DEFAULT_MAX_RUNS}); "
        "raise it explicitly",
    )
    p.add_argument(
        "--obstacle-noise",
        type=float,
        metavar="P",
        help="perturb the obstacle positions by ±P %% instead (Fig. 3)",
    )
    p.add_argument(
        "--figure-noise",
        type=float,
        metavar="A",
        help="amplitude drawn in Figs. 2a/2b (default: the largest)",
    )
    p.add_argument(
        "--split-noise",
        type=float,
        default=30.0,
        metavar="A",
        help="Fig. 11 uses the amplitude nearest this (default 30, the paper's experiments)",
    )
    p.add_argument(
        "--free-runs",
        type=cli_int(0),
        default=5,
        metavar="K",
        help="Fig. 11: K extra runs without obstacles in the no-contact group (default 5)",
    )
    add_sd_definition(p)
    p.add_argument(
        "--paths", type=cli_int(0), default=20, help="tip paths drawn in Figs. 2a/3a (default 20)"
    )
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs robustness``."""
    from trunkrs.analysis._common import AnalysisError, obstacles_of
    from trunkrs.analysis.outputs import ensure_writable_dir
    from trunkrs.limits import cap_error
    from trunkrs.simulation import load_scenario

    levels = 1 if args.obstacle_noise is not None else len(args.noise)
    free = free_runs_of(args)
    total = levels * args.runs + free
    if total > args.max_runs:  # the same count as the API's max_runs= (trunkrs.limits)
        shown = f"{args.runs} × {levels} amplitude(s)" + (f" + {free} free runs" if free else "")
        raise cap_error(
            "--runs", f"{shown} = {total} simulations", args.max_runs, AnalysisError, "--max-runs"
        )
    from trunkrs.outputs import check_not_input

    for name in OUTPUT_FILES:  # a file the study writes must not be the scenario it reads
        check_not_input(Path(args.out) / name, "--out", [("scenario", args.scenario)])
    sc = load_scenario(args.scenario)
    out = ensure_writable_dir(Path(args.out))
    with dask_client(args.dask) as client:
        if args.obstacle_noise is not None:
            return _obstacle(args, sc, out, obstacles_of(sc), client)
        return _inputs(args, sc, out, obstacles_of(sc), client)


def _inputs(
    args: argparse.Namespace, sc: Scenario, out: Path, obstacles: np.ndarray, client: Any
) -> int:
    import time

    import numpy as np

    from trunkrs.analysis.ensemble import run_ensemble
    from trunkrs.analysis.interaction import interaction_split
    from trunkrs.analysis.noise import level_rng, noise_study, perturb
    from trunkrs.analysis.outputs import write_text
    from trunkrs.analysis.plots.robustness import (
        plot_cartesian,
        plot_interaction,
        plot_radius_envelope,
        plot_sd,
        sd_title,
    )
    from trunkrs.simulation import simulate

    t0 = time.perf_counter()
    study = noise_study(sc, args.noise, **_study_options(args, client))
    wall = time.perf_counter() - t0
    write_text(out / "table1.csv", study.to_csv())
    write_text(out / "table1.md", study.to_markdown())
    print(study.to_markdown(), end="")
    print(f"{len(args.noise) * args.runs} simulations in {wall:.1f} s")
    nominal = simulate(sc)
    fig_level = args.figure_noise if args.figure_noise is not None else max(args.noise)
    ens = study.ensemble(fig_level)
    plot_cartesian(ens, obstacles, out / "fig2a.png", nominal=nominal, max_paths=args.paths)
    plot_radius_envelope(ens, out / "fig2b.png")
    plot_sd(study.ensembles, out / "fig2c.png", title=sd_title(study.ensembles[0]))
    split_ens = study.ensemble(args.split_noise)
    free = []
    if args.free_runs > 0:
        rng = level_rng(args.seed, split_ens.noise_pct, stream=3)
        k = args.free_runs
        free_ens = run_ensemble(
            sc,
            torques=perturb(study.nominal_torque, split_ens.noise_pct, k, rng),
            angles=perturb(study.nominal_angle, split_ens.noise_pct, k, rng),
            layouts=[np.zeros((0, 3))] * k,
            label="no obstacle",
            noise_pct=split_ens.noise_pct,
            **_sweep_options(args, client),
        )
        free = free_ens.trajectories
    split = interaction_split(split_ens, free)
    plot_interaction(split, obstacles, out / "fig11a.png", out / "fig11b.png")
    summary = {
        "seed": args.seed,
        "quantity": args.quantity,
        "split_noise_pct": split_ens.noise_pct,
        "touched": split.touched_stats.__dict__,
        "untouched": split.untouched_stats.__dict__,
        "wall_time_s": wall,
    }
    write_text(out / "fig11.json", json.dumps(summary, indent=2) + "\n")
    ts, us = split.touched_stats, split.untouched_stats
    what, key = (
        ("radius", "final_radius_sd_m") if args.quantity == "r" else ("position", "final_sd_m")
    )
    print(
        f"Fig. 11 (±{split_ens.noise_pct:g} %): {ts.runs} runs touched, SD of the final tip "
        f"{what} {_cm(getattr(ts, key))} cm; {us.runs} did not, {_cm(getattr(us, key))} cm"
    )
    print(f"wrote table1.csv, table1.md, fig2a-c.png, fig11a-b.png, fig11.json in {out}")
    return 0


def _sweep_options(args: argparse.Namespace, client: Any) -> dict[str, Any]:
    """The options of every sweep this command runs: ``--threads``, the Dask ``client``, the
    progress bar (off with ``--quiet``) and ``--max-runs``."""
    return {
        "threads": args.threads,
        "client": client,
        "progress": not args.quiet,
        "max_runs": args.max_runs,
    }


def _study_options(args: argparse.Namespace, client: Any) -> dict[str, Any]:
    """:func:`_sweep_options` and the study's ``--runs``, ``--seed``, ``--along`` and
    ``--quantity``."""
    return {
        "runs": args.runs,
        "seed": args.seed,
        "along": args.along,
        "quantity": args.quantity,
        **_sweep_options(args, client),
    }


def free_runs_of(args: argparse.Namespace) -> int:
    """The Fig. 11 runs without obstacles that count towards ``--max-runs``."""
    return 0 if args.obstacle_noise is not None else int(args.free_runs)


def _cm(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v * 100:.2f}"


def _obstacle(
    args: argparse.Namespace, sc: Scenario, out: Path, obstacles: np.ndarray, client: Any
) -> int:
    from trunkrs.analysis.obstacle_noise import obstacle_noise_study
    from trunkrs.analysis.outputs import write_text
    from trunkrs.analysis.plots.robustness import plot_cartesian, plot_sd, sd_title
    from trunkrs.simulation import simulate

    res = obstacle_noise_study(sc, args.obstacle_noise, **_study_options(args, client))
    write_text(out / "obstacle_noise.csv", res.to_csv())
    ens = res.ensemble
    plot_cartesian(ens, obstacles, out / "fig3a.png", nominal=simulate(sc), max_paths=args.paths)
    plot_sd([ens], out / "fig3b.png", title=sd_title(ens, " (obstacle noise)"))
    print(
        f"obstacle noise ±{ens.noise_pct:g} %: {ens.env.runs} runs ({ens.failed} failed), "
        f"{int(ens.touched.sum())} touched; SD at contact {_cm(res.sd_before_m)} cm, largest after "
        f"{_cm(res.sd_after_max_m)} cm (x{res.growth:.2f}), at the end {_cm(res.sd_end_m)} cm"
    )
    print(f"wrote obstacle_noise.csv, fig3a.png, fig3b.png in {out}")
    return 0

"""``trunkrs workspace SCENARIO --samples N --out DIR``: the flexible arm's workspace from random
motions against a rigid arm of the same length (paper Fig. 12)."""

from __future__ import annotations

import argparse
import json

from trunkrs._args import cli_int
from trunkrs.cli._analysis_args import add_common, check_cap, dask_client
from trunkrs.limits import DEFAULT_MAX_SAMPLES, MAX_CELLS


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``workspace`` sub-command."""
    p = sub.add_parser(
        "workspace",
        help="workspace of the flexible arm vs a rigid arm (Fig. 12)",
        description=(
            "Random constant-torque motions (sign ±, |torque| uniform in [plan.min_abs_torque, "
            "max |plan.torque_bounds|], start angle uniform in plan.angle_bounds) mark the cells "
            "their tip passes. Writes DIR/workspace.json (flexible_area_m2, rigid_area_m2, "
            "flexible_only_area_m2, ...) and DIR/workspace.png."
        ),
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML")
    p.add_argument("--samples", type=cli_int(1), default=1000, help="random motions (default 1000)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--cells",
        type=cli_int(2),
        default=160,
        help="grid cells per side over [-L, L], L the chain length "
        f"(default 160, at most {MAX_CELLS})",
    )
    p.add_argument(
        "--max-samples",
        type=cli_int(1),
        default=DEFAULT_MAX_SAMPLES,
        metavar="N",
        help=f"largest --samples accepted (default {DEFAULT_MAX_SAMPLES}); raise it explicitly",
    )
    add_common(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs workspace``."""
    from pathlib import Path

    from trunkrs.analysis.outputs import ensure_writable_dir, write_text
    from trunkrs.analysis.plots.workspace import plot_workspace
    from trunkrs.analysis.workspace import workspace
    from trunkrs.simulation import load_scenario

    check_cap("--samples", args.samples, args.max_samples, "--max-samples")
    check_cap("--cells", args.cells, MAX_CELLS, None)
    from trunkrs.outputs import check_not_input

    for name in ("workspace.json", "workspace.png"):
        check_not_input(Path(args.out) / name, "--out", [("scenario", args.scenario)])
    sc = load_scenario(args.scenario)
    out = ensure_writable_dir(Path(args.out))
    with dask_client(args.dask) as client:
        ws = workspace(
            sc,
            args.samples,
            seed=args.seed,
            cells=args.cells,
            threads=args.threads,
            client=client,
            progress=not args.quiet,
            max_samples=args.max_samples,
        )
    doc = ws.to_dict()
    write_text(out / "workspace.json", json.dumps(doc, indent=2) + "\n")
    plot_workspace(ws, out / "workspace.png")
    print(
        f"{ws.samples} motions ({ws.blocked} blocked starts, {ws.failed} failed) in "
        f"{ws.wall_time_s:.1f} s: flexible {ws.flexible_area_m2:.4f} m², rigid "
        f"{ws.rigid_area_m2:.4f} m², flexible only {ws.flexible_only_area_m2:.4f} m²"
    )
    print(f"wrote workspace.json, workspace.png in {out}")
    return 0

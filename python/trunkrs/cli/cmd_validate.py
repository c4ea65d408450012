"""``trunkrs validate SCENARIO --json OUT``: the scenario in trunkrs and in MuJoCo (an
independent simulator, §4.2), the largest tip deviation, and a plot."""

from __future__ import annotations

import argparse
import json


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``validate`` sub-command."""
    p = sub.add_parser(
        "validate",
        help="compare with the equivalent MuJoCo model (needs trunkrs[validate])",
        description=(
            "Builds the MuJoCo model (hinges, point masses, joint damping as in Eq. 3, a motor "
            "for the base torque), halves its step until it converges, and reports the largest "
            "tip deviation. MuJoCo's contact differs from the paper's: for contact scenes the "
            "deviation before the first contact is reported too."
        ),
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML")
    p.add_argument("--json", required=True, metavar="OUT", help="result JSON to write")
    p.add_argument("--plot", metavar="PNG", help="figure to write (default: OUT with .png)")
    p.add_argument(
        "--timestep",
        type=float,
        default=1e-4,
        help="first MuJoCo step, s, halved until converged (default 1e-4)",
    )
    p.add_argument(
        "--tol", type=float, default=2e-5, help="MuJoCo convergence tolerance, m (default 2e-5)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs validate``."""
    from pathlib import Path

    from trunkrs.analysis._common import check_positive, obstacles_of
    from trunkrs.analysis.mujoco_validate import validate
    from trunkrs.analysis.outputs import ensure_writable_file, write_text
    from trunkrs.plots_validation import plot_validation
    from trunkrs.simulation import load_scenario

    sc = load_scenario(args.scenario)
    check_positive("timestep", args.timestep)
    check_positive("tol", args.tol)
    out = ensure_writable_file(Path(args.json))
    plot = ensure_writable_file(Path(args.plot) if args.plot else out.with_suffix(".png"))
    v = validate(sc, timestep=args.timestep, converge_tol_m=args.tol)
    r = v.result
    write_text(out, json.dumps(r.to_dict(), indent=2) + "\n")
    plot_validation(v, obstacles_of(sc), plot)
    print(
        f"largest tip deviation {r.max_tip_deviation_m * 1e3:.4g} mm "
        f"(before the first contact {r.max_tip_deviation_before_contact_m * 1e3:.4g} mm); "
        f"MuJoCo step {r.mujoco_timestep_s:.3g} s, "
        f"converged to {r.mujoco_convergence_m * 1e3:.3g} mm"
    )
    if r.contact_scene:
        print("note: MuJoCo's soft contact is not the paper's contact model; see docs/analysis.md")
    print(f"wrote {out} and {plot}")
    return 0

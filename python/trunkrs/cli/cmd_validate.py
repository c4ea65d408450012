"""``trunkrs validate SCENARIO --json OUT``: the scenario in trunkrs and in MuJoCo (an
independent simulator, §4.2), the largest tip deviation, and a plot; ``--ensemble N`` runs the
paper's §4.2 ensemble (N noisy runs with the obstacles and N without) in both."""

from __future__ import annotations

import argparse
import json
import sys

from trunkrs._args import cli_int, seed_int
from trunkrs.limits import DEFAULT_MAX_RUNS, MAX_HALVINGS

FIRST_STEP_S = 1e-4
"""s: the first MuJoCo step of a single validation (halved until it converges)."""
ENSEMBLE_STEP_S = 1e-5
"""s: the MuJoCo step of an ensemble (checked once by halving)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``validate`` sub-command."""
    p = sub.add_parser(
        "validate",
        help="compare with the equivalent MuJoCo model (needs trunkrs[validate])",
        description=(
            "Builds the MuJoCo model (hinges, point masses, joint damping as in Eq. 3, a motor "
            "for the base torque, and for contact scenes capsules with MuJoCo's soft contact "
            "tuned to a plastic, sticking contact), halves its step until it converges, and "
            "reports the largest tip deviation. With --ensemble N it runs the paper's §4.2 check "
            "instead: N runs with noisy torque and start angle with the obstacles and N without, "
            "in both simulators, and reports the spread of the tip before and after contact."
        ),
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario TOML")
    p.add_argument("--json", required=True, metavar="OUT", help="result JSON to write")
    p.add_argument("--plot", metavar="PNG", help="figure to write (default: OUT with .png)")
    p.add_argument("--mjcf", metavar="XML", help="also write the MuJoCo model (MJCF) here")
    p.add_argument(
        "--timestep",
        type=float,
        metavar="S",
        help=f"MuJoCo step, s: the first one (default {FIRST_STEP_S:g}), or with --ensemble the "
        f"one used (default {ENSEMBLE_STEP_S:g})",
    )
    p.add_argument(
        "--tol", type=float, default=2e-5, help="MuJoCo convergence tolerance, m (default 2e-5)"
    )
    p.add_argument(
        "--max-halvings",
        type=cli_int(1, MAX_HALVINGS, cap="halvings"),
        default=6,
        help=f"most step halvings (default 6, at most {MAX_HALVINGS})",
    )
    p.add_argument(
        "--friction",
        type=float,
        metavar="MU",
        help="friction coefficient of both simulators (default: the scenario's contact.friction)",
    )
    p.add_argument(
        "--contact",
        choices=("plastic", "mujoco-default"),
        default="plastic",
        help="MuJoCo contact settings: tuned to the paper's plastic, sticking contact, or "
        "MuJoCo's own defaults (default plastic; docs/validation.md)",
    )
    p.add_argument(
        "--ensemble",
        type=cli_int(2),
        metavar="N",
        help="run the §4.2 ensemble, N runs per group",
    )
    p.add_argument(
        "--max-runs",
        type=cli_int(1),
        default=DEFAULT_MAX_RUNS,
        metavar="N",
        help=f"largest --ensemble accepted (default {DEFAULT_MAX_RUNS}); raise it explicitly",
    )
    p.add_argument(
        "--noise",
        type=float,
        default=50.0,
        help="ensemble noise, ± percent of nominal (default 50)",
    )
    p.add_argument("--seed", type=seed_int, default=0, help="ensemble seed (default 0)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry point of ``trunkrs validate``."""
    from pathlib import Path

    from trunkrs.analysis._common import AnalysisError, check_positive, obstacles_of
    from trunkrs.analysis.mujoco_ensemble import with_friction
    from trunkrs.analysis.mujoco_validate import CONTACT_PRESETS, build_mjcf, require_mujoco
    from trunkrs.analysis.outputs import ensure_writable_file, write_text
    from trunkrs.outputs import check_plot, check_writable
    from trunkrs.simulation import load_scenario

    out = Path(args.json)
    plot = Path(args.plot) if args.plot else out.with_suffix(".png")
    check_writable(out, "--json", [("scenario", args.scenario)])
    check_plot(plot, "--plot")
    check_writable(plot, "--plot", [("scenario", args.scenario), ("--json file", out)])
    if args.ensemble is not None:
        from trunkrs.limits import check_cap

        check_cap("--ensemble", args.ensemble, args.max_runs, AnalysisError, "--max-runs")
    check_writable(
        args.mjcf,
        "--mjcf",
        [("scenario", args.scenario), ("--json file", out), ("--plot file", plot)],
    )
    sc = load_scenario(args.scenario)
    if args.friction is not None:
        sc = with_friction(sc, args.friction)
    step = args.timestep
    if step is None:
        step = ENSEMBLE_STEP_S if args.ensemble is not None else FIRST_STEP_S
    check_positive("timestep", step)
    check_positive("tol", args.tol)
    if args.max_halvings < 1:
        raise AnalysisError(f"invalid value for `--max-halvings`: {args.max_halvings} (need >= 1)")
    contact = CONTACT_PRESETS[args.contact]
    out = ensure_writable_file(Path(args.json))
    plot = ensure_writable_file(Path(args.plot) if args.plot else out.with_suffix(".png"))
    mjcf = ensure_writable_file(Path(args.mjcf)) if args.mjcf else None
    require_mujoco()  # a clear error before any work when MuJoCo is missing
    if args.ensemble is not None:
        return _run_ensemble(args, sc, step, contact, out, plot, mjcf)

    from trunkrs.analysis.mujoco_validate import validate
    from trunkrs.analysis.plots.validation import plot_validation

    v = validate(
        sc,
        timestep=step,
        converge_tol_m=args.tol,
        max_halvings=args.max_halvings,
        contact=contact,
    )
    r = v.result
    write_text(out, json.dumps(r.to_dict(), indent=2) + "\n")
    plot_validation(v, obstacles_of(sc), plot)
    if mjcf is not None:
        write_text(mjcf, build_mjcf(sc, r.mujoco_timestep_s, contact, visual_links=True))
    print(
        f"largest tip deviation {r.max_tip_deviation_m * 1e3:.4g} mm "
        f"(before the first contact {r.max_tip_deviation_before_contact_m * 1e3:.4g} mm); "
        f"μ = {r.friction:g}, MuJoCo contact {args.contact}"
    )
    change = f"{r.mujoco_convergence_m * 1e3:.3g} mm"
    if r.converged:
        print(
            f"MuJoCo step {r.mujoco_timestep_s:.3g} s: converged, the last halving moved the tip "
            f"by {change} (--tol {r.converge_tol_m * 1e3:.3g} mm)"
        )
    else:
        print(
            f"warning: MuJoCo did not converge: after {r.halvings} halvings (step "
            f"{r.mujoco_timestep_s:.3g} s) the last one still moved the tip by {change}, more "
            f"than --tol {r.converge_tol_m * 1e3:.3g} mm; the deviation above includes MuJoCo's "
            "own step error of about that size (raise --max-halvings or loosen --tol)",
            file=sys.stderr,
        )
    print(f"wrote {out} and {plot}" + (f" and {mjcf}" if mjcf else ""))
    return 0


def _run_ensemble(args, sc, step, contact, out, plot, mjcf) -> int:  # type: ignore[no-untyped-def]
    from trunkrs.analysis.mujoco_ensemble import validate_ensemble
    from trunkrs.analysis.mujoco_validate import build_mjcf
    from trunkrs.analysis.outputs import write_text
    from trunkrs.analysis.plots.validation import plot_ensemble_validation

    v = validate_ensemble(
        sc,
        runs=args.ensemble,
        noise_pct=args.noise,
        seed=args.seed,
        timestep=step,
        contact=contact,
        max_runs=args.max_runs,
    )
    r = v.result
    write_text(out, json.dumps(r.to_dict(), indent=2) + "\n")
    plot_ensemble_validation(v, plot)
    if mjcf is not None:
        write_text(mjcf, build_mjcf(sc, step, contact, visual_links=True))
    print(
        f"{r.runs} runs with the obstacles ({r.touched} touched, median first contact "
        f"{r.contact_time_s:.3f} s) and {r.runs} without, ±{r.noise_pct:g} %, μ = {r.friction:g}"
    )
    print("spread of the tip [mm]: at contact -> end (end / at contact)")
    for key, s in r.spread.items():
        print(
            f"  {key:17s} {s['at_contact_m'] * 1e3:7.2f} -> {s['final_m'] * 1e3:7.2f} "
            f"({s['final_over_contact']:.2f})"
        )
    dev = r.max_tip_deviation_m
    print(
        f"largest trunkrs-MuJoCo tip deviation: {dev['obstacle'] * 1e3:.3g} mm with the "
        f"obstacles ({r.max_tip_deviation_before_contact_m * 1e3:.2g} mm before contact), "
        f"{dev['free'] * 1e3:.2g} mm without; MuJoCo step {step:g} s, halving it moves the tip "
        f"by {r.mujoco_step_change_m * 1e3:.2g} mm"
    )
    print(f"wrote {out} and {plot}" + (f" and {mjcf}" if mjcf else ""))
    return 0

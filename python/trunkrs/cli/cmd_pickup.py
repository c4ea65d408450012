"""``trunkrs pickup``: the pick-up experiment end to end, on hardware or on the digital twin."""

from __future__ import annotations

import argparse
from pathlib import Path

from trunkrs._args import cli_int, seed_int


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``pickup`` sub-command."""
    p = subparsers.add_parser(
        "pickup",
        help="snapshot -> scene -> plan -> drive while recording -> track -> report",
        description=(
            "Run the pick-up (paper §5.2) into a run folder, one artefact per step; --resume "
            "continues from the last complete step. --twin runs it on the simulated rig (drive "
            "emulator driving the simulator, rendered 120 Hz camera) with no other input. The "
            "motor is switched on only after the calibration, the scene and the plan are valid "
            "and the camera delivered a frame."
        ),
    )
    p.add_argument("--out", required=True, type=Path, metavar="RUN_DIR", help="the run folder")
    p.add_argument("--twin", action="store_true", help="use the digital-twin rig")
    p.add_argument("--camera", metavar="DEV_OR_FILE", help="camera device index or video file")
    p.add_argument("--port", metavar="PORT", help="serial port of the drive")
    p.add_argument("--baud", type=int, default=19200, help="drive baud rate (default 19200)")
    p.add_argument("--calib", type=Path, metavar="JSON", help="file from `trunkrs calibrate`")
    p.add_argument("--motor", type=Path, metavar="TOML", help="motor file (default: bundled)")
    p.add_argument(
        "--template",
        type=Path,
        metavar="TOML",
        help="scenario with the planner's model and GA settings (default: built-in; on the "
        "twin a small GA: population 12, 8 generations)",
    )
    p.add_argument("--markers", type=Path, metavar="JSON", help="marker configuration")
    p.add_argument("--fps", type=float, help="camera frame rate, Hz (default: the camera's)")
    p.add_argument("--rate", type=float, default=None, help="control rate, Hz (default 200; > 0)")
    p.add_argument("--population", type=int, help="GA population (overrides the template)")
    p.add_argument("--generations", type=int, help="GA generations (overrides the template)")
    p.add_argument("--seed", type=int, help="GA seed (overrides the template)")
    p.add_argument("--threads", type=int, help="planner threads (the result does not depend on it)")
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue an existing run folder (an explicit --population, --generations, --seed "
        "or --rate replaces the stored one and redoes the steps from the one that uses it)",
    )
    p.add_argument(
        "--replan",
        action="store_true",
        help="with --resume: plan again with the parameters in RUN_DIR/identify.json "
        "(from `trunkrs identify RUN_DIR`) and redo every later step",
    )
    p.add_argument(
        "--twin-damping", type=float, metavar="NMS", help="the twin's true joint damping"
    )
    p.add_argument("--twin-friction", type=float, metavar="MU", help="the twin's contact friction")
    p.add_argument(
        "--twin-fault",
        metavar="NAME",
        help="inject a drive fault in the twin (peak-current, under-voltage, mute, hang, "
        "corrupt, slow, stall)",
    )
    p.add_argument(
        "--twin-seed",
        type=seed_int,
        default=None,
        metavar="N",
        help="seed of the twin's camera noise and fault randomness (default 1: the same "
        "settings and seed give the same run record)",
    )
    p.add_argument(
        "--twin-clock",
        choices=("virtual", "wall"),
        default=None,
        help="the twin's clock: virtual (default: deterministic, two runs give the same record) "
        "or wall (real time, with the late cycles of a loaded host)",
    )
    p.add_argument(
        "--twin-stall",
        type=float,
        metavar="S",
        help="with --twin-fault stall: how late the stalled reply comes, s (default 0.2)",
    )
    p.add_argument(
        "--twin-fault-after",
        type=cli_int(0, 10**9),
        default=20,
        metavar="N",
        help="... after N torque commands (default 20)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the pick-up; returns the exit code."""
    import dataclasses
    import sys

    from trunkrs.hardware.signals import suspend_if_asked
    from trunkrs.pipeline.pickup import PickupOptions, run_pickup
    from trunkrs.pipeline.report import REPORT
    from trunkrs.pipeline.twin import TwinConfig

    changes = {
        "damping_nm_s_per_rad": args.twin_damping,
        "friction": args.twin_friction,
        "fault": args.twin_fault,
        "clock": args.twin_clock,
        "stall_s": args.twin_stall,
        "seed": args.twin_seed,
    }
    if args.twin_fault:
        changes["fault_after"] = args.twin_fault_after
    # Built (and so validated) before any work: a bad --twin-fault is refused at once.
    twin = dataclasses.replace(TwinConfig(), **{k: v for k, v in changes.items() if v is not None})
    opts = PickupOptions(
        out=args.out,
        twin=args.twin,
        camera=args.camera,
        port=args.port,
        baud=args.baud,
        calib=args.calib,
        motor=args.motor,
        template=args.template,
        markers=args.markers,
        fps=args.fps,
        rate_hz=args.rate,
        population=args.population,
        generations=args.generations,
        seed=args.seed,
        threads=args.threads,
        resume=args.resume,
        replan=args.replan,
        quiet=args.quiet,
        twin_config=twin,
    )
    try:
        run_pickup(opts)
    except BaseException as exc:
        if suspend_if_asked(exc):  # Ctrl-Z: the motor is off, suspended as asked, never resumed
            print("trunkrs pickup: continued after the suspend; the run is over", file=sys.stderr)
        raise
    report = args.out / REPORT
    line = next((ln for ln in report.read_text().splitlines() if ln.startswith("closest")), "")
    print(f"{line} -> {report}", file=sys.stdout)
    return 0

"""``trunkrs emulate-drive``: serve an emulated Elmo drive on a pseudo-terminal and print its path.

    trunkrs emulate-drive            # prints e.g. /dev/pts/3; Ctrl-C to stop
    trunkrs drive --port /dev/pts/3 --torque 0.03 --duration 0.5 --log run.csv

The first line on stdout is the device path (for scripts); everything else goes to stderr."""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
from pathlib import Path
from types import FrameType


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``emulate-drive`` sub-command."""
    p = subparsers.add_parser(
        "emulate-drive",
        help="serve an emulated Elmo drive on a pseudo-terminal (prints the device path)",
        description="Serve a byte-level Elmo drive emulator on a pseudo-terminal; connect "
        "`trunkrs drive --port PATH` to the printed path. Stops on Ctrl-C or SIGTERM.",
    )
    add_arguments(p)
    p.set_defaults(func=run)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Define the options of ``trunkrs emulate-drive`` on ``p``."""
    from trunkrs.hardware.emulator import ALL_FAULTS

    p.add_argument("--no-echo", action="store_true", help="start with EO=0 (default: echo on)")
    p.add_argument(
        "--error-framing",
        choices=("body", "manual"),
        default="body",
        help="error replies as <code>?; (body, default) or <code>;? (manual)",
    )
    p.add_argument("--accept-lf", action="store_true", help="accept LF as a terminator too")
    p.add_argument("--latency", type=float, default=0.0002, help="reply delay, s (default 0.0002)")
    p.add_argument(
        "--line-baud",
        type=int,
        default=None,
        help="send bytes no faster than a real RS-232 line at this baud rate (default: pty speed)",
    )
    p.add_argument("--max-current", type=float, default=20.0, help="the drive's MC, A (default 20)")
    p.add_argument(
        "--motor", type=Path, default=None, help="motor.toml for torque and encoder conversion"
    )
    p.add_argument(
        "--inertia", type=float, default=1.6e-3, help="plant inertia, kg·m² (default 1.6e-3)"
    )
    p.add_argument(
        "--damping", type=float, default=5e-3, help="plant damping, N·m·s/rad (default 5e-3)"
    )
    p.add_argument("--fault", choices=ALL_FAULTS, default=None, help="inject this fault")
    p.add_argument(
        "--fault-after",
        type=int,
        default=0,
        help="... after this many torque commands with the motor on (default 0: at once)",
    )
    p.add_argument(
        "--duration", type=float, default=None, help="stop after this many seconds (default: never)"
    )


def _check(args: argparse.Namespace) -> None:
    """Every number is checked before the pseudo-terminal is opened (exit 2, naming it)."""
    from trunkrs.hardware.errors import ProfileError

    rules = [
        ("--latency", args.latency, 0.0, 10.0, True),
        ("--max-current", args.max_current, 0.0, 1e4, False),
        ("--inertia", args.inertia, 0.0, 1e6, False),
        ("--damping", args.damping, 0.0, 1e6, True),
    ]
    if args.duration is not None:
        rules.append(("--duration", args.duration, 0.0, 1e9, False))
    for flag, value, lo, hi, zero_ok in rules:
        ok = math.isfinite(value) and (value >= lo if zero_ok else value > lo) and value <= hi
        if not ok:
            low = f">= {lo:g}" if zero_ok else f"> {lo:g}"
            raise ProfileError(
                f"invalid value for `{flag}`: {value!r} (must be a finite number {low} and "
                f"<= {hi:g})"
            )
    if args.line_baud is not None:
        from trunkrs.hardware.drive import check_baudrate

        check_baudrate(args.line_baud, "--line-baud")
    if not 0 <= args.fault_after <= 10**9:
        raise ProfileError(f"invalid value for `--fault-after`: {args.fault_after} (0 to 1e9)")


def run(args: argparse.Namespace) -> int:
    """Handler of ``trunkrs emulate-drive``; returns the exit status."""
    _check(args)
    from trunkrs.hardware.emulator import DriveEmulator, EmulatorConfig
    from trunkrs.hardware.emulator_model import DriveModelConfig
    from trunkrs.hardware.motor import load_motor
    from trunkrs.hardware.plant import InertiaDampingPlant

    config = EmulatorConfig(
        echo=not args.no_echo,
        error_framing=args.error_framing,
        accept_lf=args.accept_lf,
        latency_s=args.latency,
        line_baud=args.line_baud,
        model=DriveModelConfig(max_current_a=args.max_current, motor=load_motor(args.motor)),
    )
    plant = InertiaDampingPlant(args.inertia, args.damping)
    stop = threading.Event()

    def on_term(signum: int, frame: FrameType | None) -> None:
        stop.set()

    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, on_term) if main_thread else None
    emulator = DriveEmulator(config, plant)
    try:
        device = emulator.start()
        print(device, flush=True)
        if args.fault is not None:
            if args.fault_after > 0:
                emulator.schedule_fault(args.fault, args.fault_after)
            else:
                emulator.inject(args.fault)
        print(
            f"trunkrs emulate-drive: serving on {device}; connect with "
            f"`trunkrs drive --port {device} --torque 0.03 --duration 0.5`; Ctrl-C to stop",
            file=sys.stderr,
            flush=True,
        )
        try:
            stop.wait(args.duration)
        except KeyboardInterrupt:
            pass
    finally:
        emulator.stop()
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    print(
        f"trunkrs emulate-drive: stopped after {len(emulator.received)} commands; "
        f"motor {'ON' if emulator.model.mo else 'off'}",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    _parser = argparse.ArgumentParser(prog="trunkrs emulate-drive")
    add_arguments(_parser)
    sys.exit(run(_parser.parse_args()))

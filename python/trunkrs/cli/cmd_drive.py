"""``trunkrs drive``: run a torque profile on the base motor through an Elmo drive, safely.

    trunkrs drive --port PORT [--baud 19200] [--motor motor.toml] --torque 0.03 --duration 0.5 \
        --log run.csv
    trunkrs drive --port PORT --profile torque.toml|run.csv [--duration S] --log run2.csv

Exits 0 after a clean run; on any fault, time-out, or signal the motor is switched off first, then
the error is printed and the exit status is non-zero (2; 130 for Ctrl-C)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from trunkrs.errors import HardwareError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``drive`` sub-command."""
    p = subparsers.add_parser(
        "drive",
        help="run a torque profile on the motor through an Elmo drive (current mode)",
        description="Run a constant or piecewise-linear output-torque profile on the base motor "
        "through an Elmo drive in current (torque) mode over RS-232, logging every sample. "
        "The motor is switched off on every exit path.",
    )
    add_arguments(p)
    p.set_defaults(func=run)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Define the options of ``trunkrs drive`` on ``p``."""
    p.add_argument("--port", required=True, help="serial device of the drive (e.g. a pty path)")
    p.add_argument("--baud", type=int, default=19200, help="baud rate (default 19200)")
    p.add_argument(
        "--autobaud", action="store_true", help="auto-detect the baud rate (--baud is tried first)"
    )
    p.add_argument(
        "--motor",
        type=Path,
        default=None,
        help="motor.toml (default: the bundled file with conservative limits)",
    )
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--torque", type=float, help="constant output torque, N·m")
    what.add_argument(
        "--profile",
        type=Path,
        help="TOML with a [torque] table (e.g. a scenario file) or a drive log CSV to replay",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        help="run time, s (required with --torque; default for --profile: its last time)",
    )
    p.add_argument("--rate", type=float, default=200.0, help="control rate, Hz (default 200)")
    p.add_argument("--log", type=Path, default=None, help="write the samples to this CSV")
    p.add_argument(
        "--watchdog", type=float, default=0.25, help="host watchdog interval, s (default 0.25)"
    )
    p.add_argument(
        "--timeout", type=float, default=0.1, help="per-command time-out, s (default 0.1)"
    )
    p.add_argument(
        "--echo",
        choices=("keep", "on", "off"),
        default="keep",
        help="set the drive's echo at start (default: keep what it has)",
    )
    p.add_argument(
        "--clear-faults",
        action="store_true",
        help="start even if MF reports a latched fault (MO=1 clears it)",
    )


def run(args: argparse.Namespace) -> int:
    """Handler of ``trunkrs drive``; returns the exit status."""
    from trunkrs.hardware import (
        ConstantTorque,
        DriveConfig,
        DriveSession,
        ElmoDrive,
        PiecewiseLinearTorque,
        ProfileError,
        SessionConfig,
        load_motor,
        load_profile,
        run_profile,
    )
    from trunkrs.hardware.execute import estimated_max_rate_hz

    motor = load_motor(args.motor)
    limits = (
        f"limit {motor.current_limit_a:g} A (host), CL[1] {motor.continuous_current_a:g} A, "
        f"PL[1] {motor.peak_current_a:g} A; max output torque {motor.max_output_torque_nm:.4g} N·m"
    )
    label = "bundled default motor file (conservative limits)" if args.motor is None else "motor"
    print(f"{label}: {motor.source} — {motor.name}; {limits}")
    if args.torque is not None:
        if args.duration is None:
            raise SystemExit("trunkrs drive: error: --duration is required with --torque")
        profile: ConstantTorque | PiecewiseLinearTorque = ConstantTorque(args.torque)
        duration = args.duration
        peak_nm = abs(args.torque)
    else:
        profile = load_profile(args.profile)
        assert isinstance(profile, PiecewiseLinearTorque | ConstantTorque)
        if isinstance(profile, PiecewiseLinearTorque):
            duration = args.duration if args.duration is not None else float(profile.times_s[-1])
            peak_nm = float(max(abs(profile.values_nm)))
        else:
            if args.duration is None:
                raise SystemExit("trunkrs drive: error: --duration is required for this profile")
            duration = args.duration
            peak_nm = abs(profile.value_nm)
    if peak_nm > motor.max_output_torque_nm:
        print(
            f"warning: |torque| up to {peak_nm:g} N·m is clamped to "
            f"{motor.max_output_torque_nm:.4g} N·m by the current limit",
            file=sys.stderr,
        )
    if args.log is not None and not args.log.parent.resolve().is_dir():
        raise ProfileError(f"cannot write the log: directory {str(args.log.parent)!r} is missing")
    drive_config = DriveConfig(command_timeout_s=args.timeout)
    session_config = SessionConfig(
        watchdog_s=args.watchdog if args.watchdog > 0 else None,
        acknowledge_faults=args.clear_faults,
        echo=None if args.echo == "keep" else args.echo == "on",
    )
    drive = ElmoDrive.open(args.port, args.baud, autodetect=args.autobaud, config=drive_config)
    session = DriveSession(drive, motor, session_config)
    try:
        with drive, session:
            print(
                f"drive: {drive.version!r} on {drive.port_name} at {drive.baudrate} baud, "
                f"MC {session.max_current_a:g} A; motor on"
            )
            wire_hz = estimated_max_rate_hz(drive.baudrate, drive.echo)
            if args.rate > wire_hz:
                print(
                    f"note: at {drive.baudrate} baud (echo {'on' if drive.echo else 'off'}) a "
                    f"real RS-232 line carries at most about {wire_hz:.0f} cycles/s; --rate "
                    f"{args.rate:g} is reachable only on a faster line (or the emulator's pty)",
                    file=sys.stderr,
                )
            summary = run_profile(session, profile, duration, args.rate, args.log)
    except (HardwareError, KeyboardInterrupt):
        _print_stop(session)
        raise
    _print_stop(session)
    print(
        f"ran {summary.samples} samples in {summary.wall_time_s:.3f} s "
        f"({summary.achieved_rate_hz:.1f} Hz achieved of {args.rate:g} Hz; "
        f"{summary.overruns} late cycles); max |current command| "
        f"{summary.max_abs_current_command_a:.5f} A"
    )
    if args.log is not None:
        print(
            f"log: {args.log} — replay in the simulator with: "
            f"python -m trunkrs.hardware.replay {args.log}"
        )
    return 0


def _print_stop(session: object) -> None:
    report = getattr(session, "stop_report", None)
    if report is None:
        return
    if report.motor_off_confirmed:
        print("motor off (confirmed by the drive)", file=sys.stderr)
    else:
        print(
            "WARNING: motor off NOT confirmed by the drive: " + "; ".join(report.errors),
            file=sys.stderr,
        )


if __name__ == "__main__":  # pragma: no cover
    _parser = argparse.ArgumentParser(prog="trunkrs drive")
    add_arguments(_parser)
    try:
        sys.exit(run(_parser.parse_args()))
    except HardwareError as _exc:
        print(f"trunkrs drive: error: {_exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("trunkrs drive: interrupted", file=sys.stderr)
        sys.exit(130)

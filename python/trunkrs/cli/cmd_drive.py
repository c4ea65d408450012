"""``trunkrs drive``: run a torque profile on the base motor through an Elmo drive, safely.

    trunkrs drive --port PORT [--baud 19200] [--motor motor.toml] --torque 0.03 --duration 0.5 \
        --log run.csv
    trunkrs drive --port PORT --profile torque.toml|run.csv [--duration S] --log run2.csv

Every argument (duration, rate, watchdog, time-out, baud rate, profile, motor file, log path) is
checked before the serial port is opened, so a bad argument never switches the motor on; so is a
rate that the watchdog could not survive. Exits 0 after a clean run; on any fault, time-out, lost
line or signal the motor is switched off first, the motor-off line is printed, then the error;
exit status 2 for a bad argument, 4 for a drive fault, time-out or lost connection, 130 for
Ctrl-C or any other signal. Ctrl-Z switches the motor off, then suspends; after ``fg`` the run
ends (it is never resumed)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path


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
        "--watchdog",
        type=float,
        default=0.25,
        help="host watchdog interval, s (> 0; default 0.25)",
    )
    p.add_argument(
        "--no-watchdog",
        action="store_true",
        help="DANGEROUS: run without the host watchdog (the motor keeps its last command if the "
        "host stalls); printed as a warning",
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


def _positive(name: str, value: float | None) -> float:
    from trunkrs.hardware import ProfileError

    if value is None or not math.isfinite(value) or value <= 0:
        raise ProfileError(f"invalid value for `{name}`: {value} (must be a finite number > 0)")
    return float(value)


def _validate(args: argparse.Namespace) -> tuple[object, object, float, float, float | None]:
    """Check every argument before the port is opened. Returns (motor, profile, duration s,
    peak |torque| N·m, watchdog s or None)."""
    from trunkrs.hardware import (
        ConstantTorque,
        PiecewiseLinearTorque,
        ProfileError,
        load_motor,
        load_profile,
    )
    from trunkrs.hardware.drive import check_baudrate
    from trunkrs.hardware.execute import check_loop_timing
    from trunkrs.outputs import check_writable

    check_baudrate(args.baud)
    _positive("--rate", args.rate)
    _positive("--timeout", args.timeout)
    if args.no_watchdog:
        watchdog: float | None = None
    else:
        if args.watchdog == 0:
            raise ProfileError(
                "invalid value for `--watchdog`: 0 (must be > 0; to run without the host "
                "watchdog, which is dangerous, say --no-watchdog)"
            )
        watchdog = _positive("--watchdog", args.watchdog)
    # The real line is at least as fast as --baud claims (auto-baud may find a faster one).
    check_loop_timing(args.rate, watchdog, args.baud)
    motor = load_motor(args.motor)
    if args.torque is not None:
        if not math.isfinite(args.torque):
            raise ProfileError(f"invalid value for `--torque`: {args.torque} (must be finite)")
        if args.duration is None:
            raise ProfileError("invalid value for `--duration`: missing (required with --torque)")
        profile: object = ConstantTorque(args.torque)
        peak_nm = abs(args.torque)
        duration = args.duration
    else:
        profile = load_profile(args.profile)
        if isinstance(profile, PiecewiseLinearTorque):
            duration = args.duration if args.duration is not None else float(profile.times_s[-1])
            peak_nm = float(max(abs(profile.values_nm)))
        else:
            assert isinstance(profile, ConstantTorque)
            if args.duration is None:
                raise ProfileError(
                    "invalid value for `--duration`: missing (required for a constant profile)"
                )
            duration = args.duration
            peak_nm = abs(profile.value_nm)
    duration = _positive("--duration", duration)
    if args.log is not None:
        # --port too: a log written into the serial device would reach the drive as commands
        inputs = [("--profile", args.profile), ("--motor file", args.motor), ("--port", args.port)]
        check_writable(args.log, "--log", inputs)
    return motor, profile, duration, peak_nm, watchdog


def run(args: argparse.Namespace) -> int:
    """Handler of ``trunkrs drive``; returns the exit status."""
    from trunkrs.hardware import DriveConfig, DriveSession, ElmoDrive, SessionConfig, run_profile
    from trunkrs.hardware.execute import estimated_max_rate_hz
    from trunkrs.hardware.signals import suspend_if_asked

    motor, profile, duration, peak_nm, watchdog = _validate(args)
    limits = (
        f"limit {motor.current_limit_a:g} A (host), CL[1] {motor.continuous_current_a:g} A, "
        f"PL[1] {motor.peak_current_a:g} A; max output torque {motor.max_output_torque_nm:.4g} N·m"
    )
    label = "bundled default motor file (conservative limits)" if args.motor is None else "motor"
    print(f"{label}: {motor.source} — {motor.name}; {limits}")
    if watchdog is None:
        print(
            "WARNING: --no-watchdog: the host watchdog is OFF; if this process stalls the motor "
            "keeps its last torque command until the drive's own protections trip",
            file=sys.stderr,
        )
    if peak_nm > motor.max_output_torque_nm:
        print(
            f"warning: |torque| up to {peak_nm:g} N·m is clamped to "
            f"{motor.max_output_torque_nm:.4g} N·m by the current limit",
            file=sys.stderr,
        )
    drive_config = DriveConfig(command_timeout_s=args.timeout)
    session_config = SessionConfig(
        watchdog_s=watchdog,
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
    except BaseException as exc:
        # Every failure after the session started reports whether the motor is off.
        _print_stop(session)
        if suspend_if_asked(exc):  # Ctrl-Z: the motor is off, suspend as asked, never resume
            print(
                "trunkrs drive: continued after the suspend; the run is over (the motor stayed "
                "off and the profile is not resumed)",
                file=sys.stderr,
            )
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
    if report is not None:
        print(report.describe(), file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    _parser = argparse.ArgumentParser(prog="trunkrs drive")
    add_arguments(_parser)
    from trunkrs.errors import TrunkrsError, exit_code

    try:
        sys.exit(run(_parser.parse_args()))
    except KeyboardInterrupt as _exc:
        print("trunkrs drive: interrupted", file=sys.stderr)
        sys.exit(exit_code(_exc))
    except TrunkrsError as _exc:
        print(f"trunkrs drive: error: {_exc}", file=sys.stderr)
        sys.exit(exit_code(_exc))

"""Control-loop rate of ``trunkrs.hardware`` against the drive emulator on a pseudo-terminal.

    PYTHONPATH=python .venv/bin/python benchmarks/drive_rate.py [--duration 2]

The emulator runs in its own process (``trunkrs emulate-drive``), so it does not share the
driver's interpreter; the driver runs here. Each control cycle is one TC (clamped current) + IQ +
PX + VX exchange, with an SR poll every 10 cycles. Reported: achieved cycles per second, late
cycles, and per-cycle time percentiles; first free-running (as fast as the link allows), then at
fixed target rates, then with the emulator throttled to a real RS-232 line speed. The
pseudo-terminal itself has no baud-rate limit; the "wire limit" column is the estimate of
:func:`trunkrs.hardware.execute.estimated_max_rate_hz` for a real line."""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from trunkrs.hardware import (  # noqa: E402
    ConstantTorque,
    DriveConfig,
    DriveSession,
    ElmoDrive,
    SessionConfig,
    load_motor,
    run_profile,
)
from trunkrs.hardware.execute import estimated_max_rate_hz  # noqa: E402


def start_emulator(*extra: str) -> tuple[subprocess.Popen[str], str]:
    """Start ``trunkrs emulate-drive`` in a child process; return it and its device path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "python") + os.pathsep + env.get("PYTHONPATH", "")
    child = subprocess.Popen(
        [sys.executable, "-m", "trunkrs.cli.cmd_emulate_drive", *extra],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    assert child.stdout is not None
    return child, child.stdout.readline().strip()


def measure(
    device: str, rate_hz: float | None, duration_s: float, echo: bool | None, baud: int = 19200
) -> dict[str, float]:
    """Run one constant-torque profile and return the achieved rate and cycle-time statistics."""
    stamps: list[float] = []
    config = SessionConfig(watchdog_s=1.0, echo=echo)
    with ElmoDrive.open(device, baud, config=DriveConfig(command_timeout_s=0.5)) as drive:
        with DriveSession(drive, load_motor(), config) as session:
            summary = run_profile(
                session,
                ConstantTorque(0.03),
                duration_s,
                rate_hz,
                on_sample=lambda s: stamps.append(time.perf_counter()),
            )
            echo_on = drive.echo
    gaps_ms = sorted(1e3 * (b - a) for a, b in zip(stamps, stamps[1:], strict=False))
    p99 = gaps_ms[min(len(gaps_ms) - 1, int(0.99 * len(gaps_ms)))] if gaps_ms else 0.0
    return {
        "achieved_hz": summary.achieved_rate_hz,
        "samples": summary.samples,
        "overruns": summary.overruns,
        "median_ms": statistics.median(gaps_ms) if gaps_ms else 0.0,
        "p99_ms": p99,
        "wire_hz": estimated_max_rate_hz(baud, echo_on),
        "echo": echo_on,
    }


def main() -> int:
    """Run the benchmark and print a Markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0, help="seconds per row (default 2)")
    args = parser.parse_args()
    rows: list[tuple[str, str, str, dict[str, float]]] = []
    cases = [
        ("0.2 ms (default)", ["--latency", "0.0002"]),
        ("0 ms", ["--latency", "0"]),
    ]
    for latency_label, extra in cases:
        child, device = start_emulator(*extra)
        try:
            for echo in (True, False):
                r = measure(device, None, args.duration, echo)
                rows.append((latency_label, "free-running", "on" if echo else "off", r))
            for target in (200.0, 500.0, 1000.0):
                r = measure(device, target, args.duration, True)
                rows.append((latency_label, f"{target:g} Hz", "on", r))
        finally:
            child.terminate()
            child.wait(timeout=30)
    for baud in (19200, 115200):
        child, device = start_emulator("--latency", "0.0002", "--line-baud", str(baud))
        try:
            r = measure(device, None, args.duration, True, baud)
            rows.append((f"0.2 ms, line {baud} baud", "free-running", "on", r))
        finally:
            child.terminate()
            child.wait(timeout=30)
    print(f"control loop on the pty drive emulator, {args.duration:g} s per row, one core each\n")
    print(
        "| emulator reply latency | target | echo | achieved Hz | late cycles | median cycle ms "
        "| p99 cycle ms | wire limit at that baud, Hz |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for latency_label, target, echo, r in rows:
        print(
            f"| {latency_label} | {target} | {echo} | {r['achieved_hz']:.0f} | "
            f"{r['overruns']:.0f}/{r['samples']:.0f} | {r['median_ms']:.2f} | {r['p99_ms']:.2f} | "
            f"{r['wire_hz']:.0f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

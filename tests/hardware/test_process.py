"""Whole processes against the emulator: interpreter exit (atexit), an uncaught exception, SIGKILL
(the log keeps every row written), and the CLI interrupted by SIGINT/SIGTERM."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest
from trunkrs.hardware import read_drive_log
from trunkrs.hardware.emulator import DriveEmulator

from hardware.child_process import emulated_drive, spawn, spawn_python

CHILD_SESSION = """
import sys, time
from trunkrs.hardware import DriveConfig, DriveSession, ElmoDrive, SessionConfig, load_motor
drive = ElmoDrive.open(sys.argv[1], config=DriveConfig(command_timeout_s=1.0))
session = DriveSession(drive, load_motor(), SessionConfig(watchdog_s=5.0))
session.start()                      # deliberately no `with` and no stop()
for k in range(5):
    session.step(0.03, 0.0)
if sys.argv[2] == "exit":
    sys.exit(0)
raise RuntimeError("boom")           # uncaught
"""


def _torques_with_motor_on(emu: DriveEmulator) -> int:
    with emu._cond:
        return sum(1 for r in emu.received if r.text.startswith("TC=") and r.motor_on_before)


@pytest.mark.parametrize("how", ["exit", "raise"])
def test_interpreter_exit_switches_the_motor_off(emulator: DriveEmulator, how: str) -> None:
    child = spawn_python(CHILD_SESSION, emulator.device, how)
    _, err = child.communicate(timeout=60)
    assert child.returncode == (0 if how == "exit" else 1), err
    assert "MO=1" in emulator.commands()
    assert emulator.safe_stop_received()


def _drive_cli(device: str, *extra: str) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "trunkrs.cli.cmd_drive", "--port", device, "--torque", "0.03"]
    cmd += ["--timeout", "1"]  # generous: a loaded machine must not fail a healthy run
    return spawn([*cmd, *extra])


def test_sigkill_keeps_every_logged_row(emulator: DriveEmulator, tmp_path: Path) -> None:
    log = tmp_path / "run.csv"
    child = _drive_cli(emulator.device, "--duration", "60", "--log", str(log), "--watchdog", "5")
    try:
        assert emulator.wait_for(lambda e: _torques_with_motor_on(e) >= 30, timeout_s=60)
        sent = _torques_with_motor_on(emulator)
        child.kill()
    finally:
        child.communicate(timeout=60)
    # row k is written and flushed before torque command k+1 is sent; SIGKILL ran no rename, so
    # the rows are in the log's temporary file next to it (docs/hardware.md)
    (kept,) = tmp_path.glob(".run.*.tmp.csv")
    assert not log.exists()
    assert len(read_drive_log(kept)["t_s"]) >= sent - 1
    # SIGKILL runs no handler, but the drive guardian (a separate process) stops the motor
    assert emulator.wait_for(lambda e: not e.motor_on, timeout_s=20)


@pytest.mark.parametrize(
    ("sig", "code", "message"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 130, "SIGTERM")],
)
def test_cli_signal_switches_the_motor_off(
    emulator: DriveEmulator, tmp_path: Path, sig: int, code: int, message: str
) -> None:
    log = str(tmp_path / "r.csv")
    child = _drive_cli(emulator.device, "--duration", "60", "--log", log, "--watchdog", "3")
    try:
        assert emulator.wait_for(lambda e: _torques_with_motor_on(e) >= 10, timeout_s=60)
        child.send_signal(sig)
        _, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    assert child.returncode == code, err
    assert message in err and "motor off (confirmed by the drive)" in err
    assert emulator.safe_stop_received()


def test_emulate_drive_command_serves_a_drive(tmp_path: Path) -> None:
    with emulated_drive([sys.executable, "-m", "trunkrs.cli.cmd_emulate_drive"]) as (emu, device):
        assert device.startswith("/dev/")
        log = tmp_path / "run.csv"
        drive = _drive_cli(device, "--duration", "0.2", "--log", str(log), "--watchdog", "3")
        out, err = drive.communicate(timeout=60)
        assert drive.returncode == 0, err
        assert "bundled default motor file" in out and "motor off (confirmed" in err
        assert len(read_drive_log(log)["t_s"]) > 1
        emu.send_signal(signal.SIGTERM)
        _, emu_err = emu.communicate(timeout=30)
        assert emu.returncode == 0 and "motor off" in emu_err


def test_emulate_drive_fault_option_makes_drive_fail_safely(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "trunkrs.cli.cmd_emulate_drive"]
    cmd += ["--fault", "peak-current", "--fault-after", "5", "--no-echo"]
    with emulated_drive(cmd) as (emu, device):
        drive = _drive_cli(device, "--duration", "30", "--watchdog", "3")
        _, err = drive.communicate(timeout=60)
        assert drive.returncode == 4, err
        assert "peak_current_exceeded" in err and "motor off (confirmed by the drive)" in err
        emu.send_signal(signal.SIGTERM)
        _, emu_err = emu.communicate(timeout=30)
        assert "motor off" in emu_err

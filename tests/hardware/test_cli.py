"""``trunkrs drive`` through the real CLI entry point (sub-command discovery), in-process."""

from __future__ import annotations

from pathlib import Path

import pytest
import tomllib
from trunkrs.cli import main
from trunkrs.hardware import PiecewiseLinearTorque, load_profile, read_drive_log
from trunkrs.hardware.emulator import DriveEmulator
from trunkrs.hardware.replay import torque_table_from_log


def test_drive_then_replay_the_log(
    emulator: DriveEmulator, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "run.csv"
    argv = ["drive", "--port", emulator.device, "--torque", "0.03", "--duration", "0.2"]
    rc = main([*argv, "--log", str(log), "--timeout", "1", "--watchdog", "3"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "bundled default motor file (conservative limits)" in out.out
    assert "default_motor.toml" in out.out
    assert emulator.safe_stop_received()
    # replay: the log becomes a scenario [torque] table, and a --profile for the drive
    table = tomllib.loads(torque_table_from_log(str(log)))["torque"]
    profile = PiecewiseLinearTorque(table["times"], table["values"])
    assert profile(0.1) == pytest.approx(0.03, rel=0.05)
    assert isinstance(load_profile(log), PiecewiseLinearTorque)
    log2 = tmp_path / "replayed.csv"
    argv = ["drive", "--port", emulator.device, "--profile", str(log), "--log", str(log2)]
    rc = main([*argv, "--timeout", "1", "--watchdog", "3"])
    assert rc == 0, capsys.readouterr().err
    assert read_drive_log(log2)["t_s"][-1] >= table["times"][-1]


def test_drive_fault_exits_nonzero_after_motor_off(
    emulator: DriveEmulator, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    emulator.schedule_fault("peak-current", after_torque_commands=5)
    argv = ["drive", "--port", emulator.device, "--torque", "0.03", "--duration", "30"]
    rc = main([*argv, "--timeout", "1", "--watchdog", "3"])
    err = capsys.readouterr().err
    assert rc == 4  # hardware failure
    assert "peak_current_exceeded" in err and "motor off (confirmed by the drive)" in err
    assert emulator.safe_stop_received()


def test_piecewise_profile_file_and_custom_motor(
    emulator: DriveEmulator, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    profile = tmp_path / "torque.toml"
    profile.write_text('[torque]\nkind = "piecewise"\ntimes = [0, 0.1]\nvalues = [0, 5.0]\n')
    motor = tmp_path / "motor.toml"
    motor.write_text(
        "[motor]\ntorque_constant_nm_per_a = 0.05\ngear_ratio = 80\ngearbox_efficiency = 0.8\n"
        "encoder_counts_per_rev = 4000\n[limits]\ncurrent_limit_a = 0.2\n"
        "continuous_current_a = 0.4\npeak_current_a = 0.8\n"
    )
    argv = ["drive", "--port", emulator.device, "--profile", str(profile), "--motor", str(motor)]
    rc = main([*argv, "--timeout", "1", "--watchdog", "3"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "clamped" in out.err  # 5 N·m is beyond the 0.2 A limit
    assert max(abs(c) for c in emulator.torque_commands_a()) == pytest.approx(0.2)


def test_bad_port_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["drive", "--port", str(tmp_path / "ttyX"), "--torque", "0.01", "--duration", "1"])
    assert rc == 4 and "cannot open serial port" in capsys.readouterr().err

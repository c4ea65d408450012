"""The motor model: conversions, clamping, motor.toml loading and validation."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from trunkrs.hardware import MotorConfigError, MotorModel, default_motor_path, load_motor


def test_bundled_default_is_conservative(motor: MotorModel) -> None:
    assert default_motor_path().is_file()
    assert motor.gear_ratio == 80
    assert "bundled" in motor.source
    # far below the 5 A supply limit of the paper's setup, yet above the paper's torques (0.1 N·m)
    assert motor.peak_current_a <= 5.0
    assert motor.current_limit_a <= motor.continuous_current_a <= motor.peak_current_a
    assert motor.max_output_torque_nm > 0.1


def test_torque_current_round_trip(motor: MotorModel) -> None:
    per_amp = 80 * motor.gearbox_efficiency * motor.torque_constant_nm_per_a
    assert motor.current_for_torque_a(0.03) == pytest.approx(0.03 / per_amp)
    assert motor.torque_for_current_nm(motor.current_for_torque_a(0.03)) == pytest.approx(0.03)
    assert motor.current_for_torque_a(-0.03) == pytest.approx(-0.03 / per_amp)


def test_command_current_is_clamped(motor: MotorModel) -> None:
    assert motor.command_current_a(100.0) == motor.current_limit_a
    assert motor.command_current_a(-100.0) == -motor.current_limit_a
    assert motor.command_current_a(math.inf) == motor.current_limit_a
    assert motor.command_current_a(-math.inf) == -motor.current_limit_a
    with pytest.raises(MotorConfigError):
        motor.command_current_a(math.nan)


def test_counts_to_output_angle(motor: MotorModel) -> None:
    one_output_turn = motor.encoder_counts_per_rev * motor.gear_ratio
    assert motor.counts_to_angle_rad(one_output_turn) == pytest.approx(2 * math.pi)
    assert motor.counts_per_s_to_rad_per_s(one_output_turn) == pytest.approx(2 * math.pi)
    assert motor.angle_to_counts(math.pi) == pytest.approx(one_output_turn / 2)


GOOD = """
[motor]
torque_constant_nm_per_a = 0.05
gear_ratio = 80
gearbox_efficiency = 0.8
encoder_counts_per_rev = 4000
[limits]
current_limit_a = 1.0
continuous_current_a = 1.5
peak_current_a = 3.0
"""


def test_load_custom_motor(tmp_path: Path) -> None:
    path = tmp_path / "motor.toml"
    path.write_text(GOOD)
    m = load_motor(path)
    assert m.torque_constant_nm_per_a == 0.05 and m.encoder_counts_per_rev == 4000
    assert m.peak_duration_s == 1.0  # default
    assert m.source == str(path)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("gear_ratio = 80", "gear_ratio = -80"), "gear_ratio"),
        (("gearbox_efficiency = 0.8", "gearbox_efficiency = 1.2"), "gearbox_efficiency"),
        (("encoder_counts_per_rev = 4000", "encoder_counts_per_rev = 4000.5"), "encoder"),
        (("current_limit_a = 1.0", "current_limit_a = 2.0"), "current_limit_a"),
        (("peak_current_a = 3.0", "peak_current_a = 1.0"), "continuous_current_a"),
        (("gear_ratio = 80", "gear_ratio = 80\nratio = 1"), "unknown key"),
        (("[limits]", "[limit]"), "unknown table"),
        (("gear_ratio = 80", 'gear_ratio = "80"'), "gear_ratio"),
        (("gear_ratio = 80", "gear_ratio = nan"), "gear_ratio"),
        (("gear_ratio = 80\n", ""), "missing"),
        (("[motor]", "[motor"), "not valid TOML"),
    ],
)
def test_bad_motor_files_name_the_key(tmp_path: Path, edit: tuple[str, str], message: str) -> None:
    path = tmp_path / "motor.toml"
    path.write_text(GOOD.replace(*edit))
    with pytest.raises(MotorConfigError, match=message):
        load_motor(path)


def test_missing_motor_file(tmp_path: Path) -> None:
    with pytest.raises(MotorConfigError, match="nope.toml' does not exist"):
        load_motor(tmp_path / "nope.toml")

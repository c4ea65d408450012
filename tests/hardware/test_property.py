"""Property tests (hypothesis): no requested torque ever produces a current command beyond the
limit — neither in the formatted command text nor in what the drive receives through the pty."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from trunkrs.hardware import (
    DriveConfig,
    DriveSession,
    ElmoDrive,
    MotorModel,
    SessionConfig,
    load_motor,
)
from trunkrs.hardware.emulator import DriveEmulator
from trunkrs.hardware.protocol import format_value

torques = st.floats(allow_nan=False, allow_infinity=True)  # every float, subnormals, ±inf
limits = st.floats(min_value=1e-4, max_value=10.0, allow_nan=False)


@st.composite
def motors(draw: st.DrawFn) -> MotorModel:
    limit = draw(limits)
    return MotorModel(
        torque_constant_nm_per_a=draw(st.floats(1e-4, 1.0)),
        gear_ratio=draw(st.floats(1.0, 500.0)),
        gearbox_efficiency=draw(st.floats(0.05, 1.0)),
        encoder_counts_per_rev=draw(st.integers(1, 100_000)),
        current_limit_a=limit,
        continuous_current_a=limit * draw(st.floats(1.0, 2.0)),
        peak_current_a=limit * 2.0,
    )


@settings(max_examples=500, deadline=None, derandomize=True, database=None)
@given(motor=motors(), torque=torques)
def test_formatted_command_never_exceeds_the_limit(motor: MotorModel, torque: float) -> None:
    current = motor.command_current_a(torque)
    text = format_value(current)
    assert abs(float(text)) <= motor.current_limit_a
    assert abs(current) <= motor.current_limit_a
    assert math.copysign(1, current) == math.copysign(1, torque) or current == 0


@settings(max_examples=500, deadline=None, derandomize=True, database=None)
@given(current=st.floats(allow_nan=False, allow_infinity=True), limit=limits)
def test_clamp_then_format_never_exceeds_any_limit(current: float, limit: float) -> None:
    clamped = max(-limit, min(limit, current))
    assert abs(float(format_value(clamped))) <= limit


@pytest.fixture(scope="module")
def live_session() -> Iterator[tuple[DriveEmulator, DriveSession]]:
    """One session for all examples. The watchdog is off here only because hypothesis pauses
    between examples; every other test runs with it."""
    motor = load_motor()
    with DriveEmulator() as emu:
        with ElmoDrive.open(emu.device, config=DriveConfig(command_timeout_s=1.0)) as drive:
            config = SessionConfig(watchdog_s=None, motor_on_timeout_s=3.0, stop_timeout_s=0.5)
            with DriveSession(drive, motor, config) as session:
                yield emu, session
        assert emu.safe_stop_received()


@settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(torque=torques, limit=limits, current=st.floats(allow_nan=False))
def test_drive_never_receives_a_current_beyond_the_limit(
    live_session: tuple[DriveEmulator, DriveSession], torque: float, limit: float, current: float
) -> None:
    emu, session = live_session
    n = len(emu.commands())
    sample = session.step(torque, 0.0)  # the session's path: torque -> clamped current
    session.drive.set_current_a(current, limit)  # the driver's own clamp, any limit
    received = [c for c in emu.commands()[n:] if c.startswith("TC=")]
    assert len(received) == 2
    first, second = (float(c[3:]) for c in received)
    assert abs(first) <= session.motor.current_limit_a
    assert first == sample.current_command_a
    assert abs(second) <= limit

"""ElmoDrive through a real pseudo-terminal: sync, echo on/off, both error framings, EC look-up,
time-outs, resynchronisation after garbage, host-side clamping."""

from __future__ import annotations

import pytest
from trunkrs.hardware import (
    DriveConfig,
    DriveConnectionError,
    DriveError,
    DriveProtocolError,
    DriveTimeout,
    ElmoDrive,
)
from trunkrs.hardware.emulator import DriveEmulator


@pytest.mark.parametrize("echo", [True, False])
@pytest.mark.parametrize("framing", ["body", "manual"])
def test_queries_and_typed_errors(make_emulator, open_drive, echo: bool, framing: str) -> None:
    emu = make_emulator(echo=echo, error_framing=framing)
    drive = open_drive(emu)
    assert drive.echo is echo
    assert drive.query("VR") == "trunkrs Elmo emulator 1.0"
    assert drive.query_float("MC") == 20.0
    with pytest.raises(DriveError) as info:
        drive.assign("UM", 9)  # out of range
    assert (info.value.code, info.value.meaning, info.value.command) == (
        21,
        "operand out of range",
        "UM=9",
    )
    drive.assign("UM", 1)
    drive.assign("MO", 1)
    with pytest.raises(DriveError) as info:
        drive.assign("UM", 1)  # code 57 is the printable byte '9' on the wire
    assert info.value.code == 57 and info.value.meaning == "motor must be off"
    with pytest.raises(DriveError) as info:
        drive.query("XY")
    assert info.value.code == 2 and "bad command" in str(info.value)
    # the driver stays in step after errors
    assert drive.query_int("MO") == 1
    assert drive.status().motor_on
    assert drive.faults().ok


def test_echo_can_be_switched_both_ways(emulator: DriveEmulator, open_drive) -> None:
    drive = open_drive(emulator)
    assert drive.echo
    drive.set_echo(False)
    assert not drive.echo and drive.query_int("EO") == 0
    drive.set_echo(True)
    assert drive.echo and drive.query_int("EO") == 1


def test_hex_replies_are_parsed(emulator: DriveEmulator, open_drive) -> None:
    drive = open_drive(emulator)
    drive.assign("HX", 1)
    assert drive.query_int("UM") == 5
    assert drive.status().unit_mode == 5


def test_autodetect_baudrate(emulator: DriveEmulator) -> None:
    with ElmoDrive.open(emulator.device, 57600, autodetect=True) as drive:
        assert drive.baudrate == 57600  # the first candidate that answers is kept
        assert drive.query_int("EO") == 1


def test_tc_only_through_the_clamping_setter(emulator: DriveEmulator, open_drive) -> None:
    drive = open_drive(emulator)
    drive.assign("UM", 1)
    with pytest.raises(ValueError, match="set_current_a"):
        drive.assign("TC", 3.0)
    assert drive.set_current_a(3.0, limit_a=0.25) == 0.25
    assert drive.set_current_a(-3.0, limit_a=0.25) == -0.25
    with pytest.raises(ValueError):
        drive.set_current_a(float("nan"), limit_a=0.25)
    assert emulator.torque_commands_a() == [0.25, -0.25]


def test_corrupted_replies_are_resynchronised(emulator: DriveEmulator, open_drive) -> None:
    drive = open_drive(emulator)
    emulator.inject("corrupt")  # the next 3 replies have one flipped byte each
    values = [drive.query_int("EO") for _ in range(3)]
    assert values == [1, 1, 1]
    assert drive.resyncs >= 1
    assert emulator.bare_terminators >= 1  # the resync's bare CR reached the drive


def test_persistent_garbage_raises_protocol_error(make_emulator, open_drive) -> None:
    emu = make_emulator(corrupt_count=10_000)
    drive = open_drive(emu)
    emu.inject("corrupt")
    with pytest.raises(DriveProtocolError) as info:
        drive.query_int("PX")
    assert info.value.command == "PX"


def test_no_answer_raises_timeout(emulator: DriveEmulator, open_drive) -> None:
    drive = open_drive(emulator, config=DriveConfig(command_timeout_s=0.05, retries=1))
    emulator.inject("hang")
    with pytest.raises(DriveTimeout) as info:
        drive.query("VR")
    assert info.value.command == "VR"


def test_slow_replies_within_the_timeout_work(make_emulator, open_drive) -> None:
    emu = make_emulator(slow_latency_s=0.02)
    drive = open_drive(emu)  # 1 s time-out
    emu.inject("slow")
    assert drive.query_int("EO") == 1


def test_sync_fails_cleanly_on_a_dead_line(make_emulator) -> None:
    emu = make_emulator()
    emu.inject("hang")
    with pytest.raises(DriveTimeout, match="no answer"):
        ElmoDrive.open(emu.device, config=DriveConfig(command_timeout_s=0.05, retries=1))


def test_bad_port_raises_connection_error(tmp_path) -> None:
    with pytest.raises(DriveConnectionError, match="cannot open"):
        ElmoDrive.open(str(tmp_path / "no-such-tty"))


def test_port_is_opened_exclusively(emulator: DriveEmulator, open_drive) -> None:
    open_drive(emulator)
    with pytest.raises(DriveConnectionError, match="cannot open"):
        ElmoDrive.open(emulator.device)

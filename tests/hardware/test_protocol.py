"""Pure protocol helpers: formatting, reply classification, register decoding."""

from __future__ import annotations

import math

import pytest
from trunkrs.hardware import protocol
from trunkrs.hardware.protocol import DriveStatus, decode_mf, format_command, format_value


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (0.0, "0.00000"),
        (-0.0, "0.00000"),
        (0.123456789, "0.12345"),
        (-0.123456789, "-0.12345"),
        (0.999999999, "0.99999"),  # truncated, never rounded up
        (1e-9, "0.00000"),
        (-1e-9, "0.00000"),
        (2.5, "2.50000"),
        (1e-5, "0.00001"),
    ],
)
def test_format_value_truncates_toward_zero_without_exponent(value: float, text: str) -> None:
    assert format_value(value) == text
    assert "e" not in format_value(value).lower()


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e30])
def test_format_value_refuses_non_finite_and_huge(bad: float) -> None:
    with pytest.raises(ValueError):
        format_value(bad)


def test_format_command() -> None:
    assert format_command("mo") == "MO"
    assert format_command("PL", 1, 2.0) == "PL[1]=2.00000"
    assert format_command("UM", value=1) == "UM=1"
    with pytest.raises(ValueError):
        format_command("M0")


def test_error_body_detection_both_framings() -> None:
    # field-tested framing "<code>?;": the body ends with "?"
    assert protocol.looks_like_error_body(b"\x02?", assignment=False)
    assert protocol.looks_like_error_body(b"9?", assignment=True)
    # manual framing "<code>;?": body is the bare code byte
    assert protocol.looks_like_error_body(b"\x15", assignment=False)
    assert protocol.looks_like_error_body(b"9", assignment=True)  # assignments reply empty
    # successes
    assert not protocol.looks_like_error_body(b"", assignment=True)
    assert not protocol.looks_like_error_body(b"-0.2562673", assignment=False)
    assert not protocol.looks_like_error_body(b"12345", assignment=False)


def test_status_register_decoding() -> None:
    sr = DriveStatus((1 << 4) | (1 << 7) | (1 << 13))
    assert sr.motor_on and sr.unit_mode == 1 and sr.current_limited
    assert not sr.faulted and sr.servo_status == "ok"
    uv = DriveStatus(0x1 | (0b001 << 1) | (1 << 6))
    assert uv.drive_problem and uv.servo_status == "under-voltage" and uv.motor_failure
    assert uv.faulted and not uv.motor_on
    assert "drive problem (under-voltage)" in uv.flags
    # C2's SR&0xF values: 3 under-voltage, 5 over-voltage, 11 short, 13 over-temperature
    names = [DriveStatus(v).servo_status for v in (3, 5, 11, 13)]
    assert names == ["under-voltage", "over-voltage", "short circuit", "over-temperature"]


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (0x8, ["peak_current_exceeded"]),
        (0x3000, ["drive_fault", "drive fault: under-voltage"]),
        (0x5000, ["drive_fault", "drive fault: over-voltage"]),
        (0xB000, ["drive_fault", "drive fault: short circuit"]),
        (0xD000, ["drive_fault", "drive fault: over-temperature"]),
        (0x200000, ["motor_stuck"]),
    ],
)
def test_motor_fault_decoding(value: int, expected: list[str]) -> None:
    faults = decode_mf(value)
    assert list(faults.flags) == expected
    assert not faults.ok


def test_motor_fault_zero_and_unknown_bits() -> None:
    assert decode_mf(0).ok and str(decode_mf(0)) == "no fault"
    assert any("unknown" in f for f in decode_mf(0x2).flags)


def test_parse_int_decimal_and_hex() -> None:
    assert protocol.parse_int("12345") == 12345
    assert protocol.parse_int("-7") == -7
    assert protocol.parse_int("0x1F") == 31
    with pytest.raises(ValueError):
        protocol.parse_int("1#3")


def test_error_table_meanings() -> None:
    assert protocol.error_meaning(57) == "motor must be off"
    assert "not in trunkrs's table" in protocol.error_meaning(250)
    assert "EC could not be read" in protocol.error_meaning(None)

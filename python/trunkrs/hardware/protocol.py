"""The Elmo two-letter ASCII interpreter as trunkrs uses it over RS-232: command formatting, reply
classification, error codes and the status (``SR``) and motor-fault (``MF``) registers.

Pure functions only (no I/O), shared by the driver (:mod:`trunkrs.hardware.drive`) and the emulator
(:mod:`trunkrs.hardware.emulator`). See ``docs/hardware.md`` for which parts of the protocol are
documented by the vendor and which are inferred defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import ROUND_DOWN, Decimal
from enum import IntFlag

CR = b"\r"
"""Command terminator trunkrs sends (the drive also accepts ``;``)."""
REPLY_END = b";"
"""Every reply ends with ``;``."""
ERROR_MARK = b"?"
"""Marks an error reply: ``<code>?;`` (field-tested framing) or ``<code>;?`` (manual framing)."""

VALUE_DECIMALS = 5
"""Decimals sent for real values (10 µA resolution for currents); never exponent notation."""

ERROR_CODES: dict[int, str] = {
    2: "bad command",
    3: "bad index",
    5: "unexpected character",
    12: "not available in this unit mode",
    18: "empty assign",
    19: "syntax error",
    21: "operand out of range",
    23: "command cannot be assigned",
    25: "not valid while moving",
    32: "communication error (UART overrun, parity, noise or framing)",
    51: "inhibit/abort input active, motor cannot start",
    57: "motor must be off",
    58: "motor must be on",
    60: "bad unit mode",
    66: "amplifier not ready",
    97: "RS-232 receive buffer overflow",
    110: "number too long",
    162: "badly formatted number",
    164: "EC command (not an error)",
}


def error_meaning(code: int | None) -> str:
    """Human description of a drive error code (``EC``)."""
    if code is None:
        return "unknown error (EC could not be read)"
    return ERROR_CODES.get(code, f"error code {code} (not in trunkrs's table)")


class MotorFault(IntFlag):
    """Single-bit flags of the motor-fault register ``MF`` (bits 13–15 carry the drive-fault detail,
    see :func:`decode_mf`)."""

    RESOLVER_NOT_READY = 0x1
    FEEDBACK_LOSS = 0x4
    PEAK_CURRENT_EXCEEDED = 0x8
    INHIBIT = 0x10
    TWO_HALLS_CHANGED = 0x40
    SPEED_TRACKING_ERROR = 0x80
    POSITION_TRACKING_ERROR = 0x100
    INCONSISTENT_DATABASE = 0x200
    ECAM = 0x400
    CAN_HEARTBEAT = 0x800
    DRIVE_FAULT = 0x1000
    ELECTRICAL_ZERO_NOT_FOUND = 0x10000
    SPEED_LIMIT = 0x20000
    STACK_OVERFLOW = 0x40000
    CPU_EXCEPTION = 0x80000
    MOTOR_STUCK = 0x200000
    POSITION_LIMIT = 0x400000
    CANNOT_START_MOTOR = 0x20000000


SERVO_STATUS: dict[int, str] = {
    0b000: "ok",
    0b001: "under-voltage",
    0b010: "over-voltage",
    0b101: "short circuit",
    0b110: "over-temperature",
}
"""Meaning of the 3-bit drive-fault detail (SR bits 1–3, MF bits 13–15)."""

MF_DETAIL_SHIFT = 13
SR_MOTOR_ON = 1 << 4
SR_MOTOR_FAILURE = 1 << 6
SR_CURRENT_LIMITED = 1 << 13


@dataclass(frozen=True)
class MotorFaults:
    """Decoded ``MF`` register. ``flags`` lists every set fault by name; ``ok`` is true for 0."""

    raw: int
    flags: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """True when no fault bit is set."""
        return self.raw == 0

    def __str__(self) -> str:
        return "no fault" if self.ok else f"MF=0x{self.raw:X} ({', '.join(self.flags)})"


def decode_mf(value: int) -> MotorFaults:
    """Decode the motor-fault register ``MF`` into named flags."""
    names = [flag.name.lower() for flag in MotorFault if value & flag.value and flag.name]
    if value & MotorFault.DRIVE_FAULT:
        detail = (value >> MF_DETAIL_SHIFT) & 0b111
        names.append(f"drive fault: {SERVO_STATUS.get(detail, f'detail {detail:03b}')}")
    known = sum(int(f.value) for f in MotorFault) | (0b111 << MF_DETAIL_SHIFT)
    if value & ~known:
        names.append(f"unknown bits 0x{value & ~known:X}")
    return MotorFaults(raw=value, flags=tuple(names))


@dataclass(frozen=True)
class DriveStatus:
    """Decoded status register ``SR`` (bit table of the SimplIQ command reference)."""

    raw: int

    @property
    def drive_problem(self) -> bool:
        """Bit 0: the drive has a problem; details in :attr:`servo_status`."""
        return bool(self.raw & 0x1)

    @property
    def servo_status(self) -> str:
        """Bits 1–3: ``ok``, ``under-voltage``, ``over-voltage``, ``short circuit``, ..."""
        detail = (self.raw >> 1) & 0b111
        return SERVO_STATUS.get(detail, f"detail {detail:03b}")

    @property
    def motor_on(self) -> bool:
        """Bit 4: the power stage is on (MO=1)."""
        return bool(self.raw & SR_MOTOR_ON)

    @property
    def reference_mode(self) -> bool:
        """Bit 5: reference mode (RM)."""
        return bool(self.raw & 0x20)

    @property
    def motor_failure(self) -> bool:
        """Bit 6: a motor failure is latched (see ``MF``)."""
        return bool(self.raw & SR_MOTOR_FAILURE)

    @property
    def unit_mode(self) -> int:
        """Bits 7–9: the unit mode (1 = torque/current)."""
        return (self.raw >> 7) & 0b111

    @property
    def current_limited(self) -> bool:
        """Bit 13: the current is limited to the continuous limit CL[1]."""
        return bool(self.raw & SR_CURRENT_LIMITED)

    @property
    def motion_status(self) -> int:
        """Bits 14–15: motion status (MS)."""
        return (self.raw >> 14) & 0b11

    @property
    def cpu_exception(self) -> bool:
        """Bit 27: CPU exception."""
        return bool(self.raw & (1 << 27))

    @property
    def faulted(self) -> bool:
        """True when the drive reports a problem, a latched motor failure or a CPU exception."""
        return self.drive_problem or self.motor_failure or self.cpu_exception

    @property
    def flags(self) -> tuple[str, ...]:
        """Names of the set flags."""
        names = []
        if self.drive_problem:
            names.append(f"drive problem ({self.servo_status})")
        if self.motor_on:
            names.append("motor on")
        if self.reference_mode:
            names.append("reference mode")
        if self.motor_failure:
            names.append("motor failure latched")
        if self.current_limited:
            names.append("current limited to CL[1]")
        if self.cpu_exception:
            names.append("CPU exception")
        if self.raw & (1 << 28):
            names.append("stopped by limit switch")
        if self.raw & (1 << 29):
            names.append("user-program error")
        return tuple(names)

    def __str__(self) -> str:
        flags = ", ".join(self.flags) or "no flags"
        return f"SR=0x{self.raw:X} (UM={self.unit_mode}; {flags})"


def encode_servo_detail(name: str) -> int:
    """The 3-bit code of a :data:`SERVO_STATUS` name (inverse lookup, for the emulator)."""
    for code, text in SERVO_STATUS.items():
        if text == name:
            return code
    raise KeyError(name)


def format_value(value: float, decimals: int = VALUE_DECIMALS) -> str:
    """Format a real value as a plain decimal literal, truncated toward zero.

    Truncation (never rounding up) guarantees that ``abs(float(text)) <= abs(value)``, so a value
    clamped on the host can never grow past its limit in formatting. Raises ``ValueError`` for
    NaN and infinities."""
    if not math.isfinite(value):
        raise ValueError(f"cannot send non-finite value {value!r} to the drive")
    if abs(value) >= 1e12:
        raise ValueError(f"value {value!r} is too large to send to the drive")
    quantum = Decimal(1).scaleb(-decimals)
    text = format(Decimal(value).quantize(quantum, rounding=ROUND_DOWN), "f")
    if text.startswith("-") and Decimal(text) == 0:
        text = text[1:]
    return text


def format_command(
    mnemonic: str, index: int | None = None, value: float | int | None = None
) -> str:
    """Build one command without terminator: ``MN``, ``MN[i]``, ``MN=v`` or ``MN[i]=v``."""
    if len(mnemonic) != 2 or not mnemonic.isalpha():
        raise ValueError(f"mnemonic must be two letters, got {mnemonic!r}")
    text = mnemonic.upper()
    if index is not None:
        text += f"[{int(index)}]"
    if value is not None:
        text += "=" + (str(value) if isinstance(value, int) else format_value(float(value)))
    return text


def is_assignment(command: str) -> bool:
    """True for ``MN=v`` commands (their success reply has an empty body)."""
    return "=" in command


def parse_int(body: str) -> int:
    """Parse an integer reply body (decimal, or ``0x…`` hex after HX=1)."""
    text = body.strip()
    if text.lower().startswith(("0x", "-0x")):
        return int(text, 16)
    return int(text)


def parse_float(body: str) -> float:
    """Parse a real reply body."""
    value = float(body.strip())
    if not math.isfinite(value):
        raise ValueError(f"non-finite value {body!r}")
    return value


def looks_like_error_body(body: bytes, assignment: bool) -> bool:
    """Decide whether a reply body (the bytes before ``;``) is an error.

    The field-tested framing ends the body with ``?``. In the manual framing (``<code>;?``) the body
    is the binary error-code byte: any non-empty body of an assignment, or a body holding a control
    or non-ASCII byte, is an error (a ``?`` follows the ``;``)."""
    if body.endswith(ERROR_MARK):
        return True
    if assignment:
        return len(body) > 0
    return any(b < 0x20 or b >= 0x7F for b in body)


__all__ = [
    "CR",
    "ERROR_CODES",
    "ERROR_MARK",
    "REPLY_END",
    "SERVO_STATUS",
    "VALUE_DECIMALS",
    "DriveStatus",
    "MotorFault",
    "MotorFaults",
    "decode_mf",
    "encode_servo_detail",
    "error_meaning",
    "format_command",
    "format_value",
    "is_assignment",
    "looks_like_error_body",
    "parse_float",
    "parse_int",
]

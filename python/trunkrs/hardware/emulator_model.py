"""The emulated drive's interpreter and physics, independent of any byte transport.

:class:`DriveModel` executes one command line (``MN``, ``MN[i]``, ``MN=v``) and returns the reply
body or an error code, and advances the current loop and the plant with wall-clock time:

- current loop: ``i_cmd = TC`` clamped to ``±PL[1]`` (to ``±CL[1]`` after ``PL[2]`` s above
  ``CL[1]``, until the filtered current falls below ``0.9 CL[1]``; SR bit 13 meanwhile);
  ``IQ`` follows ``i_cmd`` with a first-order lag; ``IQ = 0`` while ``MO = 0``;
- plant: the output torque ``N * eta * Kt * IQ`` drives a :class:`~trunkrs.hardware.plant.Plant`;
  its angle and speed become ``PX`` and ``VX`` (encoder counts on the motor side).

The error-code mapping follows ``docs/hardware.md`` (itself inferred from the public manuals)."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from trunkrs.hardware import protocol
from trunkrs.hardware.motor import MotorModel, load_motor
from trunkrs.hardware.plant import InertiaDampingPlant, Plant

_COMMAND = re.compile(r"^([A-Za-z]{2})(?:\[(\d{1,3})\])?(?:=(.*))?$")
_NUMBER = re.compile(r"^[+-]?(?:\d+(?:\.\d*)?|\.\d+)$")
_MAX_NUMBER_CHARS = 20
_MAX_SUBSTEP_S = 5e-4
_MAX_ADVANCE_S = 1.0

FAULTS = ("peak-current", "under-voltage")
"""Drive faults the model can raise (communication faults live in the emulator)."""


class CommandError(Exception):
    """Internal: the command fails with drive error ``code``."""

    def __init__(self, code: int) -> None:
        super().__init__(code)
        self.code = code


@dataclass
class DriveModelConfig:
    """Settings of the emulated drive (currents in A, times in s)."""

    max_current_a: float = 20.0
    """MC, the drive's maximum current (read only)."""
    current_time_constant_s: float = 1e-3
    version: str = "trunkrs Elmo emulator 1.0"
    motor: MotorModel = field(default_factory=load_motor)
    """Converts IQ to output torque and the plant's angle/speed to encoder counts."""


class DriveModel:
    """State machine of the emulated drive. Not thread-safe: the emulator serialises calls."""

    def __init__(self, config: DriveModelConfig | None = None, plant: Plant | None = None):
        self.config = config or DriveModelConfig()
        self.plant: Plant = plant if plant is not None else InertiaDampingPlant()
        self.motor = self.config.motor
        self.eo = 1
        self.hx = 0
        self.um = 5
        self.mo = 0
        self.tc_a = 0.0
        self.pl = {1: 0.0, 2: 3.0}
        self.cl = {1: 0.0, 2: 0.0, 3: 60.0}
        self.mf = 0
        self.servo_detail = 0
        self.persistent_fault = False
        self.ec = 0
        self.iq_a = 0.0
        self.position_offset_counts = 0
        self.angle_rad = 0.0
        self.omega_rad_per_s = 0.0
        self.current_limited = False
        self._peak_time_s = 0.0
        self._avg_abs_current_a = 0.0
        self._last_s: float | None = None

    # ------------------------------------------------------------------------------- physics
    def limited_command_a(self) -> float:
        """The current reference after the drive's limits (DV[1]), A."""
        if not (self.mo == 1 and self.um == 1):
            return 0.0
        limit = self.cl[1] if self.current_limited else self.pl[1]
        return max(-limit, min(limit, self.tc_a))

    def advance(self, now_s: float) -> None:
        """Advance the current loop and the plant to the time ``now_s`` (monotonic seconds)."""
        if self._last_s is None:
            self._last_s = now_s
            return
        dt = min(max(0.0, now_s - self._last_s), _MAX_ADVANCE_S)
        self._last_s = now_s
        steps = max(1, math.ceil(dt / _MAX_SUBSTEP_S)) if dt > 0 else 0
        for _ in range(steps):
            self._substep(dt / steps)

    def _substep(self, h: float) -> None:
        target = self.limited_command_a()
        if self.mo == 1:
            tau = self.config.current_time_constant_s
            self.iq_a += (target - self.iq_a) * (1.0 - math.exp(-h / tau))
        else:
            self.iq_a = 0.0
        cl1, pl2 = self.cl[1], max(self.pl[2], 1e-3)
        self._avg_abs_current_a += (abs(self.iq_a) - self._avg_abs_current_a) * min(1.0, h / pl2)
        if self.current_limited:
            if self._avg_abs_current_a < 0.9 * cl1:
                self.current_limited = False
                self._peak_time_s = 0.0
        elif abs(self.iq_a) > cl1 and cl1 < self.pl[1]:
            self._peak_time_s += h
            if self._peak_time_s >= self.pl[2]:
                self.current_limited = True
        else:
            self._peak_time_s = max(0.0, self._peak_time_s - h)
        torque = self.motor.torque_for_current_nm(self.iq_a)
        self.angle_rad, self.omega_rad_per_s = self.plant.advance(torque, h)

    # -------------------------------------------------------------------------------- faults
    def inject_fault(self, kind: str) -> None:
        """Raise a drive fault: ``peak-current`` (MF 0x8, clears on the next MO=1) or
        ``under-voltage`` (MF 0x3000, SR servo status 001; persists until :meth:`clear_faults`).
        Either switches the motor off."""
        if kind == "peak-current":
            self.mf |= int(protocol.MotorFault.PEAK_CURRENT_EXCEEDED)
        elif kind == "under-voltage":
            detail = protocol.encode_servo_detail("under-voltage")
            self.mf |= int(protocol.MotorFault.DRIVE_FAULT) | (detail << protocol.MF_DETAIL_SHIFT)
            self.servo_detail = detail
            self.persistent_fault = True
        else:
            raise ValueError(f"unknown fault {kind!r}; choose from {FAULTS}")
        self.mo = 0
        self.iq_a = 0.0

    def clear_faults(self) -> None:
        """Remove persistent faults (as if the supply recovered); MF stays latched until MO=1."""
        self.persistent_fault = False
        self.servo_detail = 0

    # ------------------------------------------------------------------------------ registers
    def status_register(self) -> int:
        """The SR value for the current state."""
        sr = (self.servo_detail & 0b111) << 1
        if self.servo_detail:
            sr |= 0x1
        if self.mo:
            sr |= protocol.SR_MOTOR_ON
        if self.mf:
            sr |= protocol.SR_MOTOR_FAILURE
        sr |= (self.um & 0b111) << 7
        if self.current_limited:
            sr |= protocol.SR_CURRENT_LIMITED
        return sr

    def position_counts(self) -> int:
        """PX: encoder counts (motor side)."""
        return round(self.motor.angle_to_counts(self.angle_rad)) + self.position_offset_counts

    def velocity_counts_per_s(self) -> int:
        """VX: encoder velocity, counts/s (motor side)."""
        return round(self.motor.angle_to_counts(self.omega_rad_per_s))

    # ---------------------------------------------------------------------------- interpreter
    def execute(self, line: str, now_s: float) -> tuple[str | None, int | None]:
        """Execute one command line. Returns ``(body, None)`` on success (``body`` is ``""`` for
        an assignment) or ``(None, code)`` on error (the code is also stored for ``EC``)."""
        self.advance(now_s)
        try:
            body = self._execute(line)
        except CommandError as exc:
            self.ec = exc.code
            return None, exc.code
        return body, None

    def _format_int(self, value: int) -> str:
        return hex(value) if self.hx else str(value)

    def _execute(self, line: str) -> str:
        match = _COMMAND.match(line)
        if match is None:
            raise CommandError(19 if any(c in line for c in "()+*/") else 2)
        mnemonic = match.group(1).upper()
        index = int(match.group(2)) if match.group(2) is not None else None
        value_text = match.group(3)
        if value_text is None:
            return self._query(mnemonic, index)
        if value_text == "":
            raise CommandError(18)
        if len(value_text) > _MAX_NUMBER_CHARS:
            raise CommandError(110)
        if not _NUMBER.match(value_text):
            raise CommandError(162)
        self._assign(mnemonic, index, float(value_text))
        return ""

    def _vector_index(self, table: dict[int, float], index: int | None) -> int:
        i = 1 if index is None else index
        if i not in table:
            raise CommandError(3)
        return i

    def _query(self, mn: str, index: int | None) -> str:
        scalar = {
            "MO": lambda: self._format_int(self.mo),
            "UM": lambda: self._format_int(self.um),
            "EO": lambda: self._format_int(self.eo),
            "HX": lambda: self._format_int(self.hx),
            "SR": lambda: self._format_int(self.status_register()),
            "MF": lambda: self._format_int(self.mf),
            "EC": lambda: self._format_int(self.ec),
            "PX": lambda: self._format_int(self.position_counts()),
            "VX": lambda: self._format_int(self.velocity_counts_per_s()),
            "TC": lambda: f"{self.tc_a:.7g}",
            "IQ": lambda: f"{self.iq_a:.7g}",
            "ID": lambda: "0",
            "MC": lambda: f"{self.config.max_current_a:.7g}",
            "VR": lambda: self.config.version,
        }
        if mn in scalar:
            if index is not None:
                raise CommandError(3)
            return scalar[mn]()
        if mn == "PL":
            return f"{self.pl[self._vector_index(self.pl, index)]:.7g}"
        if mn == "CL":
            return f"{self.cl[self._vector_index(self.cl, index)]:.7g}"
        if mn == "DV":
            if index != 1:
                raise CommandError(3)
            return f"{self.limited_command_a():.7g}"
        if mn in ("ST", "BG"):
            return ""
        if mn in ("SV", "LD"):
            if self.mo:
                raise CommandError(57)
            return ""
        raise CommandError(2)

    def _assign(self, mn: str, index: int | None, value: float) -> None:
        mc = self.config.max_current_a
        if mn == "MO":
            if value not in (0.0, 1.0):
                raise CommandError(21)
            if value == 1.0:
                if self.persistent_fault:
                    raise CommandError(51)
                if self.um != 1:
                    raise CommandError(60)
                self.mf = 0
                self.mo = 1
            else:
                self.mo = 0
                self.iq_a = 0.0
        elif mn == "UM":
            if self.mo:
                raise CommandError(57)
            if value not in (1.0, 2.0, 3.0, 4.0, 5.0):
                raise CommandError(21)
            self.um = int(value)
        elif mn == "TC":
            if self.um != 1:
                raise CommandError(12)
            if abs(value) > mc:
                raise CommandError(21)
            self.tc_a = value
        elif mn == "PL":
            i = self._vector_index(self.pl, index)
            if (i == 1 and not 0 <= value <= mc) or (i == 2 and not 1 <= value <= 3):
                raise CommandError(21)
            self.pl[i] = value
        elif mn == "CL":
            i = self._vector_index(self.cl, index)
            bounds = {1: (0.0, mc / 2), 2: (0.0, 100.0), 3: (0.0, 16000.0)}[i]
            if not bounds[0] <= value <= bounds[1]:
                raise CommandError(21)
            self.cl[i] = value
        elif mn == "PX":
            if self.mo:
                raise CommandError(57)
            self.position_offset_counts += int(value) - self.position_counts()
        elif mn in ("EO", "HX"):
            if value not in (0.0, 1.0):
                raise CommandError(21)
            setattr(self, mn.lower(), int(value))
        elif mn == "MC":
            raise CommandError(2)
        elif mn in ("IQ", "ID", "DV", "VX", "SR", "MF", "EC", "VR"):
            raise CommandError(23)
        else:
            raise CommandError(2)


__all__ = ["FAULTS", "DriveModel", "DriveModelConfig"]

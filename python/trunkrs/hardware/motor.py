"""The motor model: output torque <-> motor current and encoder counts <-> output angle and speed,
read from a small ``motor.toml`` (a conservative default is bundled with trunkrs).

Gear model (standard, no static friction or backlash): when the motor drives the load the output
torque is ``tau_out = N * eta * Kt * i``, so the current for a requested output torque is
``i = tau_out / (N * eta * Kt)``. The commanded current is always clamped to ``current_limit_a``
on the host before it is formatted into a command (:meth:`MotorModel.command_current_a`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

from trunkrs.hardware import _toml
from trunkrs.hardware.errors import MotorConfigError

DEFAULT_MOTOR_FILE = "default_motor.toml"


@dataclass(frozen=True)
class MotorModel:
    """A DC motor with a gearbox and an encoder, plus the current limits used with it.

    Attributes are in SI units: ``torque_constant_nm_per_a`` (Kt at the motor shaft),
    ``gear_ratio`` (N, motor turns per output turn), ``gearbox_efficiency`` (eta),
    ``encoder_counts_per_rev`` (counts per motor revolution after quadrature), and the limits in
    amperes: ``current_limit_a`` (host clamp), ``continuous_current_a`` (drive CL[1]),
    ``peak_current_a`` (drive PL[1]) and ``peak_duration_s`` (drive PL[2])."""

    torque_constant_nm_per_a: float
    gear_ratio: float
    gearbox_efficiency: float
    encoder_counts_per_rev: int
    current_limit_a: float
    continuous_current_a: float
    peak_current_a: float
    peak_duration_s: float = 1.0
    name: str = "motor"
    source: str = ""

    def __post_init__(self) -> None:
        positive = (
            "torque_constant_nm_per_a",
            "gear_ratio",
            "current_limit_a",
            "continuous_current_a",
            "peak_current_a",
        )
        for key in positive:
            value = getattr(self, key)
            if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
                raise MotorConfigError(f"{key} must be a positive finite number, got {value!r}")
        eta = self.gearbox_efficiency
        if not isinstance(eta, int | float) or not (0 < eta <= 1):
            raise MotorConfigError(f"gearbox_efficiency must be in (0, 1], got {eta!r}")
        cpr = self.encoder_counts_per_rev
        if isinstance(cpr, bool) or not isinstance(cpr, int) or cpr <= 0:
            raise MotorConfigError(
                f"encoder_counts_per_rev must be a positive integer, got {cpr!r}"
            )
        if not (1.0 <= self.peak_duration_s <= 3.0):
            raise MotorConfigError(
                f"peak_duration_s must be within the drive's range [1, 3] s, "
                f"got {self.peak_duration_s!r}"
            )
        if self.continuous_current_a > self.peak_current_a:
            raise MotorConfigError(
                f"continuous_current_a ({self.continuous_current_a} A) must not exceed "
                f"peak_current_a ({self.peak_current_a} A)"
            )
        if self.current_limit_a > self.continuous_current_a:
            raise MotorConfigError(
                f"current_limit_a ({self.current_limit_a} A) must not exceed "
                f"continuous_current_a ({self.continuous_current_a} A)"
            )

    @property
    def output_torque_per_amp_nm(self) -> float:
        """Output torque per ampere when the motor drives the load, ``N * eta * Kt`` (N·m/A)."""
        return self.gear_ratio * self.gearbox_efficiency * self.torque_constant_nm_per_a

    @property
    def max_output_torque_nm(self) -> float:
        """The largest output torque the host clamp allows (N·m)."""
        return self.current_limit_a * self.output_torque_per_amp_nm

    def current_for_torque_a(self, torque_nm: float) -> float:
        """Motor current (A) that produces the output torque ``torque_nm`` (N·m), NOT clamped."""
        return torque_nm / self.output_torque_per_amp_nm

    def torque_for_current_nm(self, current_a: float) -> float:
        """Output torque (N·m) produced by the motor current ``current_a`` (A)."""
        return current_a * self.output_torque_per_amp_nm

    def clamp_current_a(self, current_a: float) -> float:
        """Clamp a current (A) to ``±current_limit_a``. NaN raises (never sent as a command)."""
        if math.isnan(current_a):
            raise MotorConfigError("the requested current is NaN")
        return max(-self.current_limit_a, min(self.current_limit_a, current_a))

    def command_current_a(self, torque_nm: float) -> float:
        """The current (A) to command for an output torque (N·m): mapped, then clamped to the limit.

        ``abs(result) <= current_limit_a`` for every input, infinities included; NaN raises
        :class:`MotorConfigError`."""
        if math.isnan(torque_nm):
            raise MotorConfigError("the requested torque is NaN")
        if math.isinf(torque_nm):
            return math.copysign(self.current_limit_a, torque_nm)
        return self.clamp_current_a(self.current_for_torque_a(torque_nm))

    def counts_to_angle_rad(self, counts: float) -> float:
        """Output-shaft angle (rad) for an encoder position in counts (motor side)."""
        return 2.0 * math.pi * counts / (self.encoder_counts_per_rev * self.gear_ratio)

    def angle_to_counts(self, angle_rad: float) -> float:
        """Encoder counts (motor side, not rounded) for an output-shaft angle (rad)."""
        return angle_rad * self.encoder_counts_per_rev * self.gear_ratio / (2.0 * math.pi)

    def counts_per_s_to_rad_per_s(self, counts_per_s: float) -> float:
        """Output-shaft angular speed (rad/s) for an encoder velocity in counts/s."""
        return self.counts_to_angle_rad(counts_per_s)


_KEYS = {
    "motor": {
        "name",
        "torque_constant_nm_per_a",
        "gear_ratio",
        "gearbox_efficiency",
        "encoder_counts_per_rev",
    },
    "limits": {"current_limit_a", "continuous_current_a", "peak_current_a", "peak_duration_s"},
}


def motor_from_dict(data: dict[str, Any], source: str = "") -> MotorModel:
    """Build a :class:`MotorModel` from the parsed TOML tables ``[motor]`` and ``[limits]``.
    Unknown tables or keys, missing keys and wrong types raise :class:`MotorConfigError`."""
    where = f" in {source}" if source else ""
    unknown_tables = set(data) - set(_KEYS)
    if unknown_tables:
        raise MotorConfigError(f"unknown table(s) {sorted(unknown_tables)}{where}")
    values: dict[str, Any] = {}
    for table, keys in _KEYS.items():
        section = data.get(table, {})
        if not isinstance(section, dict):
            raise MotorConfigError(f"[{table}] must be a table{where}")
        unknown = set(section) - keys
        if unknown:
            raise MotorConfigError(f"unknown key(s) {sorted(unknown)} in [{table}]{where}")
        values.update(section)
    required = {f.name for f in fields(MotorModel)} - {"name", "source", "peak_duration_s"}
    missing = required - set(values)
    if missing:
        raise MotorConfigError(f"missing key(s) {sorted(missing)}{where}")
    for key, value in values.items():
        if key == "name":
            if not isinstance(value, str):
                raise MotorConfigError(f"name must be a string, got {value!r}{where}")
        elif isinstance(value, bool) or not isinstance(value, int | float):
            raise MotorConfigError(f"{key} must be a number, got {value!r}{where}")
    try:
        return MotorModel(**values, source=source)
    except MotorConfigError as exc:
        raise MotorConfigError(f"{exc}{where}") from None


def load_motor(path: str | Path | None = None) -> MotorModel:
    """Load a motor file; ``None`` loads the bundled conservative default
    (:func:`default_motor_path`)."""
    if path is None:
        text = resources.files("trunkrs.hardware").joinpath(DEFAULT_MOTOR_FILE).read_text("utf-8")
        source = f"bundled {DEFAULT_MOTOR_FILE}"
    else:
        from trunkrs.outputs import read_text_input

        text = read_text_input(path, "motor file", MotorConfigError)
        source = str(path)
    data = _toml.loads(text, MotorConfigError, source)
    return motor_from_dict(data, source=source)


def default_motor_path() -> Path:
    """Path of the bundled default motor file (conservative limits)."""
    return Path(str(resources.files("trunkrs.hardware").joinpath(DEFAULT_MOTOR_FILE)))


__all__ = ["MotorModel", "default_motor_path", "load_motor", "motor_from_dict"]

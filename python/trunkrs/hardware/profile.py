"""Torque profiles for the drive: the same two kinds as the simulator's scenario ``[torque]`` table.

- constant: ``kind = "constant"; value = 0.085`` (N·m)
- piecewise-linear: ``kind = "piecewise"; times = [...]; values = [...]`` (s, N·m), linear
  between the points and held at the end values outside them.

A profile is a callable ``profile(t_s) -> torque_nm``."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from trunkrs.hardware import _toml
from trunkrs.hardware.errors import ProfileError


class TorqueProfile(Protocol):
    """Output torque (N·m) as a function of the time since the start of the run (s)."""

    def __call__(self, t_s: float) -> float: ...


@dataclass(frozen=True)
class ConstantTorque:
    """A constant output torque ``value_nm`` (N·m)."""

    value_nm: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.value_nm):
            raise ProfileError(f"torque value must be finite, got {self.value_nm!r}")

    def __call__(self, t_s: float) -> float:
        return self.value_nm

    def to_toml(self) -> str:
        """The scenario ``[torque]`` table for this profile."""
        return f'[torque]\nkind = "constant"\nvalue = {self.value_nm!r}\n'


class PiecewiseLinearTorque:
    """Linear interpolation of ``values_nm`` (N·m) at strictly increasing ``times_s`` (s); the
    end values are held outside ``[times_s[0], times_s[-1]]``."""

    def __init__(self, times_s: Sequence[float], values_nm: Sequence[float]) -> None:
        times = np.asarray(times_s, dtype=float)
        values = np.asarray(values_nm, dtype=float)
        if times.ndim != 1 or values.ndim != 1 or len(times) != len(values):
            raise ProfileError(
                f"times and values must be 1-D lists of the same length, got {times.shape} "
                f"and {values.shape}"
            )
        if len(times) < 1:
            raise ProfileError("a piecewise profile needs at least one point")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
            raise ProfileError("times and values must be finite")
        if np.any(np.diff(times) <= 0):
            raise ProfileError("times must be strictly increasing")
        self.times_s = times
        self.values_nm = values

    def __call__(self, t_s: float) -> float:
        return float(np.interp(t_s, self.times_s, self.values_nm))

    def to_toml(self) -> str:
        """The scenario ``[torque]`` table for this profile."""
        return piecewise_toml(self.times_s, self.values_nm)


def piecewise_toml(times_s: Sequence[float], values_nm: Sequence[float]) -> str:
    """A scenario ``[torque]`` table (``kind = "piecewise"``) for the given points."""
    times = ", ".join(repr(float(t)) for t in times_s)
    values = ", ".join(repr(float(v)) for v in values_nm)
    return f'[torque]\nkind = "piecewise"\ntimes = [{times}]\nvalues = [{values}]\n'


def profile_from_table(
    table: dict[str, Any], source: str = ""
) -> ConstantTorque | PiecewiseLinearTorque:
    """Build a profile from a parsed ``[torque]`` table."""
    where = f" in {source}" if source else ""
    kind = table.get("kind", "constant")
    if kind == "constant":
        extra = set(table) - {"kind", "value"}
        if extra or "value" not in table:
            raise ProfileError(f"[torque] kind = 'constant' needs exactly 'value'{where}")
        value = table["value"]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ProfileError(f"[torque] value must be a number, got {value!r}{where}")
        return ConstantTorque(float(value))
    if kind == "piecewise":
        extra = set(table) - {"kind", "times", "values"}
        if extra or "times" not in table or "values" not in table:
            raise ProfileError(
                f"[torque] kind = 'piecewise' needs exactly 'times' and 'values'{where}"
            )
        for key in ("times", "values"):
            seq = table[key]
            if not isinstance(seq, list) or not all(
                isinstance(x, int | float) and not isinstance(x, bool) for x in seq
            ):
                raise ProfileError(f"[torque] {key} must be a list of numbers, got {seq!r}{where}")
        try:
            return PiecewiseLinearTorque(table["times"], table["values"])
        except ProfileError as exc:
            raise ProfileError(f"[torque] {exc}{where}") from None
    raise ProfileError(f"[torque] kind must be 'constant' or 'piecewise', got {kind!r}{where}")


def load_profile(path: str | Path) -> ConstantTorque | PiecewiseLinearTorque:
    """Load a torque profile from a TOML file with a ``[torque]`` table (a scenario file works), or
    from a drive log CSV (replayed with :func:`trunkrs.hardware.log.profile_from_log`)."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        from trunkrs.hardware.log import profile_from_log

        times, values = profile_from_log(path)
        return PiecewiseLinearTorque(times, values)
    from trunkrs.outputs import read_text_input

    text = read_text_input(path, "profile", ProfileError)
    data = _toml.loads(text, ProfileError, str(path))
    table = data.get("torque")
    if not isinstance(table, dict):
        raise ProfileError(f"{path} has no [torque] table")
    return profile_from_table(table, str(path))


__all__ = [
    "ConstantTorque",
    "PiecewiseLinearTorque",
    "TorqueProfile",
    "load_profile",
    "piecewise_toml",
    "profile_from_table",
]

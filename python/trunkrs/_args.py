"""Checks of keyword arguments at the Python API: wrong types and out-of-range integers become
the package's typed errors naming the argument (not a bare ``TypeError``/``OverflowError``)."""

from __future__ import annotations

import numbers
from typing import Any

from trunkrs.errors import TrunkrsError


def int_arg(name: str, value: Any, minimum: int, error: type[TrunkrsError]) -> int | None:
    """``value`` as an int ``>= minimum`` (``None`` passes through)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise error(
            f"invalid value for `{name}`: {value!r} (must be an integer >= {minimum}, "
            f"not {type(value).__name__})"
        )
    if value < minimum:
        raise error(f"invalid value for `{name}`: {value} (must be an integer >= {minimum})")
    return int(value)


def float_arg(name: str, value: Any, error: type[TrunkrsError]) -> float | None:
    """``value`` as a float (``None`` passes through). Its range is checked by the core's one
    validation path, so a NaN torque is refused with the scenario key it would set."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise error(
            f"invalid value for `{name}`: {value!r} (must be a number, not {type(value).__name__})"
        )
    return float(value)


def str_arg(name: str, value: Any, error: type[TrunkrsError]) -> str | None:
    """``value`` as a str (``None`` passes through). Its allowed values are checked by the core,
    so the message is the one of the scenario key it would set."""
    if value is None:
        return None
    if not isinstance(value, str):
        raise error(
            f"invalid value for `{name}`: {value!r} (must be a string, not {type(value).__name__})"
        )
    return value

"""Checks of keyword arguments at the Python API and of the command lines' numeric flags: wrong
types and out-of-range numbers become the package's typed errors (or argparse's exit 2) naming the
argument and the value, not a bare ``TypeError``/``OverflowError`` traceback."""

from __future__ import annotations

import argparse
import math
import numbers
from collections.abc import Callable
from typing import Any

from trunkrs import limits as _limits
from trunkrs.errors import TrunkrsError

#: Largest integer the compiled core takes (i64); bigger ones would be an OverflowError.
MAX_INT = 2**63 - 1

#: Most worker threads of one call (:mod:`trunkrs.limits`, the core's ``limits::MAX_THREADS``).
MAX_THREADS = _limits.MAX_THREADS

#: Largest seed: a TOML integer (``plan.seed``), so that a seed given on the command line can be
#: written back into a scenario file.
MAX_SEED = MAX_INT


def int_arg(
    name: str, value: Any, minimum: int, error: type[TrunkrsError], maximum: int = MAX_INT
) -> int | None:
    """``value`` as an int in ``[minimum, maximum]`` (``None`` passes through)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise error(
            f"invalid value for `{name}`: {value!r} (must be an integer >= {minimum}, "
            f"not {type(value).__name__})"
        )
    if value < minimum:
        raise error(f"invalid value for `{name}`: {value} (must be an integer >= {minimum})")
    if value > maximum:
        raise error(f"invalid value for `{name}`: {value} (must be an integer <= {maximum})")
    return int(value)


def cli_int(minimum: int, maximum: int = MAX_INT, cap: str | None = None) -> Callable[[str], int]:
    """An argparse ``type=`` for an integer flag in ``[minimum, maximum]``: a value out of range
    (negative, or too large for the core: an OverflowError otherwise) is refused by argparse
    with the flag and the value, exit status 2, before any work. With ``cap`` (a noun: "threads")
    a value above ``maximum`` is reported as exceeding that hard cap."""

    def parse(text: str) -> int:
        try:
            value = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid integer: {text!r}") from None
        if cap is not None and value > maximum:
            raise argparse.ArgumentTypeError(
                f"{value} exceeds the cap of {maximum} {cap} (a hard limit, docs/limits.md)"
            )
        if value < minimum or value > maximum:
            # a value too large for the core says the largest (not only ">= 0")
            low = maximum == MAX_INT and value < minimum
            bound = f">= {minimum}" if low else f"from {minimum} to {maximum}"
            raise argparse.ArgumentTypeError(
                f"{value} is out of range (must be an integer {bound})"
            )
        return value

    parse.__name__ = "integer"
    return parse


def cli_float(
    minimum: float | None = None, *, strict: bool = False, maximum: float | None = None
) -> Callable[[str], float]:
    """An argparse ``type=`` for a finite number ``>= minimum`` (``> minimum`` if ``strict``)
    and ``<= maximum``: NaN, inf and values out of range are refused with the flag and the
    value, before any work."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text} is not a finite number")
        if minimum is not None and (value <= minimum if strict else value < minimum):
            op = ">" if strict else ">="
            raise argparse.ArgumentTypeError(f"{text} is out of range (must be {op} {minimum:g})")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"{text} is out of range (must be <= {maximum:g})")
        return value

    parse.__name__ = "number"
    return parse


#: ``--seed``: 0 to :data:`MAX_SEED`.
seed_int = cli_int(0, MAX_SEED)
#: ``--threads``: 1 to the thread cap.
threads_int = cli_int(1, MAX_THREADS, cap="threads")
#: A count such as ``--max-evaluations`` or ``--population``: 1 to the core's largest.
count_int = cli_int(1)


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

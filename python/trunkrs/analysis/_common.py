"""Shared pieces of the analyses: their error type and the scenario facts they read."""

from __future__ import annotations

import numpy as np

from trunkrs.errors import TrunkrsError
from trunkrs.simulation import Scenario, ScenarioLike, as_scenario


class AnalysisError(TrunkrsError, ValueError):
    """Input to an analysis is invalid; the message names the argument and the value."""


def obstacles_of(scenario: Scenario) -> np.ndarray:
    """The scenario's obstacles, ``(K, 3)``: x, y, radius in m."""
    return np.asarray(scenario.obstacles, dtype=float).reshape(-1, 3)


def nominal_inputs(scenario: ScenarioLike) -> tuple[Scenario, float, float]:
    """The scenario, its constant base torque (N·m) and its straight start angle (rad).

    The noise studies perturb these two numbers, so a piecewise torque or a bent start is an error.
    """
    sc = as_scenario(scenario)
    torque = sc.torque
    if torque["kind"] != "constant":
        raise AnalysisError(
            f"invalid value for `torque.kind`: {torque['kind']!r} "
            "(the noise study perturbs a constant torque)"
        )
    angles = [float(a) for a in sc.start_angles]
    if any(a != angles[0] for a in angles):
        raise AnalysisError(
            f"invalid value for `start.angles`: {angles} (the noise study needs a straight start)"
        )
    return sc, float(torque["value"]), angles[0]


def total_length(scenario: Scenario) -> float:
    """Total chain length L, m."""
    return float(np.sum(scenario.link_lengths))


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float if it is finite and positive (or zero when allowed)."""
    v = float(value)
    if not np.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        need = ">= 0" if allow_zero else "> 0"
        raise AnalysisError(f"invalid value for `{name}`: {value!r} (need a finite number {need})")
    return v

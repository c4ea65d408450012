"""Plants for the drive emulator: what the motor's output shaft is connected to.

A plant is any object with ``advance(torque_nm, dt_s) -> (angle_rad, omega_rad_per_s)``: it applies
the output-shaft torque (N·m) for ``dt_s`` seconds and returns the output-shaft (base link) angle
and angular velocity. The emulator converts them to encoder counts with the motor model.

The built-in :class:`InertiaDampingPlant` is one rotational inertia with viscous damping. To drive
the emulator with the trunkrs simulator instead, wrap a simulator step in an object with the same
``advance`` method (torque on link 1 in, ``theta_1`` and ``omega_1`` out); the emulator needs
nothing else."""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable


@runtime_checkable
class Plant(Protocol):
    """The load on the output shaft (see the module docstring)."""

    def advance(self, torque_nm: float, dt_s: float) -> tuple[float, float]:
        """Apply ``torque_nm`` (N·m) for ``dt_s`` (s); return (angle_rad, omega_rad_per_s)."""
        ...


class InertiaDampingPlant:
    """``J * dω/dt = τ - b * ω``, integrated exactly for a torque held constant over each step.

    Defaults: ``inertia_kg_m2 = 1.6e-3`` (a 30 g, 0.4 m chain held straight, ``m L² / 3``) and
    ``damping_nm_s_per_rad = 5e-3`` (the trunkrs default joint damping)."""

    def __init__(
        self,
        inertia_kg_m2: float = 1.6e-3,
        damping_nm_s_per_rad: float = 5e-3,
        angle_rad: float = 0.0,
        omega_rad_per_s: float = 0.0,
    ) -> None:
        if not (inertia_kg_m2 > 0 and math.isfinite(inertia_kg_m2)):
            raise ValueError(f"inertia_kg_m2 must be positive, got {inertia_kg_m2!r}")
        if not (damping_nm_s_per_rad >= 0 and math.isfinite(damping_nm_s_per_rad)):
            raise ValueError(f"damping_nm_s_per_rad must be >= 0, got {damping_nm_s_per_rad!r}")
        self.inertia_kg_m2 = inertia_kg_m2
        self.damping_nm_s_per_rad = damping_nm_s_per_rad
        self.angle_rad = angle_rad
        self.omega_rad_per_s = omega_rad_per_s

    def advance(self, torque_nm: float, dt_s: float) -> tuple[float, float]:
        """Exact step of the first-order velocity dynamics; returns (angle_rad, omega_rad_per_s)."""
        J, b, w0 = self.inertia_kg_m2, self.damping_nm_s_per_rad, self.omega_rad_per_s
        if dt_s <= 0:
            return self.angle_rad, w0
        if b == 0:
            alpha = torque_nm / J
            self.angle_rad += w0 * dt_s + 0.5 * alpha * dt_s * dt_s
            self.omega_rad_per_s = w0 + alpha * dt_s
        else:
            w_inf = torque_nm / b
            rate = b / J
            decay = math.exp(-rate * dt_s)
            self.angle_rad += w_inf * dt_s + (w0 - w_inf) * (1.0 - decay) / rate
            self.omega_rad_per_s = w_inf + (w0 - w_inf) * decay
        return self.angle_rad, self.omega_rad_per_s


__all__ = ["InertiaDampingPlant", "Plant"]

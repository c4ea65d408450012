"""The trunkrs simulator as the drive emulator's load: a :class:`~trunkrs.hardware.plant.Plant`.

The emulator calls ``advance(torque_nm, dt_s)`` from its own thread in small steps (≤ 0.5 ms)
that follow wall-clock time; the torque is the output-shaft torque of the emulated motor (``N η Kt
IQ``), applied to the base link. The compiled simulator integrates a whole interval at a time, so
the plant collects the torque of each small step and every ``chunk_s`` of simulated time
integrates from an **anchor** state to now with that torque as a piecewise-linear profile (one
knot at the middle of each small step). The returned encoder angle and speed are those at the end
of the last integration, so they lag by at most ``chunk_s``.

Restarting the integrator from a state is exact only while no contact is active: a contact's
tangential (slip) state is not part of the start state, and a start pose touching an obstacle is
rejected. The anchor therefore moves to the end of an integration only when that end has no
active contact; during contact each integration starts again from the last contact-free anchor,
so a contact phase is integrated in one piece, exactly like an offline simulation.

While the chain is at rest in equilibrium (zero torque, zero rates, no joint springs and no
gravity) nothing is integrated: the anchor just moves on."""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

from trunkrs import _core
from trunkrs.pipeline import scenario_doc as sd
from trunkrs.simulation import link_lengths


class SimulatorPlant:
    """A simulated chain behind the emulated motor (see the module docstring).

    ``doc`` is the scenario document of the *physical* chain (its ``[start]`` is the pose at rest,
    its ``[torque]`` and ``[sim] duration`` are ignored). ``output_dt_s`` is the sample interval
    of the recorded history, s. With ``background=True`` the integrations run in a worker thread
    (the simulator releases the GIL), so a slow integration — a contact phase — never delays the
    emulator's replies; the encoder values then lag by the integration time. Call :meth:`close`
    (or use the plant as a context manager) to stop the worker."""

    def __init__(
        self,
        doc: Mapping[str, Any],
        *,
        chunk_s: float = 0.005,
        output_dt_s: float = 0.001,
        background: bool = False,
    ) -> None:
        if not (chunk_s > 0 and math.isfinite(chunk_s)):
            raise ValueError(f"chunk_s must be positive, got {chunk_s!r}")
        sc = sd.to_scenario(doc, "twin scenario")
        self._doc = sd.doc_of(sc)
        self.n = sc.n_links
        start = _core.simulate(sc.replace(duration=1e-6, output_dt=1e-6, torque=0.0))
        self.chunk_s = chunk_s
        self.output_dt_s = output_dt_s
        self.time_s = 0.0
        self._anchor_t = 0.0
        self._anchor_theta = np.asarray(start["theta"][0], float)
        self._anchor_omega = np.zeros(self.n)
        self._knot_t: list[float] = []  # absolute plant times (middle of each small step)
        self._knot_tau: list[float] = []
        self._since_flush = 0.0
        # Committed history (up to the anchor) and the latest integration from the anchor.
        self._t: list[np.ndarray] = [np.array([0.0])]
        self._theta: list[np.ndarray] = [self._anchor_theta[None, :].copy()]
        self._tail: tuple[np.ndarray, np.ndarray] | None = None
        chain = self._doc["chain"]
        stiff = chain.get("stiffness", 0.0)
        stiff = stiff if isinstance(stiff, list) else [stiff]
        gravity = self._doc.get("sim", {}).get("gravity", [0.0, 0.0])
        self._rest_is_equilibrium = all(float(k) == 0.0 for k in stiff) and not any(gravity)
        self.angle_rad = float(self._anchor_theta[0])
        self.omega_rad_per_s = 0.0
        self.integrations = 0
        self.max_torque_nm = 0.0
        self.first_torque_s: float | None = None
        """Plant time at which a non-zero torque was first applied, s (``None``: never)."""
        self.last_torque_s: float | None = None
        """Plant time at which a non-zero torque was last applied (end of that step), s."""
        self.error: BaseException | None = None
        """The first exception of a background integration (it is also raised by ``advance``,
        which the emulator answers with an error, so the host stops the motor)."""
        self._lock = threading.Lock()  # guards the knots, the anchor and the history
        self._integrating = threading.Lock()  # one integration at a time
        self._wake = threading.Event()
        self._closed = False
        self._worker: threading.Thread | None = None
        if background:
            self._worker = threading.Thread(target=self._work, name="twin-plant", daemon=True)
            self._worker.start()

    # ------------------------------------------------------------------------------ Plant
    def advance(self, torque_nm: float, dt_s: float) -> tuple[float, float]:
        """Apply ``torque_nm`` (N·m) for ``dt_s`` (s); return (angle_rad, omega_rad_per_s)."""
        if self.error is not None:
            raise RuntimeError(f"twin simulation failed: {self.error}")
        if dt_s <= 0:
            return self.angle_rad, self.omega_rad_per_s
        with self._lock:
            self._knot_t.append(self.time_s + 0.5 * dt_s)
            self._knot_tau.append(float(torque_nm))
            self.max_torque_nm = max(self.max_torque_nm, abs(float(torque_nm)))
            if torque_nm != 0.0:
                if self.first_torque_s is None:
                    self.first_torque_s = self.time_s
                self.last_torque_s = self.time_s + dt_s
            self.time_s += dt_s
            self._since_flush += dt_s
            due = self._since_flush >= self.chunk_s
        if due:
            if self._worker is not None:
                self._wake.set()
            else:
                self.flush()
        return self.angle_rad, self.omega_rad_per_s

    # ---------------------------------------------------------------------------- helpers
    def _work(self) -> None:
        while not self._closed:
            self._wake.wait(0.05)
            self._wake.clear()
            if self._closed:
                break
            try:
                self.flush()
            except BaseException as exc:  # reported through advance(); the worker ends
                self.error = exc
                return

    def close(self) -> None:
        """Stop the background worker (if any) and integrate up to the present time."""
        self._closed = True
        self._wake.set()
        if self._worker is not None:
            self._worker.join()
            self._worker = None
        if self.error is not None:
            raise RuntimeError(f"twin simulation failed: {self.error}") from self.error
        self.flush()

    def __enter__(self) -> SimulatorPlant:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def coast(self, duration_s: float, step_s: float = 5e-4) -> None:
        """Let the chain move on with zero torque for ``duration_s`` (after the motor is off);
        call after :meth:`close` or without a worker."""
        steps = max(1, math.ceil(duration_s / step_s))
        for _ in range(steps):
            self.advance(0.0, duration_s / steps)
        self.flush()

    def flush(self) -> None:
        """Integrate from the anchor to the present time."""
        with self._integrating:
            with self._lock:
                self._since_flush = 0.0
                end = self.time_s
                anchor_t = self._anchor_t
                theta0, omega0 = self._anchor_theta.copy(), self._anchor_omega.copy()
                knot_t = [t - anchor_t for t in self._knot_t]
                knot_tau = list(self._knot_tau)
            span = end - anchor_t
            if span <= 1e-12 or not knot_t:
                return
            if not np.any(omega0) and not any(knot_tau) and self._rest_is_equilibrium:
                with self._lock:
                    self._commit(np.array([end]), theta0[None, :], omega0)
                return
            doc = sd.with_start_state(self._doc, list(theta0), list(omega0))
            doc = sd.with_torque_profile(doc, knot_t, knot_tau)
            doc["sim"] = dict(doc["sim"], duration=span, output_dt=min(self.output_dt_s, span))
            d = _core.simulate(sd.to_scenario(doc, "twin step"))
            t = anchor_t + np.asarray(d["t"], float)
            theta = np.asarray(d["theta"], float)
            omega = np.asarray(d["omega"], float)
            with self._lock:
                self.integrations += 1
                self.angle_rad = float(theta[-1, 0])
                self.omega_rad_per_s = float(omega[-1, 0])
                if int(d["n_contacts"][-1]) == 0:
                    self._commit(t[1:], theta[1:], omega[-1])
                else:
                    self._tail = (t[1:], theta[1:])

    def _commit(self, t: np.ndarray, theta: np.ndarray, omega_end: np.ndarray) -> None:
        self._t.append(t)
        self._theta.append(theta)
        self._tail = None
        self._anchor_t = float(t[-1])
        self._anchor_theta = theta[-1].copy()
        self._anchor_omega = np.asarray(omega_end, float).copy()
        keep = [i for i, kt in enumerate(self._knot_t) if kt > self._anchor_t]
        self._knot_t = [self._knot_t[i] for i in keep]
        self._knot_tau = [self._knot_tau[i] for i in keep]

    def history(self) -> tuple[np.ndarray, np.ndarray]:
        """The chain's motion so far: times (s, plant time) and absolute link angles (rad),
        ``(T,)`` and ``(T, N)``."""
        with self._lock:
            ts, ths = list(self._t), list(self._theta)
            if self._tail is not None:
                ts.append(self._tail[0])
                ths.append(self._tail[1])
        return np.concatenate(ts), np.concatenate(ths)

    def link_lengths(self) -> np.ndarray:
        """Link lengths of the chain, m."""
        return link_lengths(sd.to_scenario(self._doc))


def joints_xy(theta: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Joint positions ``(..., N+1, 2)`` (m, base at the origin) of absolute link angles
    ``(..., N)`` (rad): the simulator's own kinematics."""
    return _core.joint_positions(
        np.ascontiguousarray(lengths, dtype=float), np.ascontiguousarray(theta, dtype=float)
    )


__all__ = ["SimulatorPlant", "joints_xy"]

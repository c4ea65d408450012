"""Validation against an independent simulator (paper §4.2; the paper used MSC Adams, we use
MuJoCo, an optional extra: ``.venv/bin/pip install -e '.[validate]'`` in the checkout).

The equivalent MuJoCo model of a scenario:

- a chain of nested bodies, one per link, each joined to its parent (link 1: to the world at the
  origin) by a hinge about z; MuJoCo's joint coordinates are the *relative* angles
  θ_i − θ_{i−1}, and trunkrs' absolute angles are their running sums;
- each link's mass as a body inertia at the link's centre-of-mass fraction c_i, with the link's
  rotational inertia I_i about the centre of mass (zero for the point-mass models, so a tiny
  1e-12 kg·m² is used, which MuJoCo needs to be positive; it is a 1e-6 fraction of m (cL)²);
- joint damping b_i on each hinge: MuJoCo's damping force −b_i·q̇_i on the relative rate is
  exactly the dissipation of Eq. 3, ½ Σ b_i (θ̇_i − θ̇_{i−1})² with θ̇_0 = 0; joint stiffness with
  the rest angles as spring references;
- the base torque τ(t) by a motor actuator on the first hinge (gear 1, no control limits);
- the plane horizontal: gravity off unless the scenario sets one.

The chain is stiff (see docs/integrator.md), so MuJoCo runs with its ``implicit`` integrator
(velocity-dependent forces implicit, first order). The time step is halved until two successive
tip paths agree within ``converge_tol_m``; the finer path is compared with trunkrs.

Obstacles: MuJoCo has no penalty law of the paper's kind (a spring-damper at the closest point
with a sticking tangential spring). For contact scenes the links get thin capsules and each
obstacle becomes a vertical capsule (its cross-section in the plane of motion is the obstacle's
circle), and MuJoCo's soft contact is tuned to the limit the paper's law is built for: a plastic
impact (no rebound) and a contact that sticks. :class:`MujocoContact` holds the settings
(``solref``, ``solimp``, friction, ``condim``, cone, ``impratio``, no-slip iterations);
:data:`PLASTIC_STICKING` is the default and :data:`MUJOCO_DEFAULTS` is MuJoCo's own, for
comparison. docs/validation.md explains the choice and what it gives.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from trunkrs.analysis._common import AnalysisError
from trunkrs.analysis.ensemble import first_onset
from trunkrs.limits import MAX_HALVINGS, check_count
from trunkrs.simulation import Scenario, ScenarioLike, as_scenario, simulate
from trunkrs.trajectory import Trajectory

TINY_INERTIA = 1e-12
"""kg·m²: MuJoCo needs positive body inertia; the point-mass models have none."""

CAPSULE_RADIUS = 1e-3
"""m: radius of the link capsules in contact scenes (subtracted from the obstacle radius)."""


def friction_of(scenario: ScenarioLike) -> float:
    """The scenario's friction coefficient μ (``inf``: uncapped)."""
    mu = as_scenario(scenario).contact["friction"]
    return math.inf if mu is None else float(mu)


def have_mujoco() -> bool:
    """Whether the ``mujoco`` package can be imported."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def require_mujoco() -> Any:
    """The ``mujoco`` module, or an :class:`AnalysisError` saying how to install it."""
    return _mujoco()


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:
        raise AnalysisError(
            "invalid request: MuJoCo is not installed (install it from the trunkrs checkout "
            "with `.venv/bin/pip install -e '.[validate]'`)"
        ) from None
    return mujoco


OBSTACLE_HALF_HEIGHT = 0.05
"""m: half-length of the vertical obstacle capsules (only their cross-section at z = 0 is hit)."""


@dataclass(frozen=True)
class MujocoContact:
    """MuJoCo's contact settings for the links against the obstacles (MJCF names in brackets).

    ``timeconst_s`` and ``dampratio`` are ``solref``: the contact's reference response is a
    mass-normalised spring-damper with that time constant and damping ratio. ``None`` for the
    time constant means twice the time step, the stiffest MuJoCo accepts without clamping (its
    ``refsafe`` rule), so the contact tends to the rigid, plastic limit as the step is halved.
    ``solimp`` is the impedance (d0, dwidth, width m, midpoint, power): values near 1 make the
    constraint hard. ``friction`` is the sliding coefficient (``None``: the scenario's μ, with
    μ = inf written as 1e6); ``condim`` 3 is sliding friction; an ``elliptic`` cone with
    ``impratio`` > 1 makes friction stiffer than the normal constraint; ``noslip_iterations`` > 0
    runs MuJoCo's no-slip post-solve, which removes the creep of soft friction in a stuck contact.
    """

    timeconst_s: float | None = None
    dampratio: float = 1.0
    solimp: tuple[float, float, float, float, float] = (0.99, 0.9999, 0.001, 0.5, 2.0)
    friction: float | None = None
    condim: int = 3
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 20

    def solref(self, timestep: float) -> tuple[float, float]:
        """``solref`` (time constant s, damping ratio) at MuJoCo step ``timestep`` (s)."""
        tc = 2.0 * timestep if self.timeconst_s is None else self.timeconst_s
        return (float(tc), float(self.dampratio))

    def to_dict(self) -> dict[str, Any]:
        """The settings as a JSON-able dict."""
        return asdict(self)


PLASTIC_STICKING = MujocoContact()
"""MuJoCo tuned to the paper's contact (default): critically damped (no rebound, a plastic impact),
as stiff as the step allows, hard impedance, and friction that sticks (elliptic cone, impratio 10,
no-slip post-solve). The friction coefficient is the scenario's."""

MUJOCO_DEFAULTS = MujocoContact(
    timeconst_s=0.02,
    dampratio=1.0,
    solimp=(0.9, 0.95, 0.001, 0.5, 2.0),
    cone="pyramidal",
    impratio=1.0,
    noslip_iterations=0,
)
"""MuJoCo's own default contact (solref 0.02 s, solimp 0.9/0.95/1 mm, pyramidal cone, no no-slip),
with the scenario's friction coefficient; for comparison."""

CONTACT_PRESETS = {"plastic": PLASTIC_STICKING, "mujoco-default": MUJOCO_DEFAULTS}
"""The named contact settings of ``trunkrs validate --contact``."""


def _fmt(values: Any) -> str:
    return " ".join(repr(float(v)) for v in values)


def build_mjcf(
    scenario: ScenarioLike,
    timestep: float,
    contact: MujocoContact = PLASTIC_STICKING,
    *,
    visual_links: bool = False,
) -> str:
    """The MJCF (MuJoCo XML) text of the scenario's chain, actuator and obstacles, with the
    contact settings ``contact``. It opens in MuJoCo's viewer (``python -m mujoco.viewer --mjcf
    FILE``); its keyframe ``start`` holds the start pose and the torque at t = 0 (load it to run
    the motion). ``visual_links`` draws the links of a scene without obstacles too, as capsules
    that collide with nothing (contact scenes always have them)."""
    sc = as_scenario(scenario)
    ch = sc.chain
    L, m, c, inertia = ch["lengths"], ch["masses"], ch["com_fractions"], ch["inertias"]
    b, k, rest = ch["damping"], ch["stiffness"], ch["rest_angles"]
    gx, gy = sc.sim["gravity"]
    obstacles = [tuple(float(v) for v in row) for row in sc.obstacles]
    mu = friction_of(sc) if contact.friction is None else contact.friction
    mu = 1e6 if not math.isfinite(mu) else mu
    tc, zeta = contact.solref(timestep)
    # Soft contact on both geoms: MuJoCo mixes the two geoms' settings, so both carry the same.
    geom_contact = (
        f'condim="{contact.condim}" friction="{mu!r} 0.005 0.0001" '
        f'solref="{tc!r} {zeta!r}" solimp="{_fmt(contact.solimp)}"'
    )
    n = len(L)
    lines = [
        '<mujoco model="trunkrs-chain">',
        '  <compiler angle="radian" inertiafromgeom="false"/>',
        f'  <option timestep="{timestep!r}" gravity="{gx!r} {gy!r} 0" integrator="implicit" '
        f'cone="{contact.cone}" impratio="{contact.impratio!r}" '
        f'noslip_iterations="{contact.noslip_iterations}"/>',
        "  <worldbody>",
    ]
    h = OBSTACLE_HALF_HEIGHT
    for x_, y_, r_ in obstacles:
        radius = r_ + ch["thickness"] - CAPSULE_RADIUS
        lines.append(
            f'    <geom type="capsule" fromto="{x_!r} {y_!r} {-h!r} {x_!r} {y_!r} {h!r}" '
            f'size="{radius!r}" contype="0" conaffinity="1" rgba="0.8 0.2 0.2 1" '
            f"{geom_contact}/>"
        )
    indent = "    "
    for i in range(n):
        pos = "0 0 0" if i == 0 else f"{L[i - 1]!r} 0 0"
        izz = max(float(inertia[i]), TINY_INERTIA)
        lines += [
            f'{indent}<body name="link{i + 1}" pos="{pos}">',
            f'{indent}  <joint name="j{i + 1}" type="hinge" axis="0 0 1" damping="{b[i]!r}" '
            f'stiffness="{k[i]!r}" springref="{rest[i]!r}" armature="0"/>',
            f'{indent}  <inertial pos="{c[i] * L[i]!r} 0 0" mass="{m[i]!r}" '
            f'diaginertia="{TINY_INERTIA!r} {TINY_INERTIA!r} {izz!r}"/>',
        ]
        if obstacles:
            lines.append(
                f'{indent}  <geom type="capsule" fromto="0 0 0 {L[i]!r} 0 0" '
                f'size="{CAPSULE_RADIUS!r}" contype="1" conaffinity="0" {geom_contact}/>'
            )
        elif visual_links:
            lines.append(
                f'{indent}  <geom type="capsule" fromto="0 0 0 {L[i]!r} 0 0" '
                f'size="{CAPSULE_RADIUS!r}" contype="0" conaffinity="0"/>'
            )
        if i == n - 1:
            lines.append(f'{indent}  <site name="tip" pos="{L[i]!r} 0 0"/>')
        indent += "  "
    for _ in range(n):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    # The start pose and the torque at t = 0 as a keyframe, so that the viewer can load the scene
    # ready to run (constant torque: the whole motion).
    theta0 = np.asarray(sc.start_angles, dtype=float)
    rates0 = np.asarray(sc.start_rates, dtype=float)
    tau0 = _torque_fn(sc)(0.0)
    lines += [
        "  </worldbody>",
        "  <actuator>",
        '    <motor name="base" joint="j1" gear="1" ctrllimited="false"/>',
        "  </actuator>",
        "  <keyframe>",
        f'    <key name="start" qpos="{_fmt(np.diff(theta0, prepend=0.0))}" '
        f'qvel="{_fmt(np.diff(rates0, prepend=0.0))}" ctrl="{tau0!r}"/>',
        "  </keyframe>",
        "</mujoco>",
    ]
    return "\n".join(lines) + "\n"


def _torque_fn(sc: Scenario) -> Any:
    tq = sc.torque
    if tq["kind"] == "constant":
        value = float(tq["value"])
        return lambda t: value
    if tq["kind"] == "piecewise":
        times = np.asarray(tq["times"], dtype=float)
        values = np.asarray(tq["values"], dtype=float)
        return lambda t: float(np.interp(t, times, values))
    raise AnalysisError(
        f"invalid value for `torque`: {tq!r} (MuJoCo validation: constant or piecewise)"
    )


def run_mujoco(
    scenario: ScenarioLike, timestep: float, contact: MujocoContact = PLASTIC_STICKING
) -> tuple[np.ndarray, np.ndarray, float]:
    """Simulate the scenario in MuJoCo at ``timestep`` (s) with the contact settings ``contact``;
    return the output times ``(T,)`` s, the tip ``(T, 2)`` m and the wall time, s."""
    mujoco = _mujoco()
    sc = as_scenario(scenario)
    model = mujoco.MjModel.from_xml_string(build_mjcf(sc, timestep, contact))
    data = mujoco.MjData(model)
    theta0 = np.asarray(sc.start_angles, dtype=float)
    rates0 = np.asarray(sc.start_rates, dtype=float)
    data.qpos[:] = np.diff(theta0, prepend=0.0)
    data.qvel[:] = np.diff(rates0, prepend=0.0)
    torque = _torque_fn(sc)
    duration, out_dt = sc.sim["duration"], sc.sim["output_dt"]
    samples = int(math.floor(duration / out_dt + 1e-9)) + 1
    per = out_dt / timestep
    if abs(per - round(per)) > 1e-6:
        raise AnalysisError(
            f"invalid value for `timestep`: {timestep} (must divide sim.output_dt = {out_dt})"
        )
    per = int(round(per))
    site = model.site("tip").id
    times = np.arange(samples) * out_dt
    tip = np.empty((samples, 2))
    start = time.perf_counter()
    mujoco.mj_forward(model, data)
    tip[0] = data.site_xpos[site][:2]
    for s in range(1, samples):
        for _ in range(per):
            data.ctrl[0] = torque(data.time)
            mujoco.mj_step(model, data)
        tip[s] = data.site_xpos[site][:2]
    return times, tip, time.perf_counter() - start


@dataclass(frozen=True)
class ValidationResult:
    """trunkrs against MuJoCo on one scenario (lengths in m, times in s)."""

    max_tip_deviation_m: float
    """Largest distance between the two tip paths over the whole run."""
    rms_tip_deviation_m: float
    max_tip_deviation_before_contact_m: float
    """Largest distance up to trunkrs' first contact onset (the whole run if none)."""
    first_contact_s: float | None
    mujoco_timestep_s: float
    mujoco_convergence_m: float
    """Largest tip distance between MuJoCo at this step and at twice this step."""
    converged: bool
    """Whether that distance met the tolerance asked; ``False``: the halvings ran out first."""
    converge_tol_m: float
    halvings: int
    """Step halvings done (at most ``max_halvings``)."""
    max_tip_deviation_extrapolated_m: float
    """As ``max_tip_deviation_m`` against MuJoCo's Richardson extrapolation to step 0
    (2·tip(h) − tip(2h), the integrator being first order)."""
    mujoco_wall_time_s: float
    trunkrs_wall_time_s: float
    contact_scene: bool
    friction: float
    """The friction coefficient μ of both simulators."""
    mujoco_contact: dict[str, Any]
    """The MuJoCo contact settings (:class:`MujocoContact`)."""

    def to_dict(self) -> dict[str, Any]:
        """The result as a JSON-able dict."""
        return asdict(self)


@dataclass(frozen=True)
class Validation:
    """The result and both tip paths."""

    result: ValidationResult
    t: np.ndarray
    tip_trunkrs: np.ndarray
    tip_mujoco: np.ndarray
    trajectory: Trajectory


def validate(
    scenario: ScenarioLike,
    *,
    timestep: float = 1e-4,
    converge_tol_m: float = 2e-5,
    max_halvings: int = 6,
    reference_rtol: float = 1e-9,
    reference_atol: float = 1e-11,
    contact: MujocoContact = PLASTIC_STICKING,
) -> Validation:
    """Compare trunkrs (at tight tolerances) with the equivalent MuJoCo model, whose contact has
    the settings ``contact``. MuJoCo's step starts at ``timestep`` (s) and is halved until
    successive tip paths agree within ``converge_tol_m``, or ``max_halvings`` is reached; the
    result says which (``converged``)."""
    max_halvings = check_count("max_halvings", max_halvings, 1, MAX_HALVINGS, AnalysisError)
    sc = as_scenario(scenario)
    ref_sc = sc.replace(rtol=reference_rtol, atol=reference_atol)
    t0 = time.perf_counter()
    traj = simulate(ref_sc)
    ours_wall = time.perf_counter() - t0
    dt = float(timestep)
    _, coarse, wall = run_mujoco(sc, dt, contact)
    prev = coarse
    change = float("inf")
    halvings = 0
    for _ in range(int(max_halvings)):
        dt /= 2.0
        halvings += 1
        _, tip, wall = run_mujoco(sc, dt, contact)
        change = float(np.hypot(*(tip - prev).T).max())
        coarse, prev = prev, tip
        if change <= converge_tol_m:
            break
    n = min(len(traj), prev.shape[0])
    dev = np.hypot(*(traj.tip[:n] - prev[:n]).T)
    extrapolated = 2.0 * prev[:n] - coarse[:n]
    dev_x = np.hypot(*(traj.tip[:n] - extrapolated).T)
    onset = first_onset(traj)
    before = dev if onset is None else dev[traj.t[:n] <= onset]
    result = ValidationResult(
        max_tip_deviation_m=float(dev.max()),
        rms_tip_deviation_m=float(np.sqrt(np.mean(dev**2))),
        max_tip_deviation_before_contact_m=float(before.max()) if before.size else 0.0,
        first_contact_s=onset,
        mujoco_timestep_s=dt,
        mujoco_convergence_m=change,
        converged=change <= converge_tol_m,
        converge_tol_m=float(converge_tol_m),
        halvings=halvings,
        max_tip_deviation_extrapolated_m=float(dev_x.max()),
        mujoco_wall_time_s=wall,
        trunkrs_wall_time_s=ours_wall,
        contact_scene=len(sc.obstacles) > 0,
        friction=friction_of(sc),
        mujoco_contact=contact.to_dict(),
    )
    return Validation(result, traj.t[:n], traj.tip[:n], prev[:n], traj)

"""The contact law seen from outside: the material point at the contact sticks with high friction
and slides without friction; penetration stays near F/k."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trunkrs
from reference_model import RefChain, RefContact, simulate_ref

SCENE = """
[chain]
links = 6
length = 0.24
mass = 0.018
damping = 5e-3
[start]
angles = [0, 0, 0, 0, 0, 0]
rates = [4, 4, 4, 4, 4, 4]
[torque]
kind = "constant"
value = 0.03
[contact]
friction = FRICTION
[[obstacle]]
x = 0.08
y = 0.12
radius = 0.03
[sim]
duration = 0.25
output_dt = 0.0005
rtol = 1e-7
atol = 1e-9
"""
CENTRE = np.array([0.08, 0.12])
RADIUS = 0.03


def contact_point_velocities(traj: trunkrs.Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Normal and tangential velocity of the material point at the closest point of the most
    deeply penetrating link, at every sample with a contact (m/s)."""
    joints = traj.joints
    lengths = traj.link_lengths
    vn, vt = [], []
    for k in np.flatnonzero(traj.n_contacts > 0):
        best = None
        for i in range(traj.n_links):
            a, b = joints[k, i], joints[k, i + 1]
            s = np.clip(np.dot(CENTRE - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
            q = a + s * (b - a)
            depth = RADIUS - np.linalg.norm(q - CENTRE)
            if best is None or depth > best[0]:
                best = (depth, i, s, q)
        _, i, s, q = best
        th, w = traj.theta[k], traj.omega[k]
        perp = np.stack([-np.sin(th), np.cos(th)], axis=1) * (lengths * w)[:, None]
        v = perp[:i].sum(axis=0) + s * perp[i]
        n = (q - CENTRE) / np.linalg.norm(q - CENTRE)
        t = np.array([-n[1], n[0]])
        vn.append(v @ n)
        vt.append(v @ t)
    return np.array(vn), np.array(vt)


def run(friction: str) -> trunkrs.Trajectory:
    return trunkrs.simulate(trunkrs.Scenario.from_toml(SCENE.replace("FRICTION", friction)))


def swing_speed(traj: trunkrs.Trajectory) -> float:
    return float(np.abs(np.diff(traj.tip, axis=0)).max() / np.diff(traj.t).min())


@pytest.mark.parametrize("friction", ["100.0", "inf"])
def test_the_contact_point_sticks_with_high_friction(friction: str) -> None:
    traj = run(friction)
    vn, vt = contact_point_velocities(traj)
    assert vn.size > 20, "the chain must stay in contact for a while"
    # While sticking, the material point at the contact barely moves; the chain swings at m/s.
    assert swing_speed(traj) > 0.5
    assert np.median(np.abs(vt)) < 2e-3 and np.median(np.abs(vn)) < 2e-3
    assert traj.max_depth.max() < 5e-6


def test_the_contact_point_slides_without_friction() -> None:
    traj = run("0.0")
    vn, vt = contact_point_velocities(traj)
    assert vn.size > 20
    assert np.median(np.abs(vn)) < 2e-3, "no penetration rate: the normal law holds"
    assert np.median(np.abs(vt)) > 2e-2, "frictionless contact must slide"


# Two of the Fig. 12 workspace motions (examples/fig1.toml under a constant base torque, N·m,
# from a straight start at rest, rad) on which link 7 lifts off its stuck contact and rolls over
# the obstacle as a train of touches of about 1 us every 10-40 us, up to 127 contact changes per
# ms. The independent model shows the same train; the chattering guard (100 changes per ms until
# December 2026) stopped both with a ChatteringError.
ROLLING_MOTIONS = [
    (-0.0931373927988821, -2.989908467336926),
    (0.09102995324342632, -0.19020963873267904),
]
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize(("torque", "angle"), ROLLING_MOTIONS)
def test_a_link_rolling_off_a_stuck_contact_is_not_chattering(torque: float, angle: float) -> None:
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml").replace(torque=torque, angle=angle)
    assert sc.contact["friction"] == 10.0  # the default
    traj = trunkrs.simulate(sc)
    assert traj.t[-1] == pytest.approx(0.5)
    touches = [e for e in traj.events if e.kind == "onset" and e.link == 7]
    assert touches, "link 7 must touch the obstacle"


TWO_OBSTACLES = """
[chain]
links = 8
length = 0.32
mass = 0.024
damping = 5e-3
[start]
angles = [0, 0, 0, 0, 0, 0, 0, 0]
rates = [6, 6, 6, 6, 6, 6, 6, 6]
[torque]
kind = "constant"
value = 0.05
[sim]
duration = 0.5
output_dt = 0.01
rtol = RTOL
atol = ATOL
[[obstacle]]
x = 0.07
y = 0.07
radius = 0.02
[[obstacle]]
x = 0.15
y = 0.2
radius = 0.03
"""


def test_a_bouncing_contact_between_two_obstacles_converges_with_the_tolerance() -> None:
    # The 8-link chain of rust/core/tests/physics.rs (chain_wraps_two_obstacles_at_once) at the
    # default mu = 10: link 2 touches obstacle 0 for about 40 us every 200 us from 0.151 s on
    # (about 600 touches), the law's own bouncing. Each tenfold tighter rtol must move the final
    # tip less (measured 4.0e-6 m from rtol 1e-6 to 1e-7, 2.8e-7 m from 1e-7 to 1e-8).
    tips = []
    for rtol in (1e-6, 1e-7, 1e-8):
        text = TWO_OBSTACLES.replace("RTOL", repr(rtol)).replace("ATOL", repr(rtol * 1e-2))
        traj = trunkrs.simulate(trunkrs.Scenario.from_toml(text, f"rtol {rtol}"))
        assert sum(e.kind == "onset" and e.link == 2 for e in traj.events) > 100
        tips.append(traj.tip[-1])
    coarse = float(np.linalg.norm(tips[0] - tips[1]))
    fine = float(np.linalg.norm(tips[1] - tips[2]))
    assert coarse < 2e-5 and fine < coarse / 3, (coarse, fine)


@pytest.mark.parametrize(("torque", "angle"), ROLLING_MOTIONS)
def test_the_slip_cap_keeps_the_rolling_motions_on_one_branch(torque: float, angle: float) -> None:
    # Without the cap these motions reach Painleve's case (W_nn - mu sigma W_nt < 0) while link 7
    # slips, and errors at the tolerance's scale choose between holding and a train of ~1 us
    # touches, 0.21-0.26 mm apart at the end. With contact.slip_cap = 0.99 the slip's friction
    # stays below 0.99 W_nn / (sigma W_nt): no train, and the final tip moves by 1.4e-5 m (motion
    # 1) and 1e-7 m (motion 2) from rtol 1e-6 to 1e-10 (measured).
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml").replace(
        torque=torque, angle=angle, contact_slip_cap=0.99
    )
    assert sc.contact["slip_cap"] == 0.99
    tips = []
    for rtol in (1e-6, 1e-8):
        traj = trunkrs.simulate(sc.replace(rtol=rtol, atol=rtol / 10))
        touches = [e for e in traj.events if e.kind == "onset" and e.link == 7]
        assert 1 <= len(touches) <= 3, (rtol, len(touches))
        tips.append(traj.tip[-1])
    assert float(np.linalg.norm(tips[0] - tips[1])) < 5e-5


def test_the_slip_cap_agrees_with_the_independent_model() -> None:
    # Motion 1 with contact.slip_cap = 0.99 in the independent model (its own W from its dense
    # mass matrix) at rtol 1e-6 and in trunkrs at 1e-8: measured 5.7e-7 m apart at the end (the
    # reference at 1e-6 is 7e-8 m from trunkrs at 1e-10). Without the cap the two pick different
    # branches at these tolerances, 0.21 mm apart.
    torque, angle = ROLLING_MOTIONS[0]
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml").replace(
        torque=torque, angle=angle, contact_slip_cap=0.99, rtol=1e-8, atol=1e-9
    )
    traj = trunkrs.simulate(sc)
    ch, c = sc.chain, sc.contact
    chain = RefChain(
        lengths=sc.link_lengths,
        masses=sc.link_masses,
        com_fractions=ch["com_fractions"],
        inertias=ch["inertias"],
        damping=ch["damping"],
        stiffness=ch["stiffness"],
        rest_angles=ch["rest_angles"],
        thickness=sc.thickness,
    )
    law = RefContact(c["stiffness"], c["damping"], c["friction"], slip_cap=c["slip_cap"])
    ref = simulate_ref(
        chain,
        sc.start_angles,
        sc.start_rates,
        torque,
        sc.obstacles,
        law,
        t_end=0.5,
        output_dt=sc.sim["output_dt"],
        rtol=1e-6,
        atol=1e-7,
    )
    assert sum(e[3] == "onset" and e[1] == 7 for e in ref.events) == 1
    assert float(np.linalg.norm(ref.tip[-1] - traj.tip[-1])) < 1e-5


def test_the_slip_cap_is_validated() -> None:
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml")
    for bad in (1.0, -0.1, float("nan")):
        with pytest.raises(trunkrs.ScenarioError, match=r"contact\.slip_cap"):
            sc.replace(contact_slip_cap=bad)
    # Without a finite friction > 0 nothing slips, so a cap would silently do nothing.
    for friction in (0.0, float("inf")):
        with pytest.raises(trunkrs.ScenarioError, match=r"contact\.slip_cap.*finite"):
            sc.replace(contact_friction=friction, contact_slip_cap=0.5)
    doc = sc.to_dict()
    doc["contact"].update(friction=0.0, slip_cap=0.9)
    with pytest.raises(trunkrs.ScenarioError, match=r"contact\.slip_cap"):
        trunkrs.Scenario.from_dict(doc)
    assert sc.replace(contact_friction=0.0, contact_slip_cap=0.0).contact["slip_cap"] == 0.0


def test_the_slip_cap_lets_a_movable_b_layout_through_the_chattering_guard() -> None:
    # A random layout of examples/movable_b.toml on which link 7 touches 5 mm beyond the joint
    # next to link 6's contact, with W_nn / |W_nt| = 1.6 < mu: Painleve's case. Without the cap
    # both contact models stop at the chattering guard near 0.481 s (at rtol 1e-6 and 1e-8);
    # with contact.slip_cap = 0.99 it finishes, and rtol 1e-6 and 1e-8 end ~1 um apart.
    obstacles = np.array(
        [
            [-0.11850012978448682, -0.1393469248581243, 0.015769564978720434],
            [-0.01659944594451579, -0.1414231408968608, 0.006083127142670802],
        ]
    )
    sc = trunkrs.load_scenario(EXAMPLES / "movable_b.toml").replace(obstacles=obstacles)
    with pytest.raises(trunkrs.ChatteringError):
        trunkrs.simulate(sc)
    tips = []
    for rtol in (1e-6, 1e-8):
        traj = trunkrs.simulate(sc.replace(contact_slip_cap=0.99, rtol=rtol, atol=rtol / 10))
        assert traj.t[-1] == pytest.approx(0.5)
        tips.append(traj.tip[-1])
    assert float(np.linalg.norm(tips[0] - tips[1])) < 1e-5


def test_the_rigid_model_with_the_slip_cap_is_the_penalty_laws_limit() -> None:
    # Without the cap the rigid model stops both Fig. 12 motions at the chattering guard (0.347 s
    # and 0.365 s). With contact.slip_cap = 0.9 motion 1 finishes in both models; measured: the
    # rigid and the penalty final tips 4e-8 m apart at rtol 1e-10, 2e-7 m at rtol 1e-8.
    torque, angle = ROLLING_MOTIONS[0]
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml").replace(
        torque=torque, angle=angle, contact_slip_cap=0.9, rtol=1e-8, atol=1e-9
    )
    rigid = trunkrs.simulate(sc.replace(contact_model="rigid"))
    penalty = trunkrs.simulate(sc)
    assert rigid.t[-1] == pytest.approx(0.5)
    assert float(np.linalg.norm(rigid.tip[-1] - penalty.tip[-1])) < 2e-6

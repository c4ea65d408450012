"""The contact law seen from outside: the material point at the contact sticks with high friction
and slides without friction; penetration stays near F/k."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs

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

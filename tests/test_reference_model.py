"""Self-tests of the independent reference model (tests/reference_model.py).

Every check here is against something the reference does not use itself: a kinetic energy built
from an explicit loop over the links and differentiated numerically (Lagrange's equations, paper
Eq. 4), closed-form solutions, conservation laws, and geometry recomputed in the test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_model import (
    CHATTER_MAX_CHANGES,
    ChatteringError,
    RefChain,
    RefContact,
    _accelerations,
    _ChatterGuard,
    _pair_geometry,
    _torque_function,
    bias,
    joint_positions,
    kinetic_energy,
    mass_matrix,
    simulate_ref,
    spring_energy,
)

# ---------------------------------------------------------------------------------------------
# Independent helpers (explicit loops; they work with complex numbers for complex-step derivatives)
# ---------------------------------------------------------------------------------------------


def _irregular_chain(n: int = 4, seed: int = 0, thickness: float = 0.0) -> RefChain:
    rng = np.random.default_rng(seed)
    return RefChain(
        lengths=rng.uniform(0.05, 0.15, n),
        masses=rng.uniform(0.005, 0.02, n),
        com_fractions=rng.uniform(0.2, 1.0, n),
        inertias=rng.uniform(0.0, 2e-5, n),
        damping=rng.uniform(1e-3, 1e-2, n),
        stiffness=rng.uniform(0.0, 0.5, n),
        rest_angles=rng.uniform(-0.3, 0.3, n),
        thickness=thickness,
    )


def _mass_points(chain: RefChain, theta) -> list:
    """r_i = p_{i-1} + c_i L_i u_i by walking along the chain."""
    x = y = 0.0
    out = []
    for L, c, th in zip(chain.lengths, chain.com_fractions, theta, strict=True):
        ux, uy = np.cos(th), np.sin(th)
        out.append((x + c * L * ux, y + c * L * uy))
        x = x + L * ux
        y = y + L * uy
    return out


def _kinetic_direct(chain: RefChain, theta, omega) -> float:
    """T = 1/2 sum m |r_i'|^2 + 1/2 sum I w^2, r_i' by complex step (exact to rounding)."""
    eps = 1e-30
    pts = _mass_points(chain, np.asarray(theta, dtype=complex) + 1j * eps * np.asarray(omega))
    t = 0.0
    for m, (x, y) in zip(chain.masses, pts, strict=True):
        vx, vy = x.imag / eps, y.imag / eps
        t += 0.5 * m * (vx * vx + vy * vy)
    return t + 0.5 * float(np.sum(chain.inertias * np.asarray(omega) ** 2))


def _d4(f, x, h):
    """Fourth-order central difference f'(x)."""
    return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h)


def _grad(f, x, h):
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = 1.0
        out[j] = _d4(lambda s, e=e: f(x + s * e), 0.0, h)
    return out


def _closest_depth(chain: RefChain, theta, obstacle):
    """Depth and arc fraction of every link against one obstacle (loop over links)."""
    p = joint_positions(chain, theta)
    o = np.asarray(obstacle[:2], dtype=float)
    radius = obstacle[2] + chain.thickness
    depth, frac = [], []
    for i in range(chain.n):
        a, b = p[i], p[i + 1]
        s = np.clip(np.dot(o - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        depth.append(radius - np.linalg.norm(a + s * (b - a) - o))
        frac.append(s)
    return np.array(depth), np.array(frac)


# ---------------------------------------------------------------------------------------------
# Equations of motion against Lagrange's equations
# ---------------------------------------------------------------------------------------------


def test_kinematics_and_energy_match_direct_loops():
    chain = _irregular_chain(5, seed=1)
    rng = np.random.default_rng(2)
    theta = rng.uniform(-np.pi, np.pi, 5)
    omega = rng.normal(0.0, 3.0, 5)
    p = joint_positions(chain, theta)
    assert p.shape == (6, 2)
    assert np.allclose(p[0], 0.0)
    x = y = 0.0
    for i in range(5):
        x += chain.lengths[i] * math.cos(theta[i])
        y += chain.lengths[i] * math.sin(theta[i])
        assert p[i + 1] == pytest.approx([x, y], abs=1e-15)
    assert kinetic_energy(chain, theta, omega) == pytest.approx(
        _kinetic_direct(chain, theta, omega), rel=1e-12
    )
    rel = np.diff(theta, prepend=0.0) - chain.rest_angles
    assert spring_energy(chain, theta) == pytest.approx(
        0.5 * sum(k * e * e for k, e in zip(chain.stiffness, rel, strict=True)), rel=1e-12
    )


@pytest.mark.parametrize("model", ["irregular", "center", "tip", "rod"])
def test_equations_of_motion_match_lagrangian_finite_differences(model):
    """M(theta) theta'' + bias = d/dt dT/dw - dT/dtheta, the left side of paper Eq. 4."""
    n = 4
    chain = (
        _irregular_chain(n, seed=3)
        if model == "irregular"
        else RefChain.uniform(n, 0.4, 0.03, model)
    )
    rng = np.random.default_rng(4)
    theta = rng.uniform(-np.pi, np.pi, n)
    omega = rng.normal(0.0, 4.0, n)
    alpha = rng.normal(0.0, 50.0, n)

    def dtdw(th, w):
        # T is exactly quadratic in w: a central difference is exact up to rounding.
        h = 1e-3
        return np.array(
            [
                (_kinetic_direct(chain, th, w + h * e) - _kinetic_direct(chain, th, w - h * e))
                / (2 * h)
                for e in np.eye(n)
            ]
        )

    # d/dt along theta(t) = theta + w t + alpha t^2 / 2, w(t) = w + alpha t.
    ddt = np.array(
        [
            _d4(
                lambda t, j=j: dtdw(theta + omega * t + 0.5 * alpha * t * t, omega + alpha * t)[j],
                0.0,
                1e-4,
            )
            for j in range(n)
        ]
    )
    dT_dth = _grad(lambda th: _kinetic_direct(chain, th, omega), theta, 1e-4)
    lhs = ddt - dT_dth
    rhs = mass_matrix(chain, theta) @ alpha + bias(chain, theta, omega)
    assert np.allclose(rhs, lhs, rtol=1e-7, atol=1e-8 * np.max(np.abs(lhs)))  # achieved: ~1e-9
    # M is symmetric positive definite (T = 1/2 w^T M w is checked against the direct T above).
    M = mass_matrix(chain, theta)
    assert np.allclose(M, M.T)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def test_generalised_forces_match_energy_and_dissipation_functions():
    """Q = tau e_1 - dD/dw (paper Eq. 3) - dV/dtheta - dU/dtheta (gravity) - dE_c/dtheta.

    The contact part is checked with a frictionless, undamped contact (mu = 0, c = 0), whose force
    is conservative with potential 1/2 k d^2."""
    n = 4
    chain = _irregular_chain(n, seed=5, thickness=0.004)
    theta = np.array([0.3, 0.5, 0.2, -0.1])
    omega = np.array([1.0, -2.0, 0.5, 3.0])
    g = np.array([0.7, -9.81])
    tau = 0.05
    p = joint_positions(chain, theta)
    # An obstacle cutting into the interior of link 3, 3 mm deep (radius 20 mm incl. thickness).
    mid = 0.5 * (p[2] + p[3])
    normal = np.array([-math.sin(theta[2]), math.cos(theta[2])])
    obstacle = np.array([*(mid + 0.019 * normal), 0.02 - chain.thickness + 0.002])
    law = RefContact(stiffness=3e3, damping=0.0, friction=0.0)
    depth, _ = _closest_depth(chain, theta, obstacle)
    assert depth[2] > 0 and np.sum(depth > 0) == 1

    def dissipation(w):
        return 0.5 * np.sum(chain.damping * np.diff(w, prepend=0.0) ** 2)

    def potential(th):
        rel = np.diff(th, prepend=0.0) - chain.rest_angles
        v = 0.5 * np.sum(chain.stiffness * rel**2)
        u = -sum(
            m * (g[0] * x + g[1] * y)
            for m, (x, y) in zip(chain.masses, _mass_points(chain, th), strict=True)
        )
        d, _ = _closest_depth(chain, th, obstacle)
        return v + u + 0.5 * law.stiffness * np.sum(np.maximum(d, 0.0) ** 2)

    expected = -_grad(dissipation, omega, 1e-4) - _grad(potential, theta, 1e-6)
    expected[0] += tau
    acc = _accelerations(chain, theta, omega, tau, [obstacle], law, gravity=g)
    q = mass_matrix(chain, theta) @ acc + bias(chain, theta, omega)
    assert np.allclose(q, expected, rtol=1e-6, atol=1e-7 * np.max(np.abs(expected)))


# ---------------------------------------------------------------------------------------------
# Closed forms and conservation laws through simulate_ref
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("mass_model", "method"), [("center", "Radau"), ("rod", "Radau"), ("rod", "BDF")]
)
def test_single_damped_link_matches_closed_form(mass_model, method):
    L, m, b, tau = 0.2, 0.05, 0.01, 0.02
    chain = RefChain.uniform(1, L, m, mass_model, damping=b)
    J = m * (chain.com_fractions[0] * L) ** 2 + chain.inertias[0]
    res = simulate_ref(
        chain, [0.1], [0.0], tau, np.empty((0, 3)), t_end=0.3, output_dt=1e-2, method=method
    )
    t = res.t
    w = (tau / b) * (1 - np.exp(-b * t / J))
    th = 0.1 + (tau / b) * (t - (J / b) * (1 - np.exp(-b * t / J)))
    tol = 1e-6 if method == "Radau" else 1e-5
    assert np.allclose(res.omega[:, 0], w, rtol=tol, atol=1e-8)
    assert np.allclose(res.theta[:, 0], th, rtol=tol, atol=1e-8)
    assert np.allclose(res.tip, L * np.stack([np.cos(th), np.sin(th)], axis=1), atol=1e-7)
    assert res.events == [] and np.all(res.n_contacts == 0)


@pytest.mark.parametrize("with_springs", [False, True])
def test_energy_is_conserved_without_torque_damping_or_contact(with_springs):
    n = 5
    chain = RefChain.uniform(n, 0.4, 0.03, "rod", stiffness=0.002 if with_springs else 0.0)
    if with_springs:
        chain.rest_angles = np.linspace(-0.2, 0.2, n)
    gravity = (1.0, -2.0) if with_springs else (0.0, 0.0)
    rng = np.random.default_rng(6)
    theta0 = np.cumsum(rng.uniform(-0.4, 0.4, n))
    omega0 = rng.normal(0.0, 5.0, n)

    def total(th, w):
        u = -sum(
            m * (gravity[0] * x + gravity[1] * y)
            for m, (x, y) in zip(chain.masses, _mass_points(chain, th), strict=True)
        )
        return kinetic_energy(chain, th, w) + spring_energy(chain, th) + u

    res = simulate_ref(
        chain, theta0, omega0, 0.0, [], gravity=gravity, t_end=0.2, output_dt=1e-2, rtol=1e-9
    )
    e = np.array([total(th, w) for th, w in zip(res.theta, res.omega, strict=True)])
    assert np.max(np.abs(e - e[0])) < 1e-6 * abs(e[0])
    if with_springs:  # energy really moves between kinetic and potential forms
        ke = [kinetic_energy(chain, th, w) for th, w in zip(res.theta, res.omega, strict=True)]
        assert np.ptp(ke) > 1e-2 * abs(e[0])


def test_frictionless_elastic_contact_conserves_energy():
    """With mu = 0 and c = 0 the contact is a pure spring: kinetic + contact energy is conserved
    across onset and release (checks the contact forces' consistency with the geometry)."""
    chain = RefChain.uniform(3, 0.3, 0.03, "center")
    a = 0.3
    obstacle = [0.25 * math.cos(a), 0.25 * math.sin(a), 0.02]
    law = RefContact(stiffness=1e4, damping=0.0, friction=0.0)
    res = simulate_ref(
        chain, np.zeros(3), np.full(3, 5.0), 0.0, [obstacle], law, t_end=0.1, output_dt=5e-4
    )
    kinds = [e[3] for e in res.events]
    assert "onset" in kinds and "release" in kinds
    assert np.any(res.n_contacts > 0) and res.n_contacts[-1] == 0
    e = np.array([kinetic_energy(chain, th, w) for th, w in zip(res.theta, res.omega, strict=True)])
    e = e + res.contact_energy
    assert np.max(res.contact_energy) > 0.05 * e[0]  # the spring really took up energy
    assert np.max(np.abs(e - e[0])) < 1e-5 * e[0]
    # The contact energy equals 1/2 k d^2 recomputed from the geometry.
    depth = np.array([_closest_depth(chain, th, obstacle)[0].max() for th in res.theta])
    assert np.allclose(
        res.contact_energy, 0.5 * law.stiffness * np.maximum(depth, 0) ** 2, atol=1e-9 * e[0]
    )


@pytest.mark.parametrize("mu", [1.0, math.inf])
def test_contact_with_friction_only_dissipates(mu):
    """No torque, no joint damping: kinetic + contact spring energy never increases (the normal
    and tangential dampers and the Coulomb cap all oppose motion; a wrong sign pumps energy)."""
    chain = RefChain.uniform(3, 0.3, 0.03, "center")
    a = 0.3
    obstacle = [0.25 * math.cos(a), 0.25 * math.sin(a), 0.02]
    res = simulate_ref(
        chain,
        np.zeros(3),
        np.array([4.0, 5.0, 6.0]),
        0.0,
        [obstacle],
        RefContact(friction=mu),
        t_end=0.06,
        output_dt=5e-4,
        rtol=1e-6,
        atol=1e-8,
    )
    assert any(e[3] == "onset" for e in res.events)
    e = np.array([kinetic_energy(chain, th, w) for th, w in zip(res.theta, res.omega, strict=True)])
    e = e + res.contact_energy
    assert np.max(np.diff(e)) < 1e-6 * e[0]  # integration noise only (rtol = 1e-6)
    assert e[-1] < 0.5 * e[0]  # the plastic contact took out most of the energy


@pytest.mark.parametrize("mu", [0.0, math.inf])
def test_sticking_contact_holds_the_material_point(mu):
    """Gravity pulls link 2 along its axis while it lies on an obstacle: with mu = inf the
    tangential spring on the accumulated slip holds the material point (micrometres at most);
    frictionless, the link slides along the obstacle."""
    chain = RefChain.uniform(2, 0.2, 0.02, "center", damping=2e-3)
    chain.stiffness = np.array([5.0, 0.0])  # a stiff base joint, a free middle joint
    theta0 = np.array([0.0, -math.pi / 4])
    p = joint_positions(chain, theta0)
    u = (p[2] - p[1]) / np.linalg.norm(p[2] - p[1])
    below = np.array([u[1], -u[0]])
    radius = 0.01
    obstacle = [*(0.5 * (p[1] + p[2]) + (radius + 1e-5) * below), radius]
    res = simulate_ref(
        chain,
        theta0,
        np.zeros(2),
        0.0,
        [obstacle],
        RefContact(friction=mu),
        gravity=(0.0, -9.81),
        t_end=0.1,
        output_dt=1e-3,
        rtol=1e-6,
        atol=1e-8,
    )
    assert len(res.events) == 1 and res.events[0][1:4] == (1, 0, "onset")
    t_on, _, _, _, s = res.events[0]
    after = res.t >= t_on
    joints = np.array([joint_positions(chain, th) for th in res.theta[after]])
    material = joints[:, 1] + s * (joints[:, 2] - joints[:, 1])
    slide = np.max(np.linalg.norm(material - material[0], axis=1))
    if math.isinf(mu):
        assert slide < 1e-6
        # The load is held by the tangential spring on xi: its energy 1/2 k xi^2 is the part of
        # the contact energy beyond the normal spring's 1/2 k d^2 (here about 3x the latter).
        d_end = _closest_depth(chain, res.theta[-1], obstacle)[0][1]
        normal_energy = 0.5 * RefContact().stiffness * d_end**2
        assert d_end > 0 and res.contact_energy[-1] - normal_energy > 0.5 * normal_energy
    else:
        assert slide > 2e-5


def test_chain_swung_into_obstacle_makes_plastic_contact():
    """Default (paper) contact law: the chain strikes, penetration stays ~F/k (<< 1 mm)."""
    chain = RefChain.uniform(3, 0.3, 0.03, "center", damping=5e-3)
    obstacle = [0.15 * math.cos(0.5), 0.15 * math.sin(0.5) + 0.0, 0.02]
    theta0 = np.full(3, -0.2618)
    res = simulate_ref(
        chain,
        theta0,
        np.zeros(3),
        0.085,
        [obstacle],
        t_end=0.2,
        output_dt=1e-3,
        rtol=1e-6,
        atol=1e-8,
    )
    onsets = [e for e in res.events if e[3] == "onset"]
    assert len(onsets) >= 1
    t_on, link, obs, _, s = onsets[0]
    assert obs == 0 and 0 <= link < 3 and 0.0 <= s <= 1.0 and 0 < t_on < 0.2
    assert np.any(res.n_contacts > 0)
    depth = np.array([_closest_depth(chain, th, obstacle)[0] for th in res.theta])
    max_depth = depth.max()
    assert 0 < max_depth < 1e-4  # penalty spring k = 5e6: F ~ 1 N gives ~ 0.2 um
    assert np.all(res.contact_energy >= 0)
    # n_contacts agrees with the events.
    for t, nc in zip(res.t, res.n_contacts, strict=True):
        balance = sum(+1 if e[3] == "onset" else -1 for e in res.events if e[0] < t)
        if all(abs(e[0] - t) > 1e-9 for e in res.events):
            assert nc == balance


# ---------------------------------------------------------------------------------------------
# Small pieces
# ---------------------------------------------------------------------------------------------


def test_contact_at_a_shared_joint_is_counted_once():
    """An obstacle touching only the joint between links 1 and 2 belongs to link 1 (its distal
    end), not to link 2 (its proximal end: g = sigma L <= 0)."""
    chain = RefChain.uniform(3, 0.3, 0.03, "center")
    theta = np.array([0.0, 0.6, 0.6])  # joint p_1 = (0.1, 0); the chain bends left there
    # Centre below-right of p_1, on the bisector of the outer angle: closest to both links at p_1.
    bis = np.array([math.cos(0.3 - math.pi / 2), math.sin(0.3 - math.pi / 2)])
    obstacle = np.array([[*(np.array([0.1, 0.0]) + 0.0205 * bis), 0.021]])
    g, depth, s = _pair_geometry(chain, theta, obstacle)
    assert depth[0, 0] > 0 and depth[1, 0] > 0  # both links reach into it at the joint ...
    assert s[0, 0] == 1.0 and s[1, 0] == 0.0
    assert g[0, 0] > 0 and g[1, 0] <= 0 and g[2, 0] < 0  # ... but only link 1 has a contact


def test_uniform_mass_models():
    c = RefChain.uniform(4, 0.4, 0.04, "rod", damping=0.1, stiffness=0.2)
    assert np.allclose(c.lengths, 0.1) and np.allclose(c.masses, 0.01)
    assert np.allclose(c.com_fractions, 0.5) and np.allclose(c.inertias, 0.01 * 0.01 / 12)
    assert np.allclose(c.damping, 0.1) and np.allclose(c.stiffness, 0.2)
    t = RefChain.uniform(2, 1.0, 1.0, "tip")
    assert np.allclose(t.com_fractions, 1.0) and np.allclose(t.inertias, 0.0)
    with pytest.raises(ValueError):
        RefChain.uniform(2, 1.0, 1.0, "bogus")


def test_piecewise_torque_is_linear_and_held_at_the_ends():
    f = _torque_function(([0.1, 0.2, 0.4], [1.0, 3.0, -1.0]))
    assert f(0.0) == 1.0 and f(0.1) == 1.0 and f(0.15) == pytest.approx(2.0)
    assert f(0.3) == pytest.approx(1.0) and f(0.4) == -1.0 and f(9.0) == -1.0
    assert _torque_function(0.3)(123.0) == 0.3


def test_output_grid_includes_t_end():
    chain = RefChain.uniform(1, 0.1, 0.01, "center", damping=1e-3)
    res = simulate_ref(chain, [0.0], [0.0], 0.01, [], t_end=0.0105, output_dt=1e-3)
    assert np.allclose(res.t[:-1], np.arange(11) * 1e-3)
    assert res.t[-1] == pytest.approx(0.0105)
    res = simulate_ref(chain, [0.0], [0.0], 0.01, [], t_end=0.01, output_dt=1e-3)
    assert res.t.size == 11 and res.t[-1] == pytest.approx(0.01)
    assert res.theta.shape == (11, 1) and res.tip.shape == (11, 2) and res.nfev > 0


def test_chattering_guard():
    limit = CHATTER_MAX_CHANGES
    guard = _ChatterGuard()
    for k in range(limit):
        guard.record((0, 0), k * 1e-6)
    with pytest.raises(ChatteringError):
        guard.record((0, 0), (limit + 1) * 1e-6)
    spaced = _ChatterGuard()
    for k in range(3 * limit):  # just under `limit` changes per 1e-3 s: fine
        spaced.record((1, 0), k * 1.01e-3 / limit)
    for k in range(limit):  # another pair counts separately
        spaced.record((2, 0), 1e-2 + k * 1e-7)

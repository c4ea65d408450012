"""The Rust simulator against the independent NumPy/SciPy implementation in reference_model.py
(written from docs/model.md, not from the Rust code): free chains with random per-link
parameters and all mass models, and contact scenes with each friction regime."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs
from reference_model import RefChain, RefContact, simulate_ref


def toml_list(v: np.ndarray) -> str:
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


def scenario_text(
    chain: RefChain,
    model: str,
    theta0: np.ndarray,
    omega0: np.ndarray,
    torque: float,
    obstacles: list[tuple[float, float, float]],
    contact: RefContact,
    gravity: tuple[float, float],
    duration: float,
    rtol: float,
) -> str:
    friction = "inf" if np.isinf(contact.friction) else repr(contact.friction)
    text = f"""
[chain]
link_lengths = {toml_list(chain.lengths)}
link_masses = {toml_list(chain.masses)}
mass_model = "{model}"
damping = {toml_list(chain.damping)}
stiffness = {toml_list(chain.stiffness)}
[start]
angles = {toml_list(theta0)}
rates = {toml_list(omega0)}
[torque]
kind = "constant"
value = {torque!r}
[contact]
stiffness = {contact.stiffness!r}
damping = {contact.damping!r}
friction = {friction}
[sim]
duration = {duration!r}
output_dt = 0.005
gravity = [{gravity[0]!r}, {gravity[1]!r}]
rtol = {rtol!r}
atol = {rtol * 1e-2!r}
"""
    for x, y, r in obstacles:
        text += f"[[obstacle]]\nx = {x!r}\ny = {y!r}\nradius = {r!r}\n"
    return text


def random_chain(rng: np.random.Generator, n: int, model: str) -> RefChain:
    lengths = rng.uniform(0.02, 0.06, n)
    masses = rng.uniform(0.001, 0.006, n)
    com = np.full(n, 1.0 if model == "tip" else 0.5)
    inertia = masses * lengths**2 / 12.0 if model == "rod" else np.zeros(n)
    return RefChain(
        lengths=lengths,
        masses=masses,
        com_fractions=com,
        inertias=inertia,
        damping=rng.uniform(0.0, 5e-3, n),
        stiffness=rng.uniform(0.0, 2e-2, n),
        rest_angles=np.zeros(n),
    )


@pytest.mark.parametrize("case", range(6))
def test_free_chain_matches_the_reference(case: int) -> None:
    rng = np.random.default_rng(100 + case)
    n = int(rng.integers(2, 13))
    model = ["center", "tip", "rod"][case % 3]
    chain = random_chain(rng, n, model)
    theta0 = rng.uniform(-1.0, 1.0, n)
    omega0 = rng.uniform(-3.0, 3.0, n)
    torque = float(rng.uniform(-0.02, 0.02))
    gravity = (float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)))
    contact = RefContact()
    text = scenario_text(chain, model, theta0, omega0, torque, [], contact, gravity, 0.2, 1e-9)
    ours = trunkrs.simulate(trunkrs.Scenario.from_toml(text, f"case{case}"))
    ref = simulate_ref(
        chain, theta0, omega0, torque, np.zeros((0, 3)), contact, gravity, 0.2, 0.005, 1e-10, 1e-12
    )
    assert ours.t.shape == ref.t.shape and np.allclose(ours.t, ref.t)
    err = np.abs(ours.theta - ref.theta).max()
    assert err < 1e-6, f"N={n} {model}: max angle difference {err:.2e} rad"


@pytest.mark.parametrize("friction", [10.0, 1.0, 0.0, float("inf")])
def test_contact_scene_matches_the_reference(friction: float) -> None:
    n = 5
    chain = RefChain.uniform(n, 0.2, 0.015, "center", damping=5e-3)
    theta0 = np.zeros(n)
    omega0 = np.full(n, 4.0)
    obstacles = [(0.08, 0.12, 0.03)]
    contact = RefContact(friction=friction)
    text = scenario_text(
        chain, "center", theta0, omega0, 0.03, obstacles, contact, (0, 0), 0.25, 1e-8
    )
    ours = trunkrs.simulate(trunkrs.Scenario.from_toml(text, "contact"))
    ref = simulate_ref(
        chain,
        theta0,
        omega0,
        0.03,
        np.array(obstacles),
        contact,
        (0.0, 0.0),
        0.25,
        0.005,
        1e-8,
        1e-10,
    )
    onsets = [e for e in ours.events if e.kind == "onset"]
    ref_onsets = [e for e in ref.events if e[3] == "onset"]
    assert onsets and ref_onsets
    assert abs(onsets[0].t - ref_onsets[0][0]) < 1e-6
    assert onsets[0].link == ref_onsets[0][1]
    err = np.linalg.norm(ours.tip - ref.tip, axis=1).max()
    assert err < 2e-5, f"friction {friction}: tip paths differ by {err:.2e} m"
    assert np.array_equal(ours.n_contacts > 0, ref.n_contacts > 0)


def _contact_scene_text(rtol: float | None) -> str:
    """The contact scene above with trunkrs' default friction, at ``rtol`` (atol = rtol / 10) or,
    for None, at the default tolerances (no ``rtol``/``atol`` keys)."""
    chain = RefChain.uniform(5, 0.2, 0.015, "center", damping=5e-3)
    text = scenario_text(
        chain,
        "center",
        np.zeros(5),
        np.full(5, 4.0),
        0.03,
        [(0.08, 0.12, 0.03)],
        RefContact(),
        (0, 0),
        0.2,
        1.0,
    )
    lines = [line for line in text.splitlines() if not line.startswith(("rtol", "atol"))]
    if rtol is not None:
        lines.insert(lines.index("[[obstacle]]"), f"rtol = {rtol!r}\natol = {rtol * 0.1!r}")
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def converged_contact_scene() -> np.ndarray:
    """The independent model's tip path of that scene, converged (Radau, rtol 1e-10)."""
    chain = RefChain.uniform(5, 0.2, 0.015, "center", damping=5e-3)
    obstacles = np.array([(0.08, 0.12, 0.03)])
    ref = simulate_ref(
        chain,
        np.zeros(5),
        np.full(5, 4.0),
        0.03,
        obstacles,
        RefContact(),
        (0.0, 0.0),
        0.2,
        0.005,
        1e-10,
        1e-12,
    )
    assert [e[3] for e in ref.events] == ["onset"]  # contact from 0.149 s to the end
    return ref.tip


def test_contact_scene_error_falls_with_the_tolerance(converged_contact_scene) -> None:
    # At the default tolerances the tip stays within 1e-5 m of the converged independent model,
    # and each tenfold tighter rtol cuts the error (measured: 4.3e-7, 4.7e-8, 4.2e-9 m).
    errs = []
    for rtol in (None, 1e-7, 1e-8):
        sc = trunkrs.Scenario.from_toml(_contact_scene_text(rtol), f"rtol {rtol}")
        solver = sc.sim["solver"]
        expected = (1e-6, 1e-7) if rtol is None else (rtol, rtol / 10)
        assert (solver["rtol"], solver["atol"]) == pytest.approx(expected)
        ours = trunkrs.simulate(sc)
        errs.append(float(np.linalg.norm(ours.tip - converged_contact_scene, axis=1).max()))
    assert errs[0] <= 1e-5, errs
    assert errs[1] < errs[0] / 3 and errs[2] < errs[1] / 3, errs

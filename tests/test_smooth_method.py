"""The per-phase method (`[sim] method = "auto"`: BDF between contacts, ESDIRK4 in contact) and
plain BDF against the independent NumPy/SciPy model of reference_model.py, as the default
method is checked in test_against_reference.py."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs
from reference_model import RefChain, RefContact, simulate_ref
from test_against_reference import random_chain, scenario_text


def with_method(text: str, method: str) -> str:
    return text.replace("[sim]\n", f'[sim]\nmethod = "{method}"\n', 1)


@pytest.mark.parametrize(("case", "method"), [(0, "bdf"), (1, "auto")])
def test_free_chain_matches_the_reference(case: int, method: str) -> None:
    rng = np.random.default_rng(200 + case)
    n = int(rng.integers(2, 13))
    model = ["center", "tip", "rod"][case % 3]
    chain = random_chain(rng, n, model)
    theta0 = rng.uniform(-1.0, 1.0, n)
    omega0 = rng.uniform(-3.0, 3.0, n)
    torque = float(rng.uniform(-0.02, 0.02))
    gravity = (float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)))
    text = scenario_text(chain, model, theta0, omega0, torque, [], RefContact(), gravity, 0.2, 1e-9)
    ours = trunkrs.simulate(trunkrs.Scenario.from_toml(with_method(text, method), f"c{case}"))
    ref = simulate_ref(
        chain,
        theta0,
        omega0,
        torque,
        np.zeros((0, 3)),
        RefContact(),
        gravity,
        0.2,
        0.005,
        1e-10,
        1e-12,
    )
    err = np.abs(ours.theta - ref.theta).max()
    assert err < 1e-6, f"N={n} {model} {method}: max angle difference {err:.2e} rad"


@pytest.mark.parametrize("friction", [1.0])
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
    ours = trunkrs.simulate(trunkrs.Scenario.from_toml(with_method(text, "auto"), "contact"))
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
    err = np.linalg.norm(ours.tip - ref.tip, axis=1).max()
    assert err < 2e-5, f"friction {friction}: tip paths differ by {err:.2e} m"
    assert ours.stats["steps_free"] > 0 and ours.stats["steps_contact"] > 0


def test_an_unknown_method_is_refused_with_its_name() -> None:
    text = scenario_text(
        RefChain.uniform(3, 0.2, 0.015, "center", damping=5e-3),
        "center",
        np.zeros(3),
        np.zeros(3),
        0.01,
        [],
        RefContact(),
        (0, 0),
        0.1,
        1e-6,
    )
    with pytest.raises(Exception, match="method") as info:
        trunkrs.Scenario.from_toml(with_method(text, "rk45"), "bad")
    assert "rk45" in str(info.value)

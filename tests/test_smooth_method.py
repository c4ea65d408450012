"""The per-phase method (`[sim] method = "auto"`: BDF between contacts, ESDIRK4 in contact) and
plain BDF against the independent NumPy/SciPy model of reference_model.py, on the scenes of
reference_scenes.py with which test_against_reference.py checks the default method."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs
from reference_model import RefChain, RefContact
from reference_scenes import MODELS, run_contact_scene, run_free_chain, scenario_text, with_method


@pytest.mark.parametrize(("case", "method"), [(0, "bdf"), (1, "auto")])
def test_free_chain_matches_the_reference(case: int, method: str) -> None:
    model = MODELS[case % 3]
    ours, ref, n = run_free_chain(200 + case, model, method)
    err = np.abs(ours.theta - ref.theta).max()
    assert err < 1e-6, f"N={n} {model} {method}: max angle difference {err:.2e} rad"


@pytest.mark.parametrize("friction", [1.0])
def test_contact_scene_matches_the_reference(friction: float) -> None:
    ours, ref = run_contact_scene(friction, "auto")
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

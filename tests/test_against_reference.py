"""The Rust simulator against the independent NumPy/SciPy implementation in reference_model.py
(written from docs/model.md, not from the Rust code): free chains with random per-link
parameters and all mass models, and contact scenes with each friction regime."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs
from reference_model import RefContact, simulate_ref
from reference_scenes import (
    MODELS,
    OBSTACLES,
    contact_chain,
    run_contact_scene,
    run_free_chain,
    scenario_text,
)


@pytest.mark.parametrize("case", range(6))
def test_free_chain_matches_the_reference(case: int) -> None:
    model = MODELS[case % 3]
    ours, ref, n = run_free_chain(100 + case, model)
    assert ours.t.shape == ref.t.shape and np.allclose(ours.t, ref.t)
    err = np.abs(ours.theta - ref.theta).max()
    assert err < 1e-6, f"N={n} {model}: max angle difference {err:.2e} rad"


@pytest.mark.parametrize("friction", [10.0, 1.0, 0.0, float("inf")])
def test_contact_scene_matches_the_reference(friction: float) -> None:
    ours, ref = run_contact_scene(friction)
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
    text = scenario_text(
        contact_chain(),
        "center",
        np.zeros(5),
        np.full(5, 4.0),
        0.03,
        OBSTACLES,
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
    obstacles = np.array(OBSTACLES)
    ref = simulate_ref(
        contact_chain(),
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

"""Agreement with MuJoCo, an independent simulator, on a free 10-link chain."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs

pytest.importorskip(
    "mujoco", reason="MuJoCo is not installed (.venv/bin/pip install -e '.[validate]')"
)

from trunkrs.analysis.mujoco_validate import build_mjcf, run_mujoco, validate  # noqa: E402


def test_free_chain_agrees_with_mujoco(free_short: trunkrs.Scenario) -> None:
    v = validate(free_short, timestep=1e-4, converge_tol_m=5e-5)
    r = v.result
    # Tolerance: 0.1 mm on the tip over 0.1 s of a swing that moves the tip by ~4 cm.
    assert np.hypot(*(v.tip_trunkrs[-1] - v.tip_trunkrs[0])) > 0.03
    assert r.mujoco_convergence_m <= 5e-5
    assert r.max_tip_deviation_m < 1e-4
    # MuJoCo's step error is first order: its Richardson extrapolation agrees far better.
    assert r.max_tip_deviation_extrapolated_m < 1e-5
    assert not r.contact_scene and r.first_contact_s is None


def test_mujoco_model_responds_to_damping(free_short: trunkrs.Scenario) -> None:
    # The comparison can fail: the same chain with 4x the damping in MuJoCo only moves
    # measurably differently from trunkrs' original.
    heavy = trunkrs.Scenario.from_toml(
        free_short.to_toml().replace("damping = 0.005", "damping = 0.02")
    )
    assert "damping" in build_mjcf(heavy, 1e-4)
    _, tip_a, _ = run_mujoco(free_short, 2e-5)
    _, tip_b, _ = run_mujoco(heavy, 2e-5)
    assert np.hypot(*(tip_a - tip_b).T).max() > 1e-3

"""MuJoCo with contact: its soft contact tuned to the paper's plastic, sticking law agrees with
trunkrs through an impact, MuJoCo's own default contact does not, and the §4.2 ensemble shows the
spread falling after contact in both simulators."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trunkrs

pytest.importorskip(
    "mujoco", reason="MuJoCo is not installed (.venv/bin/pip install -e '.[validate]')"
)

import mujoco  # noqa: E402
from trunkrs.analysis._common import AnalysisError  # noqa: E402
from trunkrs.analysis.ensemble import first_onset  # noqa: E402
from trunkrs.analysis.mujoco_ensemble import (  # noqa: E402
    spread,
    validate_ensemble,
    with_friction,
)
from trunkrs.analysis.mujoco_validate import (  # noqa: E402
    MUJOCO_DEFAULTS,
    PLASTIC_STICKING,
    build_mjcf,
    friction_of,
    run_mujoco,
    validate,
)
from trunkrs.cli import main  # noqa: E402

STICKING_MU = 10.0


def _fig1_sticking(fig1_short: trunkrs.Scenario) -> trunkrs.Scenario:
    # 0.34 s: the first impact (0.303 s) and 37 ms of the chain pivoting on the obstacle.
    return with_friction(fig1_short, STICKING_MU).replace(duration=0.34)


def test_with_friction_sets_mu_and_rejects_bad_values(fig1_short: trunkrs.Scenario) -> None:
    assert with_friction(fig1_short, 10.0).contact["friction"] == 10.0
    assert friction_of(with_friction(fig1_short, float("inf"))) == float("inf")
    with pytest.raises(AnalysisError, match="friction"):
        with_friction(fig1_short, -1.0)


def test_tuned_contact_follows_trunkrs_through_the_impact(fig1_short: trunkrs.Scenario) -> None:
    sc = _fig1_sticking(fig1_short)
    ours = trunkrs.simulate(sc.replace(rtol=1e-8, atol=1e-10))
    onset = first_onset(ours)
    assert onset is not None and 0.29 < onset < 0.31
    _, tuned, _ = run_mujoco(sc, 1e-5, PLASTIC_STICKING)
    _, soft, _ = run_mujoco(sc, 1e-5, MUJOCO_DEFAULTS)
    after = ours.t > onset
    dev_tuned = np.hypot(*(tuned - ours.tip).T)
    dev_soft = np.hypot(*(soft - ours.tip).T)
    # Before contact both are MuJoCo's first-order step error (≈ 0.03 mm at 1e-5 s).
    assert dev_tuned[~after].max() < 1e-4
    # Through the impact the tuned contact stays within 1.5 mm (measured: 0.85 mm at 0.34 s,
    # 1.9 mm over the full 0.5 s), while MuJoCo's default, 20 ms soft contact lets the chain sink
    # into the obstacle and parts by centimetres (measured 47 cm over 0.5 s).
    assert dev_tuned[after].max() < 1.5e-3
    assert dev_soft[after].max() > 5 * dev_tuned[after].max()


def test_mjcf_opens_with_keyframe_and_contact_settings(fig1_short: trunkrs.Scenario) -> None:
    sc = _fig1_sticking(fig1_short)
    model = mujoco.MjModel.from_xml_string(build_mjcf(sc, 1e-5, visual_links=True))
    assert model.nkey == 1 and model.key_ctrl[0, 0] == pytest.approx(0.085)
    assert model.opt.noslip_iterations == PLASTIC_STICKING.noslip_iterations
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    # The obstacle capsule's friction is the scenario's μ, its solref twice the step.
    assert model.geom_friction[0, 0] == STICKING_MU
    assert model.geom_solref[0].tolist() == [2e-5, 1.0]
    # The keyframe's start pose is the scenario's (relative angles: only the first is nonzero).
    assert model.key_qpos[0, 0] == pytest.approx(-0.2618) and np.all(model.key_qpos[0, 1:] == 0)


def test_spread_is_rms_distance_from_the_mean() -> None:
    tips = np.zeros((2, 3, 2))
    tips[1, :, 0] = [0.0, 2.0, 4.0]
    assert spread(tips).tolist() == [0.0, 1.0, 2.0]


def test_ensemble_spread_falls_after_contact_in_both(fig2_short: trunkrs.Scenario) -> None:
    sc = fig2_short.replace(duration=0.5)
    v = validate_ensemble(sc, runs=3, friction=STICKING_MU, timestep=2e-5, check_step=False)
    r = v.result
    assert r.touched >= 2 and 0.3 < r.contact_time_s < 0.4
    for sim in ("trunkrs", "mujoco"):
        assert r.spread[f"{sim} obstacle"]["final_over_contact"] < 0.9
        assert r.spread[f"{sim} free"]["final_over_contact"] > 1.5
    assert r.max_tip_deviation_m["free"] < 1e-4
    assert r.max_tip_deviation_m["obstacle"] < 5e-3
    # The free runs share the obstacle runs' inputs: identical until the first contact.
    k = int(np.searchsorted(v.t, 0.25))
    assert np.allclose(v.tips["trunkrs free"][:, :k], v.tips["trunkrs obstacle"][:, :k])


def test_ensemble_rejects_bad_input(fig2_short: trunkrs.Scenario) -> None:
    with pytest.raises(AnalysisError, match="runs"):
        validate_ensemble(fig2_short, runs=1)
    with pytest.raises(AnalysisError, match="obstacle"):
        validate_ensemble(fig2_short.replace(obstacles=np.zeros((0, 3))), runs=2)


def test_validate_says_when_halvings_ran_out(
    tmp_path: Path, free_short: trunkrs.Scenario, capsys: pytest.CaptureFixture[str]
) -> None:
    sc = free_short.replace(duration=0.02)
    v = validate(sc, timestep=1e-4, converge_tol_m=1e-12, max_halvings=1)
    assert not v.result.converged and v.result.halvings == 1
    scene = tmp_path / "s.toml"
    scene.write_text(sc.to_toml())
    out = tmp_path / "v.json"
    args = ["validate", str(scene), "--json", str(out), "--tol", "1e-12", "--max-halvings", "1"]
    assert main(args + ["--mjcf", str(tmp_path / "m.xml")]) == 0
    err = capsys.readouterr().err
    assert "did not converge" in err and "after 1 halvings" in err
    assert json.loads(out.read_text())["converged"] is False
    assert mujoco.MjModel.from_xml_path(str(tmp_path / "m.xml")).ngeom == 10
    with pytest.raises(SystemExit) as exit_info:  # refused by the argument parser
        main(["validate", str(scene), "--json", str(out), "--ensemble", "1"])
    assert exit_info.value.code == 2
    assert "argument --ensemble: 1 is out of range" in capsys.readouterr().err

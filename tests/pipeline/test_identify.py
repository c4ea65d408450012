"""Identification recovers known parameters: from a synthetic track and from the twin."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from trunkrs.cli import main
from trunkrs.pipeline import scenario_doc as sd
from trunkrs.pipeline.errors import IdentificationError
from trunkrs.pipeline.identify import apply_params, identify, parse_params
from trunkrs.simulation import simulate
from trunkrs.vision.video_track import TipTrajectory

pytest.importorskip("scipy")

BASE = {
    "chain": {"links": 6, "length": 0.4, "mass": 0.03, "damping": 5e-3},
    "start": {"angle": -1.2},
    "torque": {"kind": "constant", "value": 0.04},
    "sim": {"duration": 0.45, "output_dt": 0.001},
}


def _synthetic_track(
    path: Path, damping: float, offset_s: float, noise_m: float, rho: float = 0.0, seed: int = 7
) -> None:
    """The tip of a chain with ``damping`` sampled at 120 Hz, with noise (AR(1) with lag-1
    correlation ``rho``, stationary standard deviation ``noise_m``) and a clock offset."""
    tr = simulate(sd.to_scenario(apply_params(BASE, {"damping": damping})))
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 0.45, 1 / 120)
    xy = np.column_stack([np.interp(t, tr.t, tr.tip[:, k]) for k in range(2)])
    e = rng.normal(0.0, noise_m, xy.shape)
    for k in range(1, len(e)):
        e[k] = rho * e[k - 1] + np.sqrt(1 - rho * rho) * e[k]
    xy += e
    n = len(t)
    TipTrajectory(
        frame=np.arange(n),
        time_s=t - offset_s,
        x_m=xy[:, 0],
        y_m=xy[:, 1],
        u_px=np.zeros(n),
        v_px=np.zeros(n),
        area_px=np.full(n, 400.0),
        status=np.array(["ok"] * n, dtype=object),
    ).to_csv(path)


def test_recovers_a_known_damping_from_a_synthetic_track(tmp_path: Path) -> None:
    true_b, noise = 7.5e-3, 3e-4
    track = tmp_path / "track.csv"
    _synthetic_track(track, true_b, offset_s=0.013, noise_m=noise)
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(sd.dumps(BASE))  # the model starts from 5e-3
    out = tmp_path / "fit.json"
    argv = ["identify", str(scenario), str(track), "--params", "damping", "--json", str(out)]
    assert main([*argv, "-q", "--threads", "2"]) == 0
    res = json.loads(out.read_text())
    b = res["parameters"]["damping"]
    assert abs(b["value"] - true_b) / true_b < 0.01
    assert 0 < b["sigma"] < 0.01 * true_b and abs(b["value"] - true_b) < 5 * b["sigma"]
    assert abs(res["time_offset_s"]["value"] - 0.013) < 1e-3
    # The residual left is the noise we added (x and y: RMS distance ~ sqrt(2) * sigma).
    assert res["rms_residual_m"]["fitted"] == pytest.approx(np.sqrt(2) * noise, rel=0.15)
    assert res["rms_residual_m"]["initial"] > 10 * res["rms_residual_m"]["fitted"]
    assert out.with_suffix(".png").stat().st_size > 10_000


def test_same_answer_for_any_thread_count(tmp_path: Path) -> None:
    track = tmp_path / "track.csv"
    _synthetic_track(track, 6e-3, offset_s=0.0, noise_m=2e-4)
    tip = TipTrajectory.from_csv(track)
    a, _ = identify(BASE, tip, ["damping"], threads=1)
    b, _ = identify(BASE, tip, ["damping"], threads=2)
    assert a.values == b.values and a.sigmas == b.sigmas


def test_correlated_residuals_widen_sigma_and_cover_the_truth(tmp_path: Path) -> None:
    """Strongly correlated tracking errors (AR(1), lag-1 0.95, over a 54-frame track): σ from
    independent residuals is too small (the error reaches 7 of them); the block bootstrap's σ is
    1.5-3 times larger and keeps every error within 3.5 σ, over four noise draws."""
    true_b = 6e-3
    ratios, z_boot, z_iid = [], [], []
    for seed in range(4):
        track = tmp_path / f"track{seed}.csv"
        _synthetic_track(track, true_b, offset_s=0.0, noise_m=1e-3, rho=0.95, seed=seed)
        fit, _ = identify(BASE, TipTrajectory.from_csv(track), ["damping"], threads=2)
        ratios.append(fit.sigmas[0] / fit.sigmas_independent[0])
        z_boot.append(abs(fit.values[0] - true_b) / fit.sigmas[0])
        z_iid.append(abs(fit.values[0] - true_b) / fit.sigmas_independent[0])
        assert fit.block_frames > 2 and fit.residual_lag1 > 0.6
    assert min(ratios) > 1.5
    assert max(z_boot) < 3.5 < max(z_iid)


def test_parameters_the_track_cannot_separate_are_refused(tmp_path: Path) -> None:
    """BASE has no obstacle: contact friction has no effect, its Fisher column is zero."""
    track = tmp_path / "track.csv"
    _synthetic_track(track, 6e-3, offset_s=0.0, noise_m=2e-4)
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(sd.dumps(BASE))
    out = tmp_path / "fit.json"
    argv = ["identify", str(scenario), str(track), "--params", "damping,friction"]
    assert main([*argv, "--json", str(out), "-q"]) == 2
    assert not out.exists()
    with pytest.raises(IdentificationError, match="not separately identifiable"):
        identify(BASE, TipTrajectory.from_csv(track), ["damping", "friction"], threads=2)


def test_a_json_path_in_a_missing_folder_is_refused(tmp_path: Path) -> None:
    track = tmp_path / "track.csv"
    _synthetic_track(track, 6e-3, offset_s=0.0, noise_m=2e-4)
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(sd.dumps(BASE))
    out = tmp_path / "nodir" / "x.json"
    assert main(["identify", str(scenario), str(track), "--json", str(out), "-q"]) == 2
    assert not out.parent.exists()


def test_bad_parameter_names_are_named() -> None:
    with pytest.raises(IdentificationError, match="stiffness"):
        parse_params("damping,stiffness")
    with pytest.raises(IdentificationError, match="distinct"):
        parse_params("damping,damping")


def test_recovers_the_twins_damping_from_its_rendered_track(twin_run: Path) -> None:
    settings = json.loads((twin_run / "run.json").read_text())["settings"]
    true_b = settings["twin"]["damping_nm_s_per_rad"]
    assert main(["identify", str(twin_run), "--params", "damping", "-q"]) == 0
    res = json.loads((twin_run / "identify.json").read_text())
    b = res["parameters"]["damping"]
    assert b["initial"] == pytest.approx(5e-3)  # the planner's model, 5 % off
    assert abs(b["value"] - true_b) / true_b < 0.05
    # With the drive's record of every torque command, the residual is near the tracking noise.
    assert res["rms_residual_m"]["fitted"] < 1e-3 < res["rms_residual_m"]["initial"]
    assert abs(b["value"] - true_b) / true_b < 0.02


def test_a_residual_far_above_the_noise_is_warned(tmp_path: Path) -> None:
    """A wrong torque record (0.03 N·m fitted to a 0.04 N·m motion): damping alone cannot make
    up for it, the residual stays far above the tracking noise, and the fit says not to trust
    its values; the right record fits to the noise without that warning."""
    track = tmp_path / "track.csv"
    _synthetic_track(track, 6e-3, offset_s=0.0, noise_m=2e-4)
    tip = TipTrajectory.from_csv(track)
    wrong = apply_params(BASE, {})
    wrong["torque"] = {**BASE["torque"], "value": 0.03}
    fit, _ = identify(wrong, tip, ["damping"], threads=2)
    text = " ".join(fit.warnings)
    assert "the model misses part of the motion" in text and "not to be trusted" in text
    good, _ = identify(BASE, tip, ["damping"], threads=2)
    assert not any("misses part of the motion" in w for w in good.warnings)
    assert good.values[0] == pytest.approx(6e-3, rel=0.02)

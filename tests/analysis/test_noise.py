"""The noise study: noise bounds, seeds, Table 1 metrics and the obstacle-noise inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trunkrs
from trunkrs.analysis import (
    AnalysisError,
    Ensemble,
    envelope,
    noise_inputs,
    noise_study,
    obstacle_layouts,
    sd_metrics,
)


def test_noise_inputs_respect_the_bounds_and_the_seed() -> None:
    tq, an = noise_inputs(0.028, -0.2618, 25.0, 2000, seed=7)
    assert np.all(np.abs(tq / 0.028 - 1.0) <= 0.25)
    assert np.all(np.abs(an / -0.2618 - 1.0) <= 0.25)
    # The draws fill the band (uniform noise, not a narrower one).
    assert np.abs(tq / 0.028 - 1.0).max() > 0.24
    tq2, an2 = noise_inputs(0.028, -0.2618, 25.0, 2000, seed=7)
    assert np.array_equal(tq, tq2) and np.array_equal(an, an2)
    tq3, _ = noise_inputs(0.028, -0.2618, 25.0, 2000, seed=8)
    assert not np.array_equal(tq, tq3)


def test_obstacle_layouts_perturb_only_the_centres_within_bounds() -> None:
    obs = np.array([[0.141, 0.141, 0.05], [-0.1, 0.2, 0.02]])
    lay = obstacle_layouts(obs, 1.0, 500, seed=3)
    a = np.array(lay)
    assert np.all(a[:, :, 2] == obs[:, 2])
    assert np.all(np.abs(a[:, :, :2] / obs[:, :2] - 1.0) <= 0.01)
    assert np.abs(a[:, :, :2] / obs[:, :2] - 1.0).max() > 0.0095


def test_same_seed_gives_the_same_table_and_runs_follow_their_inputs(
    fig2_short: trunkrs.Scenario,
) -> None:
    sc = fig2_short
    a = noise_study(sc, [10, 50], runs=3, seed=5, progress=False)
    b = noise_study(sc, [10, 50], runs=3, seed=5, progress=False, threads=1)
    assert a.to_csv() == b.to_csv()
    assert a.to_csv().splitlines()[0] == (
        "noise_pct,runs,sd_max_m,sd_before_m,sd_after_m,sd_difference_m,fall_time_s"
    )
    # Each ensemble holds the inputs of its level, inside its bounds.
    for ens, pct in zip(a.ensembles, (10, 50), strict=True):
        assert np.all(np.abs(ens.torques / 0.028 - 1.0) <= pct / 100)
        tq, an = noise_inputs(0.028, -0.2618, pct, 3, seed=5)
        assert np.array_equal(ens.torques, tq) and np.array_equal(ens.angles, an)
    # More noise, more spread.
    assert a.table[1].sd_max_m > a.table[0].sd_max_m
    c = noise_study(sc, [10, 50], runs=3, seed=6, progress=False)
    assert c.to_csv() != a.to_csv()


def _synthetic(sd_profile: np.ndarray, contact_s: float) -> Ensemble:
    # Two runs mirrored about the x axis at ±sd: the positional SD along S is exactly `sd`.
    S = np.linspace(0, 1, sd_profile.size)
    base = np.stack([S, np.zeros_like(S)], axis=1)
    env = envelope([base, base], [S, S], points=S.size)
    tips = np.stack([base + np.c_[0 * S, sd_profile], base - np.c_[0 * S, sd_profile]])
    env = type(env)(S=S, tips=tips, r=np.hypot(*tips.T).T, phi=env.phi, t=np.stack([S, S]))
    return Ensemble(
        label="synthetic",
        noise_pct=10.0,
        torques=np.zeros(2),
        angles=np.zeros(2),
        obstacles=None,
        trajectories=[],
        failed=0,
        env=env,
        onset_t=np.array([contact_s, np.nan]),
        onset_s=np.array([contact_s, np.nan]),
    )


def test_table1_metrics_on_a_known_sd_profile() -> None:
    # SD 0.02 up to S = 0.3, then falls linearly to 0.002 at S = 0.5 and stays; time = S (s).
    S = np.linspace(0, 1, 1001)
    sd = np.where(S < 0.3, 0.02, np.maximum(0.002, 0.02 - (S - 0.3) * 0.09))
    row = sd_metrics(_synthetic(sd, 0.3))
    assert row.sd_max_m == pytest.approx(0.02)
    assert row.sd_before_m == pytest.approx(0.02)
    assert row.sd_after_m == pytest.approx(0.002)
    assert row.sd_difference_m == pytest.approx(0.018)
    # 28 % of 0.02 = 0.0056 is reached at S = 0.3 + (0.02 − 0.0056) / 0.09 = 0.46.
    assert row.fall_time_s == pytest.approx(0.16, abs=2e-3)


def test_no_contact_gives_nan_before_after() -> None:
    ens = _synthetic(np.full(101, 0.01), 0.5)
    ens.onset_t[:] = np.nan
    ens.onset_s[:] = np.nan
    row = sd_metrics(ens)
    assert row.sd_max_m == pytest.approx(0.01)
    assert math.isnan(row.sd_before_m) and math.isnan(row.fall_time_s)


def test_bad_inputs_are_named(fig2_short: trunkrs.Scenario) -> None:
    sc = fig2_short
    with pytest.raises(AnalysisError, match="runs"):
        noise_study(sc, [10], runs=1, progress=False)
    with pytest.raises(AnalysisError, match="noise"):
        noise_study(sc, [150], runs=3, progress=False)
    with pytest.raises(AnalysisError, match="noise"):
        noise_study(sc, [-5], runs=3, progress=False)


def test_noise_study_along_time_is_the_spread_at_equal_time(
    fig1_short: trunkrs.Scenario,
) -> None:
    # Independent check of along="time": simulate the same inputs directly and take the SD of the
    # tip positions across runs at each output sample; the first contact's S is t_onset / T.
    sc = fig1_short  # 0.35 s, first contact near 0.3 s
    tq, an = noise_inputs(0.085, -0.2618, 10, 6, seed=2)
    trajs = trunkrs.simulate_batch(sc, torques=tq, angles=an)
    t_end, n = float(trajs[0].t[-1]), len(trajs[0].t)  # the time grid is the output samples
    study = noise_study(sc, [10], runs=6, seed=2, points=n, along="time", progress=False)
    ens = study.ensembles[0]
    assert ens.along == "time"
    tips = np.stack([t.tip for t in trajs])
    sd = np.sqrt(tips.var(axis=0).sum(axis=-1))
    np.testing.assert_allclose(ens.env.sd, sd, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ens.env.S * t_end, trajs[0].t, atol=1e-12)
    onsets = [min(e.t for e in t.events if e.kind == "onset") for t in trajs if t.events]
    assert onsets, "the scene must touch for this test"
    assert ens.contact_s == pytest.approx(float(np.median(onsets)) / t_end, rel=1e-12)
    row = study.table[0]
    assert row.sd_before_m == pytest.approx(float(np.interp(ens.contact_s, ens.env.S, sd)))
    # Along the arc the same runs give a different SD profile (the definitions differ).
    arc = noise_study(sc, [10], runs=6, seed=2, points=n, progress=False).ensembles[0]
    assert arc.along == "arc" and not np.allclose(arc.env.sd, sd)
    with pytest.raises(AnalysisError, match="`along`"):
        noise_study(sc, [10], runs=2, along="distance", progress=False)

"""The noise study: noise bounds, seeds, Table 1 metrics and the obstacle-noise inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trunkrs
from trunkrs.analysis import (
    AnalysisError,
    Ensemble,
    Envelope,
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
    assert "np." not in a.to_csv()  # plain numbers, not NumPy reprs
    assert a.to_csv().splitlines()[0] == (
        "noise_pct,runs,touched,contact_s,sd_max_m,sd_before_m,sd_after_m,sd_difference_m,"
        "sd_share_0_1s,window_s,fall_time_s"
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


def _synthetic(sd_profile: np.ndarray, contact_s: float, quantity: str = "r") -> Ensemble:
    # Two runs on one ray from the base, at radii 1 + S ± sd: the SD of r and the SD of the
    # position along S are both exactly `sd`. Time = S (s).
    S = np.linspace(0, 1, sd_profile.size)
    ray = np.array([np.cos(0.7), np.sin(0.7)])
    r = np.stack([1.0 + S + sd_profile, 1.0 + S - sd_profile])
    tips = r[..., None] * ray
    env = Envelope(S=S, tips=tips, r=r, phi=np.full_like(r, 0.7), t=np.stack([S, S]))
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
        quantity=quantity,
    )


@pytest.mark.parametrize("quantity", ["r", "position"])
def test_table1_metrics_on_a_known_sd_profile(quantity: str) -> None:
    # SD 0.02 up to S = 0.3, then falls linearly (0.09 per s) to 0.002 at S = 0.5 and stays.
    S = np.linspace(0, 1, 1001)
    sd = np.where(S < 0.3, 0.02, np.maximum(0.002, 0.02 - (S - 0.3) * 0.09))
    ens = _synthetic(sd, 0.3, quantity)
    np.testing.assert_allclose(ens.sd, sd, atol=1e-15)
    row = sd_metrics(ens)
    assert row.contact_s == pytest.approx(0.3) and row.touched == 1
    assert row.sd_max_m == pytest.approx(0.02)
    assert row.sd_before_m == pytest.approx(0.02)
    assert row.sd_after_m == pytest.approx(0.002)
    assert row.sd_difference_m == pytest.approx(0.018)
    # §6: within 0.1 s after the contact (t ≤ 0.4 s) the SD reaches 0.02 − 0.009 = 0.011: 55 %.
    assert row.sd_share_0_1s == pytest.approx(0.55, abs=1e-3)
    assert row.window_s == pytest.approx(0.1)
    # 28 % of 0.02 = 0.0056 is reached at S = 0.3 + (0.02 − 0.0056) / 0.09 = 0.46.
    assert row.fall_time_s == pytest.approx(0.16, abs=2e-3)


def test_late_contact_shortens_the_window_and_a_growing_sd_has_no_difference() -> None:
    S = np.linspace(0, 1, 1001)
    row = sd_metrics(_synthetic(0.01 + 0.01 * S, 0.95))  # grows all the way
    assert row.window_s == pytest.approx(0.05)
    assert row.sd_after_m == pytest.approx(row.sd_before_m)  # the contact instant counts
    assert row.sd_difference_m == 0.0 and row.sd_share_0_1s == 1.0
    assert math.isnan(row.fall_time_s)


def test_no_contact_gives_nan_before_after() -> None:
    ens = _synthetic(np.full(101, 0.01), 0.5)
    ens.onset_t[:] = np.nan
    ens.onset_s[:] = np.nan
    row = sd_metrics(ens)
    assert row.sd_max_m == pytest.approx(0.01)
    assert math.isnan(row.sd_before_m) and math.isnan(row.fall_time_s)
    assert math.isnan(row.contact_s) and math.isnan(row.sd_share_0_1s) and row.touched == 0


def test_bad_inputs_are_named(fig2_short: trunkrs.Scenario) -> None:
    sc = fig2_short
    with pytest.raises(AnalysisError, match="runs"):
        noise_study(sc, [10], runs=1, progress=False)
    with pytest.raises(AnalysisError, match="noise"):
        noise_study(sc, [150], runs=3, progress=False)
    with pytest.raises(AnalysisError, match="noise"):
        noise_study(sc, [-5], runs=3, progress=False)
    with pytest.raises(AnalysisError, match="`quantity`: 'radius'"):
        noise_study(sc, [10], runs=3, quantity="radius", progress=False)


def test_noise_study_along_time_is_the_spread_at_equal_time(
    fig1_short: trunkrs.Scenario,
) -> None:
    # Independent check of along="time": simulate the same inputs directly and take the SD of the
    # tip positions across runs at each output sample; the first contact's S is t_onset / T.
    sc = fig1_short  # 0.35 s, first contact near 0.3 s
    tq, an = noise_inputs(0.085, -0.2618, 10, 6, seed=2)
    trajs = trunkrs.simulate_batch(sc, torques=tq, angles=an)
    t_end, n = float(trajs[0].t[-1]), len(trajs[0].t)  # the time grid is the output samples
    study = noise_study(
        sc, [10], runs=6, seed=2, points=n, along="time", quantity="position", progress=False
    )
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
    arc = noise_study(
        sc, [10], runs=6, seed=2, points=n, quantity="position", progress=False
    ).ensembles[0]
    assert arc.along == "arc" and not np.allclose(arc.env.sd, sd)
    # The default quantity is the SD of the tip's radius, also checked sample by sample.
    radial_study = noise_study(sc, [10], runs=6, seed=2, points=n, along="time", progress=False)
    r_ens = radial_study.ensembles[0]
    assert r_ens.quantity == "r"
    sd_r = np.hypot(tips[..., 0], tips[..., 1]).std(axis=0)
    np.testing.assert_allclose(r_ens.sd, sd_r, rtol=1e-9, atol=1e-12)
    assert radial_study.table[0].sd_max_m == pytest.approx(float(sd_r.max()))
    with pytest.raises(AnalysisError, match="`along`"):
        noise_study(sc, [10], runs=2, along="distance", progress=False)


def test_radius_sd_is_zero_at_the_straight_start_where_the_position_sd_is_not(
    fig2_short: trunkrs.Scenario,
) -> None:
    # Every run starts straight, so its tip starts at the chain's length L from the base whatever
    # its start angle: the SD of r at S = 0 is 0, while the SD of the position there is the spread
    # of L·(cos θ_k, sin θ_k) over the start angles θ_k.
    study = noise_study(fig2_short, [50], runs=8, seed=4, progress=False)
    ens = study.ensembles[0]
    assert ens.sd[0] < 1e-12
    L = float(fig2_short.link_lengths.sum())
    start = L * np.stack([np.cos(ens.angles), np.sin(ens.angles)], axis=1)
    expected = math.sqrt(float(start.var(axis=0).sum()))
    assert expected > 0.01
    assert ens.env.sd_of("position")[0] == pytest.approx(expected, rel=1e-9)
    pos = noise_study(fig2_short, [50], runs=8, seed=4, quantity="position", progress=False)
    assert pos.table[0].sd_max_m >= expected


def test_take_and_the_interaction_split_use_the_chosen_runs(fig2_short: trunkrs.Scenario) -> None:
    from trunkrs.analysis import interaction_split

    ens = noise_study(fig2_short, [50], runs=6, seed=1, progress=False).ensembles[0]
    part = ens.take([0, 2, 5])
    np.testing.assert_array_equal(part.torques, ens.torques[[0, 2, 5]])
    np.testing.assert_allclose(part.sd, ens.env.r[[0, 2, 5]].std(axis=0), atol=1e-15)
    assert part.quantity == "r" and part.along == ens.along
    with pytest.raises(AnalysisError, match="fewer than 2"):
        ens.take([3])
    with pytest.raises(AnalysisError, match="`rows`"):
        ens.take([0, 6])
    split = interaction_split(part)
    groups = split.touched + split.untouched
    assert len(groups) == 3
    for stats, trajs in (
        (split.touched_stats, split.touched),
        (split.untouched_stats, split.untouched),
    ):
        if len(trajs) < 2:
            continue
        radii = np.array([np.hypot(*t.tip[-1]) for t in trajs])
        assert stats.final_radius_sd_m == pytest.approx(float(radii.std()))
        assert stats.final_radius_mean_m == pytest.approx(float(radii.mean()))

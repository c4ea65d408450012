"""Experiment/simulation comparison helpers on trajectories with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from trunkrs.vision import (
    VisionError,
    align_start,
    closest_approach,
    compare_trajectories,
    detect_start,
    resample_arclength,
    rms_deviation_arclength,
    rms_deviation_time,
)


def sim_path(t: np.ndarray, t0: float = 0.0) -> np.ndarray:
    """At rest at angle -80° until t0, then sweeping to +20° (radius 0.4 m)."""
    s = np.clip(t - t0, 0, None)
    theta = np.radians(-80.0) + 4.0 * s**2
    return 0.4 * np.column_stack([np.cos(theta), np.sin(theta)])


def test_start_detection_and_alignment():
    ts = np.arange(0, 0.6, 1e-3)
    xs = sim_path(ts)
    te = np.arange(0, 0.8, 1 / 120)
    xe = sim_path(te, t0=0.137)
    rng = np.random.default_rng(3)
    xe = xe + rng.normal(0, 1e-4, xe.shape)
    xe[[20, 21, 40]] = np.nan
    offset = align_start(te, xe, ts, xs, threshold_m=0.003)
    assert offset == pytest.approx(-0.137, abs=2e-3)
    assert detect_start(ts, xs) == pytest.approx(math.sqrt(0.003 / 0.4 / 4.0), abs=1e-3)
    cmp = compare_trajectories(te, xe, ts, xs, target_xy_m=(0.28, -0.27))
    assert cmp.time_offset_s == pytest.approx(offset)
    assert cmp.rms_time_m < 3e-3  # ~1 ms of start uncertainty at up to 1.5 m/s
    assert cmp.rms_arclength_m < 1.5e-3
    assert cmp.closest_sim.distance_m == pytest.approx(0.4 - math.hypot(0.28, 0.27), abs=1e-4)
    assert cmp.closest_exp.distance_m == pytest.approx(cmp.closest_sim.distance_m, abs=1e-3)
    assert cmp.closest_exp.time_s == pytest.approx(cmp.closest_sim.time_s, abs=5e-3)


def test_detect_start_errors():
    t = np.arange(10.0)
    with pytest.raises(VisionError, match="never moves"):
        detect_start(t, np.zeros((10, 2)))
    with pytest.raises(VisionError, match="valid samples"):
        detect_start(t[:3], np.zeros((3, 2)))


def test_arclength_resampling_and_rms():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    s, r = resample_arclength(xy, 5)
    np.testing.assert_allclose(s, [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(r, [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]])
    # Same path sampled differently, shifted by 1 cm: RMS at equal S is exactly 1 cm.
    dense = np.column_stack([np.linspace(0, 1, 1000), np.zeros(1000)])
    assert rms_deviation_arclength(
        dense + (0, 0.01), dense[np.r_[0:1000:7, 999]], n=300
    ) == pytest.approx(0.01)
    with pytest.raises(VisionError, match="zero length"):
        resample_arclength(np.zeros((4, 2)))


def test_rms_time():
    t = np.linspace(0, 1, 101)
    a = np.column_stack([t, t])
    b = a + (0.003, -0.004)
    assert rms_deviation_time(t, a, t[::3], b[::3]) == pytest.approx(0.005)
    with pytest.raises(VisionError, match="overlap"):
        rms_deviation_time(t, a, t + 5, b)


def test_closest_approach_is_exact_between_samples():
    t = np.array([0.0, 1.0, 2.0])
    xy = np.array([[-1.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    ca = closest_approach(t, xy, (0.25, 0.05))
    assert ca.distance_m == pytest.approx(0.05)
    assert ca.time_s == pytest.approx(0.625)
    assert ca.point_xy_m == pytest.approx((0.25, 0.0))
    assert ca.s_norm == pytest.approx(1.25 / 4.0)

"""Arc-length parametrisation on analytic paths, resampling and the SD envelope."""

from __future__ import annotations

import numpy as np
import pytest
from trunkrs.analysis import (
    AnalysisError,
    arc_length,
    envelope,
    normalised_arc_length,
    polar_angle,
    radial,
    resample_path,
    time_envelope,
)
from trunkrs.analysis.parametrise import check_along


def test_straight_line_arc_length_is_the_distance_travelled() -> None:
    # Unevenly spaced samples of the line from (0.1, 0.0) to (0.4, 0.4) (length 0.5).
    u = np.array([0.0, 0.05, 0.3, 0.31, 0.8, 1.0])
    p = np.array([0.1, 0.0]) + u[:, None] * np.array([0.3, 0.4])
    np.testing.assert_allclose(arc_length(p), 0.5 * u, atol=1e-15)
    np.testing.assert_allclose(normalised_arc_length(p), u, atol=1e-15)
    np.testing.assert_allclose(radial(p), np.hypot(p[:, 0], p[:, 1]))


def test_circle_arc_parametrisation() -> None:
    # 1.5 turns of π on a circle of radius 0.3: S must be the angle fraction, r constant and
    # φ unwrapped (continuous past ±π).
    R, span = 0.3, 1.5 * np.pi
    phi = np.linspace(0.0, span, 20001)
    p = R * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    s = arc_length(p)
    assert s[-1] == pytest.approx(R * span, rel=1e-7)  # chord sum → arc length
    np.testing.assert_allclose(normalised_arc_length(p), phi / span, atol=1e-7)
    np.testing.assert_allclose(radial(p), R, rtol=1e-12)
    np.testing.assert_allclose(polar_angle(p), phi, atol=1e-12)


def test_resampling_keeps_the_endpoints_and_interpolates_on_the_arc() -> None:
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0], [1.0, 3.0]])  # length 4
    g = np.array([0.0, 0.125, 0.25, 0.5, 1.0])
    q = resample_path(p, g)
    np.testing.assert_allclose(q[0], p[0])
    np.testing.assert_allclose(q[-1], p[-1])
    np.testing.assert_allclose(q, [[0, 0], [0.5, 0], [1, 0], [1, 1], [1, 3]], atol=1e-15)
    # Values carried along (e.g. time) are resampled at the same S.
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(resample_path(p, g, values=t), [0, 0.5, 1, 2, 4])


def test_envelope_of_identical_runs_is_zero() -> None:
    phi = np.linspace(0, 2.0, 300)
    p = np.stack([0.2 + 0.1 * np.cos(phi), 0.1 * np.sin(3 * phi)], axis=1)
    env = envelope([p, p.copy(), p.copy()], points=101)
    assert env.runs == 3
    # Zero up to the rounding of the mean of three equal numbers.
    assert env.sd.max() < 1e-15
    assert env.sd_r.max() < 1e-15
    np.testing.assert_allclose(env.tips[:, 0], np.tile(p[0], (3, 1)))
    np.testing.assert_allclose(env.tips[:, -1], np.tile(p[-1], (3, 1)))


def test_envelope_sd_of_two_offset_lines_is_half_the_offset() -> None:
    line = np.stack([np.linspace(0, 0.3, 50), np.zeros(50)], axis=1)
    env = envelope([line, line + [0.0, 0.02]], points=11)
    np.testing.assert_allclose(env.sd, 0.01, rtol=1e-12)
    np.testing.assert_allclose(env.mean_tip[:, 1], 0.01)


def test_bad_input_names_the_argument() -> None:
    with pytest.raises(AnalysisError, match="path"):
        arc_length(np.zeros((1, 2)))
    with pytest.raises(AnalysisError, match="points"):
        envelope([np.zeros((3, 2))], points=1)


def test_time_envelope_compares_runs_at_equal_time_where_arc_length_sees_no_spread() -> None:
    # Two runs over the same segment x ∈ [0, 1]: A at speed 1 until t = 1.2 s, B at speed 2 until
    # t = 0.5 s and then at rest. Along the arc both are at x = S (SD 0); at equal time the SD of
    # the two is |x_A − x_B|/2 = t/2 for t ≤ 0.5 and (1 − t)/2 after, up to T = 1 s (B's end).
    ta = np.linspace(0.0, 1.2, 13)
    a = np.stack([ta, np.zeros_like(ta)], axis=1)  # x = t
    tb = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    b = np.stack([np.minimum(2.0 * tb, 1.0), np.zeros_like(tb)], axis=1)
    arc = envelope([a[:11], b], [ta[:11], tb], points=41)  # A up to x = 1, B's whole path
    np.testing.assert_allclose(arc.sd, 0.0, atol=1e-12)
    env = time_envelope([a, b], [ta, tb], points=41)
    t = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(env.S, t)  # T = 1 s, the shorter run
    np.testing.assert_allclose(env.t[1], t)
    np.testing.assert_allclose(env.sd, np.where(t <= 0.5, t / 2, (1.0 - t) / 2), atol=1e-12)
    np.testing.assert_allclose(env.tips[0, :, 0], t, atol=1e-12)


def test_time_envelope_and_along_reject_bad_input() -> None:
    p = np.zeros((3, 2))
    with pytest.raises(AnalysisError, match="times"):
        time_envelope([p, p], [np.arange(3.0)])
    with pytest.raises(AnalysisError, match="t = 0"):
        time_envelope([p], [np.zeros(3)])
    with pytest.raises(AnalysisError, match="`along`"):
        check_along("length")

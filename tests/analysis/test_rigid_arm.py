"""The rigid-arm workspace: shadows and areas computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from trunkrs.analysis import (
    AnalysisError,
    behind_obstacle,
    blocked_angle,
    in_shadow,
    rigid_area,
    shadow_interval,
)
from trunkrs.analysis.rigid_arm import rigid_mask


def test_fig1_obstacle_area_by_hand() -> None:
    # Obstacle r = 0.05 at (0, 0.2), arm L = 0.4. The tangent points are at distance
    # sqrt(0.2² − 0.05²) = 0.1936 m < L, so the shadow is the tangent cone of half-angle
    # asin(0.05 / 0.2) = asin(0.25) = 0.2526802551 rad. Free angle 2π − 0.5053605103 =
    # 5.7778247969 rad; area = 5.7778247969 · 0.4² / 2 = 0.4622259838 m².
    assert shadow_interval(0.0, 0.2, 0.05, 0.4) == pytest.approx(
        (math.pi / 2 - 0.2526802551, math.pi / 2 + 0.2526802551), abs=1e-10
    )
    assert rigid_area(np.array([[0.0, 0.2, 0.05]]), 0.4) == pytest.approx(0.4622259838, abs=1e-10)


def test_partly_reachable_obstacle_by_hand() -> None:
    # Obstacle r = 0.05 at (0.42, 0): the arm's end (L = 0.4) reaches only its near cap. The
    # shadow's edge is where the circle of radius L meets the obstacle:
    # cos α = (0.4² + 0.42² − 0.05²) / (2 · 0.4 · 0.42) = 0.3339 / 0.336 = 0.99375, so
    # α = acos(1 − x) with x = 0.00625 ≈ √(2x)·(1 + x/12) = 0.111862 rad.
    lo, hi = shadow_interval(0.42, 0.0, 0.05, 0.4)
    assert hi == pytest.approx(0.1118617, abs=1e-6)
    assert lo == pytest.approx(-hi)
    area = rigid_area(np.array([[0.42, 0.0, 0.05]]), 0.4)
    assert area == pytest.approx((2 * math.pi - 2 * 0.1118617) * 0.08, abs=1e-6)


def test_out_of_reach_obstacle_leaves_the_full_disc() -> None:
    assert rigid_area(np.array([[0.0, 0.5, 0.05]]), 0.4) == pytest.approx(math.pi * 0.16)
    assert shadow_interval(0.0, 0.5, 0.05, 0.4) is None


def test_overlapping_shadows_merge_and_wrap() -> None:
    # Two obstacles on the −x axis side, shadows straddling ±π: each half-angle asin(0.25).
    h = math.asin(0.25)
    one = np.array([[-0.2, 0.0, 0.05]])
    assert blocked_angle(one, 0.4) == pytest.approx(2 * h)
    # A second obstacle rotated by h: the union is 3h wide, not 4h.
    two = np.vstack([one, [[0.2 * math.cos(math.pi + h), 0.2 * math.sin(math.pi + h), 0.05]]])
    assert blocked_angle(two, 0.4) == pytest.approx(3 * h)


def test_grid_mask_converges_to_the_analytic_area() -> None:
    obs = np.array([[0.0, 0.2, 0.05], [0.25, -0.1, 0.03]])
    n = 800
    xs = -0.4 + (np.arange(n) + 0.5) * 0.8 / n
    cell = (0.8 / n) ** 2
    area = rigid_mask(obs, 0.4, xs, xs).sum() * cell
    assert area == pytest.approx(rigid_area(obs, 0.4), rel=3e-3)


def test_in_shadow_and_base_inside_an_obstacle() -> None:
    obs = np.array([[0.0, 0.2, 0.05]])
    assert in_shadow(np.array([math.pi / 2, 0.0, math.pi / 2 + 0.25]), obs, 0.4).tolist() == [
        True,
        False,
        True,
    ]
    with pytest.raises(AnalysisError, match="covers the base"):
        shadow_interval(0.01, 0.0, 0.05, 0.4)


def test_behind_the_fig1_obstacle_is_its_shadow_beyond_its_centre() -> None:
    # Obstacle r = 0.05 at (0, 0.2): shadow 90° ± asin(0.25) = 75.52°–104.48°, beyond r = 0.2 m.
    def at(deg: float, r: float) -> list[float]:
        return [r * math.cos(math.radians(deg)), r * math.sin(math.radians(deg))]

    pts = np.array(
        [
            at(90.0, 0.3),  # straight behind
            at(75.6, 0.21),  # just inside the shadow's right edge, just beyond the centre
            at(75.4, 0.3),  # just outside the shadow
            at(104.4, 0.39),  # inside, left edge
            at(90.0, 0.19),  # in the shadow but in front of the centre (inside the obstacle)
            at(73.8, 0.22),  # today's Fig. 1 tip at its largest polar angle: not behind
            at(90.0 - 360.0, 0.3),  # the same direction one turn round
        ]
    )
    assert behind_obstacle(pts, (0.0, 0.2, 0.05)).tolist() == [
        True,
        True,
        False,
        True,
        False,
        False,
        True,
    ]
    with pytest.raises(AnalysisError, match="covers the base"):
        behind_obstacle(pts, (0.0, 0.01, 0.05))

"""The rigid arm of the workspace comparison (paper §5.2, Fig. 12): a straight link of length L
pivoting at the base among circular obstacles. Its workspace is the area its body sweeps over its
collision-free angles: the disc of radius L minus each obstacle's angular shadow (the angles at
which the segment [0, L] meets the obstacle). The same test tells whether a straight start pose
of the flexible chain lies inside an obstacle."""

from __future__ import annotations

import math

import numpy as np

from trunkrs.analysis._common import AnalysisError


def shadow_interval(x: float, y: float, radius: float, length: float) -> tuple[float, float] | None:
    """Angular interval (centre − half, centre + half), rad, in which a segment of ``length`` from
    the origin meets the disc of centre (x, y) and ``radius`` (m); ``None`` if it never does.
    Raises if the disc covers the base."""
    d = math.hypot(x, y)
    if d <= radius:
        raise AnalysisError(
            f"invalid obstacle at ({x}, {y}) radius {radius}: it covers the base at the origin"
        )
    if d - radius >= length:
        return None
    centre = math.atan2(y, x)
    if d * d - radius * radius <= length * length:
        # The tangent points are within reach: the shadow is the full tangent cone.
        half = math.asin(radius / d)
    else:
        # Only the near part of the disc is within reach: the segment's end touches the circle
        # at angle α from the centre line, where L² + d² − 2 L d cos α = r² (law of cosines).
        half = math.acos((length * length + d * d - radius * radius) / (2.0 * length * d))
    return centre - half, centre + half


def blocked_angle(obstacles: np.ndarray, length: float) -> float:
    """Total angle (rad, ≤ 2π) in which the rigid arm meets an obstacle (shadows merged)."""
    pieces: list[tuple[float, float]] = []
    for x, y, r in np.asarray(obstacles, dtype=float).reshape(-1, 3):
        iv = shadow_interval(x, y, r, length)
        if iv is None:
            continue
        a, b = iv
        # Map onto [0, 2π) and split an interval that wraps around.
        a0 = a % (2 * math.pi)
        b0 = a0 + (b - a)
        if b0 > 2 * math.pi:
            pieces += [(a0, 2 * math.pi), (0.0, b0 - 2 * math.pi)]
        else:
            pieces.append((a0, b0))
    pieces.sort()
    total = 0.0
    cur: list[float] | None = None
    for a, b in pieces:
        if cur is None or a > cur[1]:
            if cur is not None:
                total += cur[1] - cur[0]
            cur = [a, b]
        else:
            cur[1] = max(cur[1], b)
    if cur is not None:
        total += cur[1] - cur[0]
    return min(total, 2 * math.pi)


def rigid_area(obstacles: np.ndarray, length: float) -> float:
    """Area (m²) the rigid arm of ``length`` (m) sweeps over its collision-free angles:
    (2π − blocked angle) · L² / 2."""
    return (2 * math.pi - blocked_angle(obstacles, length)) * length * length / 2.0


def rigid_mask(obstacles: np.ndarray, length: float, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Which grid points (``xs (nx,)`` × ``ys (ny,)``, m) the rigid arm's body covers,
    ``(ny, nx)`` bool."""
    X, Y = np.meshgrid(xs, ys)
    return (np.hypot(X, Y) <= length) & ~in_shadow(np.arctan2(Y, X), obstacles, length)


def in_shadow(angles: np.ndarray, obstacles: np.ndarray, length: float) -> np.ndarray:
    """Which straight poses at ``angles`` (rad) of a segment of ``length`` (m) meet an obstacle."""
    a = np.asarray(angles, dtype=float)
    hit = np.zeros(a.shape, dtype=bool)
    for x, y, r in np.asarray(obstacles, dtype=float).reshape(-1, 3):
        iv = shadow_interval(x, y, r, length)
        if iv is None:
            continue
        centre = 0.5 * (iv[0] + iv[1])
        half = 0.5 * (iv[1] - iv[0])
        hit |= np.abs((a - centre + math.pi) % (2 * math.pi) - math.pi) <= half
    return hit


def behind_obstacle(points: np.ndarray, obstacle: tuple[float, float, float]) -> np.ndarray:
    """Which ``points (T, 2)`` (m) lie behind the obstacle (x, y, radius) seen from the base:
    inside its shadow (polar angle within asin(radius/d) of the centre's, d the centre's distance)
    and farther from the base than its centre. This is "the far side" of the paper's Fig. 1 ("reach
    the opposite side of the obstacle"), the region a rigid arm cannot reach."""
    x, y, radius = (float(v) for v in obstacle)
    d = math.hypot(x, y)
    if d <= radius:
        raise AnalysisError(
            f"invalid obstacle at ({x}, {y}) radius {radius}: it covers the base at the origin"
        )
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    off = np.arctan2(p[:, 1], p[:, 0]) - math.atan2(y, x)
    off = (off + math.pi) % (2 * math.pi) - math.pi
    return (np.abs(off) <= math.asin(radius / d)) & (np.hypot(p[:, 0], p[:, 1]) > d)

"""Comparing a tracked (experimental) tip trajectory with a simulated one (paper Fig. 13).

All functions take plain arrays: times ``t`` in seconds (N,) and tip positions ``xy`` in metres
(N×2). NaN rows (missing detections) are ignored; gaps are bridged by straight lines where a
continuous path is needed (arc length).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trunkrs.vision.errors import VisionError


def _clean(t: np.ndarray | None, xy: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    ok = np.all(np.isfinite(xy), axis=1)
    if t is not None:
        t = np.asarray(t, np.float64).ravel()
        if t.shape[0] != xy.shape[0]:
            raise VisionError(f"t has {t.shape[0]} samples but xy has {xy.shape[0]}")
        ok &= np.isfinite(t)
        return t[ok], xy[ok]
    return None, xy[ok]


def detect_start(
    t_s: np.ndarray, xy_m: np.ndarray, *, threshold_m: float = 0.003, rest_samples: int = 5
) -> float:
    """Time (s) at which the tip first moves more than ``threshold_m`` from its rest position.

    The rest position is the median of the first ``rest_samples`` valid samples; the crossing
    time is interpolated linearly between samples.

    Raises:
        VisionError: fewer than ``rest_samples`` + 1 valid samples, or the tip never moves.
    """
    t, xy = _clean(t_s, xy_m)
    assert t is not None
    if len(t) <= rest_samples:
        raise VisionError(f"need more than {rest_samples} valid samples to detect the start")
    rest = np.median(xy[:rest_samples], axis=0)
    d = np.hypot(*(xy - rest).T)
    above = np.nonzero(d > threshold_m)[0]
    if above.size == 0:
        raise VisionError(f"the tip never moves more than {threshold_m} m from rest")
    k = int(above[0])
    if k == 0:
        return float(t[0])
    f = (threshold_m - d[k - 1]) / (d[k] - d[k - 1])
    return float(t[k - 1] + f * (t[k] - t[k - 1]))


def align_start(
    t_exp_s: np.ndarray,
    xy_exp_m: np.ndarray,
    t_sim_s: np.ndarray,
    xy_sim_m: np.ndarray,
    *,
    threshold_m: float = 0.003,
) -> float:
    """Time offset (s) to add to the experiment's times so that both starts coincide.

    The same displacement threshold is applied to both trajectories, so its detection delay
    largely cancels.
    """
    return detect_start(t_sim_s, xy_sim_m, threshold_m=threshold_m) - detect_start(
        t_exp_s, xy_exp_m, threshold_m=threshold_m
    )


def resample_arclength(xy_m: np.ndarray, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Resample a path at ``n`` equally spaced values of normalised arc length S ∈ [0, 1].

    Returns ``(S, xy)``. Raises VisionError if the path has no length.
    """
    _, xy = _clean(None, xy_m)
    if len(xy) < 2:
        raise VisionError("a path needs at least 2 valid points")
    seg = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        raise VisionError("the path has zero length")
    s /= s[-1]
    keep = np.concatenate([[True], seg > 0])  # np.interp needs increasing abscissae
    s_new = np.linspace(0.0, 1.0, n)
    out = np.column_stack([np.interp(s_new, s[keep], xy[keep, k]) for k in range(2)])
    return s_new, out


def rms_deviation_arclength(xy_a_m: np.ndarray, xy_b_m: np.ndarray, n: int = 200) -> float:
    """RMS distance (m) between two paths compared at equal normalised arc length S."""
    _, a = resample_arclength(xy_a_m, n)
    _, b = resample_arclength(xy_b_m, n)
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


def rms_deviation_time(
    t_a_s: np.ndarray, xy_a_m: np.ndarray, t_b_s: np.ndarray, xy_b_m: np.ndarray
) -> float:
    """RMS distance (m) between trajectory a and trajectory b interpolated at a's times.

    Only a's samples inside b's time span count. Raises VisionError if there is no overlap.
    """
    ta, a = _clean(t_a_s, xy_a_m)
    tb, b = _clean(t_b_s, xy_b_m)
    assert ta is not None and tb is not None
    if len(tb) < 2:
        raise VisionError("trajectory b needs at least 2 valid samples")
    order = np.argsort(tb)
    tb, b = tb[order], b[order]
    inside = (ta >= tb[0]) & (ta <= tb[-1])
    if not inside.any():
        raise VisionError("the trajectories do not overlap in time")
    bi = np.column_stack([np.interp(ta[inside], tb, b[:, k]) for k in range(2)])
    return float(np.sqrt(np.mean(np.sum((a[inside] - bi) ** 2, axis=1))))


@dataclass(frozen=True)
class ClosestApproach:
    """Closest approach of a path to a target: distance (m), when (s), where (m) and at which
    normalised arc length S."""

    distance_m: float
    time_s: float
    point_xy_m: tuple[float, float]
    s_norm: float


def closest_approach(
    t_s: np.ndarray, xy_m: np.ndarray, target_xy_m: tuple[float, float]
) -> ClosestApproach:
    """Closest approach of the path to ``target_xy_m``, exact on the polyline between samples
    (the planner's own Eq. 7 cost, :func:`trunkrs.closest_approach`); ``s_norm`` is the
    arc length up to that point over the whole path's."""
    from trunkrs.simulation import closest_approach as core_closest

    t, xy = _clean(t_s, xy_m)
    assert t is not None
    if len(xy) == 0:
        raise VisionError("no valid samples")
    order = np.argsort(t, kind="stable")
    t, xy = np.ascontiguousarray(t[order]), np.ascontiguousarray(xy[order])
    c = core_closest(t, xy, (float(target_xy_m[0]), float(target_xy_m[1])))
    assert c is not None  # no window: every path has a closest point
    seg = np.hypot(*np.diff(xy, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(arc[-1])
    s = float(np.interp(c["t"], t, arc)) / total if total > 0 else 0.0
    tip = (float(c["tip"][0]), float(c["tip"][1]))
    return ClosestApproach(float(c["distance"]), float(c["t"]), tip, s)


def _cut(t: np.ndarray, xy: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """The path between times lo and hi, with end points interpolated exactly at lo and hi."""
    inside = (t > lo) & (t < hi)
    ends = [np.array([np.interp(x, t, xy[:, k]) for k in range(2)]) for x in (lo, hi)]
    return np.vstack([ends[0], xy[inside], ends[1]])


@dataclass(frozen=True)
class Comparison:
    """Result of :func:`compare_trajectories`.

    Attributes:
        time_offset_s: added to the experiment's times to align the starts.
        rms_time_m: RMS deviation at equal (aligned) times over the common time span.
        rms_arclength_m: RMS deviation at equal normalised arc length over that span.
        closest_exp, closest_sim: closest approach of each to the target (``None`` if no target).
    """

    time_offset_s: float
    rms_time_m: float
    rms_arclength_m: float
    closest_exp: ClosestApproach | None
    closest_sim: ClosestApproach | None


def compare_trajectories(
    t_exp_s: np.ndarray,
    xy_exp_m: np.ndarray,
    t_sim_s: np.ndarray,
    xy_sim_m: np.ndarray,
    *,
    target_xy_m: tuple[float, float] | None = None,
    threshold_m: float = 0.003,
    n: int = 200,
) -> Comparison:
    """Align an experiment with a simulation at the start of motion and compare them.

    The experiment's times are shifted by :func:`align_start`; both are then cut to their common
    time span and compared at equal time and at equal normalised arc length.
    """
    offset = align_start(t_exp_s, xy_exp_m, t_sim_s, xy_sim_m, threshold_m=threshold_m)
    te, xe = _clean(t_exp_s, xy_exp_m)
    ts, xs = _clean(t_sim_s, xy_sim_m)
    assert te is not None and ts is not None
    te = te + offset
    lo, hi = max(te[0], ts[0]), min(te[-1], ts[-1])
    if not hi > lo:
        raise VisionError("the aligned trajectories do not overlap in time")
    me = (te >= lo) & (te <= hi)
    rms_t = rms_deviation_time(te[me], xe[me], ts, xs)
    rms_s = rms_deviation_arclength(_cut(te, xe, lo, hi), _cut(ts, xs, lo, hi), n)
    ce = cs = None
    if target_xy_m is not None:
        ce = closest_approach(te, xe, target_xy_m)
        cs = closest_approach(ts, xs, target_xy_m)
    if not math.isfinite(rms_t):
        raise VisionError("comparison failed: non-finite deviation")
    return Comparison(offset, rms_t, rms_s, ce, cs)

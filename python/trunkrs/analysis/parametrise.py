"""Arc-length parametrisation of tip paths (paper §4.1, Fig. 2b) and resampling of many runs onto a
common grid of the normalised arc length S, with the mean and the SD envelope along S.

Two parametrisations of S ∈ [0, 1] are offered (``along``):

- ``"arc"`` (default): S is each run's own normalised arc length, so runs are compared where they
  have covered the same fraction of their own path (the paper's "trajectory's normalized length");
- ``"time"``: S = t/T, the normalised time, so runs are compared at the same instant.

Two quantities have their SD taken across the runs at each S (``quantity``):

- ``"r"`` (default): the tip's distance from the base, the paper's Fig. 2b axis ("the radial
  distance between the manipulator's origin and the end-effector") whose SD is Fig. 2c;
- ``"position"``: the tip's position, the root of the summed variances of x and y.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from trunkrs.analysis._common import AnalysisError


def arc_length(path: np.ndarray) -> np.ndarray:
    """Cumulative arc length (m) of a polyline ``path (T, 2)`` in metres, starting at 0."""
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise AnalysisError(f"invalid path: shape {p.shape} (need (T, 2) with T >= 2)")
    seg = np.hypot(*np.diff(p, axis=0).T)
    return np.concatenate([[0.0], np.cumsum(seg)])


def normalised_arc_length(path: np.ndarray) -> np.ndarray:
    """S ∈ [0, 1] along ``path (T, 2)``: arc length divided by the total. A path that does not
    move (total length 0) gets S spread evenly in sample order."""
    s = arc_length(path)
    total = s[-1]
    if total <= 0.0:
        return np.linspace(0.0, 1.0, s.shape[0])
    return s / total


def radial(path: np.ndarray) -> np.ndarray:
    """Distance r (m) of each point of ``path (T, 2)`` from the base at the origin."""
    p = np.asarray(path, dtype=float)
    return np.hypot(p[:, 0], p[:, 1])


def polar_angle(path: np.ndarray) -> np.ndarray:
    """Polar angle φ (rad, from +x, CCW) of each point, unwrapped so that it is continuous."""
    p = np.asarray(path, dtype=float)
    return np.unwrap(np.arctan2(p[:, 1], p[:, 0]))


def resample_path(
    path: np.ndarray, grid: np.ndarray, *, values: np.ndarray | None = None
) -> np.ndarray:
    """Resample ``values`` (default: the path itself) at the normalised arc lengths ``grid``.

    Linear interpolation in S; the endpoints S = 0 and S = 1 map to the first and the last sample.
    Samples where the path stands still (repeated S) keep the first of them.
    """
    p = np.asarray(path, dtype=float)
    s = normalised_arc_length(p)
    v = p if values is None else np.asarray(values, dtype=float)
    # np.interp needs increasing abscissae: drop the samples where S does not advance.
    keep = np.concatenate([[True], np.diff(s) > 0.0])
    s, v = s[keep], v[keep]
    g = np.asarray(grid, dtype=float)
    if v.ndim == 1:
        return np.interp(g, s, v)
    return np.stack([np.interp(g, s, v[:, j]) for j in range(v.shape[1])], axis=-1)


@dataclass(frozen=True)
class Envelope:
    """Many runs on a common S grid: ``S (G,)``, the resampled tip paths ``tips (R, G, 2)`` m,
    their radii ``r (R, G)`` m, polar angles ``phi (R, G)`` rad and times ``t (R, G)`` s."""

    S: np.ndarray
    tips: np.ndarray
    r: np.ndarray
    phi: np.ndarray
    t: np.ndarray

    @property
    def runs(self) -> int:
        """Number of runs R."""
        return int(self.tips.shape[0])

    @property
    def mean_tip(self) -> np.ndarray:
        """Mean tip position along S, ``(G, 2)`` m."""
        return self.tips.mean(axis=0)

    @property
    def mean_r(self) -> np.ndarray:
        """Mean radius along S, ``(G,)`` m."""
        return self.r.mean(axis=0)

    @property
    def sd_r(self) -> np.ndarray:
        """SD of the radius along S (the envelope of Fig. 2b), ``(G,)`` m."""
        return self.r.std(axis=0)

    @property
    def sd(self) -> np.ndarray:
        """SD of the tip position along S (Fig. 2c), ``(G,)`` m: the root of the summed variances
        of x and y, i.e. the RMS distance of the runs from their mean point."""
        var = self.tips.var(axis=0).sum(axis=-1)
        return np.sqrt(var)

    def sd_of(self, quantity: str) -> np.ndarray:
        """The SD along S of ``quantity`` (:data:`QUANTITIES`), ``(G,)`` m."""
        return self.sd_r if check_quantity(quantity) == "r" else self.sd

    @property
    def mean_t(self) -> np.ndarray:
        """Mean time at which the runs pass each S, ``(G,)`` s."""
        return self.t.mean(axis=0)


ALONG = ("arc", "time")
"""The parametrisations of S: per-run normalised arc length, or normalised time t/T."""


QUANTITIES = ("r", "position")
"""What the SD is taken of: the tip's radius from the base (the paper's Fig. 2b/2c), or its
position."""


def check_along(along: str) -> str:
    """``along`` if it names a parametrisation of :data:`ALONG`."""
    if along not in ALONG:
        raise AnalysisError(f"invalid value for `along`: {along!r} (expected one of {list(ALONG)})")
    return along


def check_quantity(quantity: str) -> str:
    """``quantity`` if it names one of :data:`QUANTITIES`."""
    if quantity not in QUANTITIES:
        raise AnalysisError(
            f"invalid value for `quantity`: {quantity!r} (expected one of {list(QUANTITIES)})"
        )
    return quantity


def time_envelope(
    paths: Sequence[np.ndarray], times: Sequence[np.ndarray], *, points: int = 501
) -> Envelope:
    """Resample every tip path ``(T_k, 2)`` at ``points`` evenly spaced times in [0, T], where T is
    the shortest run's last time (s); S = t/T. The SD at each S is then the spread of the runs at
    one instant."""
    if len(paths) == 0:
        raise AnalysisError("invalid paths: no runs to resample")
    if points < 2:
        raise AnalysisError(f"invalid value for `points`: {points} (need at least 2)")
    if len(times) != len(paths):
        raise AnalysisError(f"invalid times: {len(times)} time arrays for {len(paths)} paths")
    ends = [float(np.asarray(tt, dtype=float)[-1]) for tt in times]
    duration = min(ends)
    if not duration > 0.0:
        raise AnalysisError(f"invalid times: a run ends at t = {duration} s (need > 0)")
    grid_t = np.linspace(0.0, duration, points)
    tips = np.stack(
        [
            np.stack([np.interp(grid_t, tt, np.asarray(p, dtype=float)[:, j]) for j in (0, 1)], -1)
            for p, tt in zip(paths, times, strict=True)
        ]
    )
    r = np.hypot(tips[..., 0], tips[..., 1])
    phi = np.unwrap(np.arctan2(tips[..., 1], tips[..., 0]), axis=1)
    t = np.tile(grid_t, (len(paths), 1))
    return Envelope(S=grid_t / duration, tips=tips, r=r, phi=phi, t=t)


def envelope(
    paths: Sequence[np.ndarray], times: Sequence[np.ndarray] | None = None, *, points: int = 501
) -> Envelope:
    """Resample every tip path ``(T_k, 2)`` onto ``points`` evenly spaced S in [0, 1]; ``times``
    (``(T_k,)`` s, optional) are resampled alongside."""
    if len(paths) == 0:
        raise AnalysisError("invalid paths: no runs to resample")
    if points < 2:
        raise AnalysisError(f"invalid value for `points`: {points} (need at least 2)")
    grid = np.linspace(0.0, 1.0, points)
    tips = np.stack([resample_path(p, grid) for p in paths])
    if times is None:
        t = np.tile(grid, (len(paths), 1))
    else:
        t = np.stack(
            [resample_path(p, grid, values=tt) for p, tt in zip(paths, times, strict=True)]
        )
    r = np.hypot(tips[..., 0], tips[..., 1])
    phi = np.unwrap(np.arctan2(tips[..., 1], tips[..., 0]), axis=1)
    return Envelope(S=grid, tips=tips, r=r, phi=phi, t=t)

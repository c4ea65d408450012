"""Fast single-marker tracker: search near the predicted position, fall back to a coarse search.

Per frame, the tip marker is looked for in a small full-resolution window (ROI) around the
position predicted from the previous detections (constant velocity). Only if it is not there is
the whole frame searched — on a copy downscaled by ``search_scale`` (area averaging) — and each
coarse candidate is then refined in a full-resolution window. Colour conversion and thresholding
thus touch a few thousand pixels per frame instead of the ~786 000 of a 1024×768 frame.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from trunkrs.vision.markers import Blob, MarkerSpec, _hsv_mask, blobs_in_mask


class TipTracker:
    """Stateful locator of one marker kind across consecutive frames.

    Args:
        spec: the marker to follow.
        search_scale: downscaling factor of the coarse whole-frame search (1 = full resolution).
        min_roi_half_px: smallest half-size of the prediction window, in pixels.
    """

    def __init__(self, spec: MarkerSpec, *, search_scale: int = 4, min_roi_half_px: int = 24):
        if search_scale < 1:
            raise ValueError("search_scale must be >= 1")
        self.spec = spec
        self.coarse_spec = spec.scaled(1.0 / search_scale)
        self.scale = int(search_scale)
        self.min_half = int(min_roi_half_px)
        self.reset()

    def reset(self) -> None:
        """Forget the motion history (the next frame is searched whole)."""
        self._last: tuple[float, float] | None = None
        self._vel = (0.0, 0.0)
        self._gap = 0
        self._radius = 0.0
        self._saved: tuple = (None, (0.0, 0.0), 0, 0.0)

    def _nearest(
        self, frame: np.ndarray, at: tuple[float, float], half: int, cu: float, cv_: float
    ) -> tuple[Blob | None, tuple[int, int, int, int]]:
        """The blob nearest (cu, cv_) px in the window of half-width ``half`` px around ``at``
        (u, v) px (None if it has none), and the window (x0, y0, x1, y1) px clipped to the
        frame."""
        h, w = frame.shape[:2]
        x0, y0 = max(int(at[0]) - half, 0), max(int(at[1]) - half, 0)
        x1, y1 = min(int(at[0]) + half + 1, w), min(int(at[1]) + half + 1, h)
        if x0 >= x1 or y0 >= y1:
            return None, (x0, y0, x1, y1)
        roi = frame[y0:y1, x0:x1]
        hsv = cv2.cvtColor(roi, cv2.COLOR_BGR2HSV)
        blobs = blobs_in_mask(_hsv_mask(hsv, self.spec), self.spec, (x0, y0), roi)
        if not blobs:
            return None, (x0, y0, x1, y1)
        best = min(blobs, key=lambda b: (b.u_px - cu) ** 2 + (b.v_px - cv_) ** 2)
        return best, (x0, y0, x1, y1)

    def _window(self, frame: np.ndarray, cu: float, cv_: float, half: int) -> Blob | None:
        h, w = frame.shape[:2]
        best, (x0, y0, x1, y1) = self._nearest(frame, (cu, cv_), half, cu, cv_)
        if best is None:
            return None
        # A blob cut by the window edge (not the image edge) has a biased centroid: re-measure
        # in a window centred on it.
        reach = 1.6 * best.radius_px + 2
        cut = (
            (best.u_px - reach < x0 and x0 > 0)
            or (best.u_px + reach > x1 - 1 and x1 < w)
            or (best.v_px - reach < y0 and y0 > 0)
            or (best.v_px + reach > y1 - 1 and y1 < h)
        )
        if cut:
            half2 = int(max(half, 2.5 * best.radius_px + 4))
            best, _ = self._nearest(frame, (best.u_px, best.v_px), half2, cu, cv_)
        return best

    def _coarse(self, frame: np.ndarray) -> Blob | None:
        h, w = frame.shape[:2]
        s = self.scale
        if s > 1:
            small = cv2.resize(frame, (w // s, h // s), interpolation=cv2.INTER_AREA)
        else:
            small = frame
        mask = _hsv_mask(cv2.cvtColor(small, cv2.COLOR_BGR2HSV), self.coarse_spec)
        n, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        cands = [
            i
            for i in range(1, n)
            if self.coarse_spec.min_area_px <= stats[i, cv2.CC_STAT_AREA]
            and stats[i, cv2.CC_STAT_AREA] <= self.coarse_spec.max_area_px * 2
        ]
        cands.sort(key=lambda i: -stats[i, cv2.CC_STAT_AREA])
        for i in cands[:4]:
            cu, cv_ = (cents[i][0] + 0.5) * s - 0.5, (cents[i][1] + 0.5) * s - 0.5
            extent = max(stats[i, cv2.CC_STAT_WIDTH], stats[i, cv2.CC_STAT_HEIGHT]) * s
            blob = self._window(frame, cu, cv_, int(max(self.min_half, extent + 2 * s)))
            if blob is not None:
                return blob
        return None

    def locate(self, frame: np.ndarray) -> Blob | None:
        """The marker in this frame, or ``None`` if it is not visible (never extrapolated)."""
        blob = None
        if self._last is not None:
            k = self._gap + 1
            pu = self._last[0] + self._vel[0] * k
            pv = self._last[1] + self._vel[1] * k
            speed = math.hypot(*self._vel) * k
            half = int(max(self.min_half, 2.5 * self._radius + 1.5 * speed + 4))
            blob = self._window(frame, pu, pv, half)
        if blob is None:
            blob = self._coarse(frame)
        if blob is None:
            self._gap += 1
            if self._gap > 3:  # motion model too stale to predict from
                self._vel = (0.0, 0.0)
            return None
        self._saved = (self._last, self._vel, self._gap, self._radius)
        if self._last is not None and self._gap <= 3:
            k = self._gap + 1
            self._vel = ((blob.u_px - self._last[0]) / k, (blob.v_px - self._last[1]) / k)
        else:
            self._vel = (0.0, 0.0)
        self._last = (blob.u_px, blob.v_px)
        self._radius = blob.radius_px
        self._gap = 0
        return blob

    def reject(self) -> None:
        """Tell the tracker its last detection was rejected downstream (e.g. by jump gating):
        the motion state is restored to what it was before that frame, one frame older."""
        self._last, self._vel, self._gap, self._radius = self._saved
        self._gap += 1

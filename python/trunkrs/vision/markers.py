"""Colour-marker detection: HSV segmentation, size/shape filters and sub-pixel centroids.

Markers are coloured discs. By default: **blue** = end-effector (tip), **red** = obstacles,
**green** = motor origin, **yellow** = target. Hue uses OpenCV's 0–179 scale, saturation and value
0–255. A colour whose hue wraps around 0 (red) is given as two ranges.

A marker that is not found is reported as missing (``None`` / an empty list); nothing is ever
invented or carried over from another frame.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np

from trunkrs.vision.errors import MarkerError

HsvTriple = tuple[int, int, int]
HsvRange = tuple[HsvTriple, HsvTriple]


@dataclass(frozen=True)
class MarkerSpec:
    """How to recognise one kind of marker.

    Attributes:
        name: role of the marker (``tip``, ``obstacle``, ``origin``, ``target`` or user-defined).
        hsv_ranges: one or more inclusive ``((h, s, v), (h, s, v))`` lower/upper bounds; a pixel
            belongs to the marker if it lies in any of them.
        min_area_px: smallest blob area accepted, in pixels.
        max_area_px: largest blob area accepted, in pixels.
        max_aspect: largest ratio of the blob's principal axes (1 = round); rejects streaks and
            half-occluded discs.
        min_fill: smallest ratio of the blob's area to that of the ellipse with the same second
            moments (1 = filled ellipse); rejects rings and ragged shapes.
    """

    name: str
    hsv_ranges: tuple[HsvRange, ...]
    min_area_px: float = 15.0
    max_area_px: float = 40000.0
    max_aspect: float = 1.5
    min_fill: float = 0.85

    def __post_init__(self) -> None:
        if not self.hsv_ranges:
            raise MarkerError(f"marker {self.name!r}: at least one HSV range is required")
        for lo, hi in self.hsv_ranges:
            if len(lo) != 3 or len(hi) != 3:
                raise MarkerError(f"marker {self.name!r}: HSV bounds need 3 values, got {lo}, {hi}")
            for a, b, top in zip(lo, hi, (179, 255, 255), strict=True):
                if not (0 <= a <= b <= top):
                    raise MarkerError(
                        f"marker {self.name!r}: invalid HSV range {lo}..{hi} "
                        "(need 0 <= low <= high, H <= 179, S,V <= 255)"
                    )
        if not (0 < self.min_area_px <= self.max_area_px):
            raise MarkerError(f"marker {self.name!r}: need 0 < min_area_px <= max_area_px")
        if self.max_aspect < 1.0 or not (0.0 <= self.min_fill <= 1.0):
            raise MarkerError(f"marker {self.name!r}: need max_aspect >= 1 and 0 <= min_fill <= 1")

    def scaled(self, factor: float) -> MarkerSpec:
        """The same spec for an image scaled by ``factor`` (areas scale with factor²)."""
        return replace(
            self,
            min_area_px=max(1.0, self.min_area_px * factor * factor),
            max_area_px=self.max_area_px * factor * factor,
        )


DEFAULT_MARKERS: dict[str, MarkerSpec] = {
    "tip": MarkerSpec("tip", (((100, 120, 60), (130, 255, 255)),)),
    "obstacle": MarkerSpec(
        "obstacle", (((0, 120, 60), (8, 255, 255)), ((170, 120, 60), (179, 255, 255)))
    ),
    "origin": MarkerSpec("origin", (((45, 100, 50), (85, 255, 255)),)),
    "target": MarkerSpec("target", (((20, 120, 80), (35, 255, 255)),)),
}


@dataclass(frozen=True)
class Blob:
    """One detected marker blob in image pixels (OpenCV convention: pixel centres at integers).

    Attributes:
        u_px, v_px: sub-pixel centroid (column, row) in the distorted image.
        area_px: number of pixels in the blob.
        aspect: ratio of principal axes (1 = round).
        fill: area over the area of the equal-moment ellipse.
    """

    u_px: float
    v_px: float
    area_px: float
    aspect: float
    fill: float

    @property
    def radius_px(self) -> float:
        """Radius of the disc with the same area, in pixels."""
        return math.sqrt(self.area_px / math.pi)


def marker_mask(image_bgr: np.ndarray, spec: MarkerSpec) -> np.ndarray:
    """Binary mask (uint8 0/255) of the pixels of ``image_bgr`` inside the spec's HSV ranges."""
    hsv = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2HSV)
    return _hsv_mask(hsv, spec)


def _hsv_mask(hsv: np.ndarray, spec: MarkerSpec) -> np.ndarray:
    mask = None
    for lo, hi in spec.hsv_ranges:
        m = cv2.inRange(hsv, np.array(lo, np.uint8), np.array(hi, np.uint8))
        mask = m if mask is None else cv2.bitwise_or(mask, m)
    return mask


def _shape(mask_roi: np.ndarray) -> tuple[float, float, float, float, float]:
    """Centroid (x, y in ROI pixels), area, aspect and fill of a binary blob via image moments."""
    m = cv2.moments(mask_roi, binaryImage=True)
    area = m["m00"]
    if area <= 0:
        return math.nan, math.nan, 0.0, math.inf, 0.0
    cx, cy = m["m10"] / area, m["m01"] / area
    # Central second moments per pixel, plus 1/12 for each pixel's own extent.
    a, b, c = m["mu20"] / area + 1 / 12, m["mu11"] / area, m["mu02"] / area + 1 / 12
    root = math.sqrt(max(0.0, ((a - c) / 2) ** 2 + b * b))
    l1, l2 = (a + c) / 2 + root, max((a + c) / 2 - root, 1e-12)
    aspect = math.sqrt(l1 / l2)
    fill = area / (4 * math.pi * math.sqrt(l1 * l2))
    return cx, cy, area, aspect, fill


def blobs_in_mask(
    mask: np.ndarray,
    spec: MarkerSpec,
    offset: tuple[int, int] = (0, 0),
    image_bgr: np.ndarray | None = None,
) -> list[Blob]:
    """Connected components of ``mask`` that pass the spec's size and shape filters.

    Returns blobs sorted by decreasing area; ``offset`` (x, y) is added to the centroids (for
    ROIs). With ``image_bgr`` (the image the mask was computed from) the centroids are refined
    with sub-pixel coverage weights (see :func:`coverage_weights`).
    """
    return [b for b, _, _ in blob_components(mask, spec, offset, image_bgr, with_pixels=False)]


def coverage_weights(image_bgr: np.ndarray, comp: np.ndarray, others: np.ndarray) -> np.ndarray:
    """Per-pixel marker coverage α ∈ [0, 1] around a segmented blob.

    The thresholded mask's edge moves with the background colour (a dark arm under one side of
    the marker shifts it by a fraction of a pixel). Instead, each pixel's chroma (colour minus
    its grey level) is projected on the marker's own chroma, measured inside the blob: for an
    achromatic background this is the fraction of the pixel the marker covers, independent of
    the background's brightness and of lighting. The weights are kept within 2 px of the blob
    and away from other blobs (``others``: nonzero where other components lie).
    """
    inner = cv2.erode(comp, _K3)
    if cv2.countNonZero(inner) < 3:
        inner = comp
    mean = np.array(cv2.mean(image_bgr, mask=inner)[:3])
    ref = mean - mean.mean()  # the marker's chroma
    n2 = float(ref @ ref)
    if n2 < 1.0:  # marker has (almost) no chroma: fall back to the binary mask
        return comp.astype(np.float32)
    # ref is orthogonal to grey (1, 1, 1), so c·ref / |ref|² ignores each pixel's grey level.
    alpha = cv2.transform(image_bgr.astype(np.float32), (ref / n2).reshape(1, 3))
    np.clip(alpha, 0.0, 1.0, out=alpha)
    support = cv2.dilate(comp, _K5)
    support[others > 0] = 0
    return alpha * support


_K3 = np.ones((3, 3), np.uint8)
_K5 = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))


def blob_components(
    mask: np.ndarray,
    spec: MarkerSpec,
    offset: tuple[int, int] = (0, 0),
    image_bgr: np.ndarray | None = None,
    *,
    with_pixels: bool = True,
) -> list[tuple[Blob, np.ndarray | None, np.ndarray | None]]:
    """Like :func:`blobs_in_mask`, also returning each blob's pixel coordinates (N×2, u/v) and
    their weights (coverage α with ``image_bgr``, else 1)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    H, W = mask.shape[:2]
    out: list[tuple[Blob, np.ndarray | None, np.ndarray | None]] = []
    for i in range(1, n):
        area = float(stats[i, cv2.CC_STAT_AREA])
        if area < spec.min_area_px or area > spec.max_area_px:
            continue
        x, y, w, h = (int(stats[i, k]) for k in range(4))
        comp = (labels[y : y + h, x : x + w] == i).astype(np.uint8)
        cx, cy, area, aspect, fill = _shape(comp)
        if aspect > spec.max_aspect or fill < spec.min_fill:
            continue
        x0, y0 = x, y
        weights = comp.astype(np.float32)
        if image_bgr is not None:
            x0, y0 = max(x - 3, 0), max(y - 3, 0)
            x1, y1 = min(x + w + 3, W), min(y + h + 3, H)
            lab = labels[y0:y1, x0:x1]
            comp = (lab == i).astype(np.uint8)
            others = ((lab != i) & (lab != 0)).astype(np.uint8)
            weights = coverage_weights(image_bgr[y0:y1, x0:x1], comp, others)
            m = cv2.moments(weights)
            if m["m00"] > 0:
                cx, cy = m["m10"] / m["m00"], m["m01"] / m["m00"]
            else:
                cx, cy = cx + x - x0, cy + y - y0
        pix = wts = None
        if with_pixels:
            vv, uu = np.nonzero(weights > 0)
            pix = np.column_stack([uu + x0 + offset[0], vv + y0 + offset[1]]).astype(np.float64)
            wts = weights[vv, uu].astype(np.float64)
        out.append((Blob(cx + x0 + offset[0], cy + y0 + offset[1], area, aspect, fill), pix, wts))
    out.sort(key=lambda bp: -bp[0].area_px)
    return out


def detect_blobs(image_bgr: np.ndarray, spec: MarkerSpec) -> list[Blob]:
    """All blobs of one marker kind in a full image, largest first (empty list if none)."""
    return blobs_in_mask(marker_mask(image_bgr, spec), spec, image_bgr=image_bgr)


def detect_one(image_bgr: np.ndarray, spec: MarkerSpec) -> Blob | None:
    """The largest valid blob of one marker kind, or ``None`` when the marker is missing."""
    blobs = detect_blobs(image_bgr, spec)
    return blobs[0] if blobs else None


def propose_hsv_range(
    image_bgr: np.ndarray,
    center_px: tuple[float, float],
    radius_px: float,
    *,
    margin: tuple[int, int, int] = (6, 40, 40),
    percentiles: tuple[float, float] = (2.0, 98.0),
) -> tuple[HsvRange, ...]:
    """Propose HSV ranges for a marker from a snapshot, given a disc inside the marker.

    Takes the HSV values of the pixels within ``radius_px`` of ``center_px`` (column, row), keeps
    the given percentiles of each channel and widens them by ``margin``. Hues near the 0/179 wrap
    (red) yield two ranges. Check the proposal with :func:`marker_mask` before relying on it.
    """
    h, w = image_bgr.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    sel = (xx - center_px[0]) ** 2 + (yy - center_px[1]) ** 2 <= radius_px**2
    if sel.sum() < 3:
        raise MarkerError("propose_hsv_range: the sample disc contains fewer than 3 pixels")
    hsv = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2HSV)[sel].astype(float)
    lo_p, hi_p = percentiles
    hue = hsv[:, 0]
    # Unwrap hue around its circular mean so that red (near 0/179) is contiguous.
    ang = hue / 180.0 * 2 * math.pi
    mean = (math.atan2(np.sin(ang).mean(), np.cos(ang).mean()) / (2 * math.pi) * 180.0) % 180.0
    d = (hue - mean + 90.0) % 180.0 - 90.0
    h_lo = mean + np.percentile(d, lo_p) - margin[0]
    h_hi = mean + np.percentile(d, hi_p) + margin[0]
    s_lo = int(max(0, np.percentile(hsv[:, 1], lo_p) - margin[1]))
    v_lo = int(max(0, np.percentile(hsv[:, 2], lo_p) - margin[2]))
    s_hi = int(min(255, np.percentile(hsv[:, 1], hi_p) + margin[1]))
    v_hi = int(min(255, np.percentile(hsv[:, 2], hi_p) + margin[2]))
    h_lo_i, h_hi_i = int(math.floor(h_lo)), int(math.ceil(h_hi))
    if h_hi_i - h_lo_i >= 179:
        return (((0, s_lo, v_lo), (179, s_hi, v_hi)),)
    if h_lo_i < 0:
        return (
            ((0, s_lo, v_lo), (h_hi_i, s_hi, v_hi)),
            ((h_lo_i + 180, s_lo, v_lo), (179, s_hi, v_hi)),
        )
    if h_hi_i > 179:
        return (
            ((h_lo_i, s_lo, v_lo), (179, s_hi, v_hi)),
            ((0, s_lo, v_lo), (h_hi_i - 180, s_hi, v_hi)),
        )
    return (((h_lo_i, s_lo, v_lo), (h_hi_i, s_hi, v_hi)),)


@dataclass
class MarkerConfig:
    """The marker specs in use, keyed by role; unset roles use :data:`DEFAULT_MARKERS`."""

    specs: dict[str, MarkerSpec] = field(default_factory=lambda: dict(DEFAULT_MARKERS))

    def __getitem__(self, role: str) -> MarkerSpec:
        try:
            return self.specs[role]
        except KeyError:
            raise MarkerError(
                f"no marker spec for role {role!r}; known: {sorted(self.specs)}"
            ) from None

    def to_json(self) -> str:
        """Serialise to JSON (``{role: {hsv_ranges: [...], min_area_px: ..., ...}}``)."""
        return json.dumps({k: asdict(v) for k, v in self.specs.items()}, indent=2)

    @classmethod
    def from_mapping(cls, data: Mapping[str, object]) -> MarkerConfig:
        """Build from a mapping as written by :meth:`to_json`; unspecified roles keep defaults."""
        specs = dict(DEFAULT_MARKERS)
        allowed = {"name", "hsv_ranges", "min_area_px", "max_area_px", "max_aspect", "min_fill"}
        for role, raw in data.items():
            if not isinstance(raw, Mapping):
                raise MarkerError(f"marker {role!r}: expected an object, got {type(raw).__name__}")
            unknown = set(raw) - allowed
            if unknown:
                raise MarkerError(f"marker {role!r}: unknown keys {sorted(unknown)}")
            if role not in specs and "hsv_ranges" not in raw:
                raise MarkerError(f"marker {role!r} is not a default role: give its hsv_ranges")
            base = specs.get(role, MarkerSpec(role, (((0, 0, 0), (179, 255, 255)),)))
            kw: dict[str, object] = {
                k: v for k, v in raw.items() if k not in ("name", "hsv_ranges")
            }
            ranges = base.hsv_ranges
            if "hsv_ranges" in raw:
                try:
                    ranges = tuple(
                        (tuple(int(x) for x in lo), tuple(int(x) for x in hi))
                        for lo, hi in raw["hsv_ranges"]  # type: ignore[union-attr]
                    )
                except (TypeError, ValueError) as exc:
                    raise MarkerError(f"marker {role!r}: malformed hsv_ranges ({exc})") from None
            try:
                specs[role] = replace(base, name=role, hsv_ranges=ranges, **kw)  # type: ignore[arg-type]
            except TypeError as exc:
                raise MarkerError(f"marker {role!r}: {exc}") from None
        return cls(specs)

    @classmethod
    def load(cls, path: str | Path) -> MarkerConfig:
        """Load a JSON marker configuration file."""
        from trunkrs.vision.paths import require_file

        p = require_file(path, "marker configuration", MarkerError)
        from trunkrs.outputs import read_text_input

        text = read_text_input(p, "marker configuration", MarkerError)
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise MarkerError(f"marker configuration {p} is not valid JSON: {exc}") from None
        if not isinstance(data, dict):
            raise MarkerError(f"marker configuration {p}: expected a JSON object")
        return cls.from_mapping(data)


def as_config(markers: MarkerConfig | Mapping[str, MarkerSpec] | None) -> MarkerConfig:
    """Normalise ``None`` / a mapping of specs / a config to a :class:`MarkerConfig`."""
    if markers is None:
        return MarkerConfig()
    if isinstance(markers, MarkerConfig):
        return markers
    specs = dict(DEFAULT_MARKERS)
    specs.update(markers)
    return MarkerConfig(specs)

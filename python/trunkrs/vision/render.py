"""Synthetic camera renderer: the vision tests, the tracking benchmark and the digital-twin rig.

Renders a flat world (table, checkerboard, coloured marker discs, a dark arm, an occluding hand)
through a known pinhole camera with lens distortion and an oblique pose, then adds a lighting
gradient, optical blur and sensor noise. Each output pixel is traced back to the plane (exact
inverse distortion by fixed-point iteration, ray/plane intersection); edges are anti-aliased with
a 1-pixel box filter using the local Jacobian, so shapes have no systematic bias.

World frame: the plane of motion is z = 0, z points towards the camera, metres. The board lies with
its corner 0 at ``BOARD_CORNER0`` and its ``i`` axis along world +x, ``j`` along world -y, and the
square diagonally outside corner 0 is dark (the convention of ``trunkrs.vision.calibration``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

W, H = 1024, 768
N_FRAMES = 36  # frames of the test video
FPS = 120.0  # its frame rate
HIDDEN = frozenset({14, 15, 16, 17, 27})  # frames where a hand hides the tip
K = np.array([[900.0, 0.0, 515.0], [0.0, 905.0, 380.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.16, 0.07, 0.0008, -0.0006, 0.0])
BOARD = (9, 6)
SQUARE = 0.03
BOARD_CORNER0 = (0.20, 0.30)  # world metres of inner corner 0 of the board in the motion plane
BOARD_MARGIN = 0.02  # white border around the squares, metres
TABLE_BGR = (92.0, 104.0, 112.0)
ARM_BGR = (48.0, 46.0, 44.0)
HAND_BGR = (125.0, 145.0, 175.0)
BLUE_BGR = (190.0, 90.0, 25.0)
RED_BGR = (40.0, 35.0, 190.0)
GREEN_BGR = (60.0, 165.0, 45.0)
YELLOW_BGR = (30.0, 190.0, 215.0)


def rot(axis: str, a: float) -> np.ndarray:
    """Rotation matrix about a coordinate axis by ``a`` radians."""
    c, s = math.cos(a), math.sin(a)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@dataclass
class Camera:
    """A pinhole camera with OpenCV distortion, posed above the world plane."""

    K: np.ndarray = field(default_factory=lambda: K.copy())
    dist: np.ndarray = field(default_factory=lambda: DIST.copy())
    tilt_x: float = math.radians(14.0)
    tilt_y: float = math.radians(-9.0)
    yaw: float = math.radians(8.0)
    look_at: tuple[float, float] = (0.0, -0.06)
    distance: float = 1.15

    def __post_init__(self) -> None:
        # Camera axes in world coordinates: x right, y down the image (= -world y), z forward.
        r_wc = rot("z", self.yaw) @ rot("x", self.tilt_x) @ rot("y", self.tilt_y)
        r_wc = r_wc @ np.diag([1.0, -1.0, -1.0])
        centre = np.array([*self.look_at, 0.0]) - self.distance * r_wc[:, 2]
        self.R = r_wc.T  # world -> camera
        self.t = -self.R @ centre
        self._rays = self._pixel_rays()

    def _pixel_rays(self) -> np.ndarray:
        vv, uu = np.mgrid[0:H, 0:W].astype(np.float64)
        xd = (uu - self.K[0, 2]) / self.K[0, 0]
        yd = (vv - self.K[1, 2]) / self.K[1, 1]
        k1, k2, p1, p2, k3 = self.dist
        x, y = xd.copy(), yd.copy()
        for _ in range(14):  # converges to < 1e-9 px for this lens over the whole frame
            r2 = x * x + y * y
            radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2**3
            dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
            x, y = (xd - dx) / radial, (yd - dy) / radial
        return np.stack([x, y, np.ones_like(x)], axis=-1)

    def project(self, pts_world: np.ndarray) -> np.ndarray:
        """Distorted pixels of world points (N×2 on the plane or N×3)."""
        p = np.asarray(pts_world, np.float64)
        if p.shape[1] == 2:
            p = np.column_stack([p, np.zeros(len(p))])
        rv, _ = cv2.Rodrigues(self.R)
        uv, _ = cv2.projectPoints(p.reshape(-1, 1, 3), rv, self.t, self.K, self.dist)
        return uv.reshape(-1, 2)

    def plane_maps(self, r_cp: np.ndarray, t_cp: np.ndarray) -> PlaneMaps:
        """Plane coordinates of every pixel for a plane with pose (r_cp, t_cp) in the camera."""
        n = r_cp[:, 2]
        s = (n @ t_cp) / (self._rays @ n)
        pts = self._rays * s[..., None] - t_cp
        local = pts @ r_cp  # = R^T (P - t)
        X, Y = local[..., 0], local[..., 1]
        Xv, Xu = np.gradient(X)
        Yv, Yu = np.gradient(Y)
        return PlaneMaps(X, Y, Xu, Xv, Yu, Yv, valid=s > 0)

    def world_maps(self) -> PlaneMaps:
        """Plane maps of the world motion plane z = 0."""
        return self.plane_maps(self.R, self.t)


@dataclass
class PlaneMaps:
    """Per-pixel plane coordinates (metres) and their derivatives along u and v."""

    X: np.ndarray
    Y: np.ndarray
    Xu: np.ndarray
    Xv: np.ndarray
    Yu: np.ndarray
    Yv: np.ndarray
    valid: np.ndarray

    def sub(self, sl: tuple[slice, slice]) -> PlaneMaps:
        return PlaneMaps(
            *(getattr(self, k)[sl] for k in ("X", "Y", "Xu", "Xv", "Yu", "Yv", "valid"))
        )


def _ramp(d_px: np.ndarray) -> np.ndarray:
    """Coverage of a 1-px box filter at signed distance d (px, positive inside)."""
    return np.clip(0.5 + d_px, 0.0, 1.0)


def _grad_norm(m: PlaneMaps, ax: float, ay: float) -> np.ndarray:
    """|∇(ax·X + ay·Y)| in plane units per pixel."""
    return np.hypot(ax * m.Xu + ay * m.Yu, ax * m.Xv + ay * m.Yv) + 1e-15


def paint_board(img: np.ndarray, m: PlaneMaps, bx0: float, by0: float, sy: float) -> None:
    """Paint a checkerboard whose corner 0 is at plane (bx0, by0); ``j`` runs along sy·Y."""
    nx, ny = BOARD
    mg = BOARD_MARGIN / SQUARE
    bx = (m.X - bx0) / SQUARE
    by = sy * (m.Y - by0) / SQUARE
    near = m.valid & (bx > -2 - mg) & (bx < nx + 1 + mg) & (by > -2 - mg) & (by < ny + 1 + mg)
    rows, cols = np.nonzero(near.any(axis=1))[0], np.nonzero(near.any(axis=0))[0]
    if rows.size == 0:
        return
    sl = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
    m, bx, by, img = m.sub(sl), bx[sl], by[sl], img[sl]
    gx = _grad_norm(m, 1 / SQUARE, 0.0)
    gy = _grad_norm(m, 0.0, sy / SQUARE)
    # Checker pattern: dark where floor(bx)+floor(by) is even.
    fx, fy = bx - np.floor(bx), by - np.floor(by)
    sgx = np.where(np.floor(bx) % 2 == 0, 1.0, -1.0)
    sgy = np.where(np.floor(by) % 2 == 0, 1.0, -1.0)
    cx = sgx * np.clip(2 * np.minimum(fx, 1 - fx) / gx, 0, 1)
    cy = sgy * np.clip(2 * np.minimum(fy, 1 - fy) / gy, 0, 1)
    dark = 0.5 * (1 + cx * cy)
    white, black = 225.0, 28.0
    checker = white - (white - black) * dark
    # Squares region [-1, nx] x [-1, ny] (in squares), and the board with its margin.
    d_sq = np.minimum.reduce([(bx + 1) / gx, (nx - bx) / gx, (by + 1) / gy, (ny - by) / gy])
    d_bd = np.minimum.reduce(
        [(bx + 1 + mg) / gx, (nx + mg - bx) / gx, (by + 1 + mg) / gy, (ny + mg - by) / gy]
    )
    a_sq = _ramp(d_sq) * m.valid
    a_bd = _ramp(d_bd) * m.valid
    face = white * (1 - a_sq) + checker * a_sq
    for c in range(3):
        img[..., c] = img[..., c] * (1 - a_bd) + face * a_bd


def _bbox(cam: Camera, centre: np.ndarray, reach: float) -> tuple[slice, slice] | None:
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    ring = centre[None, :] + reach * np.column_stack([np.cos(ang), np.sin(ang)])
    uv = cam.project(np.vstack([ring, centre[None, :]]))
    u0, v0 = np.floor(uv.min(axis=0)).astype(int) - 3
    u1, v1 = np.ceil(uv.max(axis=0)).astype(int) + 4
    u0, v0, u1, v1 = max(u0, 0), max(v0, 0), min(u1, W), min(v1, H)
    if u0 >= u1 or v0 >= v1:
        return None
    return (slice(v0, v1), slice(u0, u1))


def paint_disc(img, cam, m, centre, radius, bgr) -> None:
    """Paint an anti-aliased disc (world centre, radius in metres)."""
    c = np.asarray(centre, np.float64)
    sl = _bbox(cam, c, radius * 1.3)
    if sl is None:
        return
    s = m.sub(sl)
    dx, dy = s.X - c[0], s.Y - c[1]
    rho = np.hypot(dx, dy) + 1e-15
    g = np.hypot((dx * s.Xu + dy * s.Yu) / rho, (dx * s.Xv + dy * s.Yv) / rho) + 1e-15
    a = _ramp((radius - rho) / g)[..., None]
    img[sl] = img[sl] * (1 - a) + np.asarray(bgr) * a


def paint_capsule(img, cam, m, p, q, half_width, bgr) -> None:
    """Paint a thick segment (capsule) between world points p and q."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    mid, half = (p + q) / 2, np.linalg.norm(q - p) / 2 + half_width
    sl = _bbox(cam, mid, half * 1.2)
    if sl is None:
        return
    s = m.sub(sl)
    d = q - p
    t = np.clip(((s.X - p[0]) * d[0] + (s.Y - p[1]) * d[1]) / (d @ d), 0, 1)
    ex, ey = s.X - (p[0] + t * d[0]), s.Y - (p[1] + t * d[1])
    dist = np.hypot(ex, ey)
    scale = np.sqrt(np.abs(s.Xu * s.Yv - s.Xv * s.Yu)) + 1e-15
    a = _ramp((half_width - dist) / scale)[..., None]
    img[sl] = img[sl] * (1 - a) + np.asarray(bgr) * a


_GAIN: np.ndarray | None = None
_NOISE: dict[tuple[Any, ...], list[np.ndarray]] = {}
_NOISE_CACHE_ENTRIES = 2  # each is 4 full frames of float32 (about 38 MB)


def _noise_fields(rng: np.random.Generator, noise: float) -> list[np.ndarray]:
    """Four noise fields for ``rng``'s seed, drawn from a child of its seed sequence, never from
    ``rng`` itself: what a frame looks like then depends only on the seed and the frame's place
    in the sequence, not on what other renderings in the same process cached before (two twin
    runs with the same seed in one process gave different images)."""
    ss = getattr(rng.bit_generator, "seed_seq", None)
    if not isinstance(ss, np.random.SeedSequence):
        key: tuple[Any, ...] = (noise, "rng", id(rng))
        source = rng
    else:
        key = (noise, repr(ss.entropy), tuple(ss.spawn_key))
        source = np.random.default_rng(
            np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, 0x7E55))
        )
    if key not in _NOISE:
        while len(_NOISE) >= _NOISE_CACHE_ENTRIES:
            _NOISE.pop(next(iter(_NOISE)))
        _NOISE[key] = [
            source.standard_normal((H, W, 3), dtype=np.float32) * np.float32(noise)
            + np.float32(0.5)
            for _ in range(4)
        ]
    return _NOISE[key]


def finish(img: np.ndarray, rng: np.random.Generator, noise: float = 2.5, blur: float = 0.7):
    """Lighting gradient, optical blur and sensor noise; returns uint8 BGR.

    The noise of each frame is one of four fields drawn once per seed (cheap per frame); ``rng``
    picks which.
    """
    global _GAIN
    if _GAIN is None:
        vv, uu = np.mgrid[0:H, 0:W].astype(np.float32)
        g = 0.78 + 0.34 * uu / W + 0.08 * vv / H
        _GAIN = np.repeat(g[..., None], 3, axis=2).astype(np.float32)
    fields = _noise_fields(rng, noise)
    out = cv2.multiply(img.astype(np.float32, copy=False), _GAIN)
    out = cv2.GaussianBlur(out, (0, 0), blur)
    out = cv2.add(out, fields[int(rng.integers(4))])
    np.clip(out, 0, 255, out=out)
    return out.astype(np.uint8)  # truncation after the +0.5 above = rounding


def table(m: PlaneMaps) -> np.ndarray:
    img = np.empty((H, W, 3), np.float32)
    img[:] = TABLE_BGR
    # A faint wood-like texture so the background is not flat.
    img += (6.0 * np.sin(m.X * 90.0 + 3.0 * np.sin(m.Y * 25.0)))[..., None]
    return img


@dataclass
class Scene:
    """Ground truth of a workspace, world metres."""

    origin: tuple[float, float] = (0.0, 0.0)
    origin_radius: float = 0.015
    obstacles: tuple[tuple[float, float, float], ...] = ((-0.17, -0.22, 0.03), (0.24, -0.16, 0.025))
    target: tuple[float, float] = (-0.26, -0.27)
    target_radius: float = 0.014
    tip_radius: float = 0.012
    board_in_plane: bool = True


def render_world(
    cam: Camera,
    maps: PlaneMaps,
    scene: Scene,
    tip: tuple[float, float] | None,
    rng: np.random.Generator,
    *,
    hand: tuple[float, float] | None = None,
    background: np.ndarray | None = None,
    show_markers: bool = True,
) -> np.ndarray:
    """One frame of the workspace; ``tip=None`` omits the arm, ``hand`` occludes a region."""
    img = background.copy() if background is not None else static_background(cam, maps, scene)
    if tip is not None:
        # The arm: a gently curved chain of dark links from the origin to the tip.
        o, t = np.array(scene.origin), np.array(tip)
        normal = np.array([-(t - o)[1], (t - o)[0]])
        pts = [
            o + (t - o) * s + 0.08 * math.sin(math.pi * s) * normal for s in np.linspace(0, 1, 9)
        ]
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            paint_capsule(img, cam, maps, a, b, 0.009, ARM_BGR)
        if show_markers:
            paint_disc(img, cam, maps, scene.origin, scene.origin_radius, GREEN_BGR)
            paint_disc(img, cam, maps, t, scene.tip_radius, BLUE_BGR)
    if hand is not None:
        paint_disc(img, cam, maps, hand, 0.045, HAND_BGR)
    return finish(img, rng)


def static_background(cam: Camera, maps: PlaneMaps, scene: Scene) -> np.ndarray:
    """Table, board in the motion plane, origin, obstacle and target markers (float32)."""
    img = table(maps)
    if scene.board_in_plane:
        paint_board(img, maps, BOARD_CORNER0[0], BOARD_CORNER0[1], -1.0)
    paint_disc(img, cam, maps, scene.origin, scene.origin_radius, GREEN_BGR)
    for x, y, r in scene.obstacles:
        paint_disc(img, cam, maps, (x, y), r, RED_BGR)
    paint_disc(img, cam, maps, scene.target, scene.target_radius, YELLOW_BGR)
    return img


def plane_image(cam: Camera, maps: PlaneMaps, rng: np.random.Generator) -> np.ndarray:
    """The calibration view: the board in the motion plane and the green origin marker."""
    img = table(maps)
    paint_board(img, maps, BOARD_CORNER0[0], BOARD_CORNER0[1], -1.0)
    paint_disc(img, cam, maps, (0.0, 0.0), 0.015, GREEN_BGR)
    return finish(img, rng)


# Board poses for the intrinsics: (centre offset x, y in metres in the camera frame, depth m,
# rotations about camera x, y, z in degrees).
TILTED_POSES = (
    (-0.22, -0.14, 0.85, 28.0, -20.0, 5.0),
    (0.20, -0.12, 0.90, 25.0, 22.0, -8.0),
    (-0.20, 0.14, 0.80, -24.0, -18.0, 12.0),
    (0.21, 0.13, 0.85, -26.0, 25.0, -4.0),
    (0.0, 0.0, 0.70, 5.0, 32.0, 20.0),
    (0.02, -0.02, 0.95, -32.0, 3.0, -15.0),
)


def tilted_board_image(cam: Camera, pose, rng: np.random.Generator) -> np.ndarray:
    """A hand-held board view at ``pose`` (see ``TILTED_POSES``) against a plain wall."""
    ox, oy, depth, ax, ay, az = pose
    r_cp = rot("x", math.radians(ax)) @ rot("y", math.radians(ay)) @ rot("z", math.radians(az))
    # Board centre, in board coordinates, sits at (ox, oy, depth) in the camera frame.
    nx, ny = BOARD
    centre_b = np.array([(nx - 1) * SQUARE / 2, (ny - 1) * SQUARE / 2, 0.0])
    t_cp = np.array([ox, oy, depth]) - r_cp @ centre_b
    m = cam.plane_maps(r_cp, t_cp)
    img = np.empty((H, W, 3), np.float32)
    img[:] = (150.0, 150.0, 150.0)
    paint_board(img, m, 0.0, 0.0, 1.0)
    return finish(img, rng)


def tip_path(n: int, rest: int = 4) -> np.ndarray:
    """A known tip path (n×2, metres): at rest for ``rest`` frames, then a sweep."""
    s = np.clip((np.arange(n) - rest) / max(n - rest - 1, 1), 0, 1)
    theta = np.radians(-78.0) + np.radians(95.0) * s**1.3
    r = 0.40 - 0.06 * np.sin(np.pi * s)
    return np.column_stack([r * np.cos(theta), r * np.sin(theta)])


def paint_chain(
    img: np.ndarray,
    cam: Camera,
    maps: PlaneMaps,
    joints_xy: np.ndarray,
    half_width: float = 0.006,
    bgr: tuple[float, float, float] = ARM_BGR,
) -> None:
    """Paint a chain of links as capsules between consecutive joints (``(N+1)×2`` world metres,
    base first)."""
    pts = np.asarray(joints_xy, np.float64)
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        paint_capsule(img, cam, maps, a, b, half_width, bgr)


def render_chain(
    cam: Camera,
    maps: PlaneMaps,
    scene: Scene,
    joints_xy: np.ndarray,
    rng: np.random.Generator,
    *,
    background: np.ndarray,
    noise: float = 2.5,
    blur: float = 0.7,
) -> np.ndarray:
    """One camera frame of a simulated chain: the static ``background`` (table, board, obstacle
    and target markers), the links, the green origin marker and the blue tip marker at the last
    joint; then lighting, blur (px) and noise (grey levels). Returns uint8 BGR."""
    img = background.copy()
    paint_chain(img, cam, maps, joints_xy)
    paint_disc(img, cam, maps, scene.origin, scene.origin_radius, GREEN_BGR)
    paint_disc(img, cam, maps, np.asarray(joints_xy)[-1], scene.tip_radius, BLUE_BGR)
    return finish(img, rng, noise=noise, blur=blur)

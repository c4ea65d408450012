"""Checkerboard calibration: intrinsics, lens distortion and the motion-plane-to-image mapping.

Convention (see docs/vision.md):

* **Board frame**: inner corner ``(i, j)`` (``i`` along the first, "columns" count of ``--board``,
  ``j`` along the second) sits at ``(i·square, j·square)`` metres. Corner 0 is the one whose
  outer corner square is *dark*; for boards with one odd and one even inner-corner count this
  makes the orientation unique (a 180° turn of the board does not flip the frame).
* **World frame**: lies in the plane of motion (where the board lies in the plane image). Its
  x axis runs along the board's ``i`` direction, its y axis along ``±j``, the sign chosen so the
  frame is right-handed with z pointing towards the camera — angles are counter-clockwise as seen
  by the camera. Its origin is the green (origin) marker; if that marker is absent, the user gives
  the world coordinates of board corner 0 (``origin_offset_m``).
* Pixels follow OpenCV: ``(u, v)`` = (column, row), pixel centres at integer coordinates.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from trunkrs.limits import MAX_BOARD_CORNERS, check_count
from trunkrs.vision.errors import CalibrationError
from trunkrs.vision.markers import MarkerConfig, as_config, detect_one

FORMAT = "trunkrs-calibration"
VERSION = 1
DEFAULT_MAX_RMS_PX = 1.0
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-9)

ImageLike = np.ndarray | str | Path


def read_image(image: ImageLike) -> np.ndarray:
    """Return a BGR image, reading it from disk if a path is given (clear error if unreadable)."""
    if isinstance(image, np.ndarray):
        if image.ndim == 2:
            return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        return image
    from trunkrs.vision.paths import require_file

    p = require_file(image, "image", CalibrationError)
    img = cv2.imread(str(p), cv2.IMREAD_COLOR)
    if img is None:
        raise CalibrationError(f"image {p} could not be decoded by OpenCV")
    return img


def check_board(board: object) -> tuple[int, int]:
    """``board`` as ``(columns, rows)`` inner-corner counts, each an integer from 2 to the cap of
    :data:`trunkrs.limits.MAX_BOARD_CORNERS` (hard; checked before any corner point is
    allocated)."""
    if not isinstance(board, (tuple, list)) or len(board) != 2:
        raise CalibrationError(
            f"invalid value for `board`: {board!r} (need (columns, rows) inner-corner counts)"
        )
    cols, rows = (
        check_count(f"board[{k}]", v, 2, MAX_BOARD_CORNERS, CalibrationError)
        for k, v in enumerate(board)
    )
    return cols, rows


def _canonical_order(gray: np.ndarray, corners: np.ndarray, board: tuple[int, int]) -> np.ndarray:
    """Reverse the corner order if corner 0's outer square is light (see module docstring)."""
    nx, ny = board
    c = corners.reshape(ny, nx, 2)
    p0, p1, pw = c[0, 0], c[0, 1], c[1, 0]
    outer = p0 - 0.5 * (p1 - p0) - 0.5 * (pw - p0)  # square diagonally outside corner 0
    beside = p0 + 0.5 * (p1 - p0) - 0.5 * (pw - p0)  # its neighbour: the opposite colour
    if _sample(gray, outer) > _sample(gray, beside):
        return corners[::-1].copy()
    return corners


def _sample(gray: np.ndarray, pt: np.ndarray) -> float:
    h, w = gray.shape
    x = int(round(min(max(pt[0], 1), w - 2)))
    y = int(round(min(max(pt[1], 1), h - 2)))
    return float(gray[y - 1 : y + 2, x - 1 : x + 2].mean())


def find_board_corners(image: ImageLike, board: tuple[int, int]) -> np.ndarray | None:
    """Sub-pixel inner corners (N×2, float64, canonical order) of a checkerboard, or ``None``.

    ``board`` is the number of inner corners ``(columns, rows)``, e.g. ``(9, 6)``.
    """
    board = check_board(board)
    img = read_image(image)
    gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    # FAST_CHECK rejects views without a board quickly (the full search can take seconds).
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
    ok, corners = cv2.findChessboardCorners(gray, board, flags=flags)
    if not ok or corners is None:
        return None
    pts = corners.reshape(-1, 2)
    grid = pts.reshape(board[1], board[0], 2)
    spacing = min(
        np.linalg.norm(np.diff(grid, axis=1), axis=2).min(),
        np.linalg.norm(np.diff(grid, axis=0), axis=2).min(),
    )
    half = int(max(3, min(11, round(0.4 * spacing))))
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-4)
    corners = cv2.cornerSubPix(gray, corners.astype(np.float32), (half, half), (-1, -1), crit)
    return _canonical_order(gray, corners.reshape(-1, 2).astype(np.float64), board)


def board_points(board: tuple[int, int], square_m: float) -> np.ndarray:
    """Board-frame coordinates (N×3, metres, z = 0) of the inner corners in canonical order."""
    nx, ny = check_board(board)
    jj, ii = np.mgrid[0:ny, 0:nx]
    return np.column_stack([ii.ravel() * square_m, jj.ravel() * square_m, np.zeros(nx * ny)])


@dataclass
class Calibration:
    """A camera calibration with the mapping between image pixels and the world plane.

    Attributes:
        camera_matrix: 3×3 intrinsic matrix (pixels).
        dist_coeffs: OpenCV distortion coefficients ``(k1, k2, p1, p2, k3)``.
        image_size: ``(width, height)`` in pixels.
        homography: 3×3 map from world metres ``(x, y, 1)`` to *undistorted* pixels.
        rms_px: reprojection RMS of the intrinsic calibration (pixels).
        plane_rms_px: reprojection RMS of the board in the motion plane (pixels).
        world_from_board: 3×3 affine map from board-frame metres to world metres.
        board: inner-corner counts ``(columns, rows)``; square_m: square side in metres.
        origin_source: ``"origin_marker"`` or ``"board_offset"``.
        plane_rvec, plane_tvec_m: pose of the plane board in the camera frame.
        per_image_rms_px: reprojection RMS of each image used for the intrinsics.
        images: names of the images used.
    """

    camera_matrix: np.ndarray
    dist_coeffs: np.ndarray
    image_size: tuple[int, int]
    homography: np.ndarray
    rms_px: float
    plane_rms_px: float
    world_from_board: np.ndarray
    board: tuple[int, int]
    square_m: float
    origin_source: str
    plane_rvec: np.ndarray = field(default_factory=lambda: np.zeros(3))
    plane_tvec_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    per_image_rms_px: list[float] = field(default_factory=list)
    images: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._h_inv = np.linalg.inv(self.homography)

    # -- mapping -------------------------------------------------------------------------------
    def undistort_px(self, uv_px: np.ndarray) -> np.ndarray:
        """Undistorted (ideal pinhole) pixel coordinates of distorted pixels ``uv_px`` (N×2)."""
        pts = np.asarray(uv_px, np.float64).reshape(-1, 1, 2)
        if pts.shape[0] == 0:
            return np.zeros((0, 2))
        out = cv2.undistortPoints(
            pts,
            self.camera_matrix,
            self.dist_coeffs,
            P=self.camera_matrix,
            criteria=_UNDISTORT_CRITERIA,
        )
        return out.reshape(-1, 2)

    def pixel_to_world(self, uv_px: np.ndarray) -> np.ndarray:
        """World-plane coordinates in metres (N×2) of distorted image pixels ``uv_px`` (N×2).

        NaN rows stay NaN (missing detections are never invented).
        """
        uv = np.asarray(uv_px, np.float64).reshape(-1, 2)
        out = np.full(uv.shape, np.nan)
        ok = np.all(np.isfinite(uv), axis=1)
        if ok.any():
            und = self.undistort_px(uv[ok])
            hom = np.column_stack([und, np.ones(len(und))]) @ self._h_inv.T
            out[ok] = hom[:, :2] / hom[:, 2:3]
        return out

    def world_to_pixel(self, xy_m: np.ndarray) -> np.ndarray:
        """Distorted image pixels (N×2) of world-plane points ``xy_m`` (N×2, metres)."""
        xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
        hom = np.column_stack([xy, np.ones(len(xy))]) @ self.homography.T
        und = hom[:, :2] / hom[:, 2:3]
        k_inv = np.linalg.inv(self.camera_matrix)
        norm = np.column_stack([und, np.ones(len(und))]) @ k_inv.T
        pts, _ = cv2.projectPoints(
            norm.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.camera_matrix, self.dist_coeffs
        )
        return pts.reshape(-1, 2)

    def area_scale_m2_per_px(self, uv_px: tuple[float, float], step_px: float = 2.0) -> float:
        """World area in m² covered by one image pixel around ``uv_px`` (local Jacobian)."""
        u, v = uv_px
        pts = np.array([[u - step_px, v], [u + step_px, v], [u, v - step_px], [u, v + step_px]])
        w = self.pixel_to_world(pts)
        du = (w[1] - w[0]) / (2 * step_px)
        dv = (w[3] - w[2]) / (2 * step_px)
        return abs(du[0] * dv[1] - du[1] * dv[0])

    def metres_per_pixel(self, uv_px: tuple[float, float]) -> float:
        """Approximate size in metres of one pixel around ``uv_px``."""
        return math.sqrt(self.area_scale_m2_per_px(uv_px))

    # -- persistence ---------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready dictionary (see :meth:`save`)."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "convention": (
                "world: origin at the motor-origin marker (or board offset), x along board "
                "columns, right-handed with z towards the camera, metres; pixels: OpenCV "
                "(u=column, v=row, centres at integers); homography maps world (x, y, 1) to "
                "undistorted pixels"
            ),
            "image_size_px": list(self.image_size),
            "camera_matrix": self.camera_matrix.tolist(),
            "dist_coeffs": self.dist_coeffs.ravel().tolist(),
            "rms_px": self.rms_px,
            "plane_rms_px": self.plane_rms_px,
            "per_image_rms_px": list(self.per_image_rms_px),
            "images": list(self.images),
            "board": {"inner_corners": list(self.board), "square_m": self.square_m},
            "plane_pose": {
                "rvec": np.ravel(self.plane_rvec).tolist(),
                "tvec_m": np.ravel(self.plane_tvec_m).tolist(),
            },
            "world_from_board": self.world_from_board.tolist(),
            "homography_world_to_undistorted_px": self.homography.tolist(),
            "origin_source": self.origin_source,
        }

    def save(self, path: str | Path) -> None:
        """Write the calibration as JSON to ``path`` (atomically)."""
        from trunkrs.outputs import write_text

        write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> Calibration:
        """Read a calibration JSON file written by :meth:`save`, validating it thoroughly."""
        from trunkrs.vision.paths import require_file

        p = require_file(
            path, "calibration file", CalibrationError, "create one with `trunkrs calibrate`"
        )
        from trunkrs.outputs import read_text_input

        text = read_text_input(p, "calibration file", CalibrationError)
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise CalibrationError(f"calibration file {p} is not valid JSON: {exc}") from None
        return cls.from_dict(data, source=str(p))

    @classmethod
    def from_dict(cls, data: object, source: str = "calibration") -> Calibration:
        """Build from a dictionary as produced by :meth:`to_dict` (validated)."""
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise CalibrationError(
                f'{source} is not a trunkrs calibration (expected "format": "{FORMAT}")'
            )
        if data.get("version") != VERSION:
            raise CalibrationError(
                f"{source}: unsupported calibration version {data.get('version')!r} "
                f"(this trunkrs reads version {VERSION})"
            )

        def arr(key: str, shape: tuple[int, ...] | None, obj: object = None) -> np.ndarray:
            raw = data.get(key) if obj is None else obj
            try:
                a = np.asarray(raw, dtype=np.float64)
            except (TypeError, ValueError):
                raise CalibrationError(f"{source}: {key!r} is not numeric") from None
            if raw is None or (shape is not None and a.shape != shape):
                raise CalibrationError(
                    f"{source}: {key!r} must have shape {shape}, got {np.shape(raw)}"
                )
            if not np.all(np.isfinite(a)):
                raise CalibrationError(f"{source}: {key!r} contains non-finite values")
            return a

        try:
            k = arr("camera_matrix", (3, 3))
            d = arr("dist_coeffs", None).ravel()
            if d.size not in (4, 5, 8, 12, 14):
                raise CalibrationError(
                    f"{source}: 'dist_coeffs' must have 4, 5, 8, 12 or 14 values"
                )
            size = arr("image_size_px", (2,))
            hmg = arr("homography_world_to_undistorted_px", (3, 3))
            wfb = arr("world_from_board", (3, 3))
            board = data["board"]
            pose = data.get("plane_pose", {})
            cal = cls(
                camera_matrix=k,
                dist_coeffs=d,
                image_size=(int(size[0]), int(size[1])),
                homography=hmg,
                rms_px=float(data["rms_px"]),
                plane_rms_px=float(data["plane_rms_px"]),
                world_from_board=wfb,
                board=(int(board["inner_corners"][0]), int(board["inner_corners"][1])),
                square_m=float(board["square_m"]),
                origin_source=str(data.get("origin_source", "unknown")),
                plane_rvec=arr("rvec", (3,), pose.get("rvec", [0, 0, 0])),
                plane_tvec_m=arr("tvec_m", (3,), pose.get("tvec_m", [0, 0, 0])),
                per_image_rms_px=[float(x) for x in data.get("per_image_rms_px", [])],
                images=[str(x) for x in data.get("images", [])],
            )
        except KeyError as exc:
            raise CalibrationError(f"{source}: missing key {exc}") from None
        except (TypeError, ValueError, IndexError, AttributeError) as exc:
            raise CalibrationError(f"{source}: malformed value ({exc})") from None
        except np.linalg.LinAlgError:
            raise CalibrationError(f"{source}: the homography is singular") from None
        return cal


def _rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a.reshape(-1, 2) - b.reshape(-1, 2)) ** 2, axis=1))))


def _views_and_names(
    images: Sequence[ImageLike], names: Sequence[str] | None, plane_image: ImageLike | None
) -> tuple[list[ImageLike], list[str]]:
    """The views in order, the plane image last (default: the last board view), and their names."""
    views = list(images)
    if names is None:
        names = [
            str(x) if not isinstance(x, np.ndarray) else f"image{i}" for i, x in enumerate(views)
        ]
    names = list(names)
    if plane_image is not None:
        views = [*views, plane_image]
        names = [*names, "plane" if isinstance(plane_image, np.ndarray) else str(plane_image)]
    if not views:
        raise CalibrationError("no images given")
    return views, names


@dataclass
class _BoardViews:
    """Board corners found in the views: object and image points of each view that shows the
    board, the names of those views, the common image size (px), and the plane image with its
    corners."""

    obj_pts: list[np.ndarray]
    img_pts: list[np.ndarray]
    used: list[str]
    size: tuple[int, int]
    plane_img: np.ndarray
    plane_corners: np.ndarray


def _find_board_views(
    views: list[ImageLike],
    names: list[str],
    board: tuple[int, int],
    objp: np.ndarray,
    progress: bool | None,
) -> _BoardViews:
    """Find the board in every view (all of one size); the plane view (the last) must show it,
    and at least 3 views in all."""
    obj_pts, img_pts, used = [], [], []
    size: tuple[int, int] | None = None
    plane_corners: np.ndarray | None = None
    plane_img: np.ndarray | None = None
    items = list(enumerate(zip(views, names, strict=True)))
    if progress or (progress is None and sys.stderr.isatty() and len(items) > 3):
        from tqdm import tqdm

        items = tqdm(items, desc="finding board corners", unit="image", leave=False)
    for idx, (view, name) in items:
        img = read_image(view)
        s = (img.shape[1], img.shape[0])
        if size is None:
            size = s
        elif s != size:
            raise CalibrationError(f"image {name} is {s[0]}x{s[1]}, others are {size[0]}x{size[1]}")
        corners = find_board_corners(img, board)
        if idx == len(views) - 1:
            plane_img, plane_corners = img, corners
        if corners is None:
            continue
        obj_pts.append(objp)
        img_pts.append(corners.astype(np.float32).reshape(-1, 1, 2))
        used.append(name)
    assert size is not None and plane_img is not None
    if plane_corners is None:
        raise CalibrationError(
            f"the {board[0]}x{board[1]} board was not found in the plane image {names[-1]}"
        )
    if len(obj_pts) < 3:
        raise CalibrationError(
            f"the {board[0]}x{board[1]} board was found in only {len(obj_pts)} image(s); "
            "at least 3 views (varied tilts) are needed for the intrinsics"
        )
    return _BoardViews(obj_pts, img_pts, used, size, plane_img, plane_corners)


def _intrinsics(
    found: _BoardViews, fix_k3: bool
) -> tuple[float, np.ndarray, np.ndarray, list[float]]:
    """OpenCV's camera calibration of the views: RMS (px), camera matrix, the first 5
    distortion coefficients and each view's reprojection RMS (px)."""
    flags = cv2.CALIB_FIX_K3 if fix_k3 else 0
    rms, k, d, rvecs, tvecs = cv2.calibrateCamera(
        found.obj_pts, found.img_pts, found.size, None, None, flags=flags
    )
    d = np.asarray(d, np.float64).ravel()[:5]
    per_image = []
    for op, ip, rv, tv in zip(found.obj_pts, found.img_pts, rvecs, tvecs, strict=True):
        proj, _ = cv2.projectPoints(op, rv, tv, k, d)
        per_image.append(_rms(proj, ip))
    return rms, k, d, per_image


@dataclass
class _PlanePose:
    """The board's pose in the plane image (Rodrigues vector, translation in m), its
    reprojection RMS (px), the board-to-undistorted-pixel homography and the y flip (±1) that
    makes the frame right-handed."""

    rvec: np.ndarray
    tvec: np.ndarray
    rms_px: float
    h_board: np.ndarray
    flip: float


def _plane_pose(
    objp: np.ndarray, plane_corners: np.ndarray, k: np.ndarray, d: np.ndarray
) -> _PlanePose:
    """Plane pose from the plane image alone (planar PnP, then Levenberg–Marquardt refinement)."""
    ok, rvec, tvec = cv2.solvePnP(
        objp, plane_corners.astype(np.float32), k, d, flags=cv2.SOLVEPNP_IPPE
    )
    if not ok:
        raise CalibrationError("could not compute the pose of the board in the plane image")
    rvec, tvec = cv2.solvePnPRefineLM(objp, plane_corners.astype(np.float32), k, d, rvec, tvec)
    proj, _ = cv2.projectPoints(objp, rvec, tvec, k, d)
    plane_rms = _rms(proj, plane_corners)
    rot, _ = cv2.Rodrigues(rvec)
    h_board = k @ np.column_stack([rot[:, 0], rot[:, 1], tvec.ravel()])
    h_board /= h_board[2, 2]
    # Board z axis pointing away from the camera => flip y for a right-handed, z-to-camera frame.
    flip = -1.0 if float(rot[:, 2] @ tvec.ravel()) > 0 else 1.0
    return _PlanePose(rvec, tvec, plane_rms, h_board, flip)


def _world_from_board(
    pose: _PlanePose,
    origin_offset_m: tuple[float, float] | None,
    found: _BoardViews,
    plane_name: str,
    markers: MarkerConfig | None,
    k: np.ndarray,
    d: np.ndarray,
) -> tuple[np.ndarray, str]:
    """The board-to-world transform (3×3) and where its origin came from: the given world
    coordinates (m) of board corner 0, or the green origin marker in the plane image."""
    if origin_offset_m is not None:
        offset = np.asarray(origin_offset_m, np.float64)
        source = "board_offset"
    else:
        blob = detect_one(found.plane_img, as_config(markers)["origin"])
        if blob is None:
            raise CalibrationError(
                f"no green origin marker found in the plane image {plane_name}; put it in view "
                "or give the world coordinates of board corner 0 "
                "(origin_offset_m / --origin-offset)"
            )
        und = cv2.undistortPoints(
            np.array([[[blob.u_px, blob.v_px]]]), k, d, P=k, criteria=_UNDISTORT_CRITERIA
        ).reshape(2)
        g = np.linalg.solve(pose.h_board, np.array([und[0], und[1], 1.0]))
        g = g[:2] / g[2]
        offset = -np.array([g[0], pose.flip * g[1]])
        source = "origin_marker"
    world_from_board = np.array(
        [[1.0, 0.0, offset[0]], [0.0, pose.flip, offset[1]], [0.0, 0.0, 1.0]]
    )
    return world_from_board, source


def calibrate(
    images: Sequence[ImageLike],
    board: tuple[int, int],
    square_m: float,
    *,
    plane_image: ImageLike | None = None,
    origin_offset_m: tuple[float, float] | None = None,
    markers: MarkerConfig | None = None,
    max_rms_px: float = DEFAULT_MAX_RMS_PX,
    force: bool = False,
    fix_k3: bool = True,
    names: Sequence[str] | None = None,
    progress: bool | None = None,
) -> Calibration:
    """Calibrate the camera and the motion plane from checkerboard images.

    Args:
        images: board views (arrays or paths) for the intrinsics; at least 3 must show the board.
        board: inner-corner counts ``(columns, rows)``, e.g. ``(9, 6)``.
        square_m: side of one square in metres.
        plane_image: the view of the board lying in the motion plane; default: the last image.
            It also contributes to the intrinsics.
        origin_offset_m: world coordinates (metres) of board corner 0. If ``None``, the origin is
            the green origin marker, which must then be visible in the plane image.
        markers: marker configuration (for the origin marker); defaults otherwise.
        max_rms_px: the calibration is refused if either reprojection RMS exceeds this (pixels).
        force: accept a calibration above ``max_rms_px`` anyway.
        fix_k3: keep the 6th-order radial term at 0 (recommended unless the lens is wide-angle).
        names: names of the images recorded in the file (defaults to the paths or indices).
        progress: show a progress bar (default: when stderr is a terminal).

    Raises:
        CalibrationError: too few usable views, board not found in the plane image, no origin,
            inconsistent image sizes, or RMS above ``max_rms_px`` without ``force``.
    """
    if square_m <= 0 or not math.isfinite(square_m):
        raise CalibrationError(f"square size must be a positive length in metres, got {square_m}")
    board = check_board(board)
    views, names = _views_and_names(images, names, plane_image)
    plane_name = names[-1]  # the plane image is always the last view
    objp = board_points(board, square_m).astype(np.float32)
    found = _find_board_views(views, names, board, objp, progress)
    rms, k, d, per_image = _intrinsics(found, fix_k3)
    pose = _plane_pose(objp, found.plane_corners, k, d)
    world_from_board, source = _world_from_board(
        pose, origin_offset_m, found, plane_name, markers, k, d
    )
    homography = pose.h_board @ np.linalg.inv(world_from_board)
    homography /= homography[2, 2]
    cal = Calibration(
        camera_matrix=np.asarray(k, np.float64),
        dist_coeffs=d,
        image_size=found.size,
        homography=homography,
        rms_px=float(rms),
        plane_rms_px=pose.rms_px,
        world_from_board=world_from_board,
        board=(int(board[0]), int(board[1])),
        square_m=float(square_m),
        origin_source=source,
        plane_rvec=pose.rvec.ravel(),
        plane_tvec_m=pose.tvec.ravel(),
        per_image_rms_px=per_image,
        images=found.used,
    )
    worst = max(cal.rms_px, cal.plane_rms_px)
    if worst > max_rms_px and not force:
        raise CalibrationError(
            f"calibration refused: reprojection RMS {cal.rms_px:.3f} px (intrinsics), "
            f"{cal.plane_rms_px:.3f} px (plane) exceeds the threshold {max_rms_px:.3f} px; "
            "use sharper, better-lit, more varied board views, or override with force=True "
            "(--force) or a larger max_rms_px (--max-rms)"
        )
    return cal

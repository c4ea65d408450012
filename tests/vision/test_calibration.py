"""Calibration on rendered checkerboard views with a known camera."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from trunkrs.vision import Calibration, CalibrationError, calibrate, find_board_corners
from trunkrs.vision import render as vr
from trunkrs.vision.calibration import _canonical_order


@pytest.fixture(scope="module")
def cal(calib_file) -> Calibration:
    return Calibration.load(calib_file)


def test_reprojection_rms_below_half_pixel(cal):
    assert cal.rms_px < 0.5
    assert cal.plane_rms_px < 0.5
    assert len(cal.images) == len(vr.TILTED_POSES) + 1


def test_intrinsics_and_distortion_recovered(cal):
    k = cal.camera_matrix
    assert k[0, 0] == pytest.approx(vr.K[0, 0], rel=5e-3)
    assert k[1, 1] == pytest.approx(vr.K[1, 1], rel=5e-3)
    assert k[0, 2] == pytest.approx(vr.K[0, 2], abs=3.0)
    assert k[1, 2] == pytest.approx(vr.K[1, 2], abs=3.0)
    # Distortion: compare its effect (not the coefficients) at the image corners.
    corners = np.array([[0, 0], [vr.W - 1, 0], [0, vr.H - 1], [vr.W - 1, vr.H - 1.0]])
    true_und = cv2.undistortPoints(corners.reshape(-1, 1, 2), vr.K, vr.DIST, P=vr.K)
    est_und = cal.undistort_px(corners)
    assert np.abs(true_und.reshape(-1, 2) - est_und).max() < 1.5


def test_world_frame_origin_and_axes(synth, cal):
    """World points (origin at the green marker, x along the board) map back within 1 mm."""
    pts = np.array([[0, 0], [0.3, 0], [0, 0.3], [-0.35, -0.4], [0.4, -0.3], vr.BOARD_CORNER0])
    uv = synth.cam.project(pts)
    back = cal.pixel_to_world(uv)
    assert np.abs(back - pts).max() < 1e-3
    assert cal.origin_source == "origin_marker"
    # And forwards: world -> pixel agrees with the true camera within 0.5 px.
    assert np.abs(cal.world_to_pixel(pts) - uv).max() < 0.5


def test_pixel_to_world_keeps_nan_rows(cal):
    out = cal.pixel_to_world(np.array([[500.0, 400.0], [np.nan, np.nan]]))
    assert np.all(np.isfinite(out[0])) and np.all(np.isnan(out[1]))


def test_board_offset_instead_of_origin_marker(synth):
    """Without using the green marker, the given offset of corner 0 defines the world."""
    cal = calibrate(synth.calib_images, vr.BOARD, vr.SQUARE, origin_offset_m=vr.BOARD_CORNER0)
    assert cal.origin_source == "board_offset"
    pts = np.array([[0, 0], [-0.2, -0.3], [0.25, -0.1]])
    assert np.abs(cal.pixel_to_world(synth.cam.project(pts)) - pts).max() < 1e-3


def test_missing_origin_marker_is_a_clear_error(synth, tmp_path):
    img = cv2.imread(str(synth.calib_images[-1]))
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    green = cv2.inRange(hsv, (40, 60, 30), (90, 255, 255)) > 0
    img[green] = (100, 100, 100)
    plane = tmp_path / "plane_no_marker.png"
    cv2.imwrite(str(plane), img)
    with pytest.raises(CalibrationError, match="origin marker"):
        calibrate(synth.calib_images[:-1], vr.BOARD, vr.SQUARE, plane_image=plane)


def test_corner_order_is_canonical(synth):
    img = cv2.imread(str(synth.calib_images[0]))
    corners = find_board_corners(img, vr.BOARD)
    assert corners is not None
    gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    np.testing.assert_array_equal(_canonical_order(gray, corners[::-1].copy(), vr.BOARD), corners)
    # Corner 0 is the true corner 0 of the rendered board.
    ox, oy, depth, ax, ay, az = vr.TILTED_POSES[0]
    r = vr.rot("x", np.radians(ax)) @ vr.rot("y", np.radians(ay)) @ vr.rot("z", np.radians(az))
    nx, ny = vr.BOARD
    centre = np.array([(nx - 1) * vr.SQUARE / 2, (ny - 1) * vr.SQUARE / 2, 0.0])
    t = np.array([ox, oy, depth]) - r @ centre
    truth, _ = cv2.projectPoints(np.zeros((1, 3)), cv2.Rodrigues(r)[0], t, vr.K, vr.DIST)
    assert np.linalg.norm(corners[0] - truth.reshape(2)) < 0.5


def test_rms_threshold_refuses_unless_forced(synth):
    with pytest.raises(CalibrationError, match="refused.*force"):
        calibrate(synth.calib_images, vr.BOARD, vr.SQUARE, max_rms_px=1e-3)
    cal = calibrate(synth.calib_images, vr.BOARD, vr.SQUARE, max_rms_px=1e-3, force=True)
    assert cal.rms_px > 1e-3


def test_too_few_views(synth):
    with pytest.raises(CalibrationError, match="at least 3 views"):
        calibrate(synth.calib_images[-2:], vr.BOARD, vr.SQUARE)


def test_board_not_in_plane_image(synth, tmp_path):
    blank = tmp_path / "no_board.png"
    cv2.imwrite(str(blank), np.full((vr.H, vr.W, 3), 120, np.uint8))
    with pytest.raises(CalibrationError, match="not found in the plane image"):
        calibrate(synth.calib_images[:-1], vr.BOARD, vr.SQUARE, plane_image=blank)


def test_json_round_trip(cal, tmp_path):
    p = tmp_path / "c.json"
    cal.save(p)
    again = Calibration.load(p)
    np.testing.assert_allclose(again.homography, cal.homography)
    np.testing.assert_allclose(again.dist_coeffs, cal.dist_coeffs)
    assert again.rms_px == cal.rms_px and again.image_size == cal.image_size


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "does not exist"),
        ("not json {", "not valid JSON"),
        ('{"format": "something-else"}', "not a trunkrs calibration"),
        ('{"format": "trunkrs-calibration", "version": 99}', "unsupported calibration version"),
    ],
)
def test_wrong_or_missing_file(tmp_path, content, message):
    p = tmp_path / "calib.json"
    if content is not None:
        p.write_text(content)
    with pytest.raises(CalibrationError, match=message):
        Calibration.load(p)


def test_corrupted_fields_are_named(calib_file, tmp_path):
    data = json.loads(calib_file.read_text())
    data["camera_matrix"] = [[1, 2], [3, 4]]
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(data))
    with pytest.raises(CalibrationError, match="camera_matrix"):
        Calibration.load(p)
    del data["camera_matrix"]
    p.write_text(json.dumps(data))
    with pytest.raises(CalibrationError, match="camera_matrix"):
        Calibration.load(p)

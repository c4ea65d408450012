"""Colour-marker detection on the rendered snapshot."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from trunkrs.vision import (
    DEFAULT_MARKERS,
    MarkerConfig,
    MarkerError,
    MarkerSpec,
    detect_blobs,
    detect_one,
    marker_mask,
    propose_hsv_range,
)


@pytest.fixture(scope="module")
def snapshot(synth) -> np.ndarray:
    return cv2.imread(str(synth.snapshot))


def test_each_marker_found_at_its_projected_centre(synth, snapshot):
    cam, sc = synth.cam, synth.scene
    expected = {
        "tip": [synth.tip_truth[0]],
        "origin": [sc.origin],
        "target": [sc.target],
        "obstacle": [(x, y) for x, y, _ in sc.obstacles],
    }
    for role, centres in expected.items():
        blobs = detect_blobs(snapshot, DEFAULT_MARKERS[role])
        assert len(blobs) == len(centres), role
        truth = cam.project(np.array(centres, float))
        for b in blobs:
            d = np.hypot(*(truth - (b.u_px, b.v_px)).T).min()
            assert d < 0.35, (role, d)  # sub-pixel


def test_missing_marker_is_reported_missing(snapshot):
    purple = MarkerSpec("purple", (((140, 100, 50), (160, 255, 255)),))
    assert detect_one(snapshot, purple) is None
    assert detect_blobs(snapshot, purple) == []


def test_size_and_shape_filters():
    img = np.full((200, 300, 3), 110, np.uint8)
    cv2.circle(img, (60, 60), 10, (200, 80, 20), -1)  # a round marker
    cv2.line(img, (150, 30), (280, 40), (200, 80, 20), 5)  # a streak
    cv2.circle(img, (80, 150), 18, (200, 80, 20), 4)  # a ring
    cv2.circle(img, (200, 150), 1, (200, 80, 20), -1)  # a speck
    blobs = detect_blobs(img, DEFAULT_MARKERS["tip"])
    assert len(blobs) == 1
    assert blobs[0].u_px == pytest.approx(60, abs=0.05)
    assert blobs[0].v_px == pytest.approx(60, abs=0.05)


def test_propose_hsv_range_from_a_snapshot(synth, snapshot):
    uv = synth.cam.project(np.array([synth.tip_truth[0]]))[0]
    ranges = propose_hsv_range(snapshot, tuple(uv), 5.0)
    spec = MarkerSpec("tip", ranges)
    blobs = detect_blobs(snapshot, spec)
    assert len(blobs) == 1
    assert np.hypot(blobs[0].u_px - uv[0], blobs[0].v_px - uv[1]) < 0.5
    # Red wraps around hue 0: the proposal splits into two ranges and still finds both obstacles.
    obst = synth.cam.project(np.array([synth.scene.obstacles[0][:2]]))[0]
    red = MarkerSpec("obstacle", propose_hsv_range(snapshot, tuple(obst), 8.0))
    assert len(detect_blobs(snapshot, red)) == 2
    assert marker_mask(snapshot, red).dtype == np.uint8


def test_spec_validation():
    with pytest.raises(MarkerError):
        MarkerSpec("x", (((0, 0, 0), (200, 255, 255)),))
    with pytest.raises(MarkerError):
        MarkerSpec("x", ())
    with pytest.raises(MarkerError):
        MarkerSpec("x", (((0, 0, 0), (10, 255, 255)),), min_area_px=0)


def test_config_json_round_trip(tmp_path):
    cfg = MarkerConfig.from_mapping({"tip": {"hsv_ranges": [[[95, 100, 50], [125, 255, 255]]]}})
    assert cfg["tip"].hsv_ranges == (((95, 100, 50), (125, 255, 255)),)
    assert cfg["obstacle"] == DEFAULT_MARKERS["obstacle"]
    p = tmp_path / "m.json"
    p.write_text(cfg.to_json())
    assert MarkerConfig.load(p)["tip"] == cfg["tip"]
    with pytest.raises(MarkerError, match="unknown keys"):
        MarkerConfig.from_mapping({"tip": {"colour": "blue"}})
    with pytest.raises(MarkerError, match="does not exist"):
        MarkerConfig.load(tmp_path / "none.json")

"""Scene extraction from the rendered snapshot into a scenario TOML."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tomllib
from hypothesis import given, settings
from hypothesis import strategies as st
from trunkrs.simulation import toml_text
from trunkrs.vision import (
    Calibration,
    SceneError,
    extract_scene,
    scenario_toml,
)

SCHEMA = {
    "chain": {"links", "length", "mass", "mass_model", "damping"},
    "start": {"angle"},
    "torque": {"kind", "value"},
    "contact": {"stiffness", "damping", "friction"},
    "obstacle": {"x", "y", "radius"},
    "sim": {"duration", "output_dt"},
    "target": {"x", "y"},
    "plan": {
        "population",
        "generations",
        "stall_generations",
        "seed",
        "min_abs_torque",
        "torque_bounds",
        "angle_bounds",
    },
}


@pytest.fixture(scope="module")
def cal(calib_file) -> Calibration:
    return Calibration.load(calib_file)


@pytest.fixture(scope="module")
def scene(synth, cal):
    return extract_scene(synth.snapshot, cal, chain_length_m=0.4)


def test_obstacles_target_and_angle_accurate(synth, scene):
    truth = sorted(synth.scene.obstacles)
    assert len(scene.obstacles) == len(truth)
    for o, (x, y, r) in zip(scene.obstacles, truth, strict=True):
        assert math.hypot(o.x_m - x, o.y_m - y) < 2e-3
        assert abs(o.radius_m - r) < 2e-3
    tx, ty = synth.scene.target
    assert math.hypot(scene.target_xy_m[0] - tx, scene.target_xy_m[1] - ty) < 2e-3
    tip = synth.tip_truth[0]
    assert abs(math.degrees(scene.start_angle_rad - math.atan2(tip[1], tip[0]))) < 1.0
    assert math.hypot(*scene.origin_shift_m) < 2e-3
    assert scene.warnings == []
    errs = [
        math.hypot(o.x_m - x, o.y_m - y)
        for o, (x, y, _) in zip(scene.obstacles, truth, strict=True)
    ]
    print(f"obstacle centre errors {np.round(np.array(errs) * 1e3, 3)} mm")


def test_known_obstacle_radius_and_given_target(synth, cal):
    sc = extract_scene(synth.snapshot, cal, obstacle_radius_m=0.05, target_xy_m=(0.1, -0.2))
    assert all(o.radius_m == 0.05 for o in sc.obstacles)
    assert sc.target_xy_m == (0.1, -0.2)


def test_scenario_toml_follows_the_schema(scene):
    doc = tomllib.loads(scenario_toml(scene))
    assert set(doc) == set(SCHEMA)
    for section, keys in SCHEMA.items():
        tables = doc[section] if section == "obstacle" else [doc[section]]
        for t in tables:
            assert set(t) == keys, section
    assert isinstance(doc["chain"]["links"], int)
    assert isinstance(doc["contact"]["stiffness"], float)
    assert doc["start"]["angle"] == pytest.approx(scene.start_angle_rad, abs=1e-6)
    assert len(doc["obstacle"]) == 2
    assert doc["plan"]["torque_bounds"] == [-0.1, 0.1]


def test_template_settings_are_kept(scene):
    template = {"chain": {"links": 12, "length": 0.5}, "sim": {"duration": 1.5, "output_dt": 2e-3}}
    doc = tomllib.loads(scenario_toml(scene, template))
    assert doc["chain"] == {"links": 12, "length": 0.5}
    assert doc["sim"]["duration"] == 1.5
    assert "angle" in doc["start"] and "x" in doc["target"]


def test_missing_target_is_a_clear_error(synth, cal):
    from trunkrs.vision import MarkerConfig

    cfg = MarkerConfig.from_mapping(
        {"target": {"hsv_ranges": [[[140, 200, 200], [150, 255, 255]]]}}
    )
    with pytest.raises(SceneError, match="target marker not found"):
        extract_scene(synth.snapshot, cal, markers=cfg)


scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=False),
    st.text(max_size=20),
)
keys = st.text(min_size=1, max_size=10)


@settings(max_examples=40, deadline=None)
@given(
    st.dictionaries(
        keys,
        st.one_of(
            scalars,
            st.lists(st.floats(allow_nan=False), max_size=4),
            st.dictionaries(keys, scalars, max_size=4),
            st.lists(
                st.dictionaries(keys, scalars, min_size=1, max_size=3), min_size=1, max_size=3
            ),
        ),
        max_size=5,
    )
)
def test_toml_writer_round_trips(doc):
    text = toml_text(doc, "a comment\nover two lines")
    assert text.startswith("# a comment\n# over two lines\n")
    assert tomllib.loads(text) == doc


def test_origin_marker_absent_uses_calibrated_origin(synth, cal, tmp_path):
    import cv2

    img = cv2.imread(str(synth.snapshot))
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    img[cv2.inRange(hsv, (40, 60, 30), (90, 255, 255)) > 0] = (100, 104, 110)
    sc = extract_scene(img, cal)
    assert sc.origin_shift_m == (0.0, 0.0)
    assert any("origin marker not visible" in w for w in sc.warnings)
    tx, ty = synth.scene.target
    assert math.hypot(sc.target_xy_m[0] - tx, sc.target_xy_m[1] - ty) < 2e-3


def test_snapshot_size_must_match_calibration(cal):
    with pytest.raises(SceneError, match="calibration is for"):
        extract_scene(np.zeros((240, 320, 3), np.uint8), cal)

"""Tracking the tip through a rendered MJPG video."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from trunkrs.vision import Calibration, TipTrajectory, TrackingError, plot_track, track_video
from trunkrs.vision import render as vr


@pytest.fixture(scope="module")
def cal(calib_file) -> Calibration:
    return Calibration.load(calib_file)


@pytest.fixture(scope="module")
def traj(synth, cal) -> TipTrajectory:
    return track_video(synth.video, cal)


def test_tip_rms_error_below_one_millimetre(synth, traj):
    ok = traj.valid
    err = np.hypot(*(traj.xy_m[ok] - synth.tip_truth[ok]).T)
    rms = float(np.sqrt(np.mean(err**2)))
    print(f"tip RMS error {1e3 * rms:.3f} mm, max {1e3 * err.max():.3f} mm over {ok.sum()} frames")
    assert rms < 1e-3
    assert err.max() < 2e-3


def test_hidden_frames_reported_missing(synth, traj):
    assert len(traj) == len(synth.tip_truth)
    missing = set(np.nonzero(traj.status == "missing")[0].tolist())
    assert missing == set(synth.hidden)
    assert np.all(np.isnan(traj.xy_m[sorted(missing)]))
    assert np.all(traj.area_px[sorted(missing)] == 0)


def test_time_from_fps_and_container(synth, cal, traj):
    np.testing.assert_allclose(traj.time_s, np.arange(len(traj)) / vr.FPS)
    assert traj.fps == pytest.approx(vr.FPS)
    slow = track_video(synth.video, cal, fps=30.0, max_frames=5)
    np.testing.assert_allclose(slow.time_s, np.arange(5) / 30.0)
    cont = track_video(synth.video, cal, time_source="container", max_frames=8)
    np.testing.assert_allclose(cont.time_s, np.arange(8) / vr.FPS, atol=1e-3)


def test_csv_round_trip(traj, tmp_path):
    p = tmp_path / "tip.csv"
    traj.to_csv(p)
    header = p.read_text().splitlines()[0]
    assert header == "frame,time_s,x_m,y_m,u_px,v_px,area_px,status"
    back = TipTrajectory.from_csv(p)
    np.testing.assert_allclose(back.xy_m, traj.xy_m, atol=1e-9, equal_nan=True)
    assert list(back.status) == list(traj.status)
    assert back.fps == pytest.approx(vr.FPS)


def test_plot_written(traj, cal, tmp_path):
    out = plot_track(traj, tmp_path / "track.png", calib=cal)
    img = cv2.imread(str(out))
    assert img is not None and img.shape[0] > 300 and img.shape[1] > 400


@pytest.fixture(scope="module")
def decoy_video(synth, tmp_path_factory):
    """Frames where the real tip is hidden and a second blue disc appears 15 cm away."""
    cam, scene = synth.cam, synth.scene
    maps = cam.world_maps()
    rng = np.random.default_rng(7)
    bg = vr.static_background(cam, maps, scene)
    path = synth.tip_truth[:8]
    p = tmp_path_factory.mktemp("decoy") / "decoy.avi"
    w = cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*"MJPG"), vr.FPS, (vr.W, vr.H))
    for k in range(len(path)):
        img = bg.copy()
        if k == 5:
            vr.paint_disc(img, cam, maps, path[k] + (-0.15, 0.0), scene.tip_radius, vr.BLUE_BGR)
            w.write(
                vr.render_world(
                    cam, maps, scene, tuple(path[k]), rng, hand=tuple(path[k]), background=img
                )
            )
        else:
            w.write(vr.render_world(cam, maps, scene, tuple(path[k]), rng, background=img))
    w.release()
    return p


def test_jump_gating(decoy_video, cal):
    raw = track_video(decoy_video, cal)
    assert raw.status[5] == "ok"  # the decoy is taken at face value without gating
    gated = track_video(decoy_video, cal, max_speed_m_s=3.0)
    assert gated.status[5] == "gated" and np.all(np.isnan(gated.xy_m[5]))
    assert np.all(gated.status[[0, 1, 2, 3, 4, 6, 7]] == "ok")


def test_video_errors(synth, cal, tmp_path):
    with pytest.raises(TrackingError, match="does not exist"):
        track_video(tmp_path / "none.avi", cal)
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"not a video at all" * 100)
    with pytest.raises(TrackingError):
        track_video(junk, cal)
    small = tmp_path / "small.avi"
    w = cv2.VideoWriter(str(small), cv2.VideoWriter_fourcc(*"MJPG"), vr.FPS, (320, 240))
    w.write(np.zeros((240, 320, 3), np.uint8))
    w.release()
    with pytest.raises(TrackingError, match="320x240"):
        track_video(small, cal)


def test_window_search_equals_full_frame_detection(synth):
    """The fast path (prediction window, coarse search) measures exactly what a full-frame
    detection measures."""
    from trunkrs.vision import DEFAULT_MARKERS, detect_one
    from trunkrs.vision.frame_search import TipTracker

    cap = cv2.VideoCapture(str(synth.video))
    tracker = TipTracker(DEFAULT_MARKERS["tip"])
    k = 0
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        fast, full = tracker.locate(frame), detect_one(frame, DEFAULT_MARKERS["tip"])
        assert (fast is None) == (full is None), k
        if fast is not None:
            assert fast.u_px == pytest.approx(full.u_px, abs=1e-6)
            assert fast.v_px == pytest.approx(full.v_px, abs=1e-6)
        k += 1
    assert k == len(synth.tip_truth)


def test_half_hidden_marker_is_missing_not_biased(synth, cal, tmp_path):
    """A hand covering half the marker would bias the centroid by ~4 mm: it must be rejected."""
    cam, scene = synth.cam, synth.scene
    maps = cam.world_maps()
    rng = np.random.default_rng(11)
    bg = vr.static_background(cam, maps, scene)
    tip = synth.tip_truth[0]
    p = tmp_path / "half.avi"
    w = cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*"MJPG"), vr.FPS, (vr.W, vr.H))
    for k in range(3):
        hand = tuple(tip + (0.045, 0.0)) if k == 1 else None  # hand edge through the tip centre
        w.write(vr.render_world(cam, maps, scene, tuple(tip), rng, hand=hand, background=bg))
    w.release()
    traj = track_video(p, cal)
    assert list(traj.status) == ["ok", "missing", "ok"]

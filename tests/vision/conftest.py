"""Session fixtures: synthetic calibration images, a workspace snapshot and a tip video, rendered
once per test session (see ``trunkrs.vision.render``) and written as real image/video files."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest
from trunkrs.vision import render as vr

N_FRAMES, FPS, HIDDEN = vr.N_FRAMES, vr.FPS, vr.HIDDEN


@dataclass
class Synth:
    """Rendered files and their ground truth."""

    root: Path
    cam: vr.Camera
    scene: vr.Scene
    calib_images: list[Path]  # tilted views, then the plane view (last)
    snapshot: Path
    video: Path
    tip_truth: np.ndarray  # N×2 world metres
    hidden: frozenset[int]


@pytest.fixture(scope="session")
def synth(tmp_path_factory: pytest.TempPathFactory) -> Synth:
    root = tmp_path_factory.mktemp("vision_synth")
    rng = np.random.default_rng(20261213)
    cam = vr.Camera()
    maps = cam.world_maps()
    scene = vr.Scene()
    calib_images = []
    for k, pose in enumerate(vr.TILTED_POSES):
        p = root / f"board_{k}.png"
        cv2.imwrite(str(p), vr.tilted_board_image(cam, pose, rng))
        calib_images.append(p)
    plane = root / "board_plane.png"
    cv2.imwrite(str(plane), vr.plane_image(cam, maps, rng))
    calib_images.append(plane)

    background = vr.static_background(cam, maps, scene)
    path = vr.tip_path(N_FRAMES)
    snapshot = root / "snapshot.png"
    cv2.imwrite(
        str(snapshot), vr.render_world(cam, maps, scene, tuple(path[0]), rng, background=background)
    )

    video = root / "tip.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (vr.W, vr.H))
    assert writer.isOpened()
    for k in range(N_FRAMES):
        hand = tuple(path[k] + np.array([0.004, -0.006])) if k in HIDDEN else None
        frame = vr.render_world(
            cam, maps, scene, tuple(path[k]), rng, hand=hand, background=background
        )
        writer.write(frame)
    writer.release()
    return Synth(root, cam, scene, calib_images, snapshot, video, path, HIDDEN)


@pytest.fixture(scope="session")
def calib_file(synth: Synth) -> Path:
    """A calibration JSON computed from the rendered board images."""
    from trunkrs.vision import calibrate

    cal = calibrate(synth.calib_images, vr.BOARD, vr.SQUARE)
    out = synth.root / "calib.json"
    cal.save(out)
    return out

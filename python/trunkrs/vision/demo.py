"""Sample data for the vision workflow: a calibration set, a workspace snapshot and a short tip
video rendered by :mod:`trunkrs.vision.render` (a known camera with lens distortion, an
oblique view, noise and blur), so that ``calibrate``, ``scene``, ``track`` and ``compare`` can
be tried in a minute without a camera. The ground truth is written next to the images."""

from __future__ import annotations

import json
import os
import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trunkrs.limits import MAX_DEMO_FRAMES, check_count
from trunkrs.vision.errors import VisionError


@dataclass(frozen=True)
class DemoData:
    """Paths of the written sample files."""

    folder: Path
    calibration_images: list[Path]
    """Tilted board views, then the board lying in the plane of motion (last)."""
    snapshot: Path
    video: Path
    truth: Path
    readme: Path


def trunkrs_command() -> str:
    """How to call this installation's ``trunkrs`` from the current folder, for commands a
    reader copies: plain ``trunkrs`` when that is this installation's script on ``PATH``, else
    the script as it was started (``.venv/bin/trunkrs`` after ``scripts/setup.sh``), else the
    ``trunkrs`` script next to the running Python (relative to the current folder when it lies
    inside it), else ``PYTHON -m trunkrs.cli``."""
    started = Path(sys.argv[0]) if sys.argv and sys.argv[0] else None
    if started is None or started.name != "trunkrs" or not started.is_file():
        started = None
    script = started or Path(sys.executable).parent / "trunkrs"
    on_path = shutil.which("trunkrs")
    if on_path and script.is_file() and os.path.samefile(on_path, script):
        return "trunkrs"
    if started is not None and str(started) != started.name:
        return shlex.quote(str(started))
    if script.is_file():
        try:
            rel = script.absolute().relative_to(Path.cwd())
            return shlex.quote(str(rel))
        except ValueError:
            return shlex.quote(str(script.absolute()))
    return f"{shlex.quote(sys.executable)} -m trunkrs.cli"


def _commands(d: Path, tool: str) -> str:
    q = shlex.quote(str(d))
    where = (
        ""
        if d.is_absolute()
        else f"\nRun them from the folder `demo-data` ran in ({Path.cwd()}).\n"
    )
    return f"""Sample data written by `trunkrs demo-data` (synthetic camera, known ground truth).

Try, in this order (each takes seconds; board_plane.png sorts last, as calibrate wants):
{where}
  {tool} calibrate {q}/board_*.png --board 9x6 --square 0.03 --out {q}/calib.json
  {tool} scene {q}/snapshot.png --calib {q}/calib.json --out {q}/scene.toml
  {tool} track {q}/tip.avi --calib {q}/calib.json --out {q}/track.csv --plot
  {tool} simulate {q}/scene.toml --out {q}/sim.csv
  {tool} compare {q}/track.csv {q}/sim.csv --scenario {q}/scene.toml --plot {q}/compare.png

The tip in the video follows a made-up path, not a simulation, so `compare` shows the workflow,
not agreement. truth.json holds the true obstacles, target, camera matrix and tip path (world
metres) to check calibrate, scene and track against.
"""


def write_demo_data(
    folder: str | Path, *, frames: int | None = None, seed: int = 1, command: str | None = None
) -> DemoData:
    """Render the sample set into ``folder`` (created if missing). ``frames`` shortens or
    lengthens the video (default: the renderer's 36 frames at 120 fps; 2 to the hard cap of
    :data:`trunkrs.limits.MAX_DEMO_FRAMES`, checked before anything is rendered or created).
    Deterministic for a given ``seed``. ``README.txt`` lists the commands to try next, calling
    ``command`` (default: :func:`trunkrs_command`, this installation's ``trunkrs`` as it can be
    called from here)."""
    import cv2

    from trunkrs.outputs import atomic_path, write_text
    from trunkrs.vision import render as vr

    n = vr.N_FRAMES
    if frames is not None:
        n = check_count("frames", frames, 2, MAX_DEMO_FRAMES, VisionError)
    root = Path(folder)
    if root.exists() and not root.is_dir():
        raise VisionError(f"demo-data folder {root} exists and is not a folder")
    root.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    cam = vr.Camera()
    maps = cam.world_maps()
    scene = vr.Scene()

    def save(name: str, img: np.ndarray) -> Path:
        p = root / name
        with atomic_path(p) as tmp:
            if not cv2.imwrite(str(tmp), img):
                raise VisionError(f"could not write {p}")
        return p

    calib = [
        save(f"board_{k}.png", vr.tilted_board_image(cam, pose, rng))
        for k, pose in enumerate(vr.TILTED_POSES)
    ]
    calib.append(save("board_plane.png", vr.plane_image(cam, maps, rng)))
    background = vr.static_background(cam, maps, scene)
    path = vr.tip_path(n)
    snapshot = save(
        "snapshot.png",
        vr.render_world(cam, maps, scene, tuple(path[0]), rng, background=background),
    )
    video = root / "tip.avi"
    with atomic_path(video) as tmp:
        writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"MJPG"), vr.FPS, (vr.W, vr.H))
        if not writer.isOpened():
            raise VisionError(f"OpenCV cannot write the MJPG video {video}")
        for k in range(n):
            hand = tuple(path[k] + np.array([0.004, -0.006])) if k in vr.HIDDEN else None
            writer.write(
                vr.render_world(
                    cam, maps, scene, tuple(path[k]), rng, hand=hand, background=background
                )
            )
        writer.release()
    truth = root / "truth.json"
    write_text(
        truth,
        json.dumps(
            {
                "board": list(vr.BOARD),
                "square_m": vr.SQUARE,
                "fps": vr.FPS,
                "camera_matrix": cam.K.tolist(),
                "distortion": cam.dist.tolist(),
                "obstacles_m": [list(o) for o in scene.obstacles],
                "target_m": list(scene.target),
                "tip_path_m": path.tolist(),
                "hidden_frames": sorted(k for k in vr.HIDDEN if k < n),
            },
            indent=2,
        )
        + "\n",
    )
    readme = root / "README.txt"
    write_text(readme, _commands(root, command or trunkrs_command()))
    return DemoData(root, calib, snapshot, video, truth, readme)

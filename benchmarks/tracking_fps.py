"""Tip-tracking speed (frames per second) on 1024×768 video, pinned to one CPU core.

Renders a synthetic workspace video with the test renderer (``trunkrs.vision.render``: known
camera with distortion and an oblique pose, board, markers, arm, noise, blur, lighting gradient,
occluded frames), calibrates from rendered board views, and then measures in the same run:

* ``tracker``  — trunkrs' tracker (prediction window, coarse search on a 4× downscaled frame
  only when needed) on frames already decoded in memory;
* ``naive``    — the straightforward approach on the same frames: full-frame HSV conversion,
  threshold, connected components, largest blob;
* ``decode``   — reading the video file with OpenCV alone (no tracking);
* ``track_video`` — the full pipeline from the file (decode + track + world mapping),

the last two for an MJPG file and for an uncompressed (I420) one, as high-speed cameras export.

It also reports the tip's RMS error against the ground truth, so speed is never bought with
accuracy. Usage::

    python benchmarks/tracking_fps.py [--frames 240] [--repeats 5] [--no-pin]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from trunkrs.vision import DEFAULT_MARKERS, calibrate, track_video  # noqa: E402
from trunkrs.vision import render as vr  # noqa: E402
from trunkrs.vision.frame_search import TipTracker  # noqa: E402
from trunkrs.vision.markers import marker_mask  # noqa: E402


def naive_locate(frame: np.ndarray, spec) -> tuple[float, float] | None:
    """Full-frame segmentation of every frame: the baseline."""
    mask = marker_mask(frame, spec)
    n, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        return None
    i = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[i, cv2.CC_STAT_AREA] < spec.min_area_px:
        return None
    return float(cents[i][0]), float(cents[i][1])


def best_of(fn, repeats: int) -> float:
    """Smallest wall time of ``repeats`` runs of ``fn`` (seconds)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=240, help="frames to render (default 240)")
    ap.add_argument("--repeats", type=int, default=5, help="timing repeats, best kept")
    ap.add_argument("--no-pin", action="store_true", help="do not pin to one CPU core")
    args = ap.parse_args()

    cv2.setNumThreads(1)
    if not args.no_pin and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    rng = np.random.default_rng(1)
    cam = vr.Camera()
    maps = cam.world_maps()
    scene = vr.Scene()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        print(f"rendering {args.frames} frames of {vr.W}x{vr.H} ...", file=sys.stderr)
        imgs = [vr.tilted_board_image(cam, p, rng) for p in vr.TILTED_POSES]
        imgs.append(vr.plane_image(cam, maps, rng))
        cal = calibrate(imgs, vr.BOARD, vr.SQUARE)
        bg = vr.static_background(cam, maps, scene)
        path = vr.tip_path(args.frames, rest=10)
        hidden = set(range(args.frames // 3, args.frames // 3 + 8))
        video = d / "bench.avi"
        raw = d / "bench_i420.avi"
        w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 120.0, (vr.W, vr.H))
        wr = cv2.VideoWriter(str(raw), cv2.VideoWriter_fourcc(*"I420"), 120.0, (vr.W, vr.H))
        for k in range(args.frames):
            hand = tuple(path[k]) if k in hidden else None
            f = vr.render_world(cam, maps, scene, tuple(path[k]), rng, hand=hand, background=bg)
            w.write(f)
            wr.write(f)
        w.release()
        wr.release()

        cap = cv2.VideoCapture(str(video))
        frames = []
        while True:
            ok, f = cap.read()
            if not ok:
                break
            frames.append(f)
        cap.release()
        n = len(frames)
        spec = DEFAULT_MARKERS["tip"]

        def run_tracker():
            tr = TipTracker(spec)
            for f in frames:
                tr.locate(f)

        def run_naive():
            for f in frames:
                naive_locate(f, spec)

        def run_decode(p: Path) -> None:
            c = cv2.VideoCapture(str(p))
            while c.grab():
                c.retrieve()
            c.release()

        result = {}

        def run_full(p: Path) -> None:
            result[p] = track_video(p, cal, progress=False)

        t_tracker = best_of(run_tracker, args.repeats)
        t_naive = best_of(run_naive, args.repeats)
        t_decode = best_of(lambda: run_decode(video), args.repeats)
        t_full = best_of(lambda: run_full(video), args.repeats)
        t_decode_raw = best_of(lambda: run_decode(raw), args.repeats)
        t_full_raw = best_of(lambda: run_full(raw), args.repeats)

        accuracy = []
        for p in (video, raw):
            traj = result[p]
            ok = traj.valid
            err = np.hypot(*(traj.xy_m[ok] - path[ok]).T)
            missing = set(np.nonzero(~ok)[0].tolist())
            accuracy.append((p.name, err, missing == hidden))

    pin = "1 core (pinned)" if not args.no_pin else "unpinned"
    print(f"\n{n} frames {vr.W}x{vr.H}, OpenCV {cv2.__version__}, cv2 threads 1, {pin}")
    print(f"{'stage':<34}{'frames/s':>10}{'ms/frame':>10}")
    rows = [
        ("tracker (decoded frames)", t_tracker),
        ("naive full-frame (decoded frames)", t_naive),
        ("MJPG decode only", t_decode),
        ("track_video on MJPG (end to end)", t_full),
        ("I420 decode only", t_decode_raw),
        ("track_video on I420 (end to end)", t_full_raw),
    ]
    for name, t in rows:
        print(f"{name:<34}{n / t:>10.0f}{1e3 * t / n:>10.3f}")
    print(f"tracker speed-up over naive: {t_naive / t_tracker:.1f}x")
    for name, err, same in accuracy:
        print(
            f"{name}: tip RMS error {1e3 * np.sqrt(np.mean(err**2)):.3f} mm "
            f"(max {1e3 * err.max():.3f} mm); hidden frames reported missing: {same}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Tracking the tip (end-effector) marker through a video into world metres."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import cv2
import numpy as np

from trunkrs.progress import Progress
from trunkrs.vision.calibration import Calibration
from trunkrs.vision.errors import TrackingError
from trunkrs.vision.frame_search import TipTracker
from trunkrs.vision.markers import MarkerConfig, as_config

CSV_COLUMNS = ("frame", "time_s", "x_m", "y_m", "u_px", "v_px", "area_px", "status")
STATUSES = ("ok", "missing", "gated")


@dataclass
class TipTrajectory:
    """The tracked tip, one row per video frame.

    Attributes:
        frame: frame index (0-based).
        time_s: time of each frame in seconds.
        x_m, y_m: world position in metres; NaN when the marker is missing or gated.
        u_px, v_px: centroid in the (distorted) image, pixels; NaN when missing.
        area_px: blob area in pixels (0 when missing) — a sudden drop hints at partial occlusion.
        status: ``"ok"``, ``"missing"`` (not found) or ``"gated"`` (found, rejected as a jump).
        fps: frame rate used for ``time_s`` (frames per second).
        first_frame: the first decoded frame (BGR), kept for plotting; not saved to CSV.
    """

    frame: np.ndarray
    time_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    u_px: np.ndarray
    v_px: np.ndarray
    area_px: np.ndarray
    status: np.ndarray
    fps: float = math.nan
    first_frame: np.ndarray | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return int(self.frame.size)

    @property
    def xy_m(self) -> np.ndarray:
        """World positions (N×2, metres), NaN rows where the tip is missing or gated."""
        return np.column_stack([self.x_m, self.y_m])

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask of frames with an accepted detection."""
        return self.status == "ok"

    def to_csv(self, path: str | Path) -> None:
        """Write the trajectory as CSV (header row; ``nan`` where missing), atomically."""
        from trunkrs.outputs import atomic_path

        with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_COLUMNS)
            for i in range(len(self)):
                w.writerow(
                    [
                        int(self.frame[i]),
                        f"{self.time_s[i]:.9g}",
                        f"{self.x_m[i]:.9g}",
                        f"{self.y_m[i]:.9g}",
                        f"{self.u_px[i]:.6f}",
                        f"{self.v_px[i]:.6f}",
                        f"{self.area_px[i]:.1f}",
                        self.status[i],
                    ]
                )

    @classmethod
    def from_csv(cls, path: str | Path) -> TipTrajectory:
        """Read a CSV written by :meth:`to_csv`."""
        from trunkrs.outputs import read_text_input
        from trunkrs.vision.paths import require_file

        p = require_file(path, "trajectory file", TrackingError)
        text = read_text_input(p, "trajectory file", TrackingError)
        rows = list(csv.reader(io.StringIO(text, newline="")))
        if not rows or tuple(rows[0]) != CSV_COLUMNS:
            found = ",".join(rows[0]) if rows else "(empty file)"
            raise TrackingError(
                f"{p} is not a trunkrs tip trajectory: header {found[:200]!r}, expected "
                f"{','.join(CSV_COLUMNS)!r}"
            )
        body = rows[1:]
        if not body:
            raise TrackingError(f"{p} has a header but no data rows (an empty track)")
        for i, r in enumerate(body):
            if len(r) != len(CSV_COLUMNS):
                raise TrackingError(
                    f"{p}, line {i + 2}: {len(r)} fields, expected {len(CSV_COLUMNS)}"
                )
        col = {name: [r[i] for r in body] for i, name in enumerate(CSV_COLUMNS)}

        def f(k: str) -> np.ndarray:
            try:
                return np.array(col[k], dtype=np.float64)
            except ValueError as exc:
                raise TrackingError(f"{p}: column {k!r} holds a non-number ({exc})") from None

        t = f("time_s")
        dt = np.diff(t[np.isfinite(t)])
        return cls(
            frame=f("frame").astype(np.int64),
            time_s=t,
            x_m=f("x_m"),
            y_m=f("y_m"),
            u_px=f("u_px"),
            v_px=f("v_px"),
            area_px=f("area_px"),
            status=np.array(col["status"], dtype=object),
            fps=float(1.0 / np.median(dt)) if dt.size else math.nan,
        )


def _open(path: str | Path) -> cv2.VideoCapture:
    from trunkrs.vision.paths import require_file

    p = require_file(path, "video", TrackingError)
    cap = cv2.VideoCapture(str(p))
    if not cap.isOpened():
        raise TrackingError(f"video {p} could not be opened by OpenCV")
    return cap


def _frame_rate(
    cap: cv2.VideoCapture, path: str | Path, fps: float | None, time_source: str
) -> float:
    """The frame rate used (Hz): ``fps`` if given, else the container's (needed when the times
    come from the frame rate)."""
    fps_used = float(fps) if fps is not None else float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
    if time_source == "fps" and not (fps_used > 0 and math.isfinite(fps_used)):
        raise TrackingError(f"video {path} has no frame rate in its container; pass fps (--fps)")
    return fps_used


@dataclass
class _JumpGate:
    """Refuses a detection farther (m) from the last accepted one than
    ``max_speed_m_s · Δt + slack_m``."""

    calib: Calibration
    max_speed_m_s: float
    slack_m: float
    last_ok: tuple[float, float, float] | None = None  # (t, x, y) of the last accepted one

    def passes(self, t: float, u_px: float, v_px: float) -> bool:
        """Whether the detection at pixel ``(u_px, v_px)`` at time ``t`` (s) is accepted."""
        x, y = self.calib.pixel_to_world(np.array([[u_px, v_px]]))[0]
        if self.last_ok is not None:
            limit = self.max_speed_m_s * abs(t - self.last_ok[0]) + self.slack_m
            if math.hypot(x - self.last_ok[1], y - self.last_ok[2]) > limit:
                return False
        self.last_ok = (t, x, y)
        return True


@dataclass
class _Frames:
    """Per-frame columns of a tracked video: index, time (s), pixel position, blob area (px)
    and status; and the first frame."""

    frames: list[int] = field(default_factory=list)
    times: list[float] = field(default_factory=list)
    us: list[float] = field(default_factory=list)
    vs: list[float] = field(default_factory=list)
    areas: list[float] = field(default_factory=list)
    status: list[str] = field(default_factory=list)
    first: np.ndarray | None = None


def _read_frames(
    cap: cv2.VideoCapture,
    path: str | Path,
    calib: Calibration,
    tracker: TipTracker,
    fps_used: float,
    time_source: str,
    gate: _JumpGate | None,
    max_frames: int | None,
    bar: Progress,
) -> _Frames:
    """Decode and track every frame (up to ``max_frames``); the first must have the
    calibration's size."""
    out = _Frames()
    i = 0
    buf = None  # decoding into the same buffer avoids a fresh 2.4 MB allocation per frame
    while max_frames is None or i < max_frames:
        ok, frame = cap.read(buf) if buf is not None else cap.read()
        if not ok:
            break
        buf = frame
        if out.first is None:
            out.first = frame.copy()
            if (frame.shape[1], frame.shape[0]) != tuple(calib.image_size):
                raise TrackingError(
                    f"video {path} is {frame.shape[1]}x{frame.shape[0]} but the calibration "
                    f"is for {calib.image_size[0]}x{calib.image_size[1]} images"
                )
        t = i / fps_used if time_source == "fps" else cap.get(cv2.CAP_PROP_POS_MSEC) / 1e3
        blob = tracker.locate(frame)
        out.frames.append(i)
        out.times.append(t)
        if blob is None:
            out.us.append(math.nan)
            out.vs.append(math.nan)
            out.areas.append(0.0)
            out.status.append("missing")
        else:
            out.us.append(blob.u_px)
            out.vs.append(blob.v_px)
            out.areas.append(blob.area_px)
            if gate is None or gate.passes(t, blob.u_px, blob.v_px):
                out.status.append("ok")
            else:
                out.status.append("gated")
                tracker.reject()
        i += 1
        bar.update(i)
    return out


def track_video(
    path: str | Path,
    calib: Calibration,
    *,
    markers: MarkerConfig | None = None,
    role: str = "tip",
    fps: float | None = None,
    time_source: Literal["fps", "container"] = "fps",
    max_speed_m_s: float | None = None,
    gate_slack_m: float = 0.005,
    max_frames: int | None = None,
    search_scale: int = 4,
    progress: bool | None = None,
) -> TipTrajectory:
    """Track the tip marker through a video file.

    Args:
        path: the video (any container/codec OpenCV's FFmpeg backend reads).
        calib: the camera/plane calibration; its image size must match the video.
        markers: marker configuration; ``role`` selects the tracked marker (default ``"tip"``).
        fps: frame rate in frames per second. Defaults to the container's value. Pass the
            recording rate when the file's playback rate differs (e.g. a 120 Hz high-speed
            recording saved at 30 fps).
        time_source: ``"fps"`` → ``time_s = frame / fps``; ``"container"`` → the decoder's
            presentation timestamps (for variable-rate files).
        max_speed_m_s: if given, gate implausible jumps: a detection farther from the last
            accepted one than ``max_speed_m_s · Δt + gate_slack_m`` (metres) is marked
            ``"gated"`` and set to NaN.
        gate_slack_m: constant allowance of the gate in metres.
        max_frames: stop after this many frames.
        search_scale: downscaling factor of the whole-frame search.
        progress: show progress on stderr — a bar on a terminal, a line every few seconds
            otherwise (default ``None``: shown); ``False`` silences it.

    Returns:
        The trajectory; frames without an accepted detection have NaN ``x_m``/``y_m``.

    Raises:
        TrackingError: the video is missing/unreadable, or its size differs from the calibration.
    """
    if time_source not in ("fps", "container"):
        raise TrackingError(f"time_source must be 'fps' or 'container', got {time_source!r}")
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        raise TrackingError(f"invalid value for `fps`: {fps} (must be a frame rate > 0, in Hz)")
    cap = _open(path)
    try:
        fps_used = _frame_rate(cap, path, fps, time_source)
        n_hint = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        if max_frames is not None:
            n_hint = min(n_hint, max_frames) if n_hint > 0 else max_frames
        spec = as_config(markers)[role]
        tracker = TipTracker(spec, search_scale=search_scale)
        gate = None if max_speed_m_s is None else _JumpGate(calib, max_speed_m_s, gate_slack_m)
        bar = Progress("tracking", n_hint or None, "frame", quiet=progress is False)
        got = _read_frames(cap, path, calib, tracker, fps_used, time_source, gate, max_frames, bar)
        bar.close()
    finally:
        cap.release()
    if got.first is None:
        raise TrackingError(f"video {path} contains no decodable frames")
    uv = np.column_stack([got.us, got.vs])
    xy = calib.pixel_to_world(uv)  # one vectorised undistortion for the whole video
    st = np.array(got.status, dtype=object)
    xy[st != "ok"] = np.nan
    return TipTrajectory(
        frame=np.array(got.frames, dtype=np.int64),
        time_s=np.array(got.times, dtype=np.float64),
        x_m=xy[:, 0],
        y_m=xy[:, 1],
        u_px=uv[:, 0],
        v_px=uv[:, 1],
        area_px=np.array(got.areas),
        status=st,
        fps=fps_used,
        first_frame=got.first,
    )

"""The camera behind a small interface, over OpenCV's ``VideoCapture``.

A camera is a device index (``0``, ``1``: a webcam or a frame grabber with an OpenCV backend) or a
video file (replayed as if it were a camera: a snapshot is its first frame, a recording copies its
frames). :func:`open_camera` opens it and reads one frame at once, so an unreadable camera fails
before anything else happens; :class:`Recorder` writes frames to a video file in a thread while
the motor runs."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from trunkrs.vision.errors import CameraError

FOURCC = "MJPG"
"""Codec of recorded videos (Motion JPEG in AVI: written and read by every OpenCV build)."""


class Camera(Protocol):
    """What the pipeline needs from a camera."""

    name: str
    fps: float
    """Frame rate the source reports, Hz (0 if unknown)."""

    def read(self) -> np.ndarray | None:
        """The next frame (BGR uint8), or ``None`` at the end of a file or on a read error."""
        ...

    def close(self) -> None:
        """Release the device."""
        ...


def parse_camera(text: str) -> int | str:
    """``"0"`` → device index 0; anything else is a file path."""
    return int(text) if text.strip().isdigit() else text


class VideoCaptureCamera:
    """A camera read through ``cv2.VideoCapture``; the first frame is read on opening."""

    def __init__(self, source: int | str) -> None:
        self.name = f"device {source}" if isinstance(source, int) else str(source)
        if isinstance(source, str) and not Path(source).is_file():
            raise CameraError(f"camera {source!r}: no such device index or video file")
        cap = cv2.VideoCapture(source)
        if not cap.isOpened():
            raise CameraError(f"camera {self.name!r} could not be opened by OpenCV")
        ok, frame = cap.read()
        if not ok or frame is None:
            cap.release()
            raise CameraError(f"camera {self.name!r} opened but delivered no frame")
        self._cap = cap
        self._first: np.ndarray | None = frame
        self.fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.size = (frame.shape[1], frame.shape[0])

    def read(self) -> np.ndarray | None:
        """The next frame, the one read on opening first."""
        if self._first is not None:
            frame, self._first = self._first, None
            return frame
        ok, frame = self._cap.read()
        return frame if ok else None

    def close(self) -> None:
        """Release the capture."""
        self._cap.release()

    def __enter__(self) -> VideoCaptureCamera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_camera(text_or_source: int | str) -> VideoCaptureCamera:
    """Open a camera from a device index or a file path (string ``"0"`` is device 0)."""
    src = parse_camera(text_or_source) if isinstance(text_or_source, str) else text_or_source
    return VideoCaptureCamera(src)


class VideoFileWriter:
    """Frames → an MJPG AVI at a given frame rate; raises :class:`CameraError` if OpenCV cannot
    write the file."""

    def __init__(self, path: str | Path, fps: float, size: tuple[int, int]) -> None:
        self.path = Path(path)
        self._w = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*FOURCC), fps, size)
        if not self._w.isOpened():
            raise CameraError(f"cannot write video {str(self.path)!r}")
        self.frames = 0

    def write(self, frame: np.ndarray) -> None:
        """Append one BGR frame."""
        self._w.write(frame)
        self.frames += 1

    def close(self) -> None:
        """Finish the file."""
        self._w.release()


class Recorder:
    """Copy frames from a camera to a video file in a background thread until :meth:`stop` (or
    the end of a file source). ``fps`` is written into the file (the camera's own rate if 0)."""

    def __init__(self, camera: Camera, path: str | Path, fps: float, size: tuple[int, int]):
        self.camera = camera
        self.writer = VideoFileWriter(path, fps, size)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="camera-recorder", daemon=True)
        self.error: BaseException | None = None

    def start(self) -> Recorder:
        """Start recording."""
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                frame = self.camera.read()
                if frame is None:
                    break
                self.writer.write(frame)
        except BaseException as exc:  # reported by stop()
            self.error = exc

    def stop(self) -> int:
        """Stop, finish the file and return the number of frames written."""
        self._stop.set()
        self._thread.join()
        self.writer.close()
        if self.error is not None:
            raise CameraError(f"recording failed: {self.error}") from self.error
        return self.writer.frames


__all__ = [
    "FOURCC",
    "Camera",
    "Recorder",
    "VideoCaptureCamera",
    "VideoFileWriter",
    "open_camera",
    "parse_camera",
]

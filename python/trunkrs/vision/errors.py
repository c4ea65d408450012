"""Errors raised by :mod:`trunkrs.vision`; all derive from :class:`trunkrs.errors.VisionError`."""

from __future__ import annotations

from trunkrs.errors import VisionError


class CalibrationError(VisionError):
    """A calibration could not be computed, is too inaccurate, or a calibration file is invalid."""


class MarkerError(VisionError):
    """A marker configuration is invalid, or a required marker was not found in an image."""


class TrackingError(VisionError):
    """A video could not be opened or read."""


class CameraError(VisionError):
    """The camera (a device index or a video file) cannot be opened, read or recorded."""


class SceneError(VisionError):
    """A scene could not be extracted from a snapshot (e.g. the target marker is missing)."""


__all__ = [
    "CalibrationError",
    "CameraError",
    "MarkerError",
    "SceneError",
    "TrackingError",
    "VisionError",
]

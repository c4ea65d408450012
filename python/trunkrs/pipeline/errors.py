"""Errors of the pick-up pipeline; all are :class:`trunkrs.errors.TrunkrsError` (exit code 2)."""

from __future__ import annotations

from trunkrs.errors import TrunkrsError
from trunkrs.vision.errors import CameraError  # the camera is vision's; named here as before


class PipelineError(TrunkrsError):
    """A pipeline step cannot run: a missing or invalid input, artefact or setting. The message
    names the file or setting and the value."""


class IdentificationError(PipelineError):
    """Model identification cannot run (bad parameter names, no overlap with the track, ...)."""


__all__ = ["CameraError", "IdentificationError", "PipelineError"]

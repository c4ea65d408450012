"""The one exception hierarchy of trunkrs. Errors raised by the compiled core arrive as these
classes (never as a PanicException); pure-Python parts (hardware, vision) subclass them too."""

from __future__ import annotations


class TrunkrsError(Exception):
    """Base class of every error trunkrs raises on purpose."""


class ScenarioError(TrunkrsError, ValueError):
    """A scenario file or argument is invalid; the message names the key and the value."""


class SolverError(TrunkrsError, RuntimeError):
    """The integrator could not finish (step budget, step-size underflow, divergence)."""


class ChatteringError(SolverError):
    """A contact switched on and off too often in too short a time (Zeno-like chattering)."""


class PlanError(TrunkrsError):
    """The planner could not run with the given settings."""


class InterruptedRun(TrunkrsError, KeyboardInterrupt):
    """A long computation was interrupted by the user (Ctrl-C)."""


class HardwareError(TrunkrsError):
    """Base class of motor-drive errors (see ``trunkrs.hardware``)."""


class VisionError(TrunkrsError):
    """Base class of calibration and tracking errors (see ``trunkrs.vision``)."""

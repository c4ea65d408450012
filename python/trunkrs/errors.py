"""The one exception hierarchy of trunkrs. Errors raised by the compiled core arrive as these
classes (never as a PanicException); pure-Python parts (hardware, vision) subclass them too."""

from __future__ import annotations


class TrunkrsError(Exception):
    """Base class of every error trunkrs raises on purpose."""

    exit_status: int | None = None
    """The exit status of a command this error ends, when the class fixes it (otherwise
    :func:`exit_code` derives it from the class)."""


class ScenarioError(TrunkrsError, ValueError):
    """A scenario file or argument is invalid; the message names the key and the value."""


class SolverError(TrunkrsError, RuntimeError):
    """The integrator could not finish (step budget, step-size underflow, divergence)."""


class ChatteringError(SolverError):
    """A contact switched on and off too often in too short a time (Zeno-like chattering)."""


class PlanError(TrunkrsError):
    """The planner could not run with the given settings."""


class InterruptedRun(TrunkrsError, KeyboardInterrupt):
    """A long computation was interrupted by the user (Ctrl-C). ``result`` holds what was
    finished: the trajectory so far, the batch with ``None`` for unfinished items, the partial
    cost map, or the best plan of the completed generations."""

    result: object = None


class OutputPathError(TrunkrsError, ValueError):
    """An output path cannot be written (checked before any work starts)."""


class HardwareError(TrunkrsError):
    """Base class of motor-drive errors (see ``trunkrs.hardware``)."""


class VisionError(TrunkrsError):
    """Base class of calibration and tracking errors (see ``trunkrs.vision``)."""


#: Exit statuses of both command-line tools, ``trunkrs`` and ``trunk-plan`` (docs/cli.md).
EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_INVALID_INPUT = 2
EXIT_SOLVER_FAILURE = 3
EXIT_HARDWARE_FAILURE = 4
EXIT_INTERRUPTED = 130


def exit_code(exc: BaseException) -> int:
    """The exit status for an exception that ended a command."""
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED
    if isinstance(exc, SolverError):
        return EXIT_SOLVER_FAILURE
    if isinstance(exc, TrunkrsError) and exc.exit_status is not None:
        return exc.exit_status
    if isinstance(exc, HardwareError):
        # Bad motor files and profiles are input (ValueError); faults and time-outs are not.
        return EXIT_INVALID_INPUT if isinstance(exc, ValueError) else EXIT_HARDWARE_FAILURE
    if isinstance(exc, TrunkrsError):
        return EXIT_INVALID_INPUT
    return EXIT_INTERNAL

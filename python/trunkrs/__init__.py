"""trunkrs: simulate, plan and run flexible underactuated multilink ("elephant-trunk") manipulators
in environments with circular obstacles. The numerics live in the compiled core ``trunkrs._core``;
this package adds typed wrappers, analysis, plots, the motor drive and camera tracking."""

from __future__ import annotations

from trunkrs.errors import (
    ChatteringError,
    HardwareError,
    InterruptedRun,
    PlanError,
    ScenarioError,
    SolverError,
    TrunkrsError,
    VisionError,
)

__version__ = "0.1.0"

__all__ = [
    "ChatteringError",
    "HardwareError",
    "InterruptedRun",
    "PlanError",
    "ScenarioError",
    "SolverError",
    "TrunkrsError",
    "VisionError",
    "__version__",
]

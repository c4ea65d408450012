"""trunkrs: simulate, plan and run flexible underactuated multilink ("elephant-trunk") manipulators
in environments with circular obstacles. The numerics live in the compiled core ``trunkrs._core``;
this package adds typed wrappers, analysis, plots, the motor drive and camera tracking."""

from __future__ import annotations

# First: a Ctrl-C while the command line tool starts up is an exit 130, not a traceback.
from trunkrs import _cli_start  # noqa: F401  (isort: skip)

from typing import Any  # noqa: E402

from trunkrs.errors import (
    ChatteringError,
    HardwareError,
    InterruptedRun,
    OutputPathError,
    PlanError,
    ScenarioError,
    SolverError,
    TrunkrsError,
    VisionError,
)
from trunkrs.simulation import (
    Scenario,
    closest_approach,
    joint_positions,
    load_scenario,
    simulate,
    simulate_batch,
)
from trunkrs.trajectory import ContactEvent, Trajectory

__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    # The planner is imported on first use: it pulls in tqdm and the GA bindings.
    if name in ("plan", "plan_obstacles", "PlanResult", "PlanProblem", "cost_map"):
        from trunkrs.planner import api as planning

        return getattr(planning, name)
    raise AttributeError(f"module 'trunkrs' has no attribute {name!r}")


__all__ = [
    "ChatteringError",
    "ContactEvent",
    "HardwareError",
    "InterruptedRun",
    "OutputPathError",
    "PlanError",
    "Scenario",
    "ScenarioError",
    "SolverError",
    "Trajectory",
    "TrunkrsError",
    "VisionError",
    "__version__",
    "closest_approach",
    "joint_positions",
    "load_scenario",
    "simulate",
    "simulate_batch",
]

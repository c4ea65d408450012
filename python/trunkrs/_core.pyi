"""Type stubs of the compiled core ``trunkrs._core`` (Rust, PyO3)."""

from collections.abc import Callable
from typing import Any, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Scenario",
    "simulate",
    "simulate_batch",
    "core_version",
    "batch_wall_time",
    "trajectory_csv",
    "plan",
    "plan_obstacles",
    "cost_map",
    "PlanProblem",
    "joint_positions",
    "toml_dumps",
    "closest_approach",
]

@final
class Scenario:
    """A validated simulation scenario (TOML schema: docs/scenario.md)."""

    @staticmethod
    def from_toml(text: str, source_name: str = "<string>") -> Scenario: ...
    @staticmethod
    def from_path(path: str | Any) -> Scenario: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    @staticmethod
    def from_dict(doc: dict[str, Any], source_name: str = "<dict>") -> Scenario: ...
    def to_json(self) -> str: ...
    def replace(
        self,
        *,
        torque: float | None = None,
        angle: float | None = None,
        obstacles: npt.NDArray[np.float64] | None = None,
        duration: float | None = None,
        output_dt: float | None = None,
        rtol: float | None = None,
        atol: float | None = None,
        target: tuple[float, float] | None = None,
        velocity: tuple[float, float] | None = None,
        orientation: tuple[float, float] | None = None,
        window: tuple[float, float] | None = None,
        direction_weight: float | None = None,
        contact_model: str | None = None,
        **keys: Any,
    ) -> Scenario: ...
    @property
    def n_links(self) -> int: ...
    @property
    def link_lengths(self) -> npt.NDArray[np.float64]: ...
    @property
    def link_masses(self) -> npt.NDArray[np.float64]: ...
    @property
    def thickness(self) -> float: ...
    @property
    def chain(self) -> dict[str, Any]: ...
    @property
    def obstacles(self) -> npt.NDArray[np.float64]: ...
    @property
    def torque(self) -> dict[str, Any]: ...
    @property
    def start_angles(self) -> npt.NDArray[np.float64]: ...
    @property
    def start_rates(self) -> npt.NDArray[np.float64]: ...
    @property
    def sim(self) -> dict[str, Any]: ...
    @property
    def contact(self) -> dict[str, Any]: ...
    @property
    def target(self) -> dict[str, Any] | None: ...
    @property
    def plan(self) -> dict[str, Any]: ...
    @property
    def obstacle_roles(self) -> list[dict[str, bool]]: ...

def simulate(
    scenario: Scenario,
    torque: float | None = None,
    angle: float | None = None,
    obstacles: npt.NDArray[np.float64] | None = None,
) -> dict[str, Any]: ...
def simulate_batch(
    scenario: Scenario,
    torques: list[float] | None = None,
    angles: list[float] | None = None,
    obstacle_layouts: list[npt.NDArray[np.float64]] | None = None,
    threads: int | None = None,
    raise_on_error: bool = True,
    progress: Callable[[int], object] | None = None,
    max_items: int | None = None,
) -> list[dict[str, Any] | Exception]: ...
def core_version() -> str: ...
def trajectory_csv(
    t: npt.NDArray[np.float64],
    theta: npt.NDArray[np.float64],
    omega: npt.NDArray[np.float64],
    tip: npt.NDArray[np.float64],
    n_contacts: npt.NDArray[np.int64],
) -> str: ...
def batch_wall_time(
    scenario: Scenario, torques: list[float], angles: list[float], threads: int | None = None
) -> float: ...
def plan(
    scenario: Scenario,
    threads: int | None = None,
    progress: Callable[[dict[str, Any]], object] | None = None,
    seed: int | None = None,
    generations: int | None = None,
    population: int | None = None,
    stall_generations: int | None = None,
    direction_weight: float | None = None,
    target_cost: float | None = None,
    max_evaluations: int | None = None,
    plan_rtol: float | None = None,
    plan_atol: float | None = None,
    plan_contact_model: str | None = None,
    screen: bool | None = None,
    goal: float | None = None,
    evaluator: Callable[[list[list[float]]], tuple[list[float], list[float], list[str | None]]]
    | None = None,
) -> dict[str, Any]: ...
def plan_obstacles(
    scenario: Scenario,
    threads: int | None = None,
    progress: Callable[[dict[str, Any]], object] | None = None,
    seed: int | None = None,
    generations: int | None = None,
    population: int | None = None,
    stall_generations: int | None = None,
    direction_weight: float | None = None,
    target_cost: float | None = None,
    max_evaluations: int | None = None,
    plan_rtol: float | None = None,
    plan_atol: float | None = None,
    plan_contact_model: str | None = None,
    screen: bool | None = None,
    goal: float | None = None,
    evaluator: Callable[[list[list[float]]], tuple[list[float], list[float], list[str | None]]]
    | None = None,
) -> dict[str, Any]: ...
def cost_map(
    scenario: Scenario,
    angles: list[float],
    torques: list[float],
    threads: int | None = None,
    progress: Callable[[int], object] | None = None,
    max_points: int | None = None,
) -> dict[str, Any]: ...

@final
class PlanProblem:
    """The planner's cost of one scenario as a vectorised, GIL-free function (docs/planner.md,
    "Other optimizers")."""

    def __new__(
        cls,
        scenario: Scenario,
        kind: str = "torque_angle",
        direction_weight: float | None = None,
        plan_rtol: float | None = None,
        plan_atol: float | None = None,
        plan_contact_model: str | None = None,
        screen: bool | None = None,
    ) -> PlanProblem: ...
    @property
    def kind(self) -> str: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def dim(self) -> int: ...
    @property
    def lower(self) -> npt.NDArray[np.float64]: ...
    @property
    def upper(self) -> npt.NDArray[np.float64]: ...
    @property
    def bounds(self) -> list[tuple[float, float]]: ...
    @property
    def screening(self) -> dict[str, Any]: ...
    def repair(self, x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def violation(self, x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def cost(
        self,
        x: npt.NDArray[np.float64],
        threads: int | None = None,
        repair: bool = True,
        verified: bool = False,
    ) -> npt.NDArray[np.float64]: ...
    def evaluate(
        self,
        x: npt.NDArray[np.float64],
        threads: int | None = None,
        repair: bool = True,
        verified: bool = False,
    ) -> dict[str, Any]: ...
    def ga_scores(
        self, x: npt.NDArray[np.float64], threads: int | None = None
    ) -> tuple[list[float], list[float], list[str | None]]: ...

def joint_positions(
    lengths: npt.NDArray[np.float64], theta: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]: ...
def closest_approach(
    t: npt.NDArray[np.float64],
    tip: npt.NDArray[np.float64],
    target: tuple[float, float],
    window: tuple[float, float] | None = None,
) -> dict[str, Any] | None: ...
def toml_dumps(doc: dict[str, Any]) -> str: ...

"""Type stubs of the compiled core ``trunkrs._core`` (Rust, PyO3)."""

from typing import Any

import numpy as np
import numpy.typing as npt

class Scenario:
    """A validated simulation scenario (TOML schema: design notes §2)."""

    @staticmethod
    def from_toml(text: str, source_name: str = "<string>") -> Scenario: ...
    @staticmethod
    def from_path(path: str | Any) -> Scenario: ...
    def to_toml(self) -> str: ...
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
    ) -> Scenario: ...
    @property
    def n_links(self) -> int: ...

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
def plan(scenario: Scenario, *args: Any, **kwargs: Any) -> dict[str, Any]: ...
def plan_obstacles(scenario: Scenario, *args: Any, **kwargs: Any) -> dict[str, Any]: ...
def cost_map(scenario: Scenario, *args: Any, **kwargs: Any) -> Any: ...

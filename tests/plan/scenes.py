"""The small planning scene the planner tests share: 3 links, one obstacle, 0.2 s."""

from __future__ import annotations

from pathlib import Path

from trunkrs import _core

_SMALL = """
[chain]
links = 3
length = 0.3
mass = 0.01
damping = 2e-3
[start]
angle = 0.3
[torque]
value = 0.03
[[obstacle]]
x = -0.05
y = 0.15
radius = 0.03
[sim]
duration = 0.2
[target]
x = {tx}
y = {ty}
[plan]
population = {pop}
generations = {gens}
torque_bounds = [-0.05, 0.05]
angle_bounds = [-1.0, 2.0]
min_abs_torque = 0.01
{defaults}{extra}
"""


def small_plan_toml(
    tx: float = 0.0, ty: float = 0.2, pop: int = 10, gens: int = 3, extra: str = ""
) -> str:
    """The scene's TOML with target (tx, ty) m, GA population and generations, and extra
    ``[plan]`` lines."""
    # The tests written for the paper's setting keep it: no default screening and no
    # good-enough stop, unless ``extra`` sets them.
    defaults = "".join(
        f"{k} = {v}\n" for k, v in (("screen", "false"), ("goal", "0.0")) if f"{k} =" not in extra
    )
    return _SMALL.format(tx=tx, ty=ty, pop=pop, gens=gens, extra=extra, defaults=defaults)


def small_plan_scenario(extra: str = "") -> _core.Scenario:
    """The scene as a core scenario, with extra ``[plan]`` lines."""
    return _core.Scenario.from_toml(small_plan_toml(extra=extra), "small.toml")


def write_small_plan(tmp_path: Path, extra: str = "", name: str = "small.toml") -> Path:
    """Write the scene's TOML (with extra ``[plan]`` lines) to ``tmp_path / name``."""
    path = tmp_path / name
    path.write_text(small_plan_toml(extra=extra))
    return path

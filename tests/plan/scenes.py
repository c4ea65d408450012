"""The small planning scene the planner tests share (``tests/scenes/plan_small.toml``, which the
Rust planner tests read too): 3 links, one obstacle, 0.2 s."""

from __future__ import annotations

from pathlib import Path

from trunkrs import _core

# Shared with the Rust planner tests; it ends inside [plan].
_SMALL = (Path(__file__).resolve().parent.parent / "scenes" / "plan_small.toml").read_text()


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
    return (
        f"{_SMALL}population = {pop}\ngenerations = {gens}\n{defaults}{extra}\n"
        f"[target]\nx = {tx}\ny = {ty}\n"
    )


def small_plan_scenario(extra: str = "") -> _core.Scenario:
    """The scene as a core scenario, with extra ``[plan]`` lines."""
    return _core.Scenario.from_toml(small_plan_toml(extra=extra), "small.toml")


def write_small_plan(tmp_path: Path, extra: str = "", name: str = "small.toml") -> Path:
    """Write the scene's TOML (with extra ``[plan]`` lines) to ``tmp_path / name``."""
    path = tmp_path / name
    path.write_text(small_plan_toml(extra=extra))
    return path

"""Resource caps refuse quickly, before anything is allocated (the child's peak RSS stays
small), name the setting and say how to raise the cap; raised explicitly, they let work run."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest
import trunkrs
from cli_process import MAX_RSS_MB, SMALL, build_binary, run_child, scenario, trunkrs_cmd
from trunkrs.errors import PlanError, ScenarioError
from trunkrs.planner.api import cost_map, plan


def small() -> trunkrs.Scenario:
    return trunkrs.Scenario.from_toml(SMALL.format(duration=0.05, pop=6, extra=""), "small")


@pytest.mark.parametrize("tool", ["trunkrs", "trunk-plan"])
def test_a_huge_map_grid_is_refused_at_once(tmp_path: Path, tool: str) -> None:
    sc = scenario(tmp_path)
    if tool == "trunkrs":
        cmd = trunkrs_cmd("map", sc, "--grid", "99999x99999", "--plot", tmp_path / "m.png")
    else:
        cmd = [str(build_binary()), "map", str(sc), "--grid", "99999x99999"]
    r, wall, rss = run_child(cmd)
    assert r.returncode == 2, r.stderr
    assert "exceeds the cap of 10000" in r.stderr and "--max-points" in r.stderr
    assert wall < 10 and rss < MAX_RSS_MB


@pytest.mark.parametrize("tool", ["trunkrs", "trunk-plan"])
def test_a_huge_population_is_refused_at_once(tmp_path: Path, tool: str) -> None:
    sc = scenario(tmp_path)
    if tool == "trunkrs":
        cmd = trunkrs_cmd("plan", sc, "--population", "100000000", "-q")
    else:
        cmd = [str(build_binary()), "plan", str(sc), "--population", "100000000"]
    r, wall, rss = run_child(cmd)
    assert r.returncode == 2, r.stderr
    assert "exceeds the cap of 250000" in r.stderr and "--max-evaluations" in r.stderr
    assert wall < 10 and rss < MAX_RSS_MB


def test_too_many_snapshots_are_refused_before_simulating(tmp_path: Path) -> None:
    sc = scenario(tmp_path, slow=True)  # would take minutes if it ran
    r, wall, _ = run_child(
        trunkrs_cmd("simulate", sc, "--plot", tmp_path / "p.png", "--snapshots", "100000")
    )
    assert r.returncode == 2 and "must be between 1 and 200" in r.stderr
    assert wall < 10


def test_links_and_output_size_caps() -> None:
    base = SMALL.format(duration=0.05, pop=6, extra="")
    with pytest.raises(ScenarioError, match="chain.links.*must be <= 1000"):
        trunkrs.Scenario.from_toml(base.replace("links = 4", "links = 100000"), "t")
    many = base.replace("duration = 0.05\noutput_dt = 0.001", "duration = 999\noutput_dt = 1e-4")
    with pytest.raises(ScenarioError, match="sim.output_dt.*cap of 1e8"):
        trunkrs.Scenario.from_toml(many, "t")
    samples = base.replace("duration = 0.05\noutput_dt = 0.001", "duration = 1e4\noutput_dt = 1e-4")
    with pytest.raises(ScenarioError, match="sim.output_dt.*1.000e8 output samples.*cap of 1e7"):
        trunkrs.Scenario.from_toml(samples, "t")


def test_python_caps_and_raising_them() -> None:
    sc = small()
    t0 = time.monotonic()
    with pytest.raises(PlanError, match="exceeds the cap of 250000"):
        plan(sc, population=10**8, progress=False)
    with pytest.raises(PlanError, match="exceeds the cap of 10000"):
        cost_map(sc, 99_999, 99_999)
    with pytest.raises(ScenarioError, match="batch items.*cap of 3"):
        trunkrs.simulate_batch(sc, torques=[0.01] * 4, max_items=3)
    assert time.monotonic() - t0 < 5
    with pytest.raises(PlanError, match="grid.*cap of 3"):
        cost_map(sc, 2, 2, max_points=3)
    m = cost_map(sc, 2, 2, max_points=4)  # raised (here: lowered) explicitly, it runs
    assert m.distance.shape == (2, 2)
    r = plan(sc, population=4, generations=3, max_evaluations=16, progress=False)
    assert r.generations <= 3


def test_the_plan_command_estimates_its_run_time(tmp_path: Path) -> None:
    sc = scenario(tmp_path)
    r, _, _ = run_child(trunkrs_cmd("plan", sc, "--generations", "1", "--population", "4"))
    assert r.returncode == 0, r.stderr
    # The forecast itself follows a few generations (tests/plan/test_estimate.py).
    assert "up to 8 simulations" in r.stderr and "estimates its time" in r.stderr


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__]))

"""Screening tolerances of the planner (``[plan] rtol`` / ``atol``): the same validation through
every door (TOML, Python API, both CLIs), the TOML round trip, verification of the reported
distance at the scenario's ``[sim]`` tolerances, and reproducibility across thread counts.

The scene is the small one of ``plan/scenes.py`` (3 links, 0.2 s, a dozen individuals).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_process import build_binary, run, trunkrs_cmd
from trunkrs import _core
from trunkrs.errors import PlanError, ScenarioError
from trunkrs.planner.api import cost_map, plan, plan_obstacles

from plan.scenes import small_plan_scenario as scene
from plan.scenes import write_small_plan as write

#: Far from sim.rtol = 1e-6, so the screening cost visibly differs from the verified one.
LOOSE = 1e-3

#: (TOML line, key, value as printed) of invalid screening tolerances.
BAD = [
    ("rtol = 0", "plan.rtol", "0"),
    ("rtol = 1.5", "plan.rtol", "1.5"),
    ("rtol = -1e-4", "plan.rtol", "-0.0001"),
    ("rtol = nan", "plan.rtol", "NaN"),
    ("atol = 0", "plan.atol", "0"),
    ("atol = -1.0", "plan.atol", "-1"),
    ("atol = inf", "plan.atol", "inf"),
]


def kwargs_of(line: str) -> dict[str, float]:
    key, value = (x.strip() for x in line.split("="))
    return {f"plan_{key}": float(value)}


@pytest.mark.parametrize(("line", "key", "value"), BAD)
def test_bad_tolerances_in_the_file_name_the_key(line, key, value):
    with pytest.raises(ScenarioError, match=rf"`{key}`: {value} \("):
        scene(line)


@pytest.mark.parametrize(("line", "key", "value"), BAD)
def test_bad_tolerances_through_the_python_api_name_the_key(line, key, value):
    sc = scene()
    for fn in (plan, plan_obstacles):
        with pytest.raises(PlanError, match=rf"`{key}`: {value} \("):
            fn(sc, progress=False, **kwargs_of(line))
    with pytest.raises(PlanError, match=rf"`{key}`: {value} \("):
        _core.plan(sc, **kwargs_of(line))


def test_wrong_types_are_plan_errors():
    with pytest.raises(PlanError, match="plan.rtol"):
        plan(scene(), progress=False, plan_rtol="1e-4")
    with pytest.raises(PlanError, match="plan.atol"):
        plan(scene(), progress=False, plan_atol=True)


def test_bad_tolerances_through_both_clis(tmp_path):
    path = write(tmp_path)
    binary = build_binary()
    for flag, value, key in [("--plan-rtol", "1", "plan.rtol"), ("--plan-atol", "-1", "plan.atol")]:
        for cmd in (
            trunkrs_cmd("plan", path, "-q", f"{flag}={value}"),
            trunkrs_cmd("plan-obstacles", path, "-q", f"{flag}={value}"),
            [str(binary), "plan", str(path), "-q", flag, value],
            [str(binary), "plan-obstacles", str(path), "-q", flag, value],
        ):
            r = run(cmd)
            assert r.returncode == 2, (cmd, r.stderr)
            assert f"`{key}`: {value} (" in r.stderr, r.stderr


def test_toml_round_trip_keeps_the_tolerances():
    sc = scene("rtol = 1e-4\natol = 1e-6")
    assert (sc.plan["rtol"], sc.plan["atol"]) == (1e-4, 1e-6)
    back = _core.Scenario.from_toml(sc.to_toml())
    assert back.to_toml() == sc.to_toml()
    assert (back.plan["rtol"], back.plan["atol"]) == (1e-4, 1e-6)
    # Absent stays absent (it keeps following [sim]), and one key alone survives alone.
    for extra, want in [("", (None, None)), ("atol = 1e-9", (None, 1e-9))]:
        back = _core.Scenario.from_toml(scene(extra).to_toml())
        assert (back.plan["rtol"], back.plan["atol"]) == want


def test_reported_distance_is_verified_at_the_scenario_tolerance():
    sc = scene()
    r = plan(sc, progress=False, plan_rtol=LOOSE)
    assert r.feasible and r.verify_failure is None
    assert (r.screen_rtol, r.screen_atol) == (LOOSE, sc.sim["solver"]["atol"])
    # An independent evaluation at the scenario's tolerances (the core's cost map, one cell)
    # gives the reported distance and cost exactly ...
    exact = cost_map(sc, [r.angle], [r.torque])
    assert r.distance == exact.distance[0, 0] and r.cost == exact.cost[0, 0]
    assert r.t_closest == exact.t_closest[0, 0]
    # ... and so does the plain simulation of the plan, measured here on its tip polyline.
    traj = r.simulate()
    tip, goal = traj.tip, np.array([0.0, 0.2])
    a, b = tip[:-1], tip[1:]
    s = np.clip(np.einsum("ij,ij->i", goal - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0, 1)
    polyline = np.min(np.linalg.norm(a + s[:, None] * (b - a) - goal, axis=1))
    assert abs(polyline - r.distance) < 1e-12
    # The GA's own cost is that of a simulation at the screening tolerance, and differs.
    loose = cost_map(sc.replace(rtol=LOOSE), [r.angle], [r.torque])
    assert r.screen_cost == loose.cost[0, 0]
    assert r.screen_cost != r.cost
    assert r.best_history[-1] == r.screen_cost
    # Both are in the JSON, and the summary shows both.
    d = json.loads(r.to_json())
    assert d["screen_cost"] == r.screen_cost and d["cost"] == r.cost
    assert d["settings"]["rtol"] == LOOSE
    assert "screening cost" in r.summary() and "closest approach" in r.summary()


def test_without_screening_the_costs_agree():
    r = plan(scene(), progress=False)
    assert r.settings["rtol"] is None and r.settings["atol"] is None
    assert r.screen_rtol == 1e-6 and r.cost == r.screen_cost
    assert "screening cost" not in r.summary()


def test_file_tolerance_and_keyword_override():
    sc = scene(f"rtol = {LOOSE}")
    assert plan(sc, progress=False).screen_rtol == LOOSE
    r = plan(sc, progress=False, plan_rtol=1e-4, plan_atol=1e-6)
    assert (r.screen_rtol, r.screen_atol) == (1e-4, 1e-6)


def test_plan_obstacles_is_verified_too():
    sc = scene("position_bounds = [[-0.3, 0.3], [-0.3, 0.3]]\nradius_bounds = [0.01, 0.03]")
    r = plan_obstacles(sc, progress=False, generations=1, plan_rtol=LOOSE)
    assert r.feasible
    placed = sc.replace(obstacles=r.obstacles)
    traj = _core.simulate(placed)
    sample_min = np.min(np.hypot(traj["tip"][:, 0], traj["tip"][:, 1] - 0.2))
    assert r.distance <= sample_min + 1e-12 and sample_min - r.distance < 1e-3
    assert r.screen_cost != r.cost


def test_screened_plans_are_identical_for_one_and_two_threads():
    sc = scene()
    one = plan(sc, threads=1, progress=False, plan_rtol=1e-4, plan_atol=1e-6)
    two = plan(sc, threads=2, progress=False, plan_rtol=1e-4, plan_atol=1e-6)
    assert one.core == two.core
    assert one.screen_rtol == 1e-4


def test_cli_json_has_both_costs(tmp_path, capsys):
    from trunkrs.cli import main

    out = tmp_path / "plan.json"
    path = write(tmp_path)
    assert main(["plan", str(path), "--json", str(out), "-q", "--plan-rtol", str(LOOSE)]) == 0
    d = json.loads(out.read_text())
    assert d["screen_rtol"] == LOOSE and d["screen_cost"] != d["cost"]
    assert d["closest"]["cost"] == d["cost"]
    assert "screening cost" in capsys.readouterr().out
    r = run([str(build_binary()), "plan", str(path), "-q", "--json", "--plan-rtol", str(LOOSE)])
    assert r.returncode == 0, r.stderr
    rust = json.loads(r.stdout)
    # The same core and seed: the binary's plan is the Python CLI's.
    assert (rust["cost"], rust["screen_cost"]) == (d["cost"], d["screen_cost"])

"""The planner's cost for other optimizers (``trunkrs.PlanProblem``), the default screening and
good-enough stop through the API, and the plan on Dask."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest
import trunkrs
from trunkrs import _core
from trunkrs.errors import PlanError
from trunkrs.planner.api import connect_dask, plan

from plan.scenes import small_plan_toml


@pytest.fixture
def scene(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(small_plan_toml(pop=8, gens=3, extra="screen = true\ngoal = 0.0\n"))
    return p


def test_cost_is_the_ga_screening_cost_and_verified_the_reported_one(scene):
    r = plan(scene, threads=2)
    p = trunkrs.PlanProblem(scene)
    assert p.names == ["torque", "angle"] and p.dim == 2
    assert p.bounds == [(-0.05, 0.05), (-1.0, 2.0)]
    assert p.screening == {"rtol": 1e-4, "atol": 1e-6, "contact_model": "rigid"}
    x = np.array([[r.torque, r.angle]])
    assert p.cost(x)[0] == r.screen_cost
    assert p.cost(x, verified=True)[0] == r.cost
    # Vectorised and the same for any thread count; repair as the GA's.
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(-0.05, 0.05, 6), rng.uniform(-1.0, 2.0, 6)])
    assert np.array_equal(p.cost(X, threads=1), p.cost(X, threads=2))
    rep = p.repair(np.array([[0.002, 5.0]]))
    assert np.allclose(rep, [[2 * 0.01 - 0.002, 2.0]], rtol=0, atol=1e-15)
    # A start inside the obstacle: not simulated, ranked above every feasible cost.
    blocked = np.array([[0.03, np.arctan2(0.15, -0.05)]])
    ev = p.evaluate(blocked)
    assert not ev["simulated"][0] and ev["violation"][0] > 0 and np.isnan(ev["cost"][0])
    assert p.cost(blocked)[0] > 10.0
    with pytest.raises(PlanError, match="X"):
        p.cost(np.zeros((2, 3)))
    with pytest.raises(PlanError, match="plan.kind"):
        trunkrs.PlanProblem(scene, "sideways")


def test_goal_stops_with_a_verified_plan_and_says_why(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(small_plan_toml(pop=12, gens=40, extra="stall_generations = 40\n"))
    # The target is out of reach: aim at the best of generation 10 of a run without goal.
    off = plan(path, goal=0.0, screen=True, threads=2)
    assert off.stop_reason != "goal" and off.verifications == 0
    goal = float(off.best_history[10]) * 1.01
    r = plan(path, goal=goal, screen=True, threads=2)
    assert r.stop_reason == "goal" and r.cost <= goal and r.generations < off.generations
    assert r.stop_detail.startswith("goal:") and "goal" in r.summary()
    assert r.verifications >= 1 and np.nanmin(r.verified_history) == r.cost
    with pytest.raises(PlanError, match="plan.goal"):
        plan(path, goal=-1.0)


def test_the_library_does_not_print(scene, capfd):
    plan(scene, threads=1)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_plan_on_dask_is_bit_identical(scene):
    pytest.importorskip("distributed")
    local = plan(scene, threads=2)
    client = connect_dask("local")
    try:
        remote = plan(scene, threads=2, client=client)
    finally:
        client.close()
    assert remote.core == local.core


def test_an_unreachable_scheduler_is_a_quick_clear_error(scene):
    pytest.importorskip("distributed")
    t0 = time.perf_counter()
    with pytest.raises(PlanError, match="--dask"):
        connect_dask("tcp://127.0.0.1:9", timeout_s=1.0)
    assert time.perf_counter() - t0 < 20
    cli = [sys.executable, "-m", "trunkrs.cli", "plan", str(scene), "-q"]
    done = subprocess.run(
        [*cli, "--dask", "tcp://127.0.0.1:9"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2, done.stderr
    assert "--dask" in done.stderr and "Traceback" not in done.stderr


def test_plan_problem_of_obstacles(scene):
    p = _core.PlanProblem(_core.Scenario.from_path(str(scene)), "obstacles")
    assert p.names == ["obstacle[0].x", "obstacle[0].y", "obstacle[0].radius"]
    X = np.array([[0.3, 0.3, 0.01], [0.0, 0.0, 0.01]])
    ev = p.evaluate(X)
    # The second overlaps the base joint: infeasible, not simulated.
    assert ev["simulated"].tolist() == [True, False]

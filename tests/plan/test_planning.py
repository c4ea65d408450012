"""Planner: Python API, reproducibility, callbacks, Ctrl-C, CLI plots and error classes.

Every scene is small and cheap (3 links, 0.2 s, a dozen individuals) and written to tmp_path.
"""

from __future__ import annotations

import copy
import json
import math
import os
import signal
import threading
import time

import numpy as np
import pytest
from trunkrs import _core
from trunkrs.errors import InterruptedRun, PlanError, ScenarioError
from trunkrs.planner.api import PlanResult, cost_map, plan, plan_obstacles

from plan.scenes import small_plan_toml


def write_scene(tmp_path, name="small.toml", tx=0.0, ty=0.2, pop=10, gens=3):
    path = tmp_path / name
    path.write_text(small_plan_toml(tx=tx, ty=ty, pop=pop, gens=gens))
    return path


@pytest.fixture
def scene(tmp_path):
    return write_scene(tmp_path)


def test_plan_result_fields(scene):
    r = plan(scene, threads=2, progress=False)
    assert isinstance(r, PlanResult)
    assert r.kind == "torque_angle"
    assert list(r.variables) == ["torque", "angle"]
    assert r.torque == r.variables["torque"] and r.angle == r.variables["angle"]
    assert -0.05 <= r.torque <= 0.05 and abs(r.torque) >= 0.01
    assert -1.0 <= r.angle <= 2.0
    assert r.feasible and r.cost is not None and r.distance is not None
    assert r.generations == 3 and r.stop_reason == "generations"
    assert r.best_history.shape == (4,) and r.mean_history.shape == (4,)
    assert np.all(np.diff(r.best_history) <= 0)
    assert r.best_history[-1] == r.cost
    assert r.evaluations >= 10 and r.failed_evaluations == 0
    assert r.seed == 1 and r.settings["population"] == 10
    assert r.ga_settings["elite_count"] == 1 and r.version
    assert r.target["x"] == 0.0 and r.target["y"] == 0.2
    # JSON round trip.
    d = json.loads(r.to_json())
    assert d["variables"][0]["name"] == "torque" and d["threads"] == 2
    assert PlanResult.from_dict(d).core["cost"] == r.cost
    # The closest approach lies on the continuous path: no sample is closer, and one is close.
    traj = _core.simulate(_core.Scenario.from_path(scene), torque=r.torque, angle=r.angle)
    sample_min = np.min(np.hypot(traj["tip"][:, 0] - 0.0, traj["tip"][:, 1] - 0.2))
    assert r.distance <= sample_min + 1e-12
    assert sample_min - r.distance < 1e-3
    assert traj["t"][0] <= r.t_closest <= traj["t"][-1]


def test_one_plan_solves_both_problems(scene):
    with pytest.raises(PlanError, match="plan.kind"):
        plan(scene, kind="layout", progress=False)
    r = plan(scene, kind="obstacles", generations=1, progress=False)
    assert r.kind == "obstacles" and r.torque is None and r.angle is None
    assert r.obstacles.shape == (1, 3) and r.obstacle_roles == [{"movable": True, "avoid": False}]
    assert list(r.variables) == ["obstacle[0].x", "obstacle[0].y", "obstacle[0].radius"]
    # plan_obstacles is that call.
    assert plan_obstacles(scene, generations=1, progress=False).core == r.core
    assert repr(r).startswith('PlanResult(kind="obstacles", feasible=')
    # The dict reads back; the summary is the same text but for the wall time and the
    # verification's contact model, which only the scenario knows.
    again = PlanResult.from_dict(r.to_dict())
    assert again.core == r.core and again.scenario is None and again.threads == r.threads
    assert again.summary().splitlines()[:4] == r.summary().splitlines()[:4]
    with pytest.raises(PlanError, match="not a plan result"):
        PlanResult.from_dict({"kind": "obstacles"})
    with pytest.raises(PlanError, match="scenario"):
        again.simulate()


def test_same_seed_same_result_for_1_and_2_threads(scene):
    sc = _core.Scenario.from_path(scene)
    one = plan(sc, threads=1, progress=False)
    two = plan(sc, threads=2, progress=False)
    assert one.core == two.core
    other = plan(sc, threads=2, progress=False, seed=5)
    assert other.seed == 5 and other.core["variables"] != one.core["variables"]


def test_callback_reports_and_can_stop(scene):
    reports = []

    def cb(rep):
        reports.append(rep)
        return rep["generation"] < 1

    r = plan(scene, threads=2, progress=False, callback=cb)
    assert r.stop_reason == "observer" and r.generations == 1
    assert [x["generation"] for x in reports] == [0, 1]
    assert reports[0]["max_generations"] == 3
    assert reports[-1]["evaluations"] == r.evaluations
    assert reports[-1]["best_cost"] == r.cost
    assert reports[-1]["evaluations_per_s"] > 0


def test_callback_exception_propagates(scene):
    def cb(rep):
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        plan(scene, threads=1, progress=False, callback=cb)


def test_ctrl_c_stops_within_a_generation_with_the_best_so_far(tmp_path):
    if threading.current_thread() is not threading.main_thread():  # pragma: no cover
        pytest.skip("signals need the main thread")
    path = write_scene(tmp_path, pop=10, gens=500)
    seen = []
    sent_after = []

    def interrupt():
        sent_after.append(len(seen))
        os.kill(os.getpid(), signal.SIGINT)

    def cb(rep):
        seen.append(rep["generation"])
        if rep["generation"] == 1:
            # SIGINT while the next generation runs in Rust (no Python code on the stack).
            threading.Timer(0.05, interrupt).start()

    t0 = time.perf_counter()
    with pytest.raises(InterruptedRun) as info:
        plan(path, threads=2, progress=False, callback=cb)
    elapsed = time.perf_counter() - t0
    partial = info.value.result
    assert isinstance(partial, PlanResult)
    assert partial.stop_reason == "interrupted"
    # The generation running at the signal is dropped (or kept if it had just completed): the
    # result ends at the last generation reported to the callback or the one after it, and at
    # most one more generation completes after the signal is sent.
    assert sent_after and 1 <= max(seen) <= partial.generations <= max(seen) + 1
    assert max(seen) <= sent_after[0] + 2
    assert partial.feasible and partial.torque is not None
    assert elapsed < 60


def test_plan_obstacles_places_obstacles_in_bounds(scene):
    r = plan_obstacles(scene, threads=2, progress=False, generations=2, population=8)
    assert r.kind == "obstacles" and r.torque is None
    assert list(r.variables) == ["obstacle[0].x", "obstacle[0].y", "obstacle[0].radius"]
    assert r.obstacles.shape == (1, 3)
    x, y, radius = r.obstacles[0]
    assert -0.4 <= x <= 0.4 and -0.4 <= y <= 0.4 and 0.005 <= radius <= 0.05
    assert r.feasible and r.generations == 2


def test_cost_map(scene):
    blocked_angle = math.atan2(0.15, -0.05)
    m = cost_map(scene, [0.0, 0.5, blocked_angle], [-0.04, 0.04], threads=2)
    assert m.distance.shape == (2, 3) and m.cost.shape == (2, 3)
    assert m.blocked == 2 and np.isnan(m.distance[:, 2]).all()
    assert np.isfinite(m.distance[:, :2]).all()
    torque, angle, best = m.argmin()
    assert best == np.nanmin(m.distance) and torque in (-0.04, 0.04)
    # Counts span the [plan] bounds.
    m2 = cost_map(scene, 3, 2, threads=1)
    assert np.allclose(m2.angles, [-1.0, 0.5, 2.0]) and np.allclose(m2.torques, [-0.05, 0.05])


def test_cli_plan_writes_plot_and_json(scene, tmp_path, capsys):
    from trunkrs.cli import main

    png = tmp_path / "plan.png"
    out = tmp_path / "plan.json"
    args = ["plan", str(scene), "--plot", str(png), "--json", str(out), "--threads", "2", "-q"]
    assert main(args) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    d = json.loads(out.read_text())
    assert d["kind"] == "torque_angle" and len(d["history"]) == 4
    assert "closest approach" in capsys.readouterr().out
    heat = tmp_path / "map.png"
    assert main(["map", str(scene), "--plot", str(heat), "--grid", "4x3", "--plan", str(out)]) == 0
    assert heat.read_bytes()[:4] == b"\x89PNG"


def test_cli_plan_obstacles_and_errors(scene, tmp_path, capsys):
    from trunkrs.cli import main

    png = tmp_path / "obst.png"
    args = ["plan-obstacles", str(scene), "--plot", str(png), "--generations", "1", "-q"]
    assert main(args) == 0
    assert png.exists()
    bad = tmp_path / "bad.toml"
    bad.write_text(small_plan_toml(tx=0.0, ty=0.2, pop=1, gens=3))
    assert main(["plan", str(bad), "-q"]) == 2
    assert "plan.population" in capsys.readouterr().err


def test_bad_settings_raise_clear_errors(scene, tmp_path):
    with pytest.raises(PlanError, match="plan.population"):
        plan(scene, population=1, progress=False)
    with pytest.raises(PlanError, match="plan.generations"):
        plan(scene, generations=0, progress=False)
    with pytest.raises(PlanError, match="threads"):
        plan(scene, threads=0, progress=False)
    with pytest.raises(PlanError):
        plan(42, progress=False)
    # An invalid [plan] table in the file is a scenario error naming the key.
    bad = tmp_path / "bad.toml"
    bad.write_text(small_plan_toml(tx=0.0, ty=0.2, pop=1, gens=3))
    with pytest.raises(ScenarioError, match="plan.population"):
        plan(bad, progress=False)
    band = tmp_path / "band.toml"
    band.write_text(
        small_plan_toml(tx=0.0, ty=0.2, pop=4, gens=1).replace(
            "torque_bounds = [-0.05, 0.05]", "torque_bounds = [-0.005, 0.005]"
        )
    )
    with pytest.raises(ScenarioError, match="plan.torque_bounds"):
        plan(band, progress=False)
    # No target, no obstacles.
    text = small_plan_toml(tx=0.0, ty=0.2, pop=4, gens=1)
    no_target = _core.Scenario.from_toml(text.replace("[target]\nx = 0.0\ny = 0.2\n", ""))
    with pytest.raises(PlanError, match="target"):
        plan(no_target, progress=False)
    no_obstacle = _core.Scenario.from_toml(
        text.replace("[[obstacle]]\nx = -0.05\ny = 0.15\nradius = 0.03\n", "")
    )
    with pytest.raises(PlanError, match="obstacle"):
        plan_obstacles(no_obstacle, progress=False)


def test_an_empty_kind_is_refused_and_a_result_copies(scene):
    with pytest.raises(PlanError, match="plan.kind"):
        plan(scene, kind="", progress=False)
    r = plan(scene, generations=1, progress=False)
    assert copy.copy(r) is r and copy.deepcopy(r) is r
    for bad in ([1, 2], "plan.json", {1: "kind"}):
        with pytest.raises(PlanError, match="not a plan result"):
            PlanResult.from_dict(bad)

"""Plans at today's defaults (default screening, the good-enough stop) are bit-identical for 1
and 2 threads and on Dask, for both planners; off a terminal the progress display prints a line
every few seconds, not one per generation."""

from __future__ import annotations

import types

import numpy as np
import pytest
import trunkrs
import trunkrs.progress as progress
from trunkrs import _core
from trunkrs.planner.api import connect_dask, plan, plan_obstacles

from plan.scenes import small_plan_toml


@pytest.fixture
def goal_scene(tmp_path):
    """The small scene with the default screening and a goal that a run reaches (just above
    the best of generation 3 of a run without it): the good-enough stop verifies and ends it."""
    path = tmp_path / "s.toml"
    path.write_text(small_plan_toml(pop=10, gens=12, extra="screen = true\ngoal = 0.0\n"))
    goal = float(plan(path, threads=1).best_history[3]) * 1.01
    path.write_text(small_plan_toml(pop=10, gens=12, extra=f"screen = true\ngoal = {goal!r}\n"))
    return path


def test_default_plans_are_identical_for_1_and_2_threads_and_on_dask(goal_scene):
    one = plan(goal_scene, threads=1)
    two = plan(goal_scene, threads=2)
    assert one.stop_reason == "goal" and one.verifications >= 1
    assert one.core == two.core
    obst_one = plan_obstacles(goal_scene, threads=1, goal=0.0, generations=3)
    obst_two = plan_obstacles(goal_scene, threads=2, goal=0.0, generations=3)
    assert obst_one.core == obst_two.core
    pytest.importorskip("distributed")
    client = connect_dask("local")
    try:
        remote = plan(goal_scene, threads=2, client=client)
        obst_remote = plan_obstacles(goal_scene, threads=2, goal=0.0, generations=3, client=client)
    finally:
        client.close()
    assert remote.core == one.core
    assert obst_remote.core == obst_one.core


def test_refined_plans_are_identical_for_1_and_2_threads_and_on_dask(tmp_path):
    """A target on the path of a known motion (0.04 N·m from 0.4 rad, at 0.15 s): the cost has
    a zero, so the good-enough stop refines the GA's best near it (docs/planner.md)."""
    extra = "screen = true\ngoal = 1e-5\n"
    sc = _core.Scenario.from_toml(small_plan_toml(pop=10, gens=12, extra=extra), "s.toml")
    traj = trunkrs.simulate_batch(sc, torques=[0.04], angles=[0.4], threads=1)[0]
    tip = traj.tip[int(np.searchsorted(traj.t, 0.15))]
    path = tmp_path / "reachable.toml"
    path.write_text(small_plan_toml(float(tip[0]), float(tip[1]), pop=10, gens=12, extra=extra))
    one = plan(path, threads=1)
    assert one.stop_reason == "goal" and one.distance <= 1e-5
    assert 0 < one.core["refinements"] < one.evaluations
    assert one.refinements == one.core["refinements"]
    assert f"{one.core['refinements']} of them refining the best" in one.summary()
    assert plan(path, threads=2).core == one.core
    pytest.importorskip("distributed")
    client = connect_dask("local")
    try:
        remote = plan(path, threads=2, client=client)
    finally:
        client.close()
    assert remote.core == one.core


def test_progress_off_a_terminal_prints_every_few_seconds(tmp_path, capsys, monkeypatch):
    # A clock that moves 1 s each time it is read: one line per LINE_INTERVAL_S (5 s) of it,
    # so about one per 5 generations, not one per generation.
    now = [0.0]

    def monotonic() -> float:
        now[0] += 1.0
        return now[0]

    monkeypatch.setattr(progress, "time", types.SimpleNamespace(monotonic=monotonic))
    path = tmp_path / "s.toml"
    path.write_text(small_plan_toml(pop=6, gens=20, extra="stall_generations = 30\n"))
    r = plan(path, threads=1, progress=True)
    assert r.generations == 20
    lines = [x for x in capsys.readouterr().err.splitlines() if x.startswith("plan: ")]
    # 21 reports, the clock read once at the start and once per report: lines at 5, 10, ... s.
    assert len(lines) == 4
    assert all(" gen in " in x and "s left" in x for x in lines)
    assert lines[0].startswith("plan: 5/21 gen in 5 s")

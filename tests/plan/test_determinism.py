"""Plans at today's defaults (default screening, the good-enough stop) are bit-identical for 1
and 2 threads and on Dask, for both planners; off a terminal the progress display prints a line
every few seconds, not one per generation."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
import trunkrs
import trunkrs.progress as progress
from cli_process import build_binary, run
from trunkrs import _core
from trunkrs.errors import PlanError, ScenarioError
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


REACHABLE_PLAN = "screen = true\ngoal = 1e-5\n"


def _reachable_toml(extra: str = "") -> str:
    """A target on the path of a known motion (0.04 N·m from 0.4 rad, at 0.15 s): the cost has
    a zero, so the good-enough stop refines the GA's best near it (docs/planner.md)."""
    plan_lines = REACHABLE_PLAN + extra
    sc = _core.Scenario.from_toml(small_plan_toml(pop=10, gens=12, extra=plan_lines), "s.toml")
    traj = trunkrs.simulate_batch(sc, torques=[0.04], angles=[0.4], threads=1)[0]
    tip = traj.tip[int(np.searchsorted(traj.t, 0.15))]
    return small_plan_toml(float(tip[0]), float(tip[1]), pop=10, gens=12, extra=plan_lines)


def _without_settings(core: dict) -> dict:
    """A result's dict without its ``settings`` (which record where ``refine`` came from)."""
    return {k: v for k, v in core.items() if k != "settings"}


def test_refined_plans_are_identical_for_1_and_2_threads_and_on_dask(tmp_path):
    path = tmp_path / "reachable.toml"
    path.write_text(_reachable_toml())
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


def test_refines_by_default_and_the_switch_turns_it_off_at_every_door(tmp_path, capsys):
    from trunkrs.cli import main

    path = tmp_path / "reachable.toml"
    path.write_text(_reachable_toml())
    on = plan(path, threads=1)
    assert on.refinements > 0 and on.core["settings"]["refine"] is None
    # Off by keyword: the GA alone with the same goal, no refinement simulations.
    off = plan(path, threads=1, refine=False)
    assert off.refinements == 0 and off.core["settings"]["refine"] is False
    assert off.core != on.core
    # Off in the file: the same run bit for bit; the keyword overrides the file both ways.
    file_off = tmp_path / "off.toml"
    file_off.write_text(_reachable_toml("refine = false\n"))
    assert plan(file_off, threads=1).core == off.core
    forced = plan(file_off, threads=1, refine=True)
    assert _without_settings(forced.core) == _without_settings(on.core)
    file_on = tmp_path / "on.toml"
    file_on.write_text(_reachable_toml("refine = true\n"))
    assert plan(file_on, threads=1, refine=False).core == off.core
    # The command line: --no-refine over the file's default, --refine over refine = false.
    out = tmp_path / "cli.json"
    assert main(["plan", str(path), "-q", "--threads", "1", "--no-refine", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["refinements"] == 0
    assert (
        main(["plan", str(file_off), "-q", "--threads", "1", "--refine", "--json", str(out)]) == 0
    )
    assert json.loads(out.read_text())["refinements"] == on.refinements
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["plan", str(path), "-q", "--refine", "--no-refine"])
    assert "not allowed with" in capsys.readouterr().err
    # trunk-plan: the same flags, the same plans.
    binary = str(build_binary())
    for args, refinements in (
        ([str(path), "--no-refine"], 0),
        ([str(file_off), "--refine"], on.refinements),
        ([str(file_off)], 0),
    ):
        r = run([binary, "plan", *args, "-q", "--json", "--threads", "1"])
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["refinements"] == refinements, args
    r = run([binary, "plan", str(path), "-q", "--refine", "--no-refine"])
    assert r.returncode == 2 and "--no-refine" in r.stderr


@pytest.mark.parametrize("bad", ["yes", 1, 0, 1.0])
def test_a_refine_that_is_not_a_bool_is_an_error_naming_plan_refine(tmp_path, bad):
    path = tmp_path / "reachable.toml"
    path.write_text(small_plan_toml(pop=4, gens=1))
    with pytest.raises(PlanError, match=r"plan\.refine") as e:
        plan(path, threads=1, refine=bad)
    assert repr(bad) in str(e.value)


@pytest.mark.parametrize("bad", ['"yes"', "1", "0.5"])
def test_a_refine_in_the_file_that_is_not_a_bool_is_an_error_naming_plan_refine(tmp_path, bad):
    path = tmp_path / "bad.toml"
    path.write_text(small_plan_toml(pop=4, gens=1, extra=f"refine = {bad}\n"))
    with pytest.raises(ScenarioError, match=r"plan\.refine") as e:
        trunkrs.load_scenario(path)
    assert bad in str(e.value)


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

"""The library does not print: ``simulate``, ``simulate_batch``, ``plan``, ``plan_obstacles``
and ``cost_map`` write nothing to stdout or stderr unless asked (``progress=True``); the
planners' progress then goes to stderr only."""

from __future__ import annotations

import pytest
import trunkrs
import trunkrs.progress
from plan.scenes import small_plan_toml
from trunkrs.planner.api import cost_map, plan, plan_obstacles


@pytest.fixture
def scene(tmp_path):
    p = tmp_path / "small.toml"
    p.write_text(small_plan_toml(pop=6, gens=2, extra="screen = true\n"))
    return p


def _calls(scene, progress: bool):
    sc = trunkrs.load_scenario(scene)
    return [
        lambda: trunkrs.simulate_batch(sc, torques=[0.02, 0.03], threads=1, progress=progress),
        lambda: plan(scene, threads=1, progress=progress),
        lambda: plan_obstacles(scene, threads=1, progress=progress),
        lambda: cost_map(scene, 3, 3, threads=1, progress=progress),
    ]


def test_nothing_is_printed_by_default(scene, capfd):
    trunkrs.simulate(trunkrs.load_scenario(scene))
    for call in _calls(scene, progress=False):
        call()
        out, err = capfd.readouterr()
        assert out == "" and err == "", (out, err)


def test_progress_when_asked_goes_to_stderr_only(scene, capfd, monkeypatch):
    # Off a terminal a line is written every LINE_INTERVAL_S; 0 writes one at every update.
    monkeypatch.setattr(trunkrs.progress, "LINE_INTERVAL_S", 0.0)
    # (simulate_batch and cost_map report every 50 ms: these small ones end before the first.)
    for call in _calls(scene, progress=True)[1:3]:
        call()
        out, err = capfd.readouterr()
        assert out == "" and err.strip(), (out, err)

"""Screening contact model of the planner (``[plan] contact_model``): the same validation through
every door (TOML, Python API, both CLIs), the TOML round trip, verification of the reported
distance with the scenario's ``[contact]`` model at its ``[sim]`` tolerances, and
reproducibility across thread counts.

The scene is the small one of ``plan/scenes.py`` (3 links, 0.2 s, ten individuals); its best
motions touch the obstacle, so the rigid and the penalty model give different costs.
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

#: Contact model names that ``contact.model`` refuses, so ``plan.contact_model`` must too.
BAD = ["soft", "Rigid", ""]


@pytest.mark.parametrize("bad", BAD)
def test_bad_model_in_the_file_names_the_key(bad):
    with pytest.raises(ScenarioError, match=rf"plan\.contact_model.*`{bad}`"):
        scene(f'contact_model = "{bad}"')
    # The same rule as [contact] model.
    with pytest.raises(ScenarioError, match=rf"contact\.model.*`{bad}`"):
        _core.Scenario.from_toml(
            scene().to_toml().replace("[contact]", f'[contact]\nmodel = "{bad}"'), "x.toml"
        )
    with pytest.raises(ScenarioError, match=r"plan\.contact_model"):
        scene("contact_model = 1")


@pytest.mark.parametrize("bad", BAD)
def test_bad_model_through_the_python_api_names_the_key(bad):
    sc = scene()
    want = rf'`plan\.contact_model`: "{bad}" \('
    for fn in (plan, plan_obstacles):
        with pytest.raises(PlanError, match=want):
            fn(sc, progress=False, plan_contact_model=bad)
    for kind in ("torque_angle", "obstacles"):
        with pytest.raises(PlanError, match=want):
            _core.plan(sc, kind, plan_contact_model=bad)


def test_wrong_type_is_a_plan_error():
    with pytest.raises(PlanError, match=r"`plan\.contact_model`: 1 \(must be a string"):
        plan(scene(), progress=False, plan_contact_model=1)


def test_bad_model_through_both_clis(tmp_path):
    path = write(tmp_path)
    binary = build_binary()
    for cmd in (
        trunkrs_cmd("plan", path, "-q", "--plan-contact-model", "soft"),
        trunkrs_cmd("plan-obstacles", path, "-q", "--plan-contact-model", "soft"),
        [str(binary), "plan", str(path), "-q", "--plan-contact-model", "soft"],
        [str(binary), "plan-obstacles", str(path), "-q", "--plan-contact-model", "soft"],
    ):
        r = run(cmd)
        assert r.returncode == 2, (cmd, r.stderr)
        assert '`plan.contact_model`: "soft" (' in r.stderr, r.stderr
        assert "--plan-contact-model" in r.stderr, r.stderr


def test_toml_round_trip_keeps_the_model():
    sc = scene('contact_model = "rigid"')
    assert sc.plan["contact_model"] == "rigid" and sc.contact["model"] == "penalty"
    text = sc.to_toml()
    assert 'contact_model = "rigid"' in text
    back = _core.Scenario.from_toml(text)
    assert back.to_toml() == text and back.plan["contact_model"] == "rigid"
    # Absent stays absent: it keeps following [contact] model.
    assert scene().plan["contact_model"] is None
    assert "contact_model" not in scene().to_toml()


def test_reported_distance_is_verified_with_the_scenario_model():
    sc = scene()
    r = plan(sc, progress=False, plan_contact_model="rigid", plan_rtol=1e-4)
    assert r.feasible and r.verify_failure is None
    assert (r.screen_contact_model, r.screen_rtol) == ("rigid", 1e-4)
    # An independent penalty evaluation at [sim]'s tolerances gives the reported distance and
    # cost exactly; a rigid one at the screening tolerance gives the GA's own cost.
    exact = cost_map(sc, [r.angle], [r.torque])
    assert r.distance == exact.distance[0, 0] and r.cost == exact.cost[0, 0]
    rigid = cost_map(sc.replace(contact_model="rigid", rtol=1e-4), [r.angle], [r.torque])
    assert r.screen_cost == rigid.cost[0, 0]
    assert r.screen_cost != r.cost
    # The verification is not the rigid model at [sim]'s tolerances either.
    assert r.cost != cost_map(sc.replace(contact_model="rigid"), [r.angle], [r.torque]).cost[0, 0]
    assert r.simulate().n_contacts.max() > 0  # the motion touches the obstacle
    d = json.loads(r.to_json())
    assert d["screen_contact_model"] == "rigid" and d["settings"]["contact_model"] == "rigid"
    summary = r.summary()
    assert "rigid contact" in summary and "penalty contact" in summary


def test_without_a_screening_model_it_is_the_scenarios():
    r = plan(scene(), progress=False)
    assert r.screen_contact_model == "penalty" and r.settings["contact_model"] is None
    assert "screening cost" not in r.summary()
    rigid = scene().replace(contact_model="rigid")
    assert plan(rigid, progress=False).screen_contact_model == "rigid"


def test_file_model_and_keyword_override():
    sc = scene('contact_model = "rigid"')
    assert plan(sc, progress=False).screen_contact_model == "rigid"
    r = plan(sc, progress=False, plan_contact_model="penalty")
    assert r.screen_contact_model == "penalty" and r.cost == r.screen_cost


def polyline_distance(tip: np.ndarray, goal: tuple[float, float]) -> float:
    """Distance from ``goal`` to the tip path's polyline, m (the planner's cost without
    direction terms)."""
    g = np.asarray(goal)
    a, b = tip[:-1], tip[1:]
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", g - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + s[:, None] * ab - g, axis=1)))


def test_plan_obstacles_is_verified_with_the_scenario_model():
    # Every obstacle of these bounds sits on the tip's path (the torque is fixed), so the
    # best layout is touched and the two models differ.
    sc = scene("position_bounds = [[0.17, 0.19], [0.21, 0.23]]\nradius_bounds = [0.015, 0.025]")
    r = plan_obstacles(sc, progress=False, generations=1, plan_contact_model="rigid")
    assert r.feasible and r.screen_contact_model == "rigid"
    placed = sc.replace(obstacles=r.obstacles)
    penalty = polyline_distance(_core.simulate(placed)["tip"], (0.0, 0.2))
    rigid = polyline_distance(
        _core.simulate(placed.replace(contact_model="rigid"))["tip"], (0.0, 0.2)
    )
    assert abs(r.distance - penalty) < 1e-12
    assert abs(r.screen_cost - rigid) < 1e-12
    assert r.screen_cost != r.cost


def test_rigid_screened_plans_are_identical_for_one_and_two_threads():
    sc = scene()
    kw = {"progress": False, "plan_contact_model": "rigid", "plan_rtol": 1e-4}
    one = plan(sc, threads=1, **kw)
    two = plan(sc, threads=2, **kw)
    assert one.core == two.core
    assert one.screen_contact_model == "rigid"


def test_cli_json_reports_the_model(tmp_path, capsys):
    from trunkrs.cli import main

    out = tmp_path / "plan.json"
    path = write(tmp_path)
    args = ["plan", str(path), "--json", str(out), "-q", "--plan-contact-model", "rigid"]
    assert main(args) == 0
    d = json.loads(out.read_text())
    assert d["screen_contact_model"] == "rigid" and d["screen_cost"] != d["cost"]
    printed = capsys.readouterr().out
    assert "rigid contact" in printed and "penalty contact" in printed
    binary = build_binary()
    r = run([binary, "plan", path, "-q", "--json", "--plan-contact-model", "rigid"])
    assert r.returncode == 0, r.stderr
    rust = json.loads(r.stdout)
    # The same core and seed: the binary's plan is the Python CLI's.
    assert rust["screen_contact_model"] == "rigid"
    assert (rust["cost"], rust["screen_cost"]) == (d["cost"], d["screen_cost"])
    r = run([binary, "plan", path, "-q", "--plan-contact-model", "rigid"])
    assert "rigid contact" in r.stdout and "penalty contact" in r.stdout, r.stdout

"""Movable obstacles and gates from Python: roles in the scenario, target keys, tiny planning runs
(3 links, 0.2 s, population ≤ 8, ≤ 2 generations), a planted layout, the CLIs.

Every scene is small and cheap and written to tmp_path.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from trunkrs import _core
from trunkrs.errors import PlanError, ScenarioError
from trunkrs.planner.api import plan, plan_obstacles

# Shared with the Rust obstacle-role tests; it ends inside [target].
SCENE = (Path(__file__).resolve().parent / "scenes" / "plan_movable.toml").read_text() + (
    "velocity = [-1.0, 0.0]\n"
)


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "movable.toml"
    path.write_text(SCENE)
    return path


def test_roles_and_target_keys_parse(scene):
    sc = _core.Scenario.from_path(str(scene))
    assert sc.obstacle_roles == [
        {"movable": False, "avoid": True},
        {"movable": True, "avoid": False},
    ]
    # Written back and read again: the roles survive.
    again = _core.Scenario.from_toml(sc.to_toml())
    assert again.obstacle_roles == sc.obstacle_roles
    changed = sc.replace(target=(0.1, 0.25), orientation=(0.0, 1.0), window=(0.05, 0.15))
    t = changed.target
    assert (t["x"], t["y"]) == (0.1, 0.25)
    assert t["velocity"] == [-1.0, 0.0] and t["orientation"] == [0.0, 1.0]
    assert t["window"] == [0.05, 0.15]


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (("avoid = true", "avoid = true\nmovable = true"), "obstacle[0].avoid"),
        (
            ("[target]\nx = 0.0", "[target]\ndirection_weight = -0.1\nx = 0.0"),
            "target.direction_weight",
        ),
        (
            (
                "position_bounds = [[-0.3, 0.3], [-0.3, 0.3]]",
                "position_bounds = [[0, 0.005], [0, 0.005]]",
            ),
            "plan.position_bounds",
        ),
    ],
)
def test_bad_roles_name_key_and_value(tmp_path, edit, key):
    path = tmp_path / "bad.toml"
    path.write_text(SCENE.replace(*edit))
    with pytest.raises(ScenarioError, match=key.replace("[", r"\[").replace("]", r"\]")):
        _core.Scenario.from_path(str(path))


def test_bad_target_override_is_a_clear_error(scene):
    with pytest.raises(PlanError, match="velocity"):
        plan(scene, velocity=(1.0,), progress=False)
    with pytest.raises(ScenarioError, match="target.window"):
        plan(scene, window=(0.3, 0.1), progress=False)


def _no_overlap(layout, radius_bounds, start_angle, lengths):
    """Layouts never overlap the base, each other or the (straight) start pose."""
    joints = np.concatenate(
        [
            [[0.0, 0.0]],
            np.cumsum(
                [[L * np.cos(start_angle), L * np.sin(start_angle)] for L in lengths], axis=0
            ),
        ]
    )
    for i, (x, y, r) in enumerate(layout):
        assert np.hypot(x, y) > r
        for j, (x2, y2, r2) in enumerate(layout):
            if j != i:
                assert np.hypot(x - x2, y - y2) >= r + r2
        for a, b in zip(joints[:-1], joints[1:], strict=True):
            s = np.clip(np.dot([x, y] - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
            assert np.hypot(*(a + s * (b - a) - [x, y])) >= r


def test_plan_obstacles_places_only_the_movable_one(scene):
    r = plan_obstacles(scene, progress=False, threads=1)
    assert list(r.variables) == ["obstacle[1].x", "obstacle[1].y", "obstacle[1].radius"]
    assert r.obstacle_roles == [
        {"movable": False, "avoid": True},
        {"movable": True, "avoid": False},
    ]
    assert tuple(r.obstacles[0]) == (-0.05, 0.15, 0.03)  # the gate stays put
    assert 0.01 <= r.obstacles[1, 2] <= 0.03
    _no_overlap(r.obstacles, (0.01, 0.03), 0.3, [0.1] * 3)
    assert r.feasible and r.velocity_angle is not None
    # Same answer on two threads.
    two = plan_obstacles(scene, progress=False, threads=2)
    assert two.core == r.core
    # plan places it jointly with torque and angle.
    p = plan(scene, progress=False)
    assert list(p.variables)[:3] == ["torque", "angle", "obstacle[1].x"]
    assert p.obstacles is not None and p.obstacle_roles[1]["movable"]
    _no_overlap(p.obstacles, (0.01, 0.03), p.angle, [0.1] * 3)


def test_planted_layout_is_recovered(tmp_path):
    """Place an obstacle by hand, simulate, take the tip position and velocity direction after
    contact as the target; the planner, starting from a random population in a box around it,
    returns a layout that reaches it within 1 cm and 15°."""
    text = (
        SCENE.replace("avoid = true\n", "")
        .replace("x = -0.05\ny = 0.15\nradius = 0.03", "x = -0.2\ny = -0.2\nradius = 0.01")
        .replace("duration = 0.2", "duration = 0.3")
    )
    path = tmp_path / "planted.toml"
    path.write_text(text)
    sc = _core.Scenario.from_path(str(path))
    planted = np.array([[-0.2, -0.2, 0.01], [0.05, 0.15, 0.02]])
    tr = _core.simulate(sc, obstacles=planted)
    contacts = np.asarray(tr["n_contacts"])
    assert contacts.any(), "the planted obstacle is touched"
    k = int(np.argmax(contacts > 0)) + 40  # 40 ms after the first contact
    tip = np.asarray(tr["tip"])[k]
    theta, omega = np.asarray(tr["theta"])[k], np.asarray(tr["omega"])[k]
    vel = (-np.sum(0.1 * omega * np.sin(theta)), np.sum(0.1 * omega * np.cos(theta)))
    text = text.replace(
        "position_bounds = [[-0.3, 0.3], [-0.3, 0.3]]",
        "position_bounds = [[0.03, 0.07], [0.13, 0.17]]",
    ).replace("radius_bounds = [0.01, 0.03]", "radius_bounds = [0.015, 0.025]")
    path.write_text(text)
    r = plan_obstacles(
        path, progress=False, target=tuple(tip), velocity=vel, population=8, generations=2
    )
    assert r.distance <= 0.01
    assert np.degrees(r.velocity_angle) <= 15.0
    assert not np.allclose(r.obstacles[1], planted[1])  # found, not copied
    assert tuple(r.obstacles[0]) == tuple(planted[0])  # the fixed one stays


def test_cli_json_lists_flagged_obstacles(scene, tmp_path):
    out = tmp_path / "r.json"
    cmd = [sys.executable, "-m", "trunkrs.cli", "plan-obstacles", str(scene), "-q"]
    cmd += ["--json", str(out), "--velocity", "0,-1", "--direction-weight", "0.01"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    d = json.loads(out.read_text())
    assert [(o["movable"], o["avoid"]) for o in d["obstacles"]] == [(False, True), (True, False)]
    assert d["target"]["velocity"] == [0.0, -1.0] and d["direction_weight"] == 0.01
    bad = subprocess.run(cmd[:-4] + ["--velocity", "1"], capture_output=True, text=True)
    assert bad.returncode == 2

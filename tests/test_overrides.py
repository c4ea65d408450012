"""Every way of building a simulation input goes through the scenario's one validation path:
a straight start pose inside an obstacle (pi/2 points the small chain into its obstacle) is
refused by the file, Scenario.replace, keyword overrides, batch items, both CLIs and the scene
extractor — with the key named and, in a batch, the item."""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
import trunkrs
from cli_process import SMALL, build_binary, scenario
from trunkrs.cli import main
from trunkrs.errors import ScenarioError

UP = math.pi / 2  # straight up: through the obstacle at (0, 0.08)
INSIDE = "the start pose puts link"


def small() -> trunkrs.Scenario:
    return trunkrs.Scenario.from_toml(SMALL.format(duration=0.05, pop=6, extra=""), "small")


def test_the_file_refuses_it() -> None:
    text = SMALL.format(duration=0.05, pop=6, extra="").replace("angle = 0.0", f"angle = {UP}")
    with pytest.raises(ScenarioError, match="start.angle") as info:
        trunkrs.Scenario.from_toml(text, "f")
    assert INSIDE in str(info.value)


def test_replace_and_keyword_overrides_refuse_it() -> None:
    sc = small()
    with pytest.raises(ScenarioError, match="start.angle"):
        sc.replace(angle=UP)
    with pytest.raises(ScenarioError, match="start.angle"):
        trunkrs.simulate(sc, angle=UP)
    # An obstacle moved over the straight start at angle 0.
    with pytest.raises(ScenarioError, match="start.angle") as info:
        trunkrs.simulate(sc, obstacles=[[0.1, 0.0, 0.02]])
    assert INSIDE in str(info.value)
    with pytest.raises(ScenarioError, match="obstacle\\[0\\].radius"):
        trunkrs.simulate(sc, obstacles=[[0.1, 0.1, -0.02]])
    with pytest.raises(ScenarioError, match="torque.value"):
        trunkrs.simulate(sc, torque=float("nan"))


def test_batch_items_are_checked_before_anything_runs() -> None:
    sc = small()
    with pytest.raises(ScenarioError, match="batch item 2"):
        trunkrs.simulate_batch(sc, angles=[0.0, 0.1, UP])
    out = trunkrs.simulate_batch(sc, angles=[0.0, UP], raise_on_error=False)
    assert isinstance(out[0], trunkrs.Trajectory)
    assert isinstance(out[1], ScenarioError) and "batch item 1" in str(out[1])
    layouts = [np.zeros((0, 3)), np.array([[0.1, 0.0, 0.02]])]
    with pytest.raises(ScenarioError, match="start.angle.*batch item 1"):
        trunkrs.simulate_batch(sc, obstacle_layouts=layouts)


def test_trunkrs_simulate_angle_flag_refuses_it(tmp_path: Path, capsys) -> None:
    sc = scenario(tmp_path)
    out = tmp_path / "t.csv"
    assert main(["simulate", str(sc), "--angle", str(UP), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "start.angle" in err and INSIDE in err
    assert not out.exists()


def test_trunk_plan_simulate_angle_flag_refuses_it(tmp_path: Path) -> None:
    binary = build_binary()
    sc = scenario(tmp_path)
    out = tmp_path / "t.csv"
    r = subprocess.run(
        [str(binary), "simulate", str(sc), "--angle", str(UP), "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2, r.stderr
    assert "start.angle" in r.stderr and INSIDE in r.stderr
    assert not out.exists()


def test_scene_extractor_refuses_an_obstacle_over_the_start_pose(tmp_path: Path) -> None:
    from trunkrs.vision.errors import SceneError
    from trunkrs.vision.scene import Obstacle, Scene, write_scenario

    out = tmp_path / "scene.toml"
    over_start = Scene([Obstacle(0.1, 0.0, 0.03)], (0.1, 0.2), (0.4, 0.0), 0.0)
    with pytest.raises(SceneError, match="start.angle"):
        write_scenario(out, over_start)
    bad_radius = Scene([Obstacle(0.1, 0.2, -0.03)], (0.1, 0.2), (0.4, 0.0), 0.0)
    with pytest.raises(SceneError, match="obstacle\\[0\\].radius"):
        write_scenario(out, bad_radius)
    nan_target = Scene([], (float("nan"), 0.2), (0.4, 0.0), 0.0)
    with pytest.raises(SceneError, match="target.x"):
        write_scenario(out, nan_target)
    assert not out.exists()
    write_scenario(out, Scene([Obstacle(0.1, 0.2, 0.03)], (0.1, 0.2), (0.4, 0.0), 0.0))
    assert trunkrs.load_scenario(out).obstacles.shape == (1, 3)


def test_contact_model_override_is_validated_and_round_trips() -> None:
    sc = trunkrs.load_scenario(Path(__file__).parent.parent / "examples" / "fig1.toml")
    rigid = sc.replace(contact_model="rigid")
    assert rigid.contact["model"] == "rigid"
    assert trunkrs.Scenario.from_toml(rigid.to_toml()).contact["model"] == "rigid"
    with pytest.raises(ScenarioError, match="contact_model.*soft"):
        sc.replace(contact_model="soft")

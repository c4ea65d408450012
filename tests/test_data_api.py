"""The data API at the Python boundary: scenarios as dicts (to_dict, from_dict, replace with any
file key), the core's kinematics and closest approach, and the TOML writer, each checked against
what the core itself does or against a formula written here."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from trunkrs import ScenarioError, _core, load_scenario, simulate
from trunkrs.simulation import toml_text

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_a_scenario_survives_the_round_trip_through_a_dict(path: Path) -> None:
    sc = load_scenario(path)
    doc = sc.to_dict()
    assert list(doc)[:2] == ["chain", "start"]  # file order, not sorted
    back = _core.Scenario.from_dict(doc)
    assert back.to_toml() == sc.to_toml()
    assert back.to_json() == sc.to_json()


def test_from_dict_uses_the_file_reader_and_names_the_key() -> None:
    doc = load_scenario(EXAMPLES[0]).to_dict()
    doc["chain"]["length"] = -0.4
    with pytest.raises(ScenarioError, match=r"chain\.length.*-0\.4"):
        _core.Scenario.from_dict(doc)
    doc["chain"]["length"] = {1, 2}
    with pytest.raises(ScenarioError, match=r"chain\.length"):
        _core.Scenario.from_dict(doc)
    doc["chain"]["length"] = 0.4
    doc["chain"]["colour"] = "red"
    with pytest.raises(ScenarioError, match="colour"):
        _core.Scenario.from_dict(doc)
    with pytest.raises(ScenarioError, match="doc"):
        _core.Scenario.from_dict([1, 2])  # type: ignore[arg-type]
    with pytest.raises(ScenarioError, match=r"chain\.mass.*None"):
        _core.Scenario.from_dict({"chain": {"links": 3, "length": 0.3, "mass": None}})


def test_numpy_values_are_taken_as_plain_numbers() -> None:
    doc = load_scenario(EXAMPLES[0]).to_dict()
    n = int(doc["chain"]["links"])
    doc["chain"]["links"] = np.int64(n)
    doc["start"] = {"angles": np.linspace(0.0, 0.1, n)}
    sc = _core.Scenario.from_dict(doc)
    assert sc.n_links == n
    np.testing.assert_array_equal(sc.start_angles, np.linspace(0.0, 0.1, n))


def test_replace_reaches_every_key_of_the_file() -> None:
    sc = load_scenario(EXAMPLES[0])
    out = sc.replace(contact_friction=1.0, chain_damping=0.004, **{"sim.max_step": 1e-3})
    assert out.contact["friction"] == 1.0
    np.testing.assert_allclose(out.chain["damping"], 0.004)
    assert out.sim["solver"]["max_step"] == 1e-3
    # The fixed keywords still apply, after the table keys.
    both = sc.replace(torque=0.05, torque_kind="constant", torque_value=0.07)
    assert both.torque == {"kind": "constant", "value": 0.05}
    # None removes a key, so its default applies.
    assert (
        sc.replace(plan_seed=123).replace(plan_seed=None).plan["seed"]
        == sc.replace(plan_seed=None).plan["seed"]
    )
    # A straight start replaced by a bent one: the two keys exclude each other.
    n = sc.n_links
    bent = sc.replace(start_angle=None, start_angles=[0.01 * i for i in range(n)])
    np.testing.assert_allclose(bent.start_angles, [0.01 * i for i in range(n)])
    with pytest.raises(ScenarioError, match="start"):
        sc.replace(start_angles=[0.0] * n)


def test_replace_refuses_unknown_keywords_and_bad_values_by_name() -> None:
    sc = load_scenario(EXAMPLES[0])
    with pytest.raises(ScenarioError, match="frobnicate.*not a keyword"):
        sc.replace(frobnicate=1)
    with pytest.raises(ScenarioError, match=r"chain\.links"):
        sc.replace(chain_links="many")
    with pytest.raises(ScenarioError, match=r"contact\.friction"):
        sc.replace(contact_friction=-1.0)


def test_joint_positions_are_the_simulators_own() -> None:
    sc = load_scenario(Path(__file__).resolve().parents[1] / "examples" / "fig1.toml")
    tr = simulate(sc.replace(duration=0.05))
    joints = _core.joint_positions(sc.link_lengths, tr.theta)
    assert joints.shape == (len(tr.t), sc.n_links + 1, 2)
    np.testing.assert_array_equal(joints[:, 0], 0.0)
    # The tip the simulator reports is computed by the same kinematics, bit for bit.
    np.testing.assert_array_equal(joints[:, -1], tr.tip)
    np.testing.assert_array_equal(tr.joints, joints)
    # And it is the formula p_i = p_{i-1} + L_i (cos, sin) (to rounding).
    steps = np.stack([np.cos(tr.theta), np.sin(tr.theta)], -1) * sc.link_lengths[:, None]
    np.testing.assert_allclose(joints[:, 1:], np.cumsum(steps, axis=1), atol=1e-15)
    # Any leading shape.
    batch = _core.joint_positions(sc.link_lengths, tr.theta[:6].reshape(2, 3, -1))
    np.testing.assert_array_equal(batch.reshape(6, sc.n_links + 1, 2), joints[:6])


def test_joint_positions_refuse_bad_shapes() -> None:
    with pytest.raises(ScenarioError, match="theta"):
        _core.joint_positions(np.ones(3), np.zeros((4, 2)))
    with pytest.raises(ScenarioError, match="lengths"):
        _core.joint_positions(np.array([0.1, -0.1]), np.zeros(2))


def brute_closest(t: np.ndarray, xy: np.ndarray, target: tuple[float, float]) -> float:
    """Distance of the target to the polyline, by dense sampling of every segment."""
    f = np.linspace(0.0, 1.0, 20001)[:, None, None]
    pts = xy[:-1][None] + f * (xy[1:] - xy[:-1])[None]
    return float(np.min(np.hypot(pts[..., 0] - target[0], pts[..., 1] - target[1])))


def test_closest_approach_is_exact_between_samples() -> None:
    c = _core.closest_approach(np.array([0.0, 1.0]), np.array([[0.0, 0.0], [1.0, 0.0]]), (0.5, 1))
    assert c == {"t": 0.5, "tip": (0.5, 0.0), "distance": 1.0}
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.01, 0.02, 40))
    xy = np.cumsum(rng.normal(0.0, 0.01, (40, 2)), axis=0)
    target = (0.02, -0.01)
    c = _core.closest_approach(t, xy, target)
    assert c is not None
    assert math.hypot(c["tip"][0] - target[0], c["tip"][1] - target[1]) == pytest.approx(
        c["distance"], abs=1e-15
    )
    assert c["distance"] == pytest.approx(brute_closest(t, xy, target), abs=1e-9)
    assert c["distance"] <= brute_closest(t, xy, target) + 1e-15
    # In a window, only that part of the path counts; outside every sample, none.
    w = (t[10], t[20])
    cw = _core.closest_approach(t, xy, target, window=w)
    assert cw is not None and w[0] <= cw["t"] <= w[1]
    assert cw["distance"] == pytest.approx(brute_closest(t[10:21], xy[10:21], target), abs=1e-9)
    assert _core.closest_approach(t, xy, target, window=(t[-1] + 1, t[-1] + 2)) is None


def test_closest_approach_matches_the_planner_on_a_simulation() -> None:
    sc = load_scenario(Path(__file__).resolve().parents[1] / "examples" / "fig4.toml")
    tr = simulate(sc)
    c = _core.closest_approach(tr.t, tr.tip, (sc.target["x"], sc.target["y"]))
    assert c is not None
    # The planner's cost of the same motion (its PlanProblem evaluates Eq. 7 on the same path).
    prob = _core.PlanProblem(sc, screen=False)
    x = np.array([[sc.torque["value"], float(sc.start_angles[0])]])
    assert prob.cost(x, repair=False, verified=True)[0] == pytest.approx(c["distance"], rel=1e-9)


def test_closest_approach_refuses_what_it_cannot_measure() -> None:
    t, xy = np.array([0.0, 1.0]), np.zeros((2, 2))
    with pytest.raises(ScenarioError, match="tip"):
        _core.closest_approach(t, np.zeros((3, 2)), (0, 0))
    with pytest.raises(ScenarioError, match=r"t\[1\]"):
        _core.closest_approach(np.array([1.0, 0.0]), xy, (0, 0))
    with pytest.raises(ScenarioError, match=r"tip\[1\]"):
        _core.closest_approach(t, np.array([[0.0, 0.0], [np.nan, 0.0]]), (0, 0))
    with pytest.raises(ScenarioError, match="window"):
        _core.closest_approach(t, xy, (0, 0), window=(1.0, 0.0))


def test_the_toml_writer_keeps_types_and_only_the_keys_given() -> None:
    doc = {
        "chain": {"links": 12, "length": 0.5},
        "contact": {"friction": math.inf},
        "obstacle": [{"x": 0.1, "y": 0.2, "radius": 0.03}, {"x": -0.1, "y": 0.2, "radius": 0.02}],
    }
    text = toml_text(doc, "made here")
    assert text.startswith("# made here\n")
    assert "links = 12\n" in text and "length = 0.5\n" in text and "friction = inf" in text
    assert text.count("[[obstacle]]") == 2
    sc = _core.Scenario.from_toml(text)
    assert sc.n_links == 12 and math.isinf(sc.replace().to_dict()["contact"]["friction"])

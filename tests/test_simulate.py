"""The Python surface of the simulator: scenarios, errors, trajectories, batches, CSV."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import trunkrs

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

SMALL = """
[chain]
links = 4
length = 0.16
mass = 0.012
damping = 5e-3
[start]
angle = 0.0
[torque]
kind = "constant"
value = 0.02
[[obstacle]]
x = 0.06
y = 0.08
radius = 0.02
[sim]
duration = 0.25
output_dt = 0.001
"""


def small() -> trunkrs.Scenario:
    return trunkrs.Scenario.from_toml(SMALL, "small")


def test_fig1_example_strikes_the_obstacle_near_0_3_s() -> None:
    traj = trunkrs.simulate(trunkrs.load_scenario(EXAMPLES / "fig1.toml"))
    assert traj.theta.shape == (501, 10) and traj.tip.shape == (501, 2)
    onsets = [e for e in traj.events if e.kind == "onset"]
    assert onsets, "the chain must touch the obstacle"
    assert 0.25 < onsets[0].t < 0.35
    # The chain's geometry is consistent: tip = last joint, link lengths preserved.
    j = traj.joints
    assert np.allclose(j[:, -1], traj.tip, atol=1e-12)
    assert np.allclose(np.linalg.norm(np.diff(j, axis=1), axis=2), 0.04, atol=1e-12)
    assert traj.max_depth.max() < 1e-5


def test_fig1_with_the_default_friction_sticks_and_reaches_the_obstacles_shadow() -> None:
    # examples/fig1.toml carries only the paper's values; the defaults give mu = 10. The paper's
    # contact point does not move (§5.2): at least 90 % of the contact time must stick, and the
    # tip must enter the obstacle's shadow seen from the base (issue 17, "Done when").
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml")
    assert sc.contact["friction"] == 10.0
    for model in ("penalty", "rigid"):
        traj = trunkrs.simulate(sc.replace(contact_model=model))
        stuck, slip = traj.stats["time_stuck_s"], traj.stats["time_slip_s"]
        assert 0.18 < stuck + slip < 0.21, (model, stuck, slip)
        assert stuck >= 0.9 * (stuck + slip), (model, stuck, slip)
        x, y = traj.tip[:, 0], traj.tip[:, 1]
        polar = np.degrees(np.arctan2(y, x))
        half = np.degrees(np.arcsin(0.05 / 0.2))
        shadow = (np.abs(polar - 90.0) <= half) & (np.hypot(x, y) > 0.2)
        assert shadow.any(), (model, polar.max())
        assert traj.contact_summary().startswith("contact 0.19"), traj.contact_summary()
    # The old default, mu = 1, slides for the whole contact.
    slides = trunkrs.simulate(
        trunkrs.Scenario.from_toml(
            (EXAMPLES / "fig1.toml")
            .read_text()
            .replace("damping = 5e4", "damping = 5e4\nfriction = 1.0")
        )
    )
    assert slides.stats["time_stuck_s"] < 0.01 * slides.stats["time_slip_s"]


def test_rigid_contact_with_uncapped_friction_is_refused_at_load() -> None:
    text = SMALL + '[contact]\nmodel = "rigid"\nfriction = "inf"\n'
    with pytest.raises(trunkrs.ScenarioError, match=r"contact\.friction.*contact\.model"):
        trunkrs.Scenario.from_toml(text, "rigid-inf")
    penalty = trunkrs.Scenario.from_toml(SMALL + '[contact]\nfriction = "inf"\n', "penalty-inf")
    with pytest.raises(trunkrs.ScenarioError, match=r"contact\.friction"):
        penalty.replace(contact_model="rigid")


@pytest.mark.parametrize(
    ("edit", "key", "value"),
    [
        (("length = 0.16", "lenght = 0.16"), "lenght", "lenght"),
        (("mass = 0.012", "mass = -0.012"), "mass", "-0.012"),
        (("radius = 0.02", "radius = nan"), "radius", "NaN"),
        (("links = 4", "links = 0"), "links", "0"),
        (("x = 0.06", "x = 0.02\ny = 0.0\nradius = 0.01\n[[obstacle]]\nx = 0.06"), "start", "0"),
    ],
)
def test_bad_input_names_the_key_and_the_value(edit: tuple[str, str], key: str, value: str) -> None:
    text = SMALL.replace(*edit, 1)
    with pytest.raises(trunkrs.ScenarioError) as info:
        trunkrs.Scenario.from_toml(text, "bad")
    msg = str(info.value)
    assert key in msg and value.lower() in msg.lower(), msg


def test_missing_file_is_a_scenario_error(tmp_path: Path) -> None:
    with pytest.raises(trunkrs.ScenarioError):
        trunkrs.load_scenario(tmp_path / "nope.toml")


def test_replace_validates() -> None:
    with pytest.raises(trunkrs.ScenarioError, match="duration"):
        small().replace(duration=-1.0)
    assert small().replace(torque=0.03).n_links == 4


def test_batch_matches_single_runs_for_any_thread_count() -> None:
    sc = small()
    torques = [0.01, 0.02, 0.03, -0.02]
    angles = [0.0, 0.3, -0.2, -1.0]
    one = trunkrs.simulate_batch(sc, torques=torques, angles=angles, threads=1)
    two = trunkrs.simulate_batch(sc, torques=torques, angles=angles, threads=2)
    for k, (a, b) in enumerate(zip(one, two, strict=True)):
        single = trunkrs.simulate(sc, torque=torques[k], angle=angles[k])
        assert isinstance(a, trunkrs.Trajectory) and isinstance(b, trunkrs.Trajectory)
        assert np.array_equal(a.theta, b.theta) and np.array_equal(a.theta, single.theta)


def test_batch_over_obstacle_layouts_and_error_isolation() -> None:
    sc = small()
    layouts = [np.array([[0.06, 0.08, 0.02]]), np.zeros((0, 3)), np.array([[0.06, 0.08, -1.0]])]
    out = trunkrs.simulate_batch(sc, obstacle_layouts=layouts, raise_on_error=False)
    assert isinstance(out[0], trunkrs.Trajectory) and isinstance(out[1], trunkrs.Trajectory)
    assert out[0].n_contacts.max() > 0 and out[1].n_contacts.max() == 0
    assert isinstance(out[2], trunkrs.ScenarioError) and "radius" in str(out[2])
    with pytest.raises(trunkrs.ScenarioError):
        trunkrs.simulate_batch(sc, torques=[0.1, 0.2], angles=[0.0])


def test_csv_has_the_design_header_and_one_row_per_sample(tmp_path: Path) -> None:
    traj = trunkrs.simulate(small())
    text = traj.to_csv(tmp_path / "t.csv")
    lines = text.splitlines()
    names = ["t"] + [f"theta_{i}" for i in range(1, 5)] + [f"omega_{i}" for i in range(1, 5)]
    assert lines[0].split(",") == names + ["tip_x", "tip_y", "n_contacts"]
    assert len(lines) == len(traj) + 1
    data = np.loadtxt(tmp_path / "t.csv", delimiter=",", skiprows=1)
    assert np.array_equal(data[:, 1:5], traj.theta) and np.array_equal(data[:, -3:-1], traj.tip)


def build_binary() -> Path:
    """Build (or confirm up to date) the trunk-plan binary of this checkout and return its path."""
    subprocess.run(["cargo", "build", "-q", "-p", "trunkrs-cli"], cwd=ROOT, check=True)
    return ROOT / "target" / "debug" / "trunk-plan"


def test_rust_binary_and_python_write_the_same_csv(tmp_path: Path) -> None:
    binary = build_binary()
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL)
    out = tmp_path / "rust.csv"
    subprocess.run([str(binary), "simulate", str(scenario), "--out", str(out)], check=True)
    traj = trunkrs.simulate(trunkrs.load_scenario(scenario))
    assert out.read_text() == traj.to_csv()
    # Both tools' summary lines carry the same contact summary.
    rust = subprocess.run(
        [str(binary), "simulate", str(scenario), "--out", str(out)],
        check=True,
        capture_output=True,
        text=True,
    )
    summary = traj.contact_summary()
    assert summary.startswith("contact ") and "stuck" in summary, summary
    assert summary in rust.stderr, rust.stderr


def test_cli_simulate_writes_csv_and_plot(tmp_path: Path, capsys) -> None:
    from trunkrs.cli import main

    code = main(
        [
            "simulate",
            str(EXAMPLES / "free_swing.toml"),
            "--out",
            str(tmp_path / "f.csv"),
            "--plot",
            str(tmp_path / "f.png"),
        ]
    )
    assert code == 0
    assert "no contact" in capsys.readouterr().out
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "f.csv").stat().st_size > 1000


def test_cli_reports_bad_scenarios_with_exit_code_2(tmp_path: Path, capsys) -> None:
    from trunkrs.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("radius = 0.02", "radius = -0.02"))
    assert main(["simulate", str(bad)]) == 2
    assert "radius" in capsys.readouterr().err


def _spin_past(clearance_m: float) -> str:
    """A straight, undamped 6-link chain spinning freely at 5 rad/s (a rigid rotation) whose tip
    passes an obstacle with ``clearance_m`` to spare at t = 0.16 s."""
    d = 0.24 + 0.02 + clearance_m
    return f"""
[chain]
links = 6
length = 0.24
mass = 0.018
damping = 0.0
[start]
angle = 0.0
rates = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
[torque]
value = 0.0
[[obstacle]]
x = {float(d * np.cos(0.8))!r}
y = {float(d * np.sin(0.8))!r}
radius = 0.02
[sim]
duration = 0.3
"""


def test_a_graze_closer_than_the_error_control_resolves_is_reported(tmp_path: Path, capsys) -> None:
    traj = trunkrs.simulate(trunkrs.Scenario.from_toml(_spin_past(74e-9), "graze"))
    assert not traj.events
    st = traj.stats
    assert st["grazes"] == 1 and abs(st["graze_t_s"] - 0.16) < 1e-4, st
    assert abs(st["graze_clearance_m"] - 74e-9) < 5e-9, st
    assert traj.graze_summary().startswith("grazing at t = 0.160 s: clearance 7")
    assert traj.graze_summary().endswith("result sensitive")
    clear = trunkrs.simulate(trunkrs.Scenario.from_toml(_spin_past(1e-3), "clear"))
    assert clear.stats["grazes"] == 0 and clear.graze_summary() == ""
    # The summary line says so.
    from trunkrs.cli import main

    path = tmp_path / "graze.toml"
    path.write_text(_spin_past(74e-9))
    assert main(["simulate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "no contact; grazing at t = 0.160 s: clearance 7" in out, out


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"torques": ...}, "`torques`: Ellipsis"),
        ({"angles": "abc"}, "`angles`: 'abc'"),
        ({"obstacle_layouts": ...}, "`obstacle_layouts`: Ellipsis"),
        ({"obstacle_layouts": 5}, "`obstacle_layouts`: 5"),
    ],
)
def test_a_batch_placeholder_is_a_named_error_not_a_type_error(kwargs, field) -> None:
    # A literal `torques=...` copied from a sketch is refused naming the argument and value.
    sc = trunkrs.load_scenario(EXAMPLES / "fig1.toml")
    with pytest.raises(trunkrs.errors.ScenarioError, match=field):
        trunkrs.simulate_batch(sc, **kwargs)

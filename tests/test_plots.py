"""The pictures' geometry: contact onsets drawn where the contact is, chains rebuilt from a
trajectory CSV, the gate zoom around the gates, and each figure written."""

from __future__ import annotations

import numpy as np
import pytest
import trunkrs
from trunkrs.cli.cmd_compare import read_simulated_theta, read_simulated_tip, simulated_joints
from trunkrs.planner.plots import _gate_box
from trunkrs.plots import _contact_points, _onset_label, animate_trajectory, plot_trajectory
from trunkrs.vision.plots import _at_times, plot_comparison

FIG1 = "examples/fig1.toml"


@pytest.fixture(scope="module")
def fig1() -> tuple[object, trunkrs.Trajectory]:
    sc = trunkrs.load_scenario(FIG1)
    return sc, trunkrs.simulate(sc)


def test_onsets_are_drawn_on_the_obstacle(fig1) -> None:
    sc, traj = fig1
    onsets = _contact_points(traj)
    assert len(onsets) == sum(e.kind == "onset" for e in traj.events) >= 1
    (x, y, r) = np.asarray(sc.obstacles)[0]
    for t, xy, link in onsets:
        assert 0 < t <= traj.t[-1] and 1 <= link <= traj.n_links
        # The contact law starts at the circle (the chain has no thickness here); 1 ms output
        # sampling moves the interpolated point by well under a millimetre.
        assert abs(np.hypot(xy[0] - x, xy[1] - y) - r) < 1e-3
    assert f"{onsets[0][0]:.3f}" in _onset_label(onsets)


def test_simulate_plot_is_written(fig1, tmp_path) -> None:
    sc, traj = fig1
    out = plot_trajectory(traj, sc.obstacles, tmp_path / "f.png", snapshots=20)
    assert out.stat().st_size > 10_000


def test_chain_rebuilt_from_a_trajectory_csv(fig1, tmp_path) -> None:
    sc, traj = fig1
    path = tmp_path / "traj.csv"
    traj.to_csv(path)
    t, tip = read_simulated_tip(str(path))
    joints = simulated_joints(read_simulated_theta(str(path)), tip)
    np.testing.assert_allclose(joints[:, -1], tip, atol=1e-9)
    np.testing.assert_allclose(joints, traj.joints, atol=1e-6)


def test_time_marks_interpolate_and_leave_gaps() -> None:
    t = np.array([0.0, 1.0, 2.0])
    xy = np.array([[0.0, 0.0], [1.0, 2.0], [np.nan, np.nan]])
    got = _at_times(t, xy, np.array([0.5, 1.0, 1.5]))
    np.testing.assert_allclose(got[:2], [[0.5, 1.0], [1.0, 2.0]])
    assert np.isnan(got[2]).all()  # beyond the last valid sample: no mark is invented


def test_comparison_plot_with_chain_and_marks(fig1, tmp_path) -> None:
    _sc, traj = fig1
    out = plot_comparison(
        traj.tip + 0.002,
        traj.tip,
        tmp_path / "cmp.png",
        t_exp_s=traj.t,
        t_sim_s=traj.t,
        joints_sim_m=traj.joints,
    )
    assert out.stat().st_size > 10_000


def test_gate_box_covers_the_gates_only() -> None:
    obstacles = np.array([[0.05, 0.25, 0.01], [0.13, 0.25, 0.01], [0.0, 0.0, 0.02]])
    roles = [{"avoid": True}, {"avoid": True}, {"movable": True}]
    (x0, x1), (y0, y1) = _gate_box(obstacles, roles)
    assert x0 < 0.0301 and x1 > 0.1499 and y0 < 0.24 and y1 > 0.26  # gates plus a radius
    assert not (x0 <= 0.0 <= x1 and y0 <= 0.0 <= y1)  # the placed obstacle is not what is zoomed
    assert _gate_box(obstacles, [{}, {}, {}]) is None


def test_animation_gif_has_the_frames_asked(fig1, tmp_path) -> None:
    from PIL import Image

    sc, traj = fig1
    out = animate_trajectory(
        traj.t, traj.joints, sc.obstacles, tmp_path / "a.gif", fps=10.0, speed=1.0, dpi=30
    )
    with Image.open(out) as im:
        assert im.n_frames == 6  # 0.5 s of motion in real time at 10 frames/s, + 1


def test_animate_refuses_before_any_work(fig1, tmp_path, monkeypatch, capsys) -> None:
    from matplotlib import animation
    from trunkrs.cli import main

    sc, traj = fig1
    csv = tmp_path / "traj.csv"
    traj.to_csv(csv)
    assert main(["animate", str(csv), "--out", str(tmp_path / "a.avi")]) == 2
    assert "must end in .gif or .mp4" in capsys.readouterr().err
    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    assert main(["animate", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "a.mp4")]) == 2
    err = capsys.readouterr().err
    assert "ffmpeg" in err and "missing.csv" not in err  # refused before the input is even read
    assert not list(tmp_path.glob("a.*"))

"""Outputs are checked before the work, messages name the real cause, both CLIs share one
exit-code table, and the small API additions (versions, Scenario accessors, Trajectory repr,
PlanResult.simulate, compare) behave."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import trunkrs
from cli_process import SMALL, build_binary, env, scenario, trunkrs_cmd
from trunkrs.cli import main
from trunkrs.errors import PlanError, ScenarioError
from trunkrs.planner.api import cost_map, plan


def small(extra: str = "") -> trunkrs.Scenario:
    return trunkrs.Scenario.from_toml(SMALL.format(duration=0.05, pop=6, extra=extra), "small")


# ----------------------------------------------------------------------------------- outputs


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "{sc}", "--json", "{missing}/p.json", "-q"],
        ["plan", "{sc}", "--plot", "{missing}/p.png", "-q"],
        ["map", "{sc}", "--plot", "{missing}/m.png", "-q"],
        ["map", "{sc}", "--plot", "{tmp}/m.png", "--npz", "{missing}/m.npz", "-q"],
        ["simulate", "{sc}", "--out", "{missing}/t.csv"],
    ],
)
def test_an_unwritable_output_fails_before_any_work(tmp_path: Path, capsys, argv) -> None:
    sc = scenario(tmp_path, slow=True)  # any simulation would take minutes
    fill = {"sc": sc, "missing": tmp_path / "no" / "such", "tmp": tmp_path}
    t0 = time.monotonic()
    assert main([a.format(**fill) for a in argv]) == 2
    assert time.monotonic() - t0 < 5
    assert "does not exist" in capsys.readouterr().err


def test_a_directory_as_output_or_input_is_named_as_such(tmp_path: Path, capsys) -> None:
    sc = scenario(tmp_path)
    assert main(["simulate", str(sc), "--out", str(tmp_path)]) == 2
    assert "is a directory, not a file" in capsys.readouterr().err
    assert main(["simulate", str(tmp_path)]) == 2
    assert "is a directory, not a scenario file" in capsys.readouterr().err
    from trunkrs.vision import Calibration
    from trunkrs.vision.errors import CalibrationError

    with pytest.raises(CalibrationError, match="is a directory, not a file"):
        Calibration.load(tmp_path)


def test_trunk_plan_checks_outputs_first_and_writes_atomically(tmp_path: Path) -> None:
    binary = build_binary()
    sc = scenario(tmp_path, slow=True)
    r = subprocess.run(
        [str(binary), "simulate", str(sc), "--out", str(tmp_path / "no" / "t.csv")],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode == 2 and "does not exist" in r.stderr
    ok = scenario(tmp_path, "ok.toml")
    out = tmp_path / "t.csv"
    r = subprocess.run([str(binary), "simulate", str(ok), "--out", str(out)], capture_output=True)
    assert r.returncode == 0 and out.read_text().startswith("t,theta_1")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.toml", "s.toml", "t.csv"]


def test_python_writes_are_atomic(tmp_path: Path) -> None:
    from trunkrs.outputs import atomic_path

    target = tmp_path / "keep.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("crash mid-write")
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


# ------------------------------------------------------------------------- exit codes, versions


@pytest.mark.parametrize(
    ("extra", "code", "text"),
    [("max_steps = 1", 3, "step budget"), ("rtol = 2.0", 2, "sim.rtol")],
)
def test_both_clis_use_one_exit_code_table(tmp_path: Path, extra, code, text) -> None:
    sc = tmp_path / "s.toml"
    sc.write_text(SMALL.format(duration=0.05, pop=6, extra=extra))
    py = subprocess.run(
        trunkrs_cmd("simulate", sc), capture_output=True, text=True, env=env(), timeout=60
    )
    rs = subprocess.run(
        [str(build_binary()), "simulate", str(sc), "--out", str(tmp_path / "t.csv")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (py.returncode, rs.returncode) == (code, code), (py.stderr, rs.stderr)
    assert text in py.stderr and text in rs.stderr
    assert "Traceback" not in py.stderr


def test_versions(capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("trunkrs ") and f"core {trunkrs._core.core_version()}" in out
    r = subprocess.run([str(build_binary()), "--version"], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == f"trunk-plan {trunkrs._core.core_version()}"


# ---------------------------------------------------------------------------------- messages


def test_negative_and_wrongly_typed_integers_name_the_argument() -> None:
    sc = small()
    with pytest.raises(PlanError, match="`plan.generations`: -1"):
        plan(sc, generations=-1, progress=False)
    with pytest.raises(PlanError, match="`plan.seed`: -1"):
        plan(sc, seed=-1, progress=False)
    with pytest.raises(PlanError, match="`threads`: -1"):
        plan(sc, threads=-1, progress=False)
    with pytest.raises(PlanError, match="`plan.population`: '10'.*not str"):
        plan(sc, population="10", progress=False)
    with pytest.raises(ScenarioError, match="`threads`: -1"):
        trunkrs.simulate_batch(sc, torques=[0.01], threads=-1)
    with pytest.raises(PlanError, match="`threads`: -1"):
        cost_map(sc, 2, 2, threads=-1)
    with pytest.raises(ScenarioError, match="`torque`: 'a lot'"):
        trunkrs.simulate(sc, torque="a lot")
    # And straight at the compiled core (no OverflowError).
    with pytest.raises(PlanError, match="plan.generations"):
        trunkrs._core.plan(sc, generations=-1)


def test_an_obstacle_over_the_base_blames_the_obstacle() -> None:
    text = SMALL.format(duration=0.05, pop=6, extra="").replace("y = 0.08", "y = 0.01")
    with pytest.raises(ScenarioError, match="obstacle\\[0\\].*covers the base joint"):
        trunkrs.Scenario.from_toml(text, "t")


def test_track_fps_zero_says_so() -> None:
    from trunkrs.vision import Calibration  # noqa: F401 (import check)
    from trunkrs.vision.errors import TrackingError
    from trunkrs.vision.video_track import track_video

    with pytest.raises(TrackingError, match="invalid value for `fps`: 0.0 \\(must be a frame"):
        track_video("missing.avi", None, fps=0.0)  # type: ignore[arg-type]


def test_a_swapped_board_is_warned_about(tmp_path: Path, capsys) -> None:
    rc = main(
        ["calibrate", str(tmp_path / "a.png"), "--board", "6x9", "--square", "0.03"]
        + [
            "--out",
            str(tmp_path / "c.json"),
        ]
    )
    err = capsys.readouterr().err
    assert rc == 2 and "pass --board 9x6, or x and y are swapped" in err


# ------------------------------------------------------------------------------ small things


def test_scenario_accessors_match_the_file() -> None:
    sc = small()
    assert sc.n_links == 4 and np.allclose(sc.link_lengths, 0.04)
    assert np.allclose(sc.link_masses, 0.003)
    assert np.array_equal(sc.obstacles, [[0.0, 0.08, 0.02]])
    assert sc.torque == {"kind": "constant", "value": 0.02}
    assert np.array_equal(sc.start_angles, np.zeros(4)) and not sc.start_rates.any()
    assert sc.sim["duration"] == 0.05 and sc.sim == json.loads(sc.to_json())["sim"]
    assert sc.target["x"] == -0.05 and sc.plan["population"] == 6
    assert sc.contact["friction"] == 10.0 and sc.thickness == 0.0
    assert sc.chain["damping"] == [0.005] * 4
    assert trunkrs.Scenario.from_toml("[chain]\nlinks = 2\nlength = 0.1\n", "t").target is None


def test_trajectory_repr_is_short() -> None:
    text = repr(trunkrs.simulate(small()))
    assert text.startswith("Trajectory(n_links=4, samples=51, t=[0, 0.05] s, final tip=(")
    assert len(text) < 160


def test_plan_result_simulate_returns_the_best_plans_trajectory() -> None:
    sc = small()
    r = plan(sc, population=4, generations=1, progress=False)
    traj = r.simulate()
    direct = trunkrs.simulate(sc, torque=r.torque, angle=r.angle)
    assert np.array_equal(traj.theta, direct.theta)
    d = float(np.min(np.hypot(*(traj.tip - [r.target["x"], r.target["y"]]).T)))
    assert d == pytest.approx(r.distance, rel=0.02, abs=1e-4)
    from trunkrs.planner.api import PlanResult

    again = PlanResult.from_dict(json.loads(r.to_json()))
    with pytest.raises(PlanError, match="pass simulate\\(scenario\\)"):
        again.simulate()
    assert np.array_equal(again.simulate(sc).theta, traj.theta)


def test_compare_command_reports_and_plots(tmp_path: Path, capsys) -> None:
    from trunkrs.vision.video_track import TipTrajectory

    sc_path = scenario(tmp_path, duration=0.2)
    sim = tmp_path / "sim.csv"
    assert main(["simulate", str(sc_path), "--out", str(sim)]) == 0
    traj = trunkrs.simulate(trunkrs.load_scenario(sc_path))
    n = len(traj)
    # The "experiment": the simulated tip, 10 ms late, sampled like a tracker would write it.
    exp = TipTrajectory(
        frame=np.arange(n + 10),
        time_s=np.arange(n + 10) * 1e-3,
        x_m=np.r_[np.full(10, traj.tip[0, 0]), traj.tip[:, 0]],
        y_m=np.r_[np.full(10, traj.tip[0, 1]), traj.tip[:, 1]],
        u_px=np.zeros(n + 10),
        v_px=np.zeros(n + 10),
        area_px=np.ones(n + 10),
        status=np.array(["ok"] * (n + 10), dtype=object),
        fps=1000.0,
    )
    track = tmp_path / "track.csv"
    exp.to_csv(track)
    png = tmp_path / "cmp.png"
    capsys.readouterr()
    argv = ["compare", str(track), str(sim), "--scenario", str(sc_path), "--plot", str(png)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    offset = float(out.split("time offset ")[1].split(" s")[0])
    assert offset == pytest.approx(-0.010, abs=1.5e-3)  # the start detector's resolution
    rms = float(out.split("RMS deviation ")[1].split(" mm")[0])
    assert rms < 1.0  # the same path, once aligned
    assert "experiment: closest approach" in out and png.stat().st_size > 10_000


def test_progress_lines_when_stderr_is_not_a_terminal(capsys, monkeypatch) -> None:
    import trunkrs.progress as progress

    monkeypatch.setattr(progress, "LINE_INTERVAL_S", 0.0)
    seen: list[int] = []
    sc = small().replace(duration=0.2)
    out = trunkrs.simulate_batch(sc, torques=[0.01, 0.02, 0.03, 0.04], progress=seen.append)
    assert len(out) == 4 and all(0 <= d <= 4 for d in seen) and seen == sorted(seen)
    trunkrs.simulate_batch(sc, torques=[0.01, 0.02, 0.03, 0.04, 0.05, 0.06], progress=True)
    p = progress.Progress("work", 10, "sim")
    p.update(4, best="1 mm")
    p.close()
    err = capsys.readouterr().err
    assert "work: 4/10 sim in 0 s, about 0 s left (best 1 mm)" in err
    quiet = progress.Progress("silent", 10, quiet=True)
    quiet.update(5)
    assert capsys.readouterr().err == ""

"""The three CLI commands end to end on the rendered files."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tomllib
from trunkrs.cli import main
from trunkrs.vision import Calibration, TipTrajectory
from trunkrs.vision import render as vr


@pytest.fixture(scope="module")
def cli_calib(synth, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "calib.json"
    args = [str(p) for p in synth.calib_images]
    assert (
        main(["calibrate", *args, "--board", "9x6", "--square", str(vr.SQUARE), "--out", str(out)])
        == 0
    )
    return out


def test_calibrate_track_scene(synth, cli_calib, tmp_path, capsys):
    cal = Calibration.load(cli_calib)
    assert cal.rms_px < 0.5 and cal.origin_source == "origin_marker"

    csv = tmp_path / "tip.csv"
    assert (
        main(["track", str(synth.video), "--calib", str(cli_calib), "--out", str(csv), "--plot"])
        == 0
    )
    assert csv.with_suffix(".png").stat().st_size > 10_000
    traj = TipTrajectory.from_csv(csv)
    ok = traj.valid
    rms = np.sqrt(np.mean(np.sum((traj.xy_m[ok] - synth.tip_truth[ok]) ** 2, axis=1)))
    assert rms < 1e-3
    assert set(np.nonzero(~ok)[0]) == set(synth.hidden)

    toml = tmp_path / "scene.toml"
    assert main(["scene", str(synth.snapshot), "--calib", str(cli_calib), "--out", str(toml)]) == 0
    doc = tomllib.loads(toml.read_text())
    tip = synth.tip_truth[0]
    assert abs(math.degrees(doc["start"]["angle"] - math.atan2(tip[1], tip[0]))) < 1.0
    assert (
        math.hypot(
            doc["target"]["x"] - synth.scene.target[0], doc["target"]["y"] - synth.scene.target[1]
        )
        < 2e-3
    )
    assert len(doc["obstacle"]) == 2
    out = capsys.readouterr().out
    assert "tracked" in out and "obstacle" in out


def test_scene_with_template(synth, cli_calib, tmp_path):
    tpl = tmp_path / "tpl.toml"
    tpl.write_text('[chain]\nlinks = 8\nlength = 0.35\n[torque]\nkind = "constant"\nvalue = 0.05\n')
    out = tmp_path / "s.toml"
    rc = main(
        [
            "scene",
            str(synth.snapshot),
            "--calib",
            str(cli_calib),
            "--out",
            str(out),
            "--template",
            str(tpl),
            "--obstacle-radius",
            "0.04",
        ]
    )
    assert rc == 0
    doc = tomllib.loads(out.read_text())
    assert doc["chain"] == {"links": 8, "length": 0.35}
    assert all(o["radius"] == 0.04 for o in doc["obstacle"])


@pytest.mark.parametrize("command", ["track", "scene"])
def test_missing_or_wrong_calibration(synth, tmp_path, capsys, command):
    src = str(synth.video if command == "track" else synth.snapshot)
    out = str(tmp_path / "out")
    assert main([command, src, "--calib", str(tmp_path / "nope.json"), "--out", out]) == 2
    assert "does not exist" in capsys.readouterr().err
    wrong = tmp_path / "wrong.json"
    wrong.write_text('{"hello": 1}')
    assert main([command, src, "--calib", str(wrong), "--out", out]) == 2
    assert "not a trunkrs calibration" in capsys.readouterr().err


def test_calibrate_refuses_high_rms_unless_forced(synth, tmp_path, capsys):
    args = [str(p) for p in synth.calib_images]
    out = tmp_path / "c.json"
    base = ["calibrate", *args, "--board", "9x6", "--square", str(vr.SQUARE), "--out", str(out)]
    assert main([*base, "--max-rms", "0.001"]) == 2
    assert "--force" in capsys.readouterr().err and not out.exists()
    assert main([*base, "--max-rms", "0.001", "--force"]) == 0
    assert out.exists() and "reprojection RMS" in capsys.readouterr().out


def test_calibrate_with_plane_and_origin_offset(synth, tmp_path):
    out = tmp_path / "c.json"
    views = [str(p) for p in synth.calib_images[:-1]]
    rc = main(
        [
            "calibrate",
            *views,
            "--plane",
            str(synth.calib_images[-1]),
            "--board",
            "9x6",
            "--square",
            str(vr.SQUARE),
            "--origin-offset",
            "0.2,0.3",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    cal = Calibration.load(out)
    assert cal.origin_source == "board_offset"
    pts = np.array([[0.0, 0.0], [-0.25, -0.3]])
    assert np.abs(cal.pixel_to_world(synth.cam.project(pts)) - pts).max() < 1e-3


def test_bad_arguments_exit_with_usage_error(synth, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "calibrate",
                str(synth.calib_images[0]),
                "--board",
                "9by6",
                "--square",
                "0.03",
                "--out",
                str(tmp_path / "c.json"),
            ]
        )
    assert exc.value.code == 2


def test_demo_data_is_enough_to_calibrate_and_extract_a_scene(tmp_path, capsys):
    import json

    from trunkrs.cli import main

    demo = tmp_path / "demo"
    assert main(["demo-data", str(demo), "--frames", "3"]) == 0
    out = capsys.readouterr().out
    assert "trunkrs calibrate" in out and (demo / "README.txt").exists()
    boards = sorted(str(p) for p in demo.glob("board_*.png"))
    assert boards[-1].endswith("board_plane.png")  # the glob puts the plane view last
    calib = demo / "calib.json"
    argv = ["calibrate", *boards, "--board", "9x6", "--square", "0.03", "--out", str(calib)]
    assert main(argv) == 0
    scene = demo / "scene.toml"
    assert (
        main(["scene", str(demo / "snapshot.png"), "--calib", str(calib), "--out", str(scene)]) == 0
    )
    truth = json.loads((demo / "truth.json").read_text())
    import trunkrs

    sc = trunkrs.load_scenario(scene)
    found = sorted(map(tuple, sc.obstacles[:, :2].round(2)))
    assert found == sorted((round(x, 2), round(y, 2)) for x, y, _ in truth["obstacles_m"])

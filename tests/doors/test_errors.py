"""No panic and no traceback at any door (issue 19, "Panics and tracebacks"): every bad value,
file and stream is a typed error naming the flag (or key) and the value, exit status 2 (3 for a
solver failure), checked before the work; through the CLIs in a child process."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from cli_process import ROOT, build_binary, env, run, scenario, trunkrs_cmd

BIG = str(2**70)

HUGE_RATES = """
[chain]
links = 3
length = 0.3
mass = 0.03
[start]
angle = 0.0
rates = [1e155, 0.0, 0.0]
[torque]
kind = "piecewise"
times = [0.0, 0.01, 0.02]
values = [0.0, 0.05, 0.0]
[sim]
duration = 0.05
"""


def _clean(r: subprocess.CompletedProcess[str], code: int = 2) -> None:
    assert r.returncode == code, r.stderr
    for bad in ("Traceback", "panicked", "PanicException", "RuntimeError"):
        assert bad not in r.stderr, r.stderr


def test_the_torque_at_nan_time_panic_is_a_solver_error(tmp_path: Path) -> None:
    sc = tmp_path / "huge.toml"
    sc.write_text(HUGE_RATES)
    r = run(trunkrs_cmd("simulate", sc))
    _clean(r, 3)
    r = run([build_binary(), "simulate", sc, "--out", tmp_path / "o.csv"])
    _clean(r, 3)
    code = (
        "import sys, numpy as np, trunkrs\n"
        "sc = trunkrs.load_scenario(sys.argv[1])\n"
        "layouts = [np.zeros((0, 3)), np.array([[0.0, 5.0, 0.1]])]\n"
        "out = trunkrs.simulate_batch(sc, obstacle_layouts=layouts, raise_on_error=False)\n"
        "print([type(o).__name__ for o in out])\n"
    )
    r = run([sys.executable, "-c", code, sc])
    assert r.returncode == 0, r.stderr  # the batch is kept, each item its own error
    assert "SolverError" in r.stdout and "RuntimeError" not in r.stdout


def _flag_cases(tmp: Path) -> list[tuple[list[str], str]]:
    sc = scenario(tmp)
    return [
        (trunkrs_cmd("simulate", sc, "--plot", tmp / "fig.xyz"), "--plot"),
        (trunkrs_cmd("simulate", sc, "--plot", tmp / "fig"), "--plot"),
        (trunkrs_cmd("map", sc, "--plot", tmp / "map.bogus"), "--plot"),
        (trunkrs_cmd("plan", sc, "--seed", BIG), "--seed"),
        (trunkrs_cmd("plan", sc, "--seed", "-1"), "--seed"),
        (trunkrs_cmd("plan", sc, "--threads", BIG), "--threads"),
        (trunkrs_cmd("plan", sc, "--threads", "-1"), "--threads"),
        (trunkrs_cmd("plan", sc, "--max-evaluations", BIG), "--max-evaluations"),
        (trunkrs_cmd("plan", sc, "--population", BIG), "--population"),
        (trunkrs_cmd("map", sc, "--plot", tmp / "m.png", "--max-points", BIG), "--max-points"),
        (trunkrs_cmd("workspace", sc, "--seed", "-1", "--out", tmp / "w"), "--seed"),
        (trunkrs_cmd("validate", sc, "--json", tmp / "v.json", "--seed", "-1"), "--seed"),
        (trunkrs_cmd("robustness", sc, "--paths", "-1", "--out", tmp / "r"), "--paths"),
        (trunkrs_cmd("robustness", sc, "--free-runs", "-1", "--out", tmp / "r"), "--free-runs"),
        (
            trunkrs_cmd("calibrate", tmp / "a.png", "--board", "9x6", "--square", "0.02",
                        "--out", tmp / "c.json", "--origin-offset", "nan,0"),
            "--origin-offset",
        ),
        (
            trunkrs_cmd("calibrate", tmp / "a.png", "--board", "9x6", "--square", "0.02",
                        "--out", tmp / "c.json", "--max-rms", "-1"),
            "--max-rms",
        ),
        (
            trunkrs_cmd("track", tmp / "v.avi", "--calib", tmp / "c.json", "--out",
                        tmp / "t.csv", "--max-speed", "-1"),
            "--max-speed",
        ),
        (
            trunkrs_cmd("track", tmp / "v.avi", "--calib", tmp / "c.json", "--out",
                        tmp / "t.csv", "--max-frames", "0"),
            "--max-frames",
        ),
        # trunk-plan: a negative count names the flag (clap took "-1" for an unknown option)
        ([build_binary(), "plan", sc, "--threads", "-1"], "--threads"),
        ([build_binary(), "plan", sc, "--seed", "-1"], "--seed"),
        ([build_binary(), "plan", sc, "--population", "-3"], "--population"),
        ([build_binary(), "plan", sc, "--seed", BIG], "--seed"),
        ([build_binary(), "map", sc, "--max-points", "-5"], "--max-points"),
        ([build_binary(), "map", sc, "--threads", "-1"], "--threads"),
    ]  # fmt: skip


def test_bad_flags_are_refused_naming_the_flag_before_any_work(tmp_path: Path) -> None:
    for cmd, flag in _flag_cases(tmp_path):
        r = run(cmd)
        shown = " ".join(str(c) for c in cmd[3:])
        assert r.returncode == 2, f"{shown}: {r.stderr}"
        assert flag in r.stderr, f"{shown}: {r.stderr}"
        assert "Traceback" not in r.stderr, f"{shown}: {r.stderr}"
        assert not list(tmp_path.glob("fig*")) and not list(tmp_path.glob("map*"))


def test_a_json_output_in_a_missing_folder_is_refused_and_not_created(tmp_path: Path) -> None:
    sc = scenario(tmp_path)
    track = tmp_path / "trk.csv"
    track.write_text("frame,time_s,x_m,y_m,u_px,v_px,area_px,status\n0,0,0,0,0,0,1,ok\n")
    r = run(trunkrs_cmd("identify", sc, track, "--json", tmp_path / "nodir" / "x.json"))
    _clean(r)
    assert "does not exist" in r.stderr
    assert not (tmp_path / "nodir").exists()


def test_bad_input_files_are_typed_errors(tmp_path: Path) -> None:
    sc = scenario(tmp_path)
    latin = tmp_path / "latin.csv"
    latin.write_bytes(b"frame,time_s,x_m,y_m,u_px,v_px,area_px,status\n0,\xe9\n")
    header_only = tmp_path / "header.csv"
    header_only.write_text("frame,time_s,x_m,y_m,u_px,v_px,area_px,status\n")
    wrong = tmp_path / "wrong.csv"
    wrong.write_text("when,where\n1,2\n")
    traj = tmp_path / "traj.csv"
    assert run(trunkrs_cmd("simulate", sc, "--out", traj)).returncode == 0
    traj_header = tmp_path / "traj_header.csv"
    traj_header.write_text(traj.read_text().splitlines()[0] + "\n")
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_bytes(b"[chain]\nlinks = 3 # \xff\xfe\n")
    cases = [
        (trunkrs_cmd("compare", latin, traj), "not UTF-8"),
        (trunkrs_cmd("compare", header_only, traj), "no data rows"),
        (trunkrs_cmd("compare", traj, traj_header), "is not a trunkrs tip trajectory"),
        (trunkrs_cmd("compare", header_only.with_name("x.csv"), traj), "does not exist"),
        (trunkrs_cmd("compare", wrong, traj), "'when,where'"),  # the header found
        (trunkrs_cmd("simulate", bad_toml), "not UTF-8"),
        ([build_binary(), "simulate", bad_toml, "--out", tmp_path / "o.csv"], "UTF-8"),
        (
            trunkrs_cmd(
                "track", tmp_path / "v.avi", "--calib", "/dev/zero", "--out", tmp_path / "t.csv"
            ),
            "not a regular file",
        ),  # noqa: E501
    ]
    for cmd, text in cases:
        r = run(cmd)
        shown = " ".join(str(c) for c in cmd[3:])
        _clean(r)
        assert text in r.stderr, f"{shown}: {r.stderr}"
    traj_only_header = run(trunkrs_cmd("compare", header_only.with_name("ok.csv"), traj_header))
    assert "Traceback" not in traj_only_header.stderr


def test_a_huge_number_is_printed_short(tmp_path: Path) -> None:
    sc = tmp_path / "s.toml"
    sc.write_text("[chain]\nlinks = 3\nlength = 0.3\nmass = -1e300\n")
    for cmd in (
        trunkrs_cmd("simulate", sc),
        [build_binary(), "simulate", sc, "--out", tmp_path / "o.csv"],
    ):
        r = run(cmd)
        _clean(r)
        assert "1e300" in r.stderr and "000000000000" not in r.stderr, r.stderr


@pytest.mark.parametrize("tool", ["trunkrs", "trunk-plan"])
def test_a_closed_stdout_is_a_typed_error(tmp_path: Path, tool: str) -> None:
    sc = scenario(tmp_path, duration=0.05, pop=4)
    if tool == "trunkrs":
        cmd = trunkrs_cmd("plan", sc, "--generations", "1", "-q")
    else:
        cmd = [str(build_binary()), "plan", str(sc), "--generations", "1", "-q"]
    child = subprocess.Popen(
        [str(c) for c in cmd],
        env=env(),
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert child.stdout is not None and child.stderr is not None
    child.stdout.close()  # the reader went away (`| head -0`)
    err = child.stderr.read()
    child.wait(60)
    assert child.returncode == 2, err
    assert "broken pipe" in err and "Traceback" not in err and "panicked" not in err


def test_non_utf8_input_files_are_typed_errors_naming_the_file(tmp_path: Path) -> None:
    """Every text input read through a flag (`--motor`, `--template`, a `drive --profile` TOML
    or CSV, `compare`'s two CSVs, `--markers`, `--calib`, `map --plan`, a run's `run.json`)
    with bytes that are not UTF-8: exit 2, the file named, no traceback (some used to raise
    UnicodeDecodeError)."""
    bad_toml = tmp_path / "latin.toml"
    bad_toml.write_bytes(b'name = "caf\xe9"\n')
    bad_csv = tmp_path / "latin.csv"
    bad_csv.write_bytes(b"t_s,torque_request_nm\n0,\xe9\n")
    bad_json = tmp_path / "latin.json"
    bad_json.write_bytes(b'{"format": "caf\xe9"}\n')
    track = tmp_path / "trk.csv"
    track.write_text(
        "frame,time_s,x_m,y_m,u_px,v_px,area_px,status\n0,0,0,0,0,0,1,ok\n1,0.01,0.01,0,0,0,1,ok\n"
    )
    sc = scenario(tmp_path)
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "run.json").write_bytes(b'{"format": "trunkrs-run-1", "x": "\xe9"}\n')
    no_port = tmp_path / "no-port"
    drive = ["drive", "--port", no_port, "--duration", "0.1"]
    pickup = ["pickup", "--twin", "--out"]
    cases = [
        (trunkrs_cmd(*drive, "--torque", "0.01", "--motor", bad_toml), bad_toml),
        (trunkrs_cmd(*drive, "--profile", bad_toml), bad_toml),
        (trunkrs_cmd(*drive, "--profile", bad_csv), bad_csv),
        (trunkrs_cmd("emulate-drive", "--motor", bad_toml), bad_toml),
        (trunkrs_cmd(*pickup, tmp_path / "p1", "--template", bad_toml), bad_toml),
        (trunkrs_cmd(*pickup, tmp_path / "p2", "--motor", bad_toml), bad_toml),
        (trunkrs_cmd(*pickup, tmp_path / "p3", "--markers", bad_json), bad_json),
        (trunkrs_cmd("compare", bad_csv, sc), bad_csv),
        (trunkrs_cmd("compare", track, bad_csv), bad_csv),
        (trunkrs_cmd("scene", track, "--calib", bad_json, "--out", tmp_path / "s.toml"), bad_json),
        (trunkrs_cmd("map", sc, "--plan", bad_json, "--plot", tmp_path / "m.png"), bad_json),
        (trunkrs_cmd("report", run_dir), run_dir / "run.json"),
    ]
    for cmd, culprit in cases:
        r = run(cmd, timeout=120)
        shown = " ".join(str(c) for c in cmd[3:])
        _clean(r)
        assert str(culprit) in r.stderr and "not UTF-8" in r.stderr, f"{shown}: {r.stderr}"
    assert not no_port.exists() and not (tmp_path / "m.png").exists()


def test_a_huge_frame_count_is_printed_short(tmp_path: Path) -> None:
    """`animate --speed 1e-300` printed the frame count with 300 digits."""
    sc = scenario(tmp_path)
    traj = tmp_path / "traj.csv"
    assert run(trunkrs_cmd("simulate", sc, "--out", traj)).returncode == 0
    r = run(trunkrs_cmd("animate", traj, "--out", tmp_path / "a.gif", "--speed", "1e-300"))
    _clean(r)
    assert "frames (more than 2000)" in r.stderr and "000000000000" not in r.stderr, r.stderr
    assert not (tmp_path / "a.gif").exists()


def test_exit_statuses_follow_the_error_class_not_its_name() -> None:
    from trunkrs.errors import (
        EXIT_HARDWARE_FAILURE,
        EXIT_INTERRUPTED,
        EXIT_INVALID_INPUT,
        EXIT_SOLVER_FAILURE,
        HardwareError,
        PlanError,
        SolverError,
        exit_code,
    )
    from trunkrs.hardware.errors import MotorConfigError, SessionTerminated

    assert exit_code(SessionTerminated("SIGTERM")) == EXIT_INTERRUPTED
    assert exit_code(MotorConfigError("bad")) == EXIT_INVALID_INPUT
    assert exit_code(HardwareError("fault")) == EXIT_HARDWARE_FAILURE
    assert exit_code(SolverError("budget")) == EXIT_SOLVER_FAILURE
    assert exit_code(PlanError("bad")) == EXIT_INVALID_INPUT

    class Renamed(HardwareError):  # a class named like it but not it keeps the hardware status
        pass

    Renamed.__name__ = "SessionTerminated"
    assert exit_code(Renamed("x")) == EXIT_HARDWARE_FAILURE

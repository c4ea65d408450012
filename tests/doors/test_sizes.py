"""Sizes and time (issue 19): a cap on every size, checked before allocation (the child stays
small and quick), and every stop signal answered within a second at every stage, through the
real door: the CLIs in a child process, real pipes and signals."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cli_process import MAX_RSS_MB, ROOT, build_binary, env, run_child, scenario, trunkrs_cmd

LIMIT_S = 1.0


def _caps(tmp: Path) -> list[tuple[list[str], str]]:
    sc = scenario(tmp)
    binary = str(build_binary())
    return [
        (trunkrs_cmd("workspace", sc, "--samples", "1000000000", "--out", tmp / "w"), "--samples"),
        (trunkrs_cmd("workspace", sc, "--cells", "1000000", "--out", tmp / "w"), "--cells"),
        (trunkrs_cmd("robustness", sc, "--runs", "1000000000", "--out", tmp / "r"), "--runs"),
        (trunkrs_cmd("robustness", sc, "--threads", "10000", "--out", tmp / "r"), "--threads"),
        (trunkrs_cmd("plan", sc, "--threads", "3000"), "--threads"),
        (trunkrs_cmd("map", sc, "--plot", tmp / "m.png", "--threads", "3000"), "--threads"),
        (
            trunkrs_cmd(
                "calibrate",
                tmp / "a.png",
                "--board",
                "100000x100000",
                "--square",
                "0.02",
                "--out",
                tmp / "c.json",
            ),
            "--board",
        ),
        (trunkrs_cmd("demo-data", tmp / "d", "--frames", "1000000000"), "--frames"),
        (
            trunkrs_cmd("validate", sc, "--json", tmp / "v.json", "--ensemble", "1000000000"),
            "--ensemble",
        ),
        (
            trunkrs_cmd("validate", sc, "--json", tmp / "v.json", "--max-halvings", "1000000"),
            "--max-halvings",
        ),
        (trunkrs_cmd("pickup", "--twin", "--out", tmp / "p", "--fps", "1e9"), "--fps"),
        (trunkrs_cmd("animate", tmp / "t.csv", "--out", tmp / "a.gif", "--dpi", "20000"), "--dpi"),
        ([binary, "plan", str(sc), "--threads", "3000"], "--threads"),
        ([binary, "map", str(sc), "--threads", "3000"], "--threads"),
    ]


def test_every_size_has_a_cap_checked_before_allocation(tmp_path: Path) -> None:
    for cmd, flag in _caps(tmp_path):
        r, wall, rss = run_child(cmd)
        shown = " ".join(str(c) for c in cmd[-4:])
        assert r.returncode == 2, f"{shown}: {r.stderr}"
        assert flag in r.stderr and "cap" in r.stderr, f"{shown}: {r.stderr}"
        assert "Traceback" not in r.stderr
        assert wall < 20 and rss < MAX_RSS_MB, f"{shown}: {wall:.1f} s, {rss:.0f} MB"


def test_the_python_thread_count_is_capped() -> None:
    code = (
        "import trunkrs, sys\n"
        "sc = trunkrs.load_scenario(sys.argv[1])\n"
        "for k in (10000, 2**70):\n"
        "    try:\n"
        "        trunkrs.simulate_batch(sc, torques=[0.02], threads=k)\n"
        "    except trunkrs.ScenarioError as e:\n"
        "        print(e)\n"
    )
    r, wall, _ = run_child([sys.executable, "-c", code, ROOT / "examples" / "fig1.toml"])
    assert r.returncode == 0, r.stderr
    assert "threads" in r.stdout and "cap of 256" in r.stdout
    assert len(r.stdout.splitlines()) == 2 and wall < 20


@pytest.mark.parametrize("tool", ["trunkrs", "trunk-plan"])
def test_an_endless_input_fails_fast(tmp_path: Path, tool: str) -> None:
    cmd = [str(build_binary())] if tool == "trunk-plan" else trunkrs_cmd()
    r, wall, rss = run_child([*cmd, "simulate", "/dev/zero", "--out", tmp_path / "o.csv"])
    assert r.returncode == 2, r.stderr
    assert "input cap" in r.stderr and "/dev/zero" in r.stderr
    assert wall < 20 and rss < MAX_RSS_MB


def _popen(cmd: list[str], **kw: object) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [str(c) for c in cmd],
        env=env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        **kw,  # type: ignore[arg-type]
    )


def _stop(child: subprocess.Popen[str], sig: int) -> tuple[int, float, str, str]:
    t0 = time.monotonic()
    child.send_signal(sig)
    try:
        # wait() before communicate(): communicate closes the child's stdin, an EOF that would
        # end a read from the pipe by itself.
        try:
            child.wait(timeout=30)
        except subprocess.TimeoutExpired:
            pass
        after = time.monotonic() - t0
        out, err = child.communicate(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    return child.returncode, after, out, err


@pytest.mark.parametrize("tool", ["trunkrs", "trunk-plan"])
def test_ctrl_c_is_answered_while_the_scenario_is_read_from_a_pipe(
    tmp_path: Path, tool: str
) -> None:
    """`sleep 15 | trunk-plan simulate /dev/stdin` used to die only to SIGKILL."""
    cmd = [str(build_binary())] if tool == "trunk-plan" else trunkrs_cmd()
    out = tmp_path / "o.csv"
    child = _popen([*cmd, "simulate", "/dev/stdin", "--out", out], stdin=subprocess.PIPE)
    time.sleep(2.0)  # well inside the read: nothing is ever written to the pipe
    assert child.poll() is None
    code, after, _, err = _stop(child, signal.SIGINT)
    assert code == 130, err
    assert after < LIMIT_S, f"{after:.2f} s"
    assert "Traceback" not in err and "interrupted" in err


@pytest.mark.parametrize("delay_s", [0.15, 0.3, 0.45, 0.6, 0.75, 0.9, 1.2])
def test_ctrl_c_during_start_up_is_exit_130_without_a_traceback(
    tmp_path: Path, delay_s: float
) -> None:
    """From start-up to exit: a Ctrl-C that arrives while the finished command's interpreter
    shuts down used to end it by SIGINT (status -2) instead of 0 or 130."""
    sc = ROOT / "examples" / "fig1.toml"
    child = _popen(trunkrs_cmd("simulate", sc, "--out", tmp_path / "o.csv"))
    time.sleep(delay_s)
    code, after, _, err = _stop(child, signal.SIGINT)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    if code != 0:  # a fast machine may have finished first
        assert code == 130, err
        assert after < LIMIT_S


def _huge_board_image(path: Path) -> None:
    import cv2

    rng = np.random.default_rng(0)
    img = rng.integers(0, 255, size=(9000, 9000), dtype=np.uint8)
    cv2.imwrite(str(path), img)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_calibrate_on_a_huge_image_answers_a_signal_at_once(tmp_path: Path, sig: int) -> None:
    img = tmp_path / "huge.png"
    _huge_board_image(img)
    cmd = trunkrs_cmd(
        "calibrate",
        img,
        img,
        img,
        "--board",
        "9x6",
        "--square",
        "0.02",
        "--out",
        tmp_path / "c.json",
    )
    child = _popen(cmd)
    time.sleep(3.0)
    assert child.poll() is None, child.communicate()
    code, after, _, err = _stop(child, sig)
    assert code == 130, err
    assert after < LIMIT_S, f"{after:.2f} s"
    assert "Traceback" not in err


@pytest.mark.parametrize("command", ["robustness", "workspace"])
def test_sigterm_to_an_analysis_exits_130(tmp_path: Path, command: str) -> None:
    sc = scenario(tmp_path, duration=2.0)
    extra = ["--runs", "400"] if command == "robustness" else ["--samples", "4000"]
    child = _popen(trunkrs_cmd(command, sc, *extra, "--out", tmp_path / "o", "-q"))
    time.sleep(3.0)
    assert child.poll() is None, child.communicate()
    code, after, _, err = _stop(child, signal.SIGTERM)
    assert code == 130, err
    assert after < LIMIT_S, f"{after:.2f} s"
    assert "Traceback" not in err and "interrupted" in err


def test_sigterm_to_plan_prints_and_writes_the_best_plan(tmp_path: Path) -> None:
    sc = scenario(tmp_path, duration=1.0, pop=40)
    out = tmp_path / "plan.json"
    child = _popen(trunkrs_cmd("plan", sc, "--json", out))
    assert child.stderr is not None
    seen = ""
    deadline = time.monotonic() + 60
    while "simulations" not in seen and time.monotonic() < deadline:
        seen += child.stderr.readline()
    time.sleep(2.5)
    code, after, stdout, err = _stop(child, signal.SIGTERM)
    assert code == 130, seen + err
    assert after < LIMIT_S
    assert "the best plan so far follows" in err
    assert "stop reason: interrupted" in stdout
    assert json.loads(out.read_text())["stop_reason"] == "interrupted"


def test_an_interrupted_map_does_not_speak_of_dot_result(tmp_path: Path) -> None:
    sc = scenario(tmp_path, duration=2.0)
    child = _popen(trunkrs_cmd("map", sc, "--grid", "60x60", "--plot", tmp_path / "m.png", "-q"))
    time.sleep(3.0)
    code, _, _, err = _stop(child, signal.SIGINT)
    assert code == 130, err
    assert "cost map interrupted with" in err and ".result" not in err

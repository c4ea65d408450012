"""A real SIGINT sent to a child process running each long command: it exits within 1 s with
status 130, prints no traceback, and the planners keep (print / write) the best plan so far."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from cli_process import build_binary, run_and_interrupt, scenario, trunkrs_cmd

LIMIT_S = 1.0


def check(r, what: str) -> None:
    assert r.returncode == 130, r.stderr
    assert r.exit_after_s < LIMIT_S, f"{what} took {r.exit_after_s:.2f} s to exit"
    assert "Traceback" not in r.stderr and "PanicException" not in r.stderr, r.stderr
    assert "interrupted" in r.stderr


def test_simulate_stops_at_once(tmp_path: Path) -> None:
    sc = scenario(tmp_path, slow=True)  # minutes of work
    r = run_and_interrupt(trunkrs_cmd("simulate", sc, "--out", tmp_path / "t.csv"), 5.0)
    check(r, "simulate")
    assert "simulation interrupted at t =" in r.stderr
    assert not (tmp_path / "t.csv").exists()  # nothing half-written


def test_map_stops_at_once(tmp_path: Path) -> None:
    sc = scenario(tmp_path, duration=2.0)
    cmd = trunkrs_cmd("map", sc, "--grid", "60x60", "--plot", tmp_path / "m.png", "-q")
    r = run_and_interrupt(cmd, 2.0)
    check(r, "map")
    assert "cost map interrupted with" in r.stderr
    assert not (tmp_path / "m.png").exists()


@pytest.mark.parametrize("command", ["plan", "plan-obstacles"])
def test_plan_keeps_the_best_so_far(tmp_path: Path, command: str) -> None:
    sc = scenario(tmp_path, duration=1.0, pop=40)
    out = tmp_path / "plan.json"
    r = run_and_interrupt(trunkrs_cmd(command, sc, "--json", out), 2.5, ready="simulations")
    check(r, command)
    assert "the best plan so far follows" in r.stderr
    result = json.loads(out.read_text())
    assert result["stop_reason"] == "interrupted"
    assert "stop reason: interrupted" in r.stdout


BATCH = """
import sys, trunkrs
from trunkrs.errors import InterruptedRun
sc = trunkrs.load_scenario(sys.argv[1])
try:
    # Many more simulations than fit in the 2 s before the signal, on any machine speed.
    trunkrs.simulate_batch(sc, torques=[0.02 + 1e-5 * k for k in range(4000)])
except InterruptedRun as exc:
    done = sum(r is not None for r in exc.result)
    assert len(exc.result) == 4000 and 0 <= done < 4000
    assert all(isinstance(r, trunkrs.Trajectory) for r in exc.result if r is not None)
    print("interrupted with", done, "finished", file=sys.stderr)
    sys.exit(130)
"""


def test_simulate_batch_stops_at_once_with_the_finished_items(tmp_path: Path) -> None:
    sc = scenario(tmp_path, duration=2.0)
    r = run_and_interrupt([sys.executable, "-c", BATCH, str(sc)], 2.0)
    check(r, "simulate_batch")


def test_trunk_plan_plan_prints_the_best_so_far(tmp_path: Path) -> None:
    binary = build_binary()
    sc = scenario(tmp_path, duration=1.0, pop=40)
    r = run_and_interrupt([str(binary), "plan", str(sc), "--json"], 1.5, ready="gen    0")
    check(r, "trunk-plan plan")
    result = json.loads(r.stdout)
    assert result["stop_reason"] == "interrupted"
    assert result["generations"] >= 0 and "variables" in result


@pytest.mark.parametrize("command", ["map", "simulate"])
def test_trunk_plan_stops_at_once(tmp_path: Path, command: str) -> None:
    binary = build_binary()
    if command == "map":
        sc = scenario(tmp_path, duration=2.0)
        cmd = [str(binary), "map", str(sc), "--grid", "60x60", "--out", str(tmp_path / "m.json")]
    else:
        sc = scenario(tmp_path, slow=True)
        cmd = [str(binary), "simulate", str(sc), "--out", str(tmp_path / "t.csv")]
    r = run_and_interrupt(cmd, 1.0)
    check(r, f"trunk-plan {command}")
    assert "SIGINT received" in r.stderr
    assert not list(tmp_path.glob("*.json")) and not list(tmp_path.glob("*.csv"))

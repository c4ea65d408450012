"""examples/plan_with_optimizers.py: SciPy's differential evolution and CMA-ES on
``trunkrs.PlanProblem``, run as a reader runs it (at a tiny budget), and its results checked
against the library's cost."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trunkrs

from plan.scenes import small_plan_toml

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "plan_with_optimizers.py"
BUDGET = 40


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    pytest.importorskip("scipy")
    pytest.importorskip("cma")
    tmp = tmp_path_factory.mktemp("opt")
    scene = tmp / "small.toml"
    scene.write_text(small_plan_toml(tx=0.1, ty=0.15, pop=8, gens=3, extra="screen = true\n"))
    out = tmp / "best.json"
    cmd = [sys.executable, str(EXAMPLE), str(scene), "--budget", str(BUDGET), "--threads", "2"]
    cmd += ["--methods", "de,cma,random", "--json", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=tmp)
    assert done.returncode == 0, done.stderr
    return scene, json.loads(out.read_text()), done.stdout


def test_each_best_is_the_library_cost_of_its_point(run):
    scene, data, stdout = run
    p = trunkrs.PlanProblem(scene)
    res = data["results"]
    assert sorted(res) == ["cma", "de", "random"]
    mid = (p.lower + p.upper)[None, :] / 2
    mid_cost = p.cost(mid)[0]
    for m, r in res.items():
        x = np.array([r["best_x"]])
        # The reported best is PlanProblem.cost of the reported point, bit for bit, and its
        # verified cost is the library's verified cost of that point.
        assert p.cost(x)[0] == r["best_cost"], m
        assert p.cost(x, verified=True)[0] == r["verified_cost"], m
        assert np.isfinite(r["best_cost"]) and r["best_cost"] < 10.0, m  # a feasible point
        assert r["best_cost"] <= mid_cost, m
        # Every evaluated point: its recorded cost is the library's, and the best is their min.
        hx, hc = np.array(r["history_x"]), np.array(r["history_cost"])
        assert len(hx) == len(hc) >= 1
        assert np.array_equal(p.cost(hx), hc), m
        assert r["best_cost"] == hc.min(), m
        # The budget counts simulations: admissible start poses, blocked ones are free.
        assert r["simulations"] == int(np.count_nonzero(p.violation(hx) == 0.0)) <= BUDGET, m
        assert r["success"] == (r["best_cost"] <= r["tol"]), m
        assert f"{m:6s} best" in stdout


def test_the_runners_stop_at_the_tolerance():
    pytest.importorskip("scipy")
    sys.path.insert(0, str(EXAMPLE.parent))
    try:
        from plan_with_optimizers import run_differential_evolution
    finally:
        sys.path.remove(str(EXAMPLE.parent))
    sc = trunkrs._core.Scenario.from_toml(small_plan_toml(tx=0.1, ty=0.15, extra="screen = true\n"))
    p = trunkrs.PlanProblem(sc)
    # A tolerance any feasible point meets: DE stops after its first generation (30 points).
    r = run_differential_evolution(p, 200, seed=3, tol=1.0, threads=1)
    assert r.success and r.calls == 1 and r.simulations <= 30
    r = run_differential_evolution(p, 200, seed=3, tol=0.0, threads=1)
    assert not r.success and 200 - 30 < r.simulations <= 200

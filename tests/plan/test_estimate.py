"""The plan's run-time forecast (trunkrs.planner.estimate): fed generation reports built from given
per-simulation costs and cost histories, it must predict the figures its rules say. No timing is
measured here: the elapsed times are made up."""

from __future__ import annotations

import math

import pytest
from trunkrs.cli import cmd_plan
from trunkrs.planner.api import plan
from trunkrs.planner.estimate import GOAL_REACH, GOAL_SLOWDOWN, PlanEstimator, PlanForecast

from plan.scenes import small_plan_toml


def reports(costs_s, sims, bests, stalls):
    """Generation reports of a run whose generation g simulates ``sims[g]`` motions at
    ``costs_s[g]`` wall seconds each, with best cost ``bests[g]`` and stall count
    ``stalls[g]``."""
    elapsed = evaluations = 0
    out = []
    for g, (c, n, b, s) in enumerate(zip(costs_s, sims, bests, stalls, strict=True)):
        elapsed += c * n
        evaluations += n
        out.append(
            {
                "generation": g,
                "elapsed_s": elapsed,
                "evaluations": evaluations,
                "best_cost": b,
                "stall_count": s,
            }
        )
    return out


def feed(est: PlanEstimator, reps) -> list[PlanForecast]:
    return [est.update(r) for r in reps]


def test_the_cost_per_simulation_is_the_recent_generations_not_generation_0():
    # Generation 0: 50 cheap motions (2 ms, free swings); then 47 per generation at 10 ms
    # (the population found the obstacles). A stalled best: the stall rule's figure.
    n = 12
    reps = reports([0.002] + [0.010] * (n - 1), [50] + [47] * (n - 1), [0.01] * n, list(range(n)))
    est = PlanEstimator(max_generations=500, stall_generations=50, goal=0.0)
    f = feed(est, reps)
    # Generation 0 alone: its own cost and count.
    assert f[0].seconds_per_simulation == pytest.approx(0.002)
    assert f[0].simulations_per_generation == 50
    # From generation 5 on the window (5 generations) holds only the later ones.
    last = f[-1]
    assert last.seconds_per_simulation == pytest.approx(0.010)
    assert last.simulations_per_generation == pytest.approx(47)
    # Stall rule: the last improvement at generation 0 is earlier than the prior (50), so
    # the end is expected at 50 + 50; time left = generations left × 47 × 10 ms.
    assert last.rule == "stall" and last.end_generation == 100
    assert last.seconds_left == pytest.approx((100 - (n - 1)) * 47 * 0.010)
    assert last.total_s == pytest.approx(reps[-1]["elapsed_s"] + last.seconds_left)
    # The generation cap (not the stall rule) would have been 500: 4x more.
    assert last.seconds_left < (500 - (n - 1)) * 47 * 0.010 / 4


def test_the_stall_rule_follows_the_last_improvement_once_past_the_prior():
    # 90 generations, the last significant improvement at generation 70 (stall count 20).
    n = 91
    stalls = [0] * 71 + list(range(1, 21))
    reps = reports([0.004] * n, [47] * n, [0.01] * n, stalls)
    est = PlanEstimator(max_generations=500, stall_generations=25, goal=0.0)
    f = feed(est, reps)[-1]
    assert f.rule == "stall" and f.end_generation == 70 + 25 and f.generations_left == 5
    assert f.seconds_left == pytest.approx(5 * 47 * 0.004)


def test_the_goal_rule_extrapolates_the_recent_fall_of_the_best_cost():
    # The best halves every generation from 1.6 mm; goal 0.1 mm.
    bests = [1.6e-3 / 2**g for g in range(4)]  # 1.6, 0.8, 0.4, 0.2 mm
    reps = reports([0.005] * 4, [47] * 4, bests, [0] * 4)
    est = PlanEstimator(max_generations=500, stall_generations=50, goal=1e-4)
    f = feed(est, reps)
    # Generation 0 (16x the goal): too far for the trend, the stall rule's figure.
    assert bests[0] > GOAL_REACH * 1e-4 and f[0].rule == "stall"
    # Generation 1 (8x): falling by ln 2 per generation, expected to slow by GOAL_SLOWDOWN;
    # 8x needs 3 generations at the full rate.
    assert GOAL_SLOWDOWN == 2.0
    assert f[1].rule == "goal" and f[1].end_generation == 1 + 3 * 2
    assert f[3].rule == "goal" and f[3].end_generation == 3 + 1 * 2
    assert f[3].seconds_left == pytest.approx(2 * 47 * 0.005)
    # A best within the goal: its check runs now; one generation more at most.
    reps = reports([0.005] * 2, [47] * 2, [2e-4, 5e-5], [0, 0])
    f = feed(PlanEstimator(max_generations=500, stall_generations=50, goal=1e-4), reps)[-1]
    assert f.rule == "goal" and f.end_generation == 2
    # A best that has not fallen lately: no trend, the stall rule; goal 0: never the goal.
    flat = reports([0.005] * 12, [47] * 12, [3e-4] * 12, list(range(12)))
    assert feed(PlanEstimator(max_generations=500, stall_generations=50, goal=1e-4), flat)[
        -1
    ].rule == ("stall")
    falling = reports([0.005] * 4, [47] * 4, bests, [0] * 4)
    assert feed(PlanEstimator(max_generations=500, stall_generations=50, goal=0.0), falling)[
        -1
    ].rule == ("stall")


def test_the_rate_window_forgets_early_exploration():
    # Ten fast drops, then a slow decline: the trend is that of the last ten generations.
    bests = [1e-1 / 3**g for g in range(10)] + [
        (1e-1 / 3**9) * 0.95 ** (g - 9) for g in range(10, 21)
    ]
    reps = reports([0.005] * 21, [47] * 21, bests, [0] * 21)
    est = PlanEstimator(max_generations=500, stall_generations=50, goal=bests[-1] / 5)
    f = feed(est, reps)[-1]
    rate = math.log(bests[10] / bests[20]) / 10 / GOAL_SLOWDOWN  # ln(1/0.95) / 2 per generation
    assert f.rule == "goal"
    assert f.end_generation == 20 + math.ceil(math.log(5) / rate)


def test_the_cap_bounds_the_forecast_and_reports_come_in_order():
    reps = reports([0.01] * 3, [47] * 3, [0.02] * 3, [0, 1, 2])
    est = PlanEstimator(max_generations=30, stall_generations=25, goal=1e-4)
    f = feed(est, reps)[-1]
    assert f.rule == "cap" and f.end_generation == 30
    assert f.seconds_left == pytest.approx(28 * 47 * 0.01)
    with pytest.raises(ValueError, match="generation 5"):
        est.update({**reps[0], "generation": 5})


def test_the_announcement_waits_for_the_first_generations_and_says_the_rule():
    assert not cmd_plan.should_announce({"generation": 2, "elapsed_s": 4.0}, 1e-4)
    assert not cmd_plan.should_announce({"generation": 3, "elapsed_s": 1.0}, 1e-4)
    assert cmd_plan.should_announce({"generation": 3, "elapsed_s": 2.0}, 1e-4)
    assert cmd_plan.should_announce({"generation": 1, "elapsed_s": 5.0}, 1e-4)
    assert cmd_plan.should_announce({"generation": 0, "elapsed_s": 20.0}, 0.0)
    # Not when the goal is ending the run.
    done = {"generation": 4, "elapsed_s": 3.0, "verified_cost": 5e-5}
    assert not cmd_plan.should_announce(done, 1e-4)
    reps = reports([0.005] * 4, [47] * 4, [1.6e-3 / 2**g for g in range(4)], [0] * 4)
    f = feed(PlanEstimator(max_generations=500, stall_generations=50, goal=1e-4), reps)[-1]
    text = cmd_plan.describe_forecast(f, 1e-4)
    assert "4 generations in" in text and "5.0 ms per simulation" in text
    assert "goal 0.1 mm" in text and "generation 5" in text
    stall = reports([0.005] * 4, [47] * 4, [0.02] * 4, [0, 1, 2, 3])
    f = feed(PlanEstimator(max_generations=500, stall_generations=50, goal=1e-4), stall)[-1]
    assert "stall rule" in cmd_plan.describe_forecast(f, 1e-4)


def test_the_planner_hands_the_forecast_to_the_callback(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(small_plan_toml(pop=8, gens=4))
    seen = []
    r = plan(path, threads=1, callback=seen.append)
    assert [x["generation"] for x in seen] == list(range(r.generations + 1))
    for rep in seen:
        f = rep["forecast"]
        assert isinstance(f, PlanForecast) and f.generation == rep["generation"]
        assert rep["generation"] <= f.end_generation <= 4 and f.seconds_left >= 0
        assert "verified_cost" in rep
    assert seen[-1]["forecast"].generations_left == 0  # the cap: generation 4 is the last


def test_the_cli_prints_the_forecast_once(tmp_path, capsys, monkeypatch):
    from trunkrs.cli import main

    path = tmp_path / "s.toml"
    path.write_text(small_plan_toml(pop=8, gens=4))
    monkeypatch.setattr(cmd_plan, "should_announce", lambda rep, goal: rep["generation"] >= 1)
    assert main(["plan", str(path), "--threads", "1"]) == 0
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if "ms per simulation lately" in x]
    assert len(lines) == 1 and "more, to the generation cap (4)" in lines[0]

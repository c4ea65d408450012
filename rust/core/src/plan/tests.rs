//! Tests of the planner on hand-computed paths and small, cheap scenes (3 links, 0.2 s).

use std::ops::ControlFlow;
use std::sync::Mutex;

use super::cost::{ClosestApproach, Objective};
use super::problems::{repair_torque, score_variant};
use super::*;
use crate::batch::{simulate_variant, Variant};
use crate::dynamics::geometry::penetration;
use crate::ga::{Problem, StopReason};
use crate::stats::SolverStats;
use crate::trajectory::Trajectory;

/// A one-link "trajectory" whose tip visits `tips` at `ts` (angles/rates consistent with a unit
/// link pointing at the tip).
fn path(ts: &[f64], tips: &[[f64; 2]]) -> Trajectory {
    Trajectory {
        n: 1,
        t: ts.to_vec(),
        theta: tips.iter().map(|p| p[1].atan2(p[0])).collect(),
        omega: vec![0.0; ts.len()],
        tip: tips.to_vec(),
        n_contacts: vec![0; ts.len()],
        max_depth: vec![0.0; ts.len()],
        energy: vec![0.0; ts.len()],
        events: Vec::new(),
        stats: SolverStats::default(),
    }
}

fn target(x: f64, y: f64) -> Target {
    Target {
        x,
        y,
        velocity: None,
        orientation: None,
        window: None,
        direction_weight: None,
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// The shared small scene (`tests/scenes/plan_small.toml`) with its GA size and target.
const SMALL: &str = concat!(
    include_str!("../../../../tests/scenes/plan_small.toml"),
    "population = 12\ngenerations = 4\n[target]\nx = 0.0\ny = 0.2\n"
);

pub(super) fn small() -> Scenario {
    Scenario::from_toml_str(SMALL, "<small>").expect("valid small scene")
}

/// The options with `kind = obstacles`.
pub(super) fn obstacles(options: &PlanOptions) -> PlanOptions {
    PlanOptions {
        kind: PlanKind::Obstacles,
        ..options.clone()
    }
}

/// Obstacle planning of `sc`, quietly.
pub(super) fn place(sc: &Scenario, options: &PlanOptions) -> Result<PlanResult> {
    plan(sc, &obstacles(options), Hooks::default())
}

pub(super) fn quiet() -> impl FnMut(&GenerationReport) -> ControlFlow<()> {
    |_| ControlFlow::Continue(())
}

/// The plan of `sc` with `opts` on 1 and on 2 threads, asserted identical (also as JSON).
pub(super) fn plan_on_one_and_two_threads(sc: &Scenario, opts: &PlanOptions) -> PlanResult {
    let one = in_pool(Some(1), || plan(sc, opts, Hooks::default()))
        .unwrap()
        .unwrap();
    let two = in_pool(Some(2), || plan(sc, opts, Hooks::default()))
        .unwrap()
        .unwrap();
    assert_eq!(one, two);
    assert_eq!(one.to_json_pretty(), two.to_json_pretty());
    one
}

#[test]
fn closest_approach_is_on_the_continuous_path() {
    // Tip path (0,0) -> (1,0) -> (1,1) at t = 0, 1, 2; target (0.4, 0.3).
    // Samples: nearest is (0,0) at 0.5. Continuous: (0.4, 0) at t = 0.4, distance 0.3.
    let traj = path(&[0.0, 1.0, 2.0], &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
    let obj = Objective::new(target(0.4, 0.3), &[1.0]);
    let c = obj.closest_approach(&traj).expect("has samples");
    assert!(close(c.distance, 0.3, 1e-15), "{c:?}");
    assert!(close(c.t, 0.4, 1e-15) && close(c.tip[0], 0.4, 1e-15) && c.tip[1] == 0.0);
    assert_eq!(c.cost, c.distance);
    assert!(c.velocity_angle.is_none() && c.orientation_angle.is_none());

    // On the second segment: target (1.5, 0.5) -> (1, 0.5) at t = 1.5, distance 0.5.
    let c = Objective::new(target(1.5, 0.5), &[1.0])
        .closest_approach(&traj)
        .unwrap();
    assert!(close(c.distance, 0.5, 1e-15) && close(c.t, 1.5, 1e-15));
}

#[test]
fn window_clips_the_path() {
    let traj = path(&[0.0, 1.0, 2.0], &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
    let mut tg = target(0.4, 0.3);
    // Window [0.5, 2]: the first segment starts at (0.5, 0): distance sqrt(0.01 + 0.09).
    tg.window = Some([0.5, 2.0]);
    let c = Objective::new(tg, &[1.0]).closest_approach(&traj).unwrap();
    assert!(
        close(c.distance, 0.1f64.sqrt(), 1e-15) && close(c.t, 0.5, 1e-15),
        "{c:?}"
    );
    // Window inside one segment: [0.1, 0.2] -> the point at t = 0.2, (0.2, 0).
    tg.window = Some([0.1, 0.2]);
    let c = Objective::new(tg, &[1.0]).closest_approach(&traj).unwrap();
    assert!(close(c.t, 0.2, 1e-15) && close(c.tip[0], 0.2, 1e-15));
    assert!(close(c.distance, (0.04f64 + 0.09).sqrt(), 1e-15));
    // A window after the trajectory: nothing to score.
    tg.window = Some([5.0, 6.0]);
    assert!(Objective::new(tg, &[1.0]).closest_approach(&traj).is_none());
}

#[test]
fn direction_terms_weigh_the_angle_error() {
    // One unit link turning CCW at 1 rad/s: tip (cos t, sin t), velocity (−sin t, cos t).
    let ts: Vec<f64> = (0..=10).map(|k| k as f64 * 0.01).collect();
    let mut traj = path(
        &ts,
        &ts.iter().map(|t| [t.cos(), t.sin()]).collect::<Vec<_>>(),
    );
    traj.omega = vec![1.0; ts.len()];
    let mut tg = target(1.0, 0.0);
    tg.velocity = Some([0.0, 2.0]); // the actual direction at t = 0
    let obj = Objective::new(tg, &[1.0]);
    let c = obj.closest_approach(&traj).unwrap();
    assert!(c.distance < 1e-12 && c.cost < 1e-12);
    assert!(c.velocity_angle.unwrap() < 1e-12);
    // Opposite desired velocity: 1 − cos(π) = 2 → cost 2 w at the target point (no point of
    // the path does better: moving away costs distance and the angle stays ≈ π).
    tg.velocity = Some([0.0, -1.0]);
    let c = Objective::new(tg, &[1.0]).closest_approach(&traj).unwrap();
    assert!(close(c.cost, 2.0 * DEFAULT_DIRECTION_WEIGHT, 1e-9), "{c:?}");
    assert!(close(c.velocity_angle.unwrap(), std::f64::consts::PI, 1e-9));
    // Orientation along +y while the link points along +x at t = 0: 90° → cost w.
    tg.velocity = None;
    tg.orientation = Some([0.0, 1.0]);
    let c = Objective::new(tg, &[1.0]).closest_approach(&traj).unwrap();
    assert!(c.orientation_angle.unwrap() > 1.4 && c.cost > 0.9 * DEFAULT_DIRECTION_WEIGHT);
}

#[test]
fn torque_repair_leaves_the_band_and_stays_in_bounds() {
    let m = 0.02;
    assert_eq!(repair_torque(0.05, m, -0.1, 0.1), 0.05);
    assert!(close(repair_torque(0.005, m, -0.1, 0.1), 0.035, 1e-15));
    assert!(close(repair_torque(-0.015, m, -0.1, 0.1), -0.025, 1e-15));
    assert!(close(repair_torque(0.0, m, -0.1, 0.1), 0.04, 1e-15));
    // Mirror out of bounds: try the other sign, then the nearest feasible torque.
    assert!(close(repair_torque(0.005, m, -0.1, 0.03), -0.035, 1e-15));
    assert!(close(repair_torque(0.01, m, 0.0, 0.025), 0.02, 1e-15));
    for k in 0..=2000 {
        let tau = -0.1 + 0.2 * k as f64 / 2000.0;
        for (lo, hi) in [(-0.1, 0.1), (-0.1, 0.03), (0.0, 0.025), (-0.021, 0.1)] {
            let t = repair_torque(tau.clamp(lo, hi), m, lo, hi);
            assert!(
                t.abs() >= m && t >= lo && t <= hi,
                "{tau} [{lo}, {hi}] -> {t}"
            );
        }
    }
}

/// Records every point the GA evaluates.
struct Recording<P> {
    inner: P,
    seen: Mutex<Vec<Vec<f64>>>,
}
impl<P: Problem> Problem for Recording<P> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.inner.bounds()
    }
    fn evaluate(&self, x: &[f64]) -> Option<f64> {
        self.seen.lock().unwrap().push(x.to_vec());
        self.inner.evaluate(x)
    }
    fn constraint_violation(&self, x: &[f64]) -> f64 {
        self.inner.constraint_violation(x)
    }
    fn repair(&self, x: &mut [f64]) {
        self.inner.repair(x)
    }
}

#[test]
fn every_evaluated_point_respects_bounds_and_the_torque_constraint() {
    let mut sc = small();
    sc.plan.min_abs_torque = 0.03; // a wide band: most uniform draws need repair
    let p = Recording {
        inner: TorqueAngleProblem::new(&sc, Objective::new(sc.target.unwrap(), &sc.chain.lengths)),
        seen: Mutex::new(Vec::new()),
    };
    let settings = ga_settings(&sc.plan, &PlanOptions::default(), false);
    let r = crate::ga::minimize(&p, &settings, &mut quiet()).unwrap();
    let seen = p.seen.into_inner().unwrap();
    assert_eq!(seen.len(), r.evaluations);
    assert!(seen.len() >= 12);
    let [tlo, thi] = sc.plan.torque_bounds;
    let [alo, ahi] = sc.plan.angle_bounds;
    for x in &seen {
        assert!(x[0] >= tlo && x[0] <= thi && x[0].abs() >= 0.03, "{x:?}");
        assert!(x[1] >= alo && x[1] <= ahi, "{x:?}");
        let pose = vec![x[1]; 3];
        assert_eq!(
            penetration(&sc.chain.lengths, &pose, 0.0, &sc.obstacles),
            0.0
        );
    }
}

#[test]
fn start_pose_inside_an_obstacle_is_infeasible() {
    let sc = small();
    let p = TorqueAngleProblem::new(&sc, Objective::new(sc.target.unwrap(), &sc.chain.lengths));
    // The obstacle at (−0.05, 0.15) lies on the ray at atan2(0.15, −0.05) ≈ 1.89 rad.
    let blocked = 0.15f64.atan2(-0.05);
    assert!(p.constraint_violation(&[0.03, blocked]) > 0.0);
    assert_eq!(p.constraint_violation(&[0.03, 0.0]), 0.0);
    assert!(p.constraint_violation(&[0.001, 0.0]) > 0.0);
    // Obstacle problem: a layout on top of the start pose is infeasible.
    let q = ObstacleProblem::new(&sc, Objective::new(sc.target.unwrap(), &sc.chain.lengths));
    let on_chain = [0.1 * 0.3f64.cos(), 0.1 * 0.3f64.sin(), 0.01];
    assert!(q.constraint_violation(&on_chain) > 0.0);
    assert_eq!(q.constraint_violation(&[-0.2, -0.2, 0.01]), 0.0);
}

#[test]
fn same_seed_same_result_for_1_and_2_threads() {
    let sc = small();
    let opts = PlanOptions::default();
    let one = plan_on_one_and_two_threads(&sc, &opts);
    assert_eq!(one.generations, 4);
    assert_eq!(one.history.len(), 5);
    assert_eq!(one.variables.len(), 2);
    assert_eq!(one.variables[0].name, "torque");
    assert_eq!(one.torque, Some(one.variables[0].value));
    // The reported closest approach is that of the best point, and its cost is the GA's.
    let c = one.closest.unwrap();
    assert_eq!(Some(c.cost), one.cost);
    // A different seed gives a different run.
    let other = in_pool(Some(2), || {
        plan(
            &sc,
            &PlanOptions {
                seed: Some(7),
                ..opts.clone()
            },
            Hooks::default(),
        )
    })
    .unwrap()
    .unwrap();
    assert_ne!(other.variables, one.variables);
    assert_eq!(other.seed, 7);
}

#[test]
fn finds_a_reachable_target_within_5mm() {
    let mut sc = small();
    // Make the target reachable: simulate a known (torque, angle), take a point of its path.
    let known = Variant {
        torque: Some(0.037),
        angle: Some(0.4),
        obstacles: None,
    };
    let traj = simulate_variant(&sc, &known).unwrap();
    let k = traj.len() * 3 / 4;
    let goal = traj.tip[k];
    sc.target = Some(target(goal[0], goal[1]));
    sc.plan.population = 30;
    sc.plan.generations = 40;
    sc.plan.stall_generations = 40;
    let opts = PlanOptions {
        target_cost: Some(0.002),
        ..PlanOptions::default()
    };
    let r = plan(&sc, &opts, Hooks::default()).unwrap();
    let d = r.distance().unwrap();
    assert!(
        d <= 0.005,
        "closest approach {d} m after {} generations",
        r.generations
    );
    // Re-simulating the plan reproduces the reported distance.
    let v = TorqueAngleProblem::variant(&[r.torque.unwrap(), r.angle.unwrap()]);
    let again = score_variant(
        &sc,
        &v,
        &Objective::new(sc.target.unwrap(), &sc.chain.lengths),
        &Control::default(),
    );
    assert_eq!(again.unwrap().distance, d);
}

#[test]
fn window_stops_the_simulation_without_changing_the_cost() {
    let mut sc = small();
    let mut tg = sc.target.unwrap();
    tg.window = Some([0.02, 0.08]);
    sc.target = Some(tg);
    let v = Variant {
        torque: Some(0.04),
        angle: Some(0.2),
        obstacles: None,
    };
    let obj = Objective::new(tg, &sc.chain.lengths);
    let early: ClosestApproach = score_variant(&sc, &v, &obj, &Control::default()).unwrap();
    let full = simulate_variant(&sc, &v).unwrap();
    let late = obj.closest_approach(&full).unwrap();
    assert_eq!(early, late);
    assert!(early.t >= 0.02 && early.t <= 0.08);
}

#[test]
fn failed_simulations_are_counted_not_fatal() {
    let mut sc = small();
    sc.sim.solver.max_steps = 3;
    sc.plan.generations = 2;
    let r = plan(&sc, &PlanOptions::default(), Hooks::default()).unwrap();
    assert!(!r.feasible && r.cost.is_none() && r.closest.is_none());
    assert!(r.evaluations > 0);
    assert_eq!(r.failed_evaluations, r.evaluations);
    assert_eq!(r.failures.get("step_budget"), Some(&r.evaluations));
}

#[test]
fn plan_obstacles_moves_the_obstacles_within_bounds() {
    let mut sc = small();
    sc.plan.population = 8;
    sc.plan.generations = 2;
    sc.plan.position_bounds = [[-0.3, 0.3], [-0.3, 0.3]];
    sc.plan.radius_bounds = [0.01, 0.03];
    let r = place(&sc, &PlanOptions::default()).unwrap();
    assert_eq!(r.kind, PlanKind::Obstacles);
    let names: Vec<&str> = r.variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        ["obstacle[0].x", "obstacle[0].y", "obstacle[0].radius"]
    );
    let o = r.obstacles.as_ref().unwrap()[0];
    assert!(o.radius >= 0.01 && o.radius <= 0.03 && o.x.abs() <= 0.3 && o.y.abs() <= 0.3);
    assert!(r.feasible && r.torque.is_none());
    // Reproducible across thread counts too.
    let two = in_pool(Some(2), || place(&sc, &PlanOptions::default()))
        .unwrap()
        .unwrap();
    assert_eq!(r, two);
}

fn key(e: TrunkError) -> String {
    match e {
        TrunkError::InvalidInput { key, .. } => key,
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

#[test]
fn bad_settings_give_clear_errors() {
    let sc = small();
    let err = |o: PlanOptions| key(plan(&sc, &o, Hooks::default()).unwrap_err());
    assert_eq!(
        err(PlanOptions {
            population: Some(1),
            ..Default::default()
        }),
        "plan.population"
    );
    assert_eq!(
        err(PlanOptions {
            generations: Some(0),
            ..Default::default()
        }),
        "plan.generations"
    );
    assert_eq!(
        err(PlanOptions {
            direction_weight: Some(-1.0),
            ..Default::default()
        }),
        "direction_weight"
    );
    let mut no_target = sc.clone();
    no_target.target = None;
    assert_eq!(
        key(plan(&no_target, &PlanOptions::default(), Hooks::default()).unwrap_err()),
        "target"
    );
    let mut no_obstacles = sc.clone();
    no_obstacles.obstacles.clear();
    assert_eq!(
        key(place(&no_obstacles, &PlanOptions::default()).unwrap_err()),
        "obstacle"
    );
    assert_eq!(key(in_pool(Some(0), || ()).unwrap_err()), "threads");
    // Bounds excluding every feasible torque are rejected by the scenario rules.
    let mut band = sc.clone();
    band.plan.torque_bounds = [-0.005, 0.005];
    assert_eq!(
        key(plan(&band, &PlanOptions::default(), Hooks::default()).unwrap_err()),
        "plan.torque_bounds"
    );
}

#[test]
fn observer_break_returns_the_best_so_far() {
    let sc = small();
    let mut calls = 0;
    let r = plan(
        &sc,
        &PlanOptions::default(),
        Hooks::default().observer(|_r: &GenerationReport| {
            calls += 1;
            if calls == 2 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }),
    )
    .unwrap();
    assert_eq!(r.stop_reason, StopReason::Observer);
    assert_eq!(r.generations, 1);
    assert!(r.cost.is_some());
}

#[test]
fn cost_map_matches_single_evaluations() {
    let sc = small();
    let angles = [0.0, 0.5, 0.15f64.atan2(-0.05)];
    let torques = [-0.04, 0.04];
    let m = cost_map(&sc, &angles, &torques).unwrap();
    assert_eq!(m.shape(), (2, 3));
    assert_eq!(m.blocked, 2); // the third angle points the chain through the obstacle
    assert!(m.distance[2].is_nan() && m.distance[5].is_nan());
    let obj = Objective::new(sc.target.unwrap(), &sc.chain.lengths);
    let v = TorqueAngleProblem::variant(&[0.04, 0.5]);
    let one = score_variant(&sc, &v, &obj, &Control::default()).unwrap();
    assert_eq!(m.distance[3 + 1], one.distance);
    assert_eq!(m.t_closest[3 + 1], one.t);
    assert!(cost_map(&sc, &[], &torques).is_err());
}

#[test]
fn cancelled_plan_keeps_the_last_complete_generation() {
    let sc = small();
    let control = Control::new();
    let opts = PlanOptions {
        generations: Some(50),
        population: Some(6),
        ..PlanOptions::default()
    };
    let mut seen = 0;
    // Cancel while generation 2 is being computed: its evaluations are cut short and dropped.
    let hooks = Hooks::default()
        .observer(|rep| {
            seen = rep.generation;
            if rep.generation == 1 {
                control.cancel();
            }
            ControlFlow::Continue(())
        })
        .control(&control);
    let r = plan(&sc, &opts, hooks).unwrap();
    assert_eq!(r.stop_reason, StopReason::Interrupted);
    assert_eq!(seen, 1);
    assert_eq!(r.generations, 1);
    assert_eq!(r.history.len(), 2);
    // The reported best is the same as an uninterrupted run's after generation 1.
    let mut calls = 0;
    let hooks = Hooks::default().observer(|_| {
        calls += 1;
        if calls == 2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    let full = plan(&sc, &opts, hooks).unwrap();
    assert_eq!(r.variables, full.variables);
    assert_eq!(r.cost, full.cost);
    assert!(r.closest.is_some());
    assert!(!r.failures.contains_key("interrupted"));
}

#[test]
fn planner_budget_cap_refuses_before_running() {
    let sc = small();
    let opts = PlanOptions {
        population: Some(100_000_000),
        ..PlanOptions::default()
    };
    let t0 = std::time::Instant::now();
    let err = plan(&sc, &opts, Hooks::default()).unwrap_err();
    assert!(t0.elapsed().as_secs_f64() < 0.5);
    let msg = err.to_string();
    assert!(msg.contains("exceeds the cap of 250000"), "{msg}");
    assert!(msg.contains("--max-evaluations"), "{msg}");
    // Raised explicitly, the same settings pass validation.
    let raised = PlanOptions {
        max_evaluations: Some(usize::MAX),
        ..opts
    };
    assert!(effective_settings(&sc.plan, &raised).is_ok());
}

#[test]
fn cost_map_cap_and_cancel() {
    let sc = small();
    let big = linspace(-1.0, 1.0, 99_999);
    let err = cost_map(&sc, &big, &big).unwrap_err();
    assert!(
        err.to_string().contains("exceeds the cap of 10000"),
        "{err}"
    );
    let control = Control::new();
    control.cancel();
    let m = cost_map_with(&sc, &[0.0, 0.5], &[0.04], 10, &control).unwrap();
    assert_eq!(m.interrupted, 2);
    assert!(m.distance.iter().all(|d| d.is_nan()));
}

#[test]
fn the_summary_names_the_plan_and_the_result_reads_back_from_json() {
    let sc = small();
    let opts = PlanOptions {
        generations: Some(1),
        ..PlanOptions::default()
    };
    let r = plan(&sc, &opts, Hooks::default()).unwrap();
    let text = r.summary(Some(&sc), 1.5);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("stop reason: generations"), "{text}");
    assert!(lines[1].starts_with("torque ") && lines[1].ends_with("(bounds [-0.05, 0.05])"));
    let mm = r.distance().unwrap() * 1e3;
    assert!(
        text.contains(&format!("closest approach: {mm:.3} mm")),
        "{text}"
    );
    assert!(
        lines[lines.len() - 1].ends_with("seed 1, 1.50 s wall"),
        "{text}"
    );
    // The default screening (rigid contact, rtol 1e-4) is not [sim]'s and [contact]'s: named.
    assert!(text.contains("screening cost") && text.contains("1e-4, atol 1e-6, rigid contact"));
    assert_eq!(PlanResult::from_json(&r.to_json_pretty()).unwrap(), r);
    // Without screening there is nothing to name, with or without the scenario.
    let plain = PlanOptions {
        screen: Some(false),
        ..opts
    };
    let u = plan(&sc, &plain, Hooks::default()).unwrap();
    assert_eq!(u.cost, u.screen_cost);
    assert!(!u.summary(Some(&sc), 0.0).contains("screening cost"));
    assert!(!u.summary(None, 0.0).contains("screening cost"));
}

#[test]
fn a_plan_file_from_before_screening_and_the_goal_still_reads() {
    let sc = small();
    let opts = PlanOptions {
        generations: Some(1),
        ..PlanOptions::default()
    };
    let r = plan(&sc, &opts, Hooks::default()).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&r.to_json_pretty()).unwrap();
    let later = [
        "screen_cost",
        "screen_rtol",
        "screen_atol",
        "screen_contact_model",
        "verify_failure",
        "violation",
        "direction_weight",
        "verifications",
        "failures",
        "stop_detail",
    ];
    for k in later {
        v.as_object_mut().unwrap().remove(k);
    }
    let old = PlanResult::from_json(&v.to_string()).unwrap();
    assert_eq!(old.torque, r.torque);
    assert_eq!(old.cost, r.cost);
    assert!(old.screen_rtol.is_nan() && old.screen_atol.is_nan());
    assert_eq!((old.verifications, old.failures.len()), (0, 0));
    // A required field is still required.
    v.as_object_mut().unwrap().remove("seed");
    let e = PlanResult::from_json(&v.to_string()).unwrap_err();
    assert!(e.to_string().contains("seed"), "{e}");
}

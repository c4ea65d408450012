//! The default screening, the good-enough stop (`plan.goal`), the external batch evaluator and
//! the cost function for other optimizers.

use std::sync::atomic::{AtomicUsize, Ordering};

use super::problems::score_variant;
use super::tests::{obstacles, plan_on_one_and_two_threads, small};
use super::*;
use crate::ga::StopReason;

fn objective_of(sc: &Scenario) -> Objective {
    Objective::new(sc.target.unwrap(), &sc.chain.lengths)
}

#[test]
fn screening_is_on_by_default_rigid_and_loose_and_off_on_request() {
    let sc = small();
    assert!(sc.plan.screen);
    let (own, screen) = screening_scenarios(&sc, &sc.plan);
    assert_eq!(own.sim.solver, sc.sim.solver);
    assert_eq!(screen.sim.solver.rtol, crate::scenario::DEFAULT_SCREEN_RTOL);
    assert_eq!(
        screen.sim.solver.atol,
        sc.sim.solver.atol.max(crate::scenario::DEFAULT_SCREEN_ATOL)
    );
    assert_eq!(screen.contact.model, ContactModel::Rigid);
    let off = PlanOptions {
        screen: Some(false),
        ..PlanOptions::default()
    };
    let settings = effective_settings(&sc.plan, &off).unwrap();
    let (_, screen) = screening_scenarios(&sc, &settings);
    assert_eq!(screen.sim.solver, sc.sim.solver);
    assert_eq!(screen.contact, sc.contact);
    // A scene with a gate keeps its own contact model (a rigid chain does not penetrate a
    // gate, so the touch would not be seen) and its own tolerances (rtol 1e-4 alone misled
    // the GA on examples/movable_c.toml): no default screening.
    let mut gated = sc.clone();
    gated.roles = vec![crate::scenario::ObstacleRole {
        movable: false,
        avoid: true,
    }];
    let (_, screen) = screening_scenarios(&gated, &gated.plan);
    assert_eq!(screen.contact.model, ContactModel::Penalty);
    assert_eq!(screen.sim.solver, gated.sim.solver);
    assert!(!gated
        .plan
        .screens(&gated.sim.solver, &gated.contact, has_gates(&gated)));
}

#[test]
fn goal_stops_on_a_verified_cost_within_it() {
    let mut sc = small();
    sc.plan.generations = 40;
    sc.plan.stall_generations = 40;
    // Unreachable within 40 generations of 12: the stall and cap rules are all that stop it.
    let never = PlanOptions {
        goal: Some(1e-12),
        ..PlanOptions::default()
    };
    let long = plan(&sc, &never, Hooks::default()).unwrap();
    assert_ne!(long.stop_reason, StopReason::Goal);
    // A goal the run passes on the way (the target is out of reach; take the best of its
    // tenth generation, 1 % up): it stops there, on a verified cost within the goal.
    let goal = long.history[10].best_cost.unwrap() * 1.01;
    assert!(goal < long.history[0].best_cost.unwrap());
    let opts = PlanOptions {
        goal: Some(goal),
        ..PlanOptions::default()
    };
    let r = plan_on_one_and_two_threads(&sc, &opts);
    assert_eq!(r.stop_reason, StopReason::Goal, "{}", r.stop_explanation());
    assert!(r.generations < long.generations);
    assert!(r.cost.unwrap() <= goal);
    assert!(r.verifications >= 1);
    // The reported cost is the scenario's own simulation of the plan (not the screening's).
    let v = TorqueAngleProblem::variant(&[r.torque.unwrap(), r.angle.unwrap()]);
    let exact = score_variant(&sc, &v, &objective_of(&sc), &Control::default()).unwrap();
    assert_eq!(r.cost, Some(exact.cost));
    let checked = r.history.iter().rev().find_map(|h| h.verified_cost);
    assert_eq!(checked, r.cost);
    assert!(r.stop_explanation().starts_with("goal:"));
    // Goal 0 is the paper's stall-only stop: the same run as without any goal check.
    let off = PlanOptions {
        goal: Some(0.0),
        ..PlanOptions::default()
    };
    let r0 = plan(&sc, &off, Hooks::default()).unwrap();
    assert_eq!(r0.verifications, 0);
    assert_ne!(r0.stop_reason, StopReason::Goal);
    assert_eq!(r0.history.len(), long.history.len());
    // A negative or NaN goal is refused, naming the key.
    for bad in [-1e-4, f64::NAN] {
        let o = PlanOptions {
            goal: Some(bad),
            ..PlanOptions::default()
        };
        match plan(&sc, &o, Hooks::default()) {
            Err(crate::TrunkError::InvalidInput { key, .. }) => assert_eq!(key, "plan.goal"),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn an_external_evaluator_gives_the_local_plan() {
    // The evaluator a Dask run uses: the cost function's scores of each batch.
    let sc = small();
    let opts = PlanOptions::default();
    let local = plan(&sc, &opts, Hooks::default()).unwrap();
    let f = CostFunction::new(&sc, &opts).unwrap();
    let batches = AtomicUsize::new(0);
    let external = |xs: &[&[f64]]| -> Vec<std::result::Result<(f64, f64), String>> {
        batches.fetch_add(1, Ordering::Relaxed);
        let rows: Vec<Vec<f64>> = xs.iter().map(|x| x.to_vec()).collect();
        f.score(&rows, false, &Control::default())
            .into_iter()
            .map(|s| match (s.failure, s.cost) {
                (Some(kind), _) => Err(kind.to_string()),
                (None, Some(c)) => Ok((c, s.violation)),
                (None, None) => Err("not_simulated".to_string()),
            })
            .collect()
    };
    let remote = plan(&sc, &opts, Hooks::default().external(Some(&external))).unwrap();
    assert_eq!(remote, local);
    assert_eq!(batches.load(Ordering::Relaxed), local.generations + 1);
}

#[test]
fn the_cost_function_scores_as_the_ga_does() {
    let sc = small();
    let opts = PlanOptions::default();
    let f = CostFunction::new(&sc, &opts).unwrap();
    assert_eq!(f.names(), vec!["torque", "angle"]);
    let (lo, hi) = f.bounds();
    assert_eq!(lo, vec![sc.plan.torque_bounds[0], sc.plan.angle_bounds[0]]);
    assert_eq!(hi, vec![sc.plan.torque_bounds[1], sc.plan.angle_bounds[1]]);
    // Repair mirrors a torque out of the band |τ| < min_abs_torque and clamps into the box.
    let mut x = vec![0.002, 10.0];
    f.repair(&mut x);
    assert_eq!(x, vec![2.0 * sc.plan.min_abs_torque - 0.002, hi[1]]);
    // Its scores are the screening simulation's (the GA's), and the verified ones the
    // scenario's own.
    let r = plan(&sc, &opts, Hooks::default()).unwrap();
    let best = vec![r.torque.unwrap(), r.angle.unwrap()];
    let scored = f.score(std::slice::from_ref(&best), false, &Control::default());
    assert_eq!(scored[0].cost, r.screen_cost);
    let verified = f.score(std::slice::from_ref(&best), true, &Control::default());
    assert_eq!(verified[0].cost, r.cost);
    // A start inside the obstacle is infeasible and not simulated.
    let blocked: Vec<f64> = vec![0.03, (0.15f64).atan2(-0.05)];
    let s = &f.score(&[blocked], false, &Control::default())[0];
    assert!(!s.simulated && !s.feasible() && s.violation > 0.0);
    // The obstacle problem exposes its triples.
    let g = CostFunction::new(&sc, &obstacles(&opts)).unwrap();
    assert_eq!(
        g.names(),
        vec!["obstacle[0].x", "obstacle[0].y", "obstacle[0].radius"]
    );
}

#[test]
fn refine_option_overrides_the_file_and_the_file_the_default() {
    let mut sc = small();
    let eff = |plan: &crate::scenario::PlanSettings, refine| {
        let o = PlanOptions {
            refine,
            ..PlanOptions::default()
        };
        effective_settings(plan, &o).unwrap().refine
    };
    assert_eq!(eff(&sc.plan, None), None);
    assert_eq!(eff(&sc.plan, Some(false)), Some(false));
    sc.plan.refine = Some(false);
    assert_eq!(eff(&sc.plan, None), Some(false));
    assert_eq!(eff(&sc.plan, Some(true)), Some(true));
}

#[test]
fn the_refinement_reaches_a_reachable_target_in_fewer_simulations() {
    // A target on the path of a known motion (τ = 0.04 N·m from θ₀ = 0.4 rad, at 0.15 s), so
    // the cost has a zero; the GA's budget is too small to get within the goal by itself.
    let mut sc = small();
    sc.plan.generations = 30;
    sc.plan.stall_generations = 30;
    let v = TorqueAngleProblem::variant(&[0.04, 0.4]);
    let traj = crate::batch::simulate_variant(&sc, &v).unwrap();
    let k = traj.t.iter().position(|&t| t >= 0.15).unwrap();
    let tip = traj.tip[k];
    sc.target.as_mut().unwrap().x = tip[0];
    sc.target.as_mut().unwrap().y = tip[1];
    let goal = 1e-5;
    let with = |refine| PlanOptions {
        goal: Some(goal),
        refine: Some(refine),
        ..PlanOptions::default()
    };
    let alone = plan(&sc, &with(false), Hooks::default()).unwrap();
    assert_eq!(alone.refinements, 0);
    let r = plan_on_one_and_two_threads(&sc, &with(true));
    assert_eq!(r.stop_reason, StopReason::Goal, "{}", r.stop_explanation());
    assert!(r.cost.unwrap() <= goal && r.feasible);
    assert!(r.refinements > 0 && r.refinements < r.evaluations);
    assert!(
        r.evaluations < alone.evaluations,
        "{} against {}",
        r.evaluations,
        alone.evaluations
    );
    assert!(r
        .summary(Some(&sc), 0.0)
        .contains(&format!("{} of them refining the best", r.refinements)));
    // By default it is on (a target without direction terms), and off without a goal.
    let default = PlanOptions {
        refine: None,
        ..with(true)
    };
    // The same run bit for bit; `settings` records where the choice came from.
    let same = |mut a: PlanResult, b: &PlanResult| {
        a.settings.refine = b.settings.refine;
        assert_eq!(&a, b);
    };
    same(plan(&sc, &default, Hooks::default()).unwrap(), &r);
    // `plan.refine = false` in the file: the GA alone, bit for bit; the option overrides it.
    let mut off = sc.clone();
    off.plan.refine = Some(false);
    let file_off = plan(&off, &default, Hooks::default()).unwrap();
    assert_eq!(file_off.settings.refine, Some(false));
    same(file_off, &alone);
    same(plan(&off, &with(true), Hooks::default()).unwrap(), &r);
    off.plan.refine = Some(true);
    same(plan(&off, &with(false), Hooks::default()).unwrap(), &alone);
    let no_goal = PlanOptions {
        goal: Some(0.0),
        ..default
    };
    assert_eq!(
        plan(&sc, &no_goal, Hooks::default()).unwrap().refinements,
        0
    );
}

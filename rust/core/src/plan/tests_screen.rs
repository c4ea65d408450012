//! Screening tolerances (`plan.rtol`, `plan.atol`): the GA simulates at them, the reported best
//! point is verified at the scenario's `[sim]` tolerances.

use super::problems::{score_gated, score_variant, ObstacleProblem, TorqueAngleProblem};
use super::tests::{place, plan_on_one_and_two_threads};
use super::*;
use crate::batch::{simulate_variant, Variant};
use crate::error::TrunkError;

/// The shared small scene with the default screening and the good-enough stop off, so that
/// only the screening options a test gives apply (as before screening was the default).
fn small() -> Scenario {
    let mut s = super::tests::small();
    s.plan.screen = false;
    s.plan.goal = 0.0;
    s
}

/// A loose screening tolerance: far from `sim.rtol` = 1e-6, so the costs differ visibly.
const LOOSE: f64 = 1e-3;

fn screened(rtol: f64) -> PlanOptions {
    PlanOptions {
        rtol: Some(rtol),
        ..PlanOptions::default()
    }
}

/// The scenario with its solver tolerances replaced.
fn at_tolerance(sc: &Scenario, rtol: f64, atol: f64) -> Scenario {
    let mut s = sc.clone();
    s.sim.solver.rtol = rtol;
    s.sim.solver.atol = atol;
    s
}

fn objective_of(sc: &Scenario) -> Objective {
    Objective::new(sc.target.unwrap(), &sc.chain.lengths)
}

#[test]
fn reported_distance_is_verified_at_the_scenario_tolerance() {
    let sc = small();
    let r = plan(&sc, &screened(LOOSE), Hooks::default()).unwrap();
    assert!(r.feasible && r.verify_failure.is_none());
    assert_eq!((r.screen_rtol, r.screen_atol), (LOOSE, sc.sim.solver.atol));
    assert_eq!(r.settings.rtol, Some(LOOSE));
    let v = TorqueAngleProblem::variant(&[r.torque.unwrap(), r.angle.unwrap()]);
    let obj = objective_of(&sc);
    // An independent simulation of the best point at [sim]'s tolerances gives the reported
    // closest approach and cost ...
    let exact = score_variant(&sc, &v, &obj, &Control::default()).unwrap();
    assert_eq!(r.closest, Some(exact));
    assert_eq!(r.cost, Some(exact.cost));
    // ... and one at the screening tolerance gives the GA's own cost, which differs.
    let loose_sc = at_tolerance(&sc, LOOSE, sc.sim.solver.atol);
    let loose = score_variant(&loose_sc, &v, &obj, &Control::default()).unwrap();
    assert_eq!(r.screen_cost, Some(loose.cost));
    assert_eq!(r.history.last().unwrap().best_cost, r.screen_cost);
    assert_ne!(r.screen_cost, r.cost, "the screening run should differ");
    // The verification is the scenario's own simulation of the plan.
    let traj = simulate_variant(&sc, &v).unwrap();
    assert_eq!(obj.closest_approach(&traj), Some(exact));
}

#[test]
fn without_screening_both_costs_agree() {
    let sc = small();
    let r = plan(&sc, &PlanOptions::default(), Hooks::default()).unwrap();
    assert_eq!(r.settings.rtol, None);
    assert_eq!(
        (r.screen_rtol, r.screen_atol),
        (sc.sim.solver.rtol, sc.sim.solver.atol)
    );
    assert!(r.cost.is_some());
    assert_eq!(r.cost, r.screen_cost);
    // Screening tolerances equal to [sim]'s give the very same result.
    let same = PlanOptions {
        rtol: Some(sc.sim.solver.rtol),
        atol: Some(sc.sim.solver.atol),
        ..PlanOptions::default()
    };
    let again = plan(&sc, &same, Hooks::default()).unwrap();
    assert_eq!(again.variables, r.variables);
    assert_eq!((again.cost, again.screen_cost), (r.cost, r.screen_cost));
}

#[test]
fn screening_changes_the_search_not_just_the_report() {
    // The GA's simulations run at the screening tolerance: its history differs from a run at
    // [sim]'s.
    let sc = small();
    let tight = plan(&sc, &PlanOptions::default(), Hooks::default()).unwrap();
    let loose = plan(&sc, &screened(LOOSE), Hooks::default()).unwrap();
    assert_ne!(tight.history, loose.history);
}

#[test]
fn screened_plans_are_identical_for_one_and_two_threads() {
    let sc = small();
    let opts = PlanOptions {
        rtol: Some(1e-4),
        atol: Some(1e-6),
        ..PlanOptions::default()
    };
    let one = plan_on_one_and_two_threads(&sc, &opts);
    assert_eq!((one.screen_rtol, one.screen_atol), (1e-4, 1e-6));
}

#[test]
fn scenario_tolerances_and_option_overrides() {
    let mut sc = small();
    sc.plan.rtol = Some(LOOSE);
    sc.validate().unwrap();
    let from_file = plan(&sc, &PlanOptions::default(), Hooks::default()).unwrap();
    assert_eq!(from_file.screen_rtol, LOOSE);
    // The run's option wins over the file's.
    let r = plan(&sc, &screened(1e-4), Hooks::default()).unwrap();
    assert_eq!((r.screen_rtol, r.settings.rtol), (1e-4, Some(1e-4)));
    // Absent atol follows sim.atol.
    assert_eq!(r.screen_atol, sc.sim.solver.atol);
}

#[test]
fn plan_obstacles_screens_and_verifies() {
    let mut sc = small();
    sc.plan.population = 8;
    sc.plan.generations = 2;
    sc.plan.position_bounds = [[-0.3, 0.3], [-0.3, 0.3]];
    sc.plan.radius_bounds = [0.01, 0.03];
    let r = place(&sc, &screened(LOOSE)).unwrap();
    assert!(r.feasible);
    let problem = ObstacleProblem::new(&sc, objective_of(&sc));
    let x: Vec<f64> = r.variables.iter().map(|v| v.value).collect();
    let exact = problem.score(&x).unwrap();
    assert_eq!(r.closest, Some(exact));
    assert_eq!(r.cost, Some(exact.cost));
    let loose_sc = at_tolerance(&sc, LOOSE, sc.sim.solver.atol);
    let variant = Variant {
        torque: None,
        angle: None,
        obstacles: Some(problem.layout(&x)),
    };
    let loose = score_gated(
        &loose_sc,
        &variant,
        &objective_of(&sc),
        &Control::default(),
        Some(&problem.roles),
    )
    .unwrap();
    assert_eq!(r.screen_cost, Some(loose.0.cost));
    assert_ne!(r.screen_cost, r.cost);
}

#[test]
fn a_failed_verification_makes_the_plan_infeasible() {
    // A step budget that the loose screening runs fit in and the scenario's runs do not: the
    // scenario asks for a very tight tolerance, so its runs take many times the loose steps.
    let mut sc = small();
    sc.sim.solver.rtol = 1e-10;
    sc.sim.solver.atol = 1e-12;
    let v = TorqueAngleProblem::variant(&[0.04, 0.2]);
    let steps = |rtol: f64| {
        let s = at_tolerance(&sc, rtol, sc.sim.solver.atol);
        let t = simulate_variant(&s, &v).unwrap();
        t.stats.steps + t.stats.rejected_steps
    };
    let (loose, tight) = (steps(0.3), steps(sc.sim.solver.rtol));
    assert!(4 * loose < tight, "loose {loose} tight {tight}");
    sc.sim.solver.max_steps = 2 * loose;
    let r = plan(&sc, &screened(0.3), Hooks::default()).unwrap();
    if r.screen_cost.is_some() && r.verify_failure.is_some() {
        assert!(!r.feasible);
        assert!(r.cost.is_none() && r.closest.is_none());
        assert_eq!(r.verify_failure.as_deref(), Some("step_budget"));
        let json = r.to_json_pretty();
        assert!(
            json.contains("\"verify_failure\": \"step_budget\""),
            "{json}"
        );
    } else {
        panic!(
            "expected a feasible screening run whose verification fails: {:?} {:?}",
            r.screen_cost, r.verify_failure
        );
    }
}

fn invalid(e: TrunkError) -> (String, String) {
    match e {
        TrunkError::InvalidInput { key, value, .. } => (key, value),
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

#[test]
fn bad_screening_options_name_the_key_and_value() {
    let sc = small();
    let cases = [
        (Some(0.0), None, "plan.rtol", "0"),
        (Some(1.0), None, "plan.rtol", "1"),
        (Some(-1e-4), None, "plan.rtol", "-0.0001"),
        (Some(f64::NAN), None, "plan.rtol", "NaN"),
        (None, Some(0.0), "plan.atol", "0"),
        (None, Some(-1.0), "plan.atol", "-1"),
        (None, Some(f64::INFINITY), "plan.atol", "inf"),
    ];
    for (rtol, atol, key, value) in cases {
        let o = PlanOptions {
            rtol,
            atol,
            ..PlanOptions::default()
        };
        let want = (key.to_string(), value.to_string());
        assert_eq!(invalid(effective_settings(&sc.plan, &o).unwrap_err()), want);
        assert_eq!(invalid(plan(&sc, &o, Hooks::default()).unwrap_err()), want);
        let e = place(&sc, &o).unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
    }
    // A scenario edited in code goes through the same rule.
    let mut bad = sc.clone();
    bad.plan.atol = Some(-1e-9);
    assert_eq!(invalid(bad.validate().unwrap_err()).0, "plan.atol");
}

// ---------------------------------------------------------------------------------------------
// Screening contact model (`plan.contact_model`)
// ---------------------------------------------------------------------------------------------

use crate::params::ContactModel;

/// The scenario with its contact model replaced.
fn with_model(sc: &Scenario, model: ContactModel) -> Scenario {
    let mut s = sc.clone();
    s.contact.model = model;
    s
}

fn rigid_screening(rtol: Option<f64>) -> PlanOptions {
    PlanOptions {
        rtol,
        contact_model: Some(ContactModel::Rigid),
        ..PlanOptions::default()
    }
}

#[test]
fn rigid_screening_is_verified_with_the_scenario_contact_model() {
    let sc = small();
    assert_eq!(sc.contact.model, ContactModel::Penalty);
    let r = plan(&sc, &rigid_screening(Some(1e-4)), Hooks::default()).unwrap();
    assert!(r.feasible && r.verify_failure.is_none());
    assert_eq!(r.screen_contact_model, ContactModel::Rigid);
    assert_eq!(r.settings.contact_model, Some(ContactModel::Rigid));
    assert_eq!(r.screen_rtol, 1e-4);
    let v = TorqueAngleProblem::variant(&[r.torque.unwrap(), r.angle.unwrap()]);
    let obj = objective_of(&sc);
    let ctl = Control::default();
    // The best motion touches the obstacle, so the two models give different costs.
    let traj = simulate_variant(&sc, &v).unwrap();
    assert!(traj.n_contacts.iter().any(|&k| k > 0), "no contact");
    // The reported closest approach is an independent penalty simulation at [sim]'s tolerances ...
    let exact = score_variant(&sc, &v, &obj, &ctl).unwrap();
    assert_eq!(r.closest, Some(exact));
    assert_eq!(r.cost, Some(exact.cost));
    // ... not a rigid one at them ...
    let rigid_sim = score_variant(&with_model(&sc, ContactModel::Rigid), &v, &obj, &ctl).unwrap();
    assert_ne!(r.cost, Some(rigid_sim.cost));
    // ... and the GA's own cost is a rigid simulation at the screening tolerance.
    let screen_sc = at_tolerance(
        &with_model(&sc, ContactModel::Rigid),
        1e-4,
        sc.sim.solver.atol,
    );
    let screen = score_variant(&screen_sc, &v, &obj, &ctl).unwrap();
    assert_eq!(r.screen_cost, Some(screen.cost));
    assert_eq!(r.history.last().unwrap().best_cost, r.screen_cost);
    let json = r.to_json_pretty();
    assert!(
        json.contains("\"screen_contact_model\": \"rigid\""),
        "{json}"
    );
    assert!(json.contains("\"contact_model\": \"rigid\""), "{json}");
}

#[test]
fn rigid_screening_alone_keeps_the_tolerances() {
    // Only the model is screened: the GA simulates rigid at [sim]'s tolerances.
    let sc = small();
    let r = plan(&sc, &rigid_screening(None), Hooks::default()).unwrap();
    assert_eq!(
        (r.screen_rtol, r.screen_atol, r.screen_contact_model),
        (sc.sim.solver.rtol, sc.sim.solver.atol, ContactModel::Rigid)
    );
    let v = TorqueAngleProblem::variant(&[r.torque.unwrap(), r.angle.unwrap()]);
    let obj = objective_of(&sc);
    let rigid = with_model(&sc, ContactModel::Rigid);
    let screen = score_variant(&rigid, &v, &obj, &Control::default()).unwrap();
    assert_eq!(r.screen_cost, Some(screen.cost));
    let exact = score_variant(&sc, &v, &obj, &Control::default()).unwrap();
    assert_eq!(r.cost, Some(exact.cost));
    assert_ne!(r.screen_cost, r.cost);
    // The search itself ran on the rigid model: its history differs from a penalty run's.
    let penalty = plan(&sc, &PlanOptions::default(), Hooks::default()).unwrap();
    assert_eq!(penalty.screen_contact_model, ContactModel::Penalty);
    assert_eq!(penalty.settings.contact_model, None);
    assert_ne!(penalty.history, r.history);
}

#[test]
fn penalty_screening_of_a_rigid_scenario_is_verified_rigid() {
    let mut sc = with_model(&small(), ContactModel::Rigid);
    sc.plan.contact_model = Some(ContactModel::Penalty);
    sc.validate().unwrap();
    let r = plan(&sc, &PlanOptions::default(), Hooks::default()).unwrap();
    assert_eq!(r.screen_contact_model, ContactModel::Penalty);
    let v = TorqueAngleProblem::variant(&[r.torque.unwrap(), r.angle.unwrap()]);
    let obj = objective_of(&sc);
    let exact = score_variant(&sc, &v, &obj, &Control::default()).unwrap();
    assert_eq!(r.closest, Some(exact));
    let penalty = with_model(&sc, ContactModel::Penalty);
    let screen = score_variant(&penalty, &v, &obj, &Control::default()).unwrap();
    assert_eq!(r.screen_cost, Some(screen.cost));
    // The run's option wins over the file's; a model equal to [contact]'s is no screening.
    let r = plan(&sc, &rigid_screening(None), Hooks::default()).unwrap();
    assert_eq!(r.screen_contact_model, ContactModel::Rigid);
    assert_eq!(r.cost, r.screen_cost);
}

#[test]
fn rigid_screened_plans_are_identical_for_one_and_two_threads() {
    let sc = small();
    let opts = rigid_screening(Some(1e-4));
    let one = plan_on_one_and_two_threads(&sc, &opts);
    assert_eq!(one.screen_contact_model, ContactModel::Rigid);
}

#[test]
fn plan_obstacles_screens_rigid_and_verifies_penalty() {
    let mut sc = small();
    sc.plan.population = 8;
    sc.plan.generations = 2;
    // Every obstacle of these bounds sits on the tip's path (the torque is fixed), so the best
    // layout is touched and the two models differ.
    sc.plan.position_bounds = [[0.17, 0.19], [0.21, 0.23]];
    sc.plan.radius_bounds = [0.015, 0.025];
    let r = place(&sc, &rigid_screening(None)).unwrap();
    assert!(r.feasible);
    assert_eq!(r.screen_contact_model, ContactModel::Rigid);
    let problem = ObstacleProblem::new(&sc, objective_of(&sc));
    let x: Vec<f64> = r.variables.iter().map(|v| v.value).collect();
    assert_eq!(r.closest, Some(problem.score(&x).unwrap()));
    let rigid_sc = with_model(&sc, ContactModel::Rigid);
    let rigid = ObstacleProblem::new(&rigid_sc, objective_of(&sc));
    assert_eq!(r.screen_cost, Some(rigid.score(&x).unwrap().cost));
    assert_ne!(r.screen_cost, r.cost);
}

#[test]
fn screening_contact_model_option_is_applied_and_validated() {
    let sc = small();
    let p = effective_settings(&sc.plan, &rigid_screening(None)).unwrap();
    assert_eq!(p.contact_model, Some(ContactModel::Rigid));
    assert_eq!(
        p.screening_contact(&sc.contact, true).model,
        ContactModel::Rigid
    );
    // Other bad settings are still refused with their key when a model is given.
    let bad = PlanOptions {
        rtol: Some(2.0),
        contact_model: Some(ContactModel::Rigid),
        ..PlanOptions::default()
    };
    assert_eq!(
        invalid(plan(&sc, &bad, Hooks::default()).unwrap_err()).0,
        "plan.rtol"
    );
}

//! Tests of obstacle roles (`movable`, `avoid`): parsing and validation, the layout and gate
//! constraints on hand-computed poses and paths, and tiny planning runs (3 links, 0.2 s).

use super::roles::Roles;
use super::tests::place;
use super::*;
use crate::ga::Problem;
use crate::params::Obstacle;
use crate::stats::SolverStats;
use crate::trajectory::Trajectory;

/// The shared scene with a gate and a movable obstacle (`tests/scenes/plan_movable.toml`),
/// its target weighing the approach direction.
const SCENE: &str = concat!(
    include_str!("../../../../tests/scenes/plan_movable.toml"),
    "direction_weight = 0.02\n"
);

fn scene() -> Scenario {
    Scenario::from_toml_str(SCENE, "<scene>").expect("valid scene")
}

fn err_key(text: &str) -> String {
    match Scenario::from_toml_str(text, "<t>") {
        Err(TrunkError::InvalidInput { key, .. }) => key,
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

#[test]
fn roles_parse_round_trip_and_validate() {
    let sc = scene();
    assert!(sc.role(0).avoid && !sc.role(0).movable);
    assert!(sc.role(1).movable && !sc.role(1).avoid);
    assert_eq!(sc.target.unwrap().direction_weight, Some(0.02));
    let again = Scenario::from_toml_str(&sc.to_toml_string(), "<again>").unwrap();
    assert_eq!(again, sc);

    // A layout with fewer obstacles (e.g. given to simulate) is fine: roles go by index.
    let mut fewer = sc.clone();
    fewer.obstacles.truncate(1);
    assert!(fewer.validate().is_ok());

    let both = SCENE.replace("avoid = true", "avoid = true\nmovable = true");
    assert_eq!(err_key(&both), "obstacle[0].avoid");
    // A box so small around the base that every centre sits on it.
    let tight = SCENE.replace(
        "position_bounds = [[-0.3, 0.3], [-0.3, 0.3]]",
        "position_bounds = [[-0.005, 0.005], [-0.005, 0.005]]",
    );
    assert_eq!(err_key(&tight), "plan.position_bounds");
    let weight = SCENE.replace("direction_weight = 0.02", "direction_weight = -1.0");
    assert_eq!(err_key(&weight), "target.direction_weight");
}

#[test]
fn layouts_overlapping_base_start_or_each_other_are_infeasible() {
    let sc = scene();
    let roles = Roles::of(&sc, true);
    assert_eq!(roles.movable, vec![1]);
    assert_eq!(roles.gates, vec![0]);
    let start = &sc.start.angles;
    let v = |x: f64, y: f64, r: f64| roles.layout_violation(&roles.layout(&[x, y, r]), start);
    assert_eq!(v(0.2, -0.2, 0.02), 0.0);
    // On the base: overlap 0.02 − 0.005 with the base, plus the start pose through it.
    assert!(v(0.005, 0.0, 0.02) >= 0.015 - 1e-15);
    // On the start pose (the chain points at 0.3 rad).
    assert!(v(0.2 * 0.3f64.cos(), 0.2 * 0.3f64.sin(), 0.01) > 0.0);
    // Overlapping the gate at (−0.05, 0.15), r 0.03, but clear of the chain: exactly the overlap.
    let got = v(-0.05, 0.19, 0.02);
    assert!((got - 0.01).abs() < 1e-12, "{got}");
    // Two movable obstacles overlapping each other count once.
    let mut two = sc.clone();
    two.obstacles.push(Obstacle {
        x: 0.2,
        y: 0.2,
        radius: 0.02,
    });
    two.roles.push(crate::scenario::ObstacleRole {
        movable: true,
        avoid: false,
    });
    let r2 = Roles::of(&two, true);
    let lay = r2.layout(&[-0.2, -0.2, 0.02, -0.2, -0.17, 0.02]);
    let got = r2.layout_violation(&lay, &two.start.angles);
    assert!((got - 0.01).abs() < 1e-12, "{got}");
}

/// A one-link path at angles `thetas` at times `ts`.
fn swing(ts: &[f64], thetas: &[f64]) -> Trajectory {
    Trajectory {
        n: 1,
        t: ts.to_vec(),
        theta: thetas.to_vec(),
        omega: vec![0.0; ts.len()],
        tip: thetas.iter().map(|a| [a.cos(), a.sin()]).collect(),
        n_contacts: vec![0; ts.len()],
        max_depth: vec![0.0; ts.len()],
        energy: vec![0.0; ts.len()],
        events: Vec::new(),
        stats: SolverStats::default(),
    }
}

#[test]
fn gate_violation_is_depth_times_duration() {
    // Unit link; gate at (0.5, 0.1), r = 0.05: the link at angle 0 is 0.1 away (clear), at the
    // gate's own angle it passes through the centre (depth 0.05).
    let roles = Roles {
        base: vec![Obstacle {
            x: 0.5,
            y: 0.1,
            radius: 0.05,
        }],
        movable: vec![],
        gates: vec![0],
        lengths: vec![1.0],
        thickness: 0.0,
    };
    let clear = swing(&[0.0, 0.1, 0.2], &[0.0, -0.1, -0.2]);
    assert_eq!(roles.gate_violation(&clear), 0.0);
    let hit = 0.1f64.atan2(0.5);
    let through = swing(&[0.0, 0.1, 0.2], &[0.0, hit, -0.2]);
    let got = roles.gate_violation(&through);
    assert!((got - 0.05 * 0.1).abs() < 1e-12, "{got}");
    // Without gates nothing is measured.
    let none = Roles {
        gates: vec![],
        ..roles
    };
    assert_eq!(none.gate_violation(&through), 0.0);
}

#[test]
fn plan_with_a_gate_never_returns_a_touching_path() {
    // Unconstrained (the obstacle plain) and with the gate: the torque/angle planner's best.
    let sc = scene();
    let mut plain = sc.clone();
    plain.roles[0].avoid = false;
    let free = plan(&plain, &PlanOptions::default(), Hooks::default()).unwrap();
    let gated = plan(&sc, &PlanOptions::default(), Hooks::default()).unwrap();
    let roles = Roles::of(&sc, false);
    let obj = Objective::new(sc.target.unwrap(), &sc.chain.lengths);
    let touch = |r: &PlanResult| {
        let p = TorqueAngleProblem::new(&sc, obj.clone());
        let x: Vec<f64> = r.variables.iter().map(|v| v.value).collect();
        p.score_gated(&x).unwrap().1
    };
    assert!(gated.feasible);
    assert_eq!(touch(&gated), 0.0);
    // The constraint is active: the unconstrained optimum touches the gate and costs less.
    assert!(
        touch(&free) > 0.0,
        "unconstrained best does not touch the gate"
    );
    assert!(free.cost.unwrap() < gated.cost.unwrap());
    assert_eq!(roles.gates, vec![0]);
}

#[test]
fn movable_obstacles_in_both_planners_respect_bounds_and_threads() {
    let sc = scene();
    let r = place(&sc, &PlanOptions::default()).unwrap();
    let names: Vec<&str> = r.variables.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        ["obstacle[1].x", "obstacle[1].y", "obstacle[1].radius"]
    );
    let layout = r.obstacles.clone().unwrap();
    assert_eq!(layout.len(), 2);
    // The gate stays where the file puts it; the movable one is in bounds.
    assert!(layout[0].avoid && !layout[0].movable);
    assert_eq!(
        (layout[0].x, layout[0].y, layout[0].radius),
        (-0.05, 0.15, 0.03)
    );
    let m = layout[1];
    assert!(m.movable && (0.01..=0.03).contains(&m.radius) && m.x.abs() <= 0.3);
    let roles = Roles::of(&sc, true);
    let obs: Vec<Obstacle> = layout.iter().map(PlacedObstacle::circle).collect();
    assert!(r.feasible);
    assert_eq!(roles.layout_violation(&obs, &sc.start.angles), 0.0);
    let two = in_pool(Some(2), || place(&sc, &PlanOptions::default()))
        .unwrap()
        .unwrap();
    assert_eq!(r, two);

    // Torque/angle planning places the movable obstacle too.
    let p = plan(&sc, &PlanOptions::default(), Hooks::default()).unwrap();
    assert_eq!(p.variables.len(), 5);
    assert_eq!(p.variables[2].name, "obstacle[1].x");
    assert!(p.obstacles.as_ref().unwrap()[1].movable);
    let q = TorqueAngleProblem::new(&sc, Objective::new(sc.target.unwrap(), &sc.chain.lengths));
    let x: Vec<f64> = p.variables.iter().map(|v| v.value).collect();
    assert_eq!(q.constraint_violation(&x), 0.0);
    let p2 = in_pool(Some(1), || {
        plan(&sc, &PlanOptions::default(), Hooks::default())
    })
    .unwrap()
    .unwrap();
    assert_eq!(p, p2);
    // The scenario's direction weight is used unless the run overrides it.
    assert_eq!(p.direction_weight, 0.02);

    // Only gates: nothing to place.
    let mut gates_only = sc.clone();
    gates_only.obstacles.truncate(1);
    gates_only.roles.truncate(1);
    match place(&gates_only, &PlanOptions::default()) {
        Err(TrunkError::InvalidInput { key, .. }) => assert_eq!(key, "obstacle"),
        other => panic!("expected an error, got {other:?}"),
    }
}

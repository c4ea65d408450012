//! The rigid contact model (`contact.model = "rigid"`): its constraint kinematics against finite
//! differences, its convergence to the penalty law as the penalty spring and damper grow, energy
//! conservation of frictionless sliding, and resting contact in long steps.

use trunkrs_core::dynamics::contact::{Active, Pair, Regime};
use trunkrs_core::dynamics::model::Model;
use trunkrs_core::dynamics::rigid;
use trunkrs_core::integrator::simulate::simulate;
use trunkrs_core::params::{
    Chain, ContactLaw, ContactModel, MassModel, Obstacle, Sim, SolverSettings, Start, Torque,
    DEFAULT_FRICTION,
};
use trunkrs_core::trajectory::{EventKind, Trajectory};

fn sim(duration: f64, dt: f64, rtol: f64) -> Sim {
    Sim {
        duration,
        output_dt: dt,
        solver: SolverSettings {
            rtol,
            atol: rtol * 1e-2,
            max_steps: 2_000_000,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn rigid_law(friction: f64) -> ContactLaw {
    ContactLaw {
        friction,
        model: ContactModel::Rigid,
        ..ContactLaw::default()
    }
}

/// The paper's Fig. 1 scene (10 links, 40 cm, 30 g, b = 5e-3, 0.085 N·m, −15°, one obstacle).
fn fig1(law: ContactLaw, rtol: f64) -> Trajectory {
    let chain = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    let obs = [Obstacle {
        x: 0.0,
        y: 0.2,
        radius: 0.05,
    }];
    let model = Model::new(&chain, &obs, law, [0.0, 0.0], Torque::Constant(0.085)).unwrap();
    let start = Start {
        angles: vec![-0.2618; 10],
        rates: vec![0.0; 10],
    };
    simulate(&model, &start, &sim(0.5, 1e-3, rtol)).unwrap()
}

/// The chain of Fig. 1 among the two obstacles of examples/fig4.toml.
fn two_obstacle_scene() -> (Chain, [Obstacle; 2]) {
    let chain = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    let obs = [
        Obstacle {
            x: -0.158,
            y: 0.153,
            radius: 0.03,
        },
        Obstacle {
            x: 0.1,
            y: -0.2,
            radius: 0.025,
        },
    ];
    (chain, obs)
}

/// The model of [`two_obstacle_scene`] under the constant torque `tau`, and the straight start
/// at rest at `angle`: the planner's runs on examples/fig4.toml.
fn two_obstacle_motion(law: ContactLaw, tau: f64, angle: f64) -> (Model, Start) {
    let (chain, obs) = two_obstacle_scene();
    let model = Model::new(&chain, &obs, law, [0.0, 0.0], Torque::Constant(tau)).unwrap();
    let start = Start {
        angles: vec![angle; 10],
        rates: vec![0.0; 10],
    };
    (model, start)
}

/// [`two_obstacle_motion`] simulated for 0.65 s at `rtol` and `atol`.
fn two_obstacle_run(law: ContactLaw, tau: f64, angle: f64, rtol: f64, atol: f64) -> Trajectory {
    let (model, start) = two_obstacle_motion(law, tau, angle);
    let mut s = sim(0.65, 1e-3, rtol);
    s.solver.atol = atol;
    simulate(&model, &start, &s).unwrap()
}

/// An 8-link chain (32 cm, 24 g, joint damping `b`) swung at 6 rad/s into one obstacle, 0.3 s.
fn swing(b: f64, law: ContactLaw, tau: f64, rtol: f64) -> Trajectory {
    let chain = Chain::uniform(8, 0.32, 0.024, MassModel::Center, b, 0.0).unwrap();
    let obs = [Obstacle {
        x: 0.1,
        y: 0.15,
        radius: 0.04,
    }];
    let model = Model::new(&chain, &obs, law, [0.0, 0.0], Torque::Constant(tau)).unwrap();
    let start = Start {
        angles: vec![0.0; 8],
        rates: vec![6.0; 8],
    };
    simulate(&model, &start, &sim(0.3, 1e-4, rtol)).unwrap()
}

/// The chain of examples/resting.toml (rigid, μ = 1) pushed by `tau` against the small obstacle
/// near its base from a straight start at `angle`, for `duration` s at rtol 1e-6.
fn pressed(tau: f64, angle: f64, duration: f64) -> Trajectory {
    let chain = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    let obs = [Obstacle {
        x: 0.02,
        y: 0.03,
        radius: 0.015,
    }];
    let model = Model::new(
        &chain,
        &obs,
        rigid_law(1.0),
        [0.0, 0.0],
        Torque::Constant(tau),
    )
    .unwrap();
    let start = Start {
        angles: vec![angle; 10],
        rates: vec![0.0; 10],
    };
    simulate(&model, &start, &sim(duration, 0.01, 1e-6)).unwrap()
}

fn max_tip_distance(a: &Trajectory, b: &Trajectory) -> f64 {
    a.tip
        .iter()
        .zip(&b.tip)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max)
}

#[test]
fn constraint_accelerations_meet_their_targets() {
    // A chain whose link 3 touches an obstacle at an interior point, with arbitrary rates: along
    // the flow, the normal velocity changes at the rate the (stabilised) constraint asks for, and
    // so does the slip velocity while sticking. Finite differences of the contact point's own
    // kinematics (closest point recomputed) check the bias terms ṡ, ṅ and the centripetal part.
    let chain = Chain::uniform(6, 0.3, 0.02, MassModel::Center, 2e-3, 0.0).unwrap();
    let theta: Vec<f64> = vec![0.1, 0.25, 0.3, 0.2, -0.1, 0.4];
    let omega: Vec<f64> = vec![1.0, -2.0, 3.0, 0.5, -1.5, 2.5];
    // Place the obstacle tangent to link 3 at 40 % of its length.
    let l = 0.05;
    let mut p = [0.0, 0.0];
    for th in &theta[..3] {
        p = [p[0] + l * th.cos(), p[1] + l * th.sin()];
    }
    let u = [theta[3].cos(), theta[3].sin()];
    let q = [p[0] + 0.4 * l * u[0], p[1] + 0.4 * l * u[1]];
    let r = 0.02;
    let obs = [Obstacle {
        x: q[0] + r * u[1],
        y: q[1] - r * u[0],
        radius: r,
    }];
    let pair = Pair {
        link: 3,
        obstacle: 0,
    };
    for (friction, regime) in [
        (
            1.0,
            Regime {
                normal: true,
                stick: true,
                dir: 0,
            },
        ),
        (
            0.3,
            Regime {
                normal: true,
                stick: false,
                dir: 1,
            },
        ),
    ] {
        let model = Model::new(
            &chain,
            &obs,
            rigid_law(friction),
            [0.0, 0.0],
            Torque::Constant(0.01),
        )
        .unwrap();
        let active = [Active {
            pair,
            regime,
            live: false,
        }];
        let mut ws = model.workspace();
        let mut y: Vec<f64> = theta.iter().chain(&omega).copied().collect();
        y.push(0.0);
        let mut f = vec![0.0; y.len()];
        model.rhs(0.0, &y, &active, &mut f, &mut ws);
        let forces = ws.rigid_forces[0];
        model.kinematics(&y[..6], &mut ws);
        let p0 = model.contact_point(pair, &y[6..12], &ws);
        let target = rigid::target(&p0);
        // Central differences along the flow (error O(eps²)).
        let eps = 1e-6;
        let at = |sign: f64, ws: &mut trunkrs_core::dynamics::model::Workspace| {
            let ys: Vec<f64> = y.iter().zip(&f).map(|(a, b)| a + sign * eps * b).collect();
            model.kinematics(&ys[..6], ws);
            model.contact_point(pair, &ys[6..12], ws)
        };
        let p1 = at(1.0, &mut ws);
        let pm = at(-1.0, &mut ws);
        let eps = 2.0 * eps;
        let gn = (p1.vn - pm.vn) / eps;
        let gap_rate = (p1.gap - pm.gap) / eps;
        assert!(
            (gap_rate - p0.vn).abs() < 1e-8,
            "ġ {gap_rate} vs v_n {}",
            p0.vn
        );
        assert!(
            (gn - target[0]).abs() < 1e-6 * (1.0 + target[0].abs()),
            "μ = {friction}: g̈ {gn} vs target {}",
            target[0]
        );
        let vt_rate = (p1.vt - pm.vt) / eps;
        if regime.stick {
            assert!(
                (vt_rate - target[1]).abs() < 1e-6 * (1.0 + target[1].abs()),
                "v̇_t {vt_rate} vs target {}",
                target[1]
            );
        } else {
            // Slip along +t: friction −μ F_n along t.
            assert!(
                (forces[1] + friction * forces[0]).abs() < 1e-12,
                "{forces:?}"
            );
        }
    }
}

#[test]
fn rigid_contact_is_the_limit_of_the_penalty_law() {
    // Penalty springs and dampers growing together (c/k = 0.01 s, the paper's ratio): the tip
    // path approaches the rigid one at first order in 1/k (measured: 0.23, 0.025, 0.0026 mm).
    let rigid = fig1(rigid_law(DEFAULT_FRICTION), 1e-9);
    let onsets = rigid
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Onset)
        .count();
    assert!(onsets >= 2, "the chain must wrap: {:?}", rigid.events);
    let mut gaps = Vec::new();
    for k in [5e3, 5e4, 5e5] {
        let law = ContactLaw {
            stiffness: k,
            damping: k / 100.0,
            ..ContactLaw::default()
        };
        gaps.push(max_tip_distance(&fig1(law, 1e-9), &rigid));
    }
    assert!(
        gaps[0] > 1e-5,
        "the softest penalty law must differ: {gaps:?}"
    );
    assert!(
        gaps[1] < gaps[0] / 5.0 && gaps[2] < gaps[1] / 5.0,
        "no first-order convergence to the rigid limit: {gaps:?} m"
    );
    assert!(gaps[2] < 1e-5, "{gaps:?}");
}

#[test]
fn the_default_penalty_scene_and_its_rigid_limit_agree_within_a_micrometre() {
    let penalty = fig1(ContactLaw::default(), 1e-9);
    let rigid = fig1(rigid_law(DEFAULT_FRICTION), 1e-9);
    let d = max_tip_distance(&penalty, &rigid);
    assert!(d < 1e-6, "tip distance {d:e} m");
    assert_eq!(penalty.events.len(), rigid.events.len());
}

#[test]
fn a_frictional_impact_follows_the_penalty_impact() {
    // A two-obstacle scene whose tip link strikes an obstacle while sliding: a closed-form
    // impact rule (friction against the post-impact slip) moved the tip by 6.6 mm here; the
    // penalty law's own limit (dynamics::impact) agrees with the penalty law.
    let run = |law: ContactLaw, rtol: f64| {
        two_obstacle_run(
            law,
            -0.083_689_476_527_297_47,
            -0.718_432_950_438_922_6,
            rtol,
            rtol * 1e-2,
        )
    };
    // μ = 1: at the default μ = 10 the tip link sticks at once instead of sliding.
    let rigid = run(rigid_law(1.0), 1e-8);
    let penalty = run(
        ContactLaw {
            friction: 1.0,
            ..ContactLaw::default()
        },
        1e-8,
    );
    assert!(
        rigid.events.len() >= 9,
        "the run must include the late impact: {:?}",
        rigid.events
    );
    let d = max_tip_distance(&penalty, &rigid);
    assert!(d < 5e-5, "tip distance {d:e} m");
}

#[test]
fn frictionless_sliding_conserves_energy_and_impacts_dissipate() {
    // No damping, no torque, μ = 0: the constraint force does no work, so the energy is constant
    // between events; each plastic impact can only remove energy.
    let traj = swing(0.0, rigid_law(0.0), 0.0, 1e-10);
    assert!(
        traj.events.iter().any(|e| e.kind == EventKind::Onset),
        "the chain must touch"
    );
    let mut last_event = 0.0;
    let mut segment_start: Option<f64> = None;
    let mut ev = traj.events.iter().map(|e| e.t).peekable();
    for (i, &t) in traj.t.iter().enumerate() {
        while ev.peek().is_some_and(|&te| te <= t) {
            let te = ev.next().unwrap();
            if let Some(e0) = segment_start {
                // Energy just before the event vs at the segment start: no gain.
                assert!(traj.energy[i - 1] <= e0 * (1.0 + 1e-6));
            }
            last_event = te;
            segment_start = None;
        }
        match segment_start {
            None => segment_start = Some(traj.energy[i]),
            Some(e0) => assert!(
                (traj.energy[i] - e0).abs() <= 1e-6 * e0,
                "energy drifts at t = {t} (last event {last_event}): {} vs {e0}",
                traj.energy[i]
            ),
        }
    }
    assert!(traj.energy.last().unwrap() < &(traj.energy[0] * (1.0 + 1e-9)));
}

#[test]
fn a_chain_pressed_against_an_obstacle_comes_to_rest_in_long_steps() {
    let traj = pressed(0.085, 0.0, 20.0);
    assert!(traj.n_contacts.last().unwrap() > &0, "pressed at the end");
    let n = 10;
    let last = &traj.omega[traj.omega.len() - n..];
    assert!(last.iter().all(|w| w.abs() < 1e-6), "at rest: {last:?}");
    assert!(
        traj.stats.steps < 1000,
        "{} steps for 20 s",
        traj.stats.steps
    );
}

#[test]
fn uncapped_friction_is_refused_before_any_step() {
    // With μ = inf a stuck rigid contact can reach a state where it would have to pull while its
    // release drives the point in, and no rigid motion exists (the Fig. 1 scene did at
    // t = 0.303 s). The model refuses the combination up front, naming both keys; a finite μ runs.
    let chain = Chain::uniform(8, 0.32, 0.024, MassModel::Center, 5e-3, 0.0).unwrap();
    let obs = [Obstacle {
        x: 0.1,
        y: 0.15,
        radius: 0.04,
    }];
    let model = |mu: f64| {
        Model::new(
            &chain,
            &obs,
            rigid_law(mu),
            [0.0, 0.0],
            Torque::Constant(-0.3),
        )
    };
    let e = match model(f64::INFINITY) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("rigid contact with μ = inf accepted"),
    };
    assert!(
        e.contains("contact.friction") && e.contains("contact.model") && e.contains("inf"),
        "{e}"
    );
    let start = Start {
        angles: vec![0.0; 8],
        rates: vec![6.0; 8],
    };
    for mu in [1.0, 10.0, 1e3] {
        let traj = simulate(&model(mu).unwrap(), &start, &sim(0.3, 1e-4, 1e-6)).unwrap();
        assert!(
            traj.events.iter().any(|e| e.kind == EventKind::Onset),
            "μ {mu}"
        );
    }
}

#[test]
fn random_motions_among_two_obstacles_all_finish_with_every_method() {
    // The planner's use: many (torque, angle) pairs on one scene. Every run must end at the
    // duration (no mode deadlock, no restart loop), for each integrator and loose or tight
    // tolerance.
    use trunkrs_core::params::Method;
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut runs = 0;
    for _ in 0..24 {
        let tau = -0.1 + 0.2 * next();
        let angle = -3.0 + 6.0 * next();
        let (model, start) = two_obstacle_motion(rigid_law(1.0), tau, angle);
        for method in [Method::Esdirk4, Method::Sdirk4, Method::Radau5] {
            for rtol in [1e-2, 1e-4, 1e-6] {
                let mut s = sim(0.65, 1e-3, rtol);
                s.solver.method = method;
                match simulate(&model, &start, &s) {
                    Ok(traj) => {
                        assert!((traj.t.last().unwrap() - 0.65).abs() < 1e-12);
                        runs += 1;
                    }
                    // A start inside an obstacle is refused before any step: not a solver failure.
                    Err(trunkrs_core::TrunkError::InvalidInput { .. }) => {}
                    Err(e) => panic!("τ = {tau}, angle = {angle}, {method:?}, rtol {rtol}: {e}"),
                }
            }
        }
    }
    assert!(runs > 100, "{runs} runs");
}

#[test]
fn redundant_contacts_at_a_joint_do_not_stall_the_newton_solve() {
    // The base link and link 1 both pressed against one small obstacle near their common joint:
    // with link 1 sticking, the three constraint rows act on two rates, and the Newton Schur
    // system is singular. Without its regularisation the steps shrank to 1e-15 s at t ≈ 1.5 s.
    let traj = pressed(0.082_395_961_777_815_25, 1.511_391_723_224_183_4, 2.0);
    assert_eq!(*traj.t.last().unwrap(), 2.0);
    assert!(traj.stats.steps < 5000, "{} steps", traj.stats.steps);
}

#[test]
fn loose_tolerances_do_not_step_through_obstacles() {
    // A clockwise sweep into obstacle 0 of the Fig. 4 scene: link 7 strikes it at t ≈ 0.380 s.
    // At loose tolerances the steps before the strike are long enough for the link to pass the
    // obstacle's centre between two onset tests; the contact was then never made and the chain
    // went through the obstacle (0.57 m from the converged motion at rtol 1e-4).
    let run = |law: ContactLaw, rtol: f64| {
        two_obstacle_run(
            law,
            -0.075_401_450_546_397_88,
            -1.776_657_968_078_167_6,
            rtol,
            1e-7,
        )
    };
    let reference = run(rigid_law(1.0), 1e-8);
    let first = reference.events[0];
    assert_eq!((first.link, first.obstacle), (7, 0));
    assert!((first.t - 0.380).abs() < 1e-3, "{}", first.t);
    let penalty = ContactLaw {
        friction: 1.0,
        ..ContactLaw::default()
    };
    for (name, law) in [("rigid", rigid_law(1.0)), ("penalty", penalty)] {
        for rtol in [1e-2, 1e-3, 1e-4] {
            let traj = run(law, rtol);
            let onset = traj
                .events
                .iter()
                .find(|e| e.kind == EventKind::Onset)
                .unwrap_or_else(|| panic!("{name}, rtol {rtol}: no contact at all"));
            assert_eq!((onset.link, onset.obstacle), (7, 0), "{name}, rtol {rtol}");
            assert!(
                (onset.t - first.t).abs() < 2e-3,
                "{name}, rtol {rtol}: {}",
                onset.t
            );
            let d = max_tip_distance(&traj, &reference);
            assert!(d < 5e-3, "{name}, rtol {rtol}: tip {:.2} mm off", d * 1e3);
        }
    }
}

#[test]
fn a_release_seen_at_a_step_end_is_located_where_it_happened() {
    // A rigid release is a force test at step ends only. When the thirds of the step had been
    // tested for onsets (near an obstacle), a release first seen at the step end was located
    // within the step's last third only, up to two thirds of a step late. On this motion (found
    // among 150 random Fig. 4 motions) the last release then came 0.63 ms off the converged one
    // at rtol 1e-4. It is now bisected over the whole step: 0.02 ms.
    let run = |rtol: f64| {
        two_obstacle_run(
            rigid_law(1.0),
            0.083_915_159_277_050_72,
            -1.661_799_109_444_668_5,
            rtol,
            rtol * 1e-2,
        )
    };
    let releases = |t: &Trajectory| -> Vec<(usize, usize, f64)> {
        t.events
            .iter()
            .filter(|e| e.kind == EventKind::Release)
            .map(|e| (e.link, e.obstacle, e.t))
            .collect()
    };
    let reference = releases(&run(1e-9));
    assert!(!reference.is_empty());
    let got = releases(&run(1e-4));
    assert_eq!(got.len(), reference.len(), "{got:?} against {reference:?}");
    for (g, r) in got.iter().zip(&reference) {
        assert_eq!((g.0, g.1), (r.0, r.1));
        assert!(
            (g.2 - r.2).abs() < 2e-4,
            "release of link {} from obstacle {} at {:.6} s, reference {:.6} s",
            g.0,
            g.1,
            g.2,
            r.2
        );
    }
}

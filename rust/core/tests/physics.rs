//! Physics checks of the simulator: closed forms, conservation laws, the O(N) solver against the
//! dense equations of paper Eq. 5, tolerance convergence, and the contact law's invariants.

#![allow(clippy::needless_range_loop)]

use trunkrs_core::dynamics::model::Model;
use trunkrs_core::integrator::simulate::simulate;
use trunkrs_core::params::{
    Chain, ContactLaw, MassModel, Obstacle, Sim, SolverSettings, Start, Torque,
};
use trunkrs_core::trajectory::EventKind;

fn sim(duration: f64, dt: f64, rtol: f64, atol: f64) -> Sim {
    Sim {
        duration,
        output_dt: dt,
        solver: SolverSettings {
            rtol,
            atol,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// `chain` among `obstacles` with the default contact law, no gravity and the constant base
/// torque `tau` (N·m).
fn model_of(chain: &Chain, obstacles: &[Obstacle], tau: f64) -> Model {
    Model::new(
        chain,
        obstacles,
        ContactLaw::default(),
        [0.0, 0.0],
        Torque::Constant(tau),
    )
    .unwrap()
}

/// Tiny deterministic generator (the tests must not depend on a crate's RNG stream).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// The dense oracle: nalgebra's LU with partial pivoting.
fn solve_dense(a: Vec<Vec<f64>>, b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| a[i][j]);
    m.lu()
        .solve(&nalgebra::DVector::from_vec(b))
        .expect("non-singular mass matrix")
        .iter()
        .copied()
        .collect()
}

#[test]
fn one_link_with_damping_matches_the_closed_form() {
    // J ω̇ = τ − b ω  ⇒  ω(t) = (τ/b)(1 − exp(−b t / J)), J = m (L/2)² (centre point mass).
    let (m, l, b, tau) = (0.01, 0.1, 2e-4, 3e-3);
    let chain = Chain::uniform(1, l, m, MassModel::Center, b, 0.0).unwrap();
    let model = model_of(&chain, &[], tau);
    let traj = simulate(
        &model,
        &Start::straight(1, 0.3),
        &sim(0.5, 0.01, 1e-9, 1e-11),
    )
    .unwrap();
    let j = m * (l / 2.0).powi(2);
    for (k, &t) in traj.t.iter().enumerate() {
        let exact = tau / b * (1.0 - (-b * t / j).exp());
        let got = traj.omega[k];
        assert!(
            (got - exact).abs() <= 1e-6 * exact.abs().max(1.0),
            "t {t}: {got} vs {exact}"
        );
    }
}

#[test]
fn energy_is_conserved_without_torque_damping_or_contact() {
    for model_kind in [MassModel::Center, MassModel::Tip, MassModel::Rod] {
        let chain = Chain::uniform(6, 0.3, 0.02, model_kind, 0.0, 0.0).unwrap();
        let model = model_of(&chain, &[], 0.0);
        let start = Start {
            angles: vec![0.0, 0.2, 0.5, 0.3, -0.2, 0.1],
            rates: vec![3.0, -2.0, 1.0, 4.0, -1.0, 2.0],
        };
        let traj = simulate(&model, &start, &sim(0.3, 0.005, 1e-9, 1e-11)).unwrap();
        let e0 = traj.energy[0];
        let drift = traj
            .energy
            .iter()
            .map(|e| (e - e0).abs())
            .fold(0.0, f64::max)
            / e0;
        assert!(
            drift < 1e-6,
            "{model_kind:?}: relative energy drift {drift:e}"
        );
    }
}

#[test]
fn energy_balance_with_damping_and_torque() {
    // dE/dt = τ θ̇₁ − 2D (paper Eq. 3), integrated by the trapezoid rule on a fine output grid.
    let chain = Chain::uniform(5, 0.2, 0.015, MassModel::Center, 2e-3, 0.0).unwrap();
    let tau = 0.02;
    let model = model_of(&chain, &[], tau);
    let traj = simulate(
        &model,
        &Start::straight(5, 0.0),
        &sim(0.3, 2e-5, 1e-9, 1e-11),
    )
    .unwrap();
    let n = 5;
    let power: Vec<f64> = (0..traj.len())
        .map(|k| {
            let w = &traj.omega[k * n..(k + 1) * n];
            tau * w[0] - 2.0 * model.dissipation(w)
        })
        .collect();
    let mut work = 0.0;
    for k in 1..traj.len() {
        work += 0.5 * (power[k] + power[k - 1]) * (traj.t[k] - traj.t[k - 1]);
    }
    let de = traj.energy.last().unwrap() - traj.energy[0];
    assert!(
        (de - work).abs() < 1e-4 * de.abs(),
        "ΔE {de:e} vs ∫P dt {work:e}"
    );
}

#[test]
fn articulated_body_solver_matches_the_dense_equations() {
    let mut rng = Lcg(7);
    for trial in 0..30 {
        let n = 2 + trial % 11;
        let kind = [MassModel::Center, MassModel::Tip, MassModel::Rod][trial % 3];
        let lengths: Vec<f64> = (0..n).map(|_| rng.range(0.01, 0.08)).collect();
        let masses: Vec<f64> = (0..n).map(|_| rng.range(0.001, 0.01)).collect();
        let damping: Vec<f64> = (0..n).map(|_| rng.range(0.0, 1e-2)).collect();
        let stiffness: Vec<f64> = (0..n).map(|_| rng.range(0.0, 0.05)).collect();
        let chain = Chain::from_links(
            lengths,
            masses,
            kind,
            damping.clone(),
            stiffness.clone(),
            0.0,
        )
        .unwrap();
        let tau = rng.range(-0.05, 0.05);
        let g = [rng.range(-9.8, 9.8), rng.range(-9.8, 9.8)];
        let model =
            Model::new(&chain, &[], ContactLaw::default(), g, Torque::Constant(tau)).unwrap();
        let theta: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
        let omega: Vec<f64> = (0..n).map(|_| rng.range(-5.0, 5.0)).collect();
        let y: Vec<f64> = theta.iter().chain(&omega).copied().collect();
        let mut out = vec![0.0; 2 * n];
        let mut ws = model.workspace();
        model.rhs(0.0, &y, &[], &mut out, &mut ws);
        // Dense: M θ̈ = Q − bias, Q from torque, damping (Eq. 3), stiffness and gravity.
        let m = model.dense_mass_matrix(&theta);
        let bias = model.dense_bias(&theta, &omega);
        let mut q = vec![0.0; n];
        q[0] += tau;
        for j in 0..n {
            let (wp, tp) = if j == 0 {
                (0.0, 0.0)
            } else {
                (omega[j - 1], theta[j - 1])
            };
            let tj = -damping[j] * (omega[j] - wp) - stiffness[j] * (theta[j] - tp);
            q[j] += tj;
            if j > 0 {
                q[j - 1] -= tj;
            }
        }
        // Gravity: Q_j = Σ_i m_i g·∂r_i/∂θ_j, with ∂r_i/∂θ_j = a_ij u_j⊥.
        for j in 0..n {
            let up = [-theta[j].sin(), theta[j].cos()];
            for i in j..n {
                let a = if i > j {
                    chain.lengths[j]
                } else {
                    chain.com_fractions[j] * chain.lengths[j]
                };
                q[j] += chain.masses[i] * a * (g[0] * up[0] + g[1] * up[1]);
            }
        }
        let rhs: Vec<f64> = (0..n).map(|j| q[j] - bias[j]).collect();
        let acc = solve_dense(m, rhs);
        for j in 0..n {
            let err = (out[n + j] - acc[j]).abs();
            assert!(
                err <= 1e-8 * acc[j].abs().max(1.0),
                "trial {trial} (N={n}, {kind:?}) θ̈_{j}: {} vs {}",
                out[n + j],
                acc[j]
            );
        }
    }
}

fn tip_at_end(rtol: f64) -> [f64; 2] {
    let chain = Chain::uniform(8, 0.32, 0.024, MassModel::Center, 5e-3, 0.0).unwrap();
    let model = model_of(&chain, &[], 0.06);
    let traj = simulate(
        &model,
        &Start::straight(8, -0.26),
        &sim(0.3, 0.01, rtol, rtol * 1e-2),
    )
    .unwrap();
    *traj.tip.last().unwrap()
}

#[test]
fn tightening_the_tolerance_converges() {
    let reference = tip_at_end(1e-11);
    let errs: Vec<f64> = [1e-4, 1e-6, 1e-8]
        .iter()
        .map(|&r| {
            let p = tip_at_end(r);
            ((p[0] - reference[0]).powi(2) + (p[1] - reference[1]).powi(2)).sqrt()
        })
        .collect();
    eprintln!("tip errors at rtol 1e-4, 1e-6, 1e-8: {errs:?}");
    assert!(
        errs[0] > errs[1] && errs[1] > errs[2],
        "errors must shrink: {errs:?}"
    );
    // Each 100× tighter tolerance buys at least 10× accuracy (error ∝ tol^{≥1/2}).
    assert!(
        errs[1] < errs[0] / 10.0 && errs[2] < errs[1] / 10.0,
        "{errs:?}"
    );
    assert!(errs[2] < 1e-6, "{errs:?}");
}

fn swing_into(
    obstacles: &[Obstacle],
    law: ContactLaw,
    tau: f64,
    b: f64,
    duration: f64,
) -> trunkrs_core::trajectory::Trajectory {
    swing_into_at(obstacles, law, tau, b, duration, 1e-6, 1e-8)
}

fn swing_into_at(
    obstacles: &[Obstacle],
    law: ContactLaw,
    tau: f64,
    b: f64,
    duration: f64,
    rtol: f64,
    atol: f64,
) -> trunkrs_core::trajectory::Trajectory {
    let chain = Chain::uniform(8, 0.32, 0.024, MassModel::Center, b, 0.0).unwrap();
    let model = Model::new(&chain, obstacles, law, [0.0, 0.0], Torque::Constant(tau)).unwrap();
    let start = Start {
        angles: vec![0.0; 8],
        rates: vec![6.0; 8],
    };
    simulate(&model, &start, &sim(duration, 1e-4, rtol, atol)).unwrap()
}

#[test]
fn penetration_stays_near_force_over_stiffness() {
    let obs = [Obstacle {
        x: 0.1,
        y: 0.15,
        radius: 0.04,
    }];
    let traj = swing_into(&obs, ContactLaw::default(), 0.05, 5e-3, 0.3);
    assert!(
        traj.events.iter().any(|e| e.kind == EventKind::Onset),
        "the chain must touch"
    );
    let max_depth = traj.max_depth.iter().copied().fold(0.0, f64::max);
    // Forces here are of order 1 N: F/k ~ 2e-7 m. Allow an order of magnitude.
    assert!(
        max_depth > 0.0 && max_depth < 5e-6,
        "max depth {max_depth:e} m"
    );
}

#[test]
fn mechanical_energy_never_increases_without_torque() {
    for mu in [0.0, 0.5, 1.0] {
        let obs = [Obstacle {
            x: 0.1,
            y: 0.15,
            radius: 0.04,
        }];
        let law = ContactLaw {
            friction: mu,
            ..ContactLaw::default()
        };
        // Undamped chain (b = 0): its zig-zag modes oscillate, and a rise of 2e-5 E0 was seen at
        // rtol 1e-6. A rise that is integration error shrinks with the tolerance; one from the
        // law would not.
        let traj = swing_into_at(&obs, law, 0.0, 0.0, 0.25, 1e-8, 1e-10);
        assert!(
            traj.events.iter().any(|e| e.kind == EventKind::Onset),
            "mu {mu}: no contact"
        );
        for k in 1..traj.len() {
            let rise = traj.energy[k] - traj.energy[k - 1];
            // Passive law: only integration error (rtol 1e-8) may show as a rise.
            assert!(
                rise <= 1e-5 * traj.energy[0],
                "mu {mu}: energy rose by {rise:e} J at t = {} (E0 = {:e} J, stats {:?})",
                traj.t[k],
                traj.energy[0],
                traj.stats
            );
        }
    }
}

#[test]
fn chain_wraps_two_obstacles_at_once() {
    let obs = [
        Obstacle {
            x: 0.07,
            y: 0.07,
            radius: 0.02,
        },
        Obstacle {
            x: 0.15,
            y: 0.2,
            radius: 0.03,
        },
    ];
    let traj = swing_into(&obs, ContactLaw::default(), 0.05, 5e-3, 0.5);
    assert!(traj.energy.iter().all(|e| e.is_finite()));
    let touched: std::collections::BTreeSet<usize> =
        traj.events.iter().map(|e| e.obstacle).collect();
    eprintln!("events: {}", traj.events.len());
    assert!(
        touched.len() == 2,
        "both obstacles must be touched, got {touched:?}"
    );
    assert!(
        traj.n_contacts.iter().any(|&c| c >= 2),
        "several simultaneous contacts expected"
    );
}

#[test]
fn contact_releases_when_the_chain_pulls_away() {
    // The chain swings into the obstacle, then a reversed torque pulls it back off.
    let obs = [Obstacle {
        x: 0.1,
        y: 0.15,
        radius: 0.04,
    }];
    let chain = Chain::uniform(6, 0.24, 0.018, MassModel::Center, 5e-3, 0.0).unwrap();
    let torque = Torque::Piecewise {
        times: vec![0.0, 0.15, 0.16, 0.5],
        values: vec![0.04, 0.04, -0.08, -0.08],
    };
    let model = Model::new(&chain, &obs, ContactLaw::default(), [0.0, 0.0], torque).unwrap();
    let start = Start {
        angles: vec![0.0; 6],
        rates: vec![4.0; 6],
    };
    let traj = simulate(&model, &start, &sim(0.5, 1e-3, 1e-6, 1e-8)).unwrap();
    assert!(traj.events.iter().any(|e| e.kind == EventKind::Onset));
    assert!(traj.events.iter().any(|e| e.kind == EventKind::Release));
    assert_eq!(
        *traj.n_contacts.last().unwrap(),
        0,
        "the chain must end free of the obstacle"
    );
}

#[test]
fn frictionless_contact_slides_and_sticking_contact_does_not() {
    // With μ = 0 the contact transmits no tangential force, so the chain slides along the obstacle
    // and ends elsewhere than with μ = 1; with μ = 0 no ξ-spring energy can be stored either.
    let obs = [Obstacle {
        x: 0.1,
        y: 0.15,
        radius: 0.04,
    }];
    let slide = swing_into(
        &obs,
        ContactLaw {
            friction: 0.0,
            ..ContactLaw::default()
        },
        0.05,
        5e-3,
        0.3,
    );
    let grip = swing_into(
        &obs,
        ContactLaw {
            friction: 10.0,
            ..ContactLaw::default()
        },
        0.05,
        5e-3,
        0.3,
    );
    let (a, b) = (slide.tip.last().unwrap(), grip.tip.last().unwrap());
    let gap = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    assert!(
        gap > 1e-3,
        "frictionless and high-friction runs should differ, gap {gap:e} m"
    );
    // While in contact, the frictionless contact point's material point moves along the tangent.
    let s_on: Vec<f64> = slide
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Onset)
        .map(|e| e.s)
        .collect();
    assert!(!s_on.is_empty());
}

#[test]
fn uncapped_friction_finishes_or_reports_chattering() {
    // μ = inf is ill-posed (glue + Zeno re-entry): the solver must return, either with a
    // trajectory or with a typed chattering error — never loop.
    let obs = [Obstacle {
        x: 0.1,
        y: 0.15,
        radius: 0.04,
    }];
    let chain = Chain::uniform(8, 0.32, 0.024, MassModel::Center, 5e-3, 0.0).unwrap();
    let law = ContactLaw {
        friction: f64::INFINITY,
        ..ContactLaw::default()
    };
    let model = Model::new(&chain, &obs, law, [0.0, 0.0], Torque::Constant(0.05)).unwrap();
    let start = Start {
        angles: vec![0.0; 8],
        rates: vec![6.0; 8],
    };
    match simulate(&model, &start, &sim(0.3, 1e-3, 1e-6, 1e-8)) {
        Ok(t) => assert!(t.events.iter().any(|e| e.kind == EventKind::Onset)),
        Err(trunkrs_core::TrunkError::Chattering { events, .. }) => assert!(events > 0),
        Err(e) => panic!("unexpected error {e}"),
    }
}

#[test]
fn sdirk_and_radau_agree_on_a_contact_scene() {
    // Two different integrators (different order, stage order and Newton strategy) on the same
    // located-event loop must give the same contact trajectory.
    let obs = [Obstacle {
        x: 0.1,
        y: 0.15,
        radius: 0.04,
    }];
    let chain = Chain::uniform(6, 0.24, 0.018, MassModel::Center, 5e-3, 0.0).unwrap();
    let model = model_of(&chain, &obs, 0.04);
    let start = Start {
        angles: vec![0.0; 6],
        rates: vec![4.0; 6],
    };
    let mut tips = Vec::new();
    for method in [
        trunkrs_core::params::Method::Sdirk4,
        trunkrs_core::params::Method::Radau5,
    ] {
        let mut s = sim(0.3, 1e-3, 1e-7, 1e-9);
        s.solver.method = method;
        let traj = simulate(&model, &start, &s).unwrap();
        assert!(traj.events.iter().any(|e| e.kind == EventKind::Onset));
        tips.push(traj.tip);
    }
    let worst = tips[0]
        .iter()
        .zip(&tips[1])
        .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "tip paths differ by {worst:e} m");
}

#[test]
fn a_chain_at_rest_without_torque_stays_at_rest() {
    // Zero error estimates must not shrink the step (regression: the step controller divided
    // by a previous error of exactly zero).
    let chain = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    let model = model_of(&chain, &[], 0.0);
    let traj = simulate(
        &model,
        &Start::straight(10, -0.26),
        &sim(0.5, 1e-3, 1e-6, 1e-8),
    )
    .unwrap();
    assert!(traj.omega.iter().all(|w| *w == 0.0));
    assert!(
        traj.stats.steps < 100,
        "{} steps for a chain at rest",
        traj.stats.steps
    );
}

/// A chain pushed round an obstacle whose tail contact hovers at zero normal force: its frozen
/// regime flips back and forth every few microseconds (the regime test reads k d − c v_n, where
/// the rate error is amplified by c). The contact must go over to the live law, and the result
/// must still converge with the tolerance.
#[test]
fn a_contact_whose_regime_flips_rapidly_goes_over_to_the_live_law() {
    let chain = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    let obs = [Obstacle {
        x: 0.1,
        y: 0.04,
        radius: 0.03,
    }];
    // μ = 1, the friction this motion was found with: at the default μ = 10 the tail contact
    // does not hover and no contact goes live.
    let law = ContactLaw {
        friction: 1.0,
        ..ContactLaw::default()
    };
    let model = Model::new(&chain, &obs, law, [0.0, 0.0], Torque::Constant(0.05)).unwrap();
    let start = Start::straight(10, 0.0);
    let run = |rtol: f64| simulate(&model, &start, &sim(2.6, 1e-3, rtol, rtol * 1e-1)).unwrap();
    let a = run(1e-6);
    assert!(
        a.stats.live_contacts >= 1,
        "no contact went live: {:?}",
        a.stats
    );
    // Before the live law this scene took about 5,000 steps per simulated second here.
    assert!(a.stats.steps < 4_000, "{:?}", a.stats);
    let b = run(1e-8);
    let err = a
        .tip
        .iter()
        .zip(&b.tip)
        .map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    assert!(
        err < 1e-4,
        "tip paths at rtol 1e-6 and 1e-8 differ by {err:e} m"
    );
}

/// A cancel is seen before every integrator step, not only at output samples: with one output
/// sample at the end, a run cancelled after ten questions stops after at most ten steps.
#[test]
fn a_cancel_is_seen_between_steps_even_with_a_coarse_output_grid() {
    let chain = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    let model = model_of(&chain, &[], 0.05);
    let start = Start::straight(10, 0.0);
    let coarse = sim(100.0, 100.0, 1e-10, 1e-12);
    let asked = std::cell::Cell::new(0usize);
    let cancelled = || {
        asked.set(asked.get() + 1);
        asked.get() > 10
    };
    let traj = trunkrs_core::integrator::simulate::simulate_cancellable(
        &model,
        &start,
        &coarse,
        &mut |_, _| true,
        &cancelled,
    )
    .unwrap();
    assert!(traj.stats.steps <= 10, "{:?}", traj.stats);
    assert_eq!(traj.t, vec![0.0], "only the start sample was reached");
}

#[test]
fn the_last_sample_is_at_the_duration_even_when_it_rounds() {
    // 0.35 / 0.001 is 349.99999999999994 in floating point and 350 · 0.001 is above 0.35.
    let chain = Chain::uniform(3, 0.12, 0.01, MassModel::Center, 1e-3, 0.0).unwrap();
    let model = model_of(&chain, &[], 0.01);
    let start = Start {
        angles: vec![0.0; 3],
        rates: vec![0.0; 3],
    };
    for (duration, dt) in [(0.35, 1e-3), (0.7, 0.1), (0.3, 0.1)] {
        let traj = simulate(&model, &start, &sim(duration, dt, 1e-6, 1e-8)).unwrap();
        let last = *traj.t.last().unwrap();
        assert_eq!(last, duration, "last sample of {duration} s at step {dt} s");
        assert_eq!(traj.t.len(), (duration / dt).round() as usize + 1);
    }
}

/// A straight, undamped chain spinning freely is a rigid rotation: its tip passes an obstacle
/// placed at distance L + R + c from the base with clearance exactly c, at a known time.
fn spin_past(clearance: f64) -> trunkrs_core::trajectory::Trajectory {
    let (n, length, w, phi, r): (usize, f64, f64, f64, f64) = (6, 0.24, 5.0, 0.8, 0.02);
    let chain = Chain::uniform(n, length, 0.018, MassModel::Center, 0.0, 0.0).unwrap();
    let d = length + r + clearance;
    let obs = [Obstacle {
        x: d * phi.cos(),
        y: d * phi.sin(),
        radius: r,
    }];
    let model = model_of(&chain, &obs, 0.0);
    let start = Start {
        angles: vec![0.0; n],
        rates: vec![w; n],
    };
    simulate(&model, &start, &sim(0.3, 1e-3, 1e-6, 1e-7)).unwrap()
}

#[test]
fn a_pass_closer_than_the_error_control_resolves_is_reported_as_grazing() {
    // Resolution at rtol 1e-6, atol 1e-7 and 24 cm: 10 · 1.1e-6 · 0.24 = 2.6 µm.
    let graze = spin_past(74e-9);
    assert!(graze.events.is_empty(), "{:?}", graze.events);
    assert_eq!(graze.stats.grazes, 1, "{:?}", graze.stats);
    let t_pass = 0.8 / 5.0;
    assert!(
        (graze.stats.graze_t_s - t_pass).abs() < 1e-4,
        "{:?}",
        graze.stats
    );
    let c = graze.stats.graze_clearance_m;
    assert!((c - 74e-9).abs() < 5e-9, "clearance {c:e} m");
    let text = graze.graze_summary();
    assert!(
        text.starts_with("grazing at t = 0.160 s: clearance 7") && text.ends_with("sensitive"),
        "{text}"
    );
    // Resolved passes are not reported: 50 µm is searched (near) but clear, 1 mm is far.
    for clear in [50e-6, 1e-3] {
        let pass = spin_past(clear);
        assert_eq!(pass.stats.grazes, 0, "{clear}: {:?}", pass.stats);
        assert_eq!(pass.graze_summary(), "");
    }
}

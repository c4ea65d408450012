//! Quick probe of the Fig. 1 scene: prints timing, solver counters and the tip path summary.
//! `cargo run --release -p trunkrs-core --example fig1_probe -- [rtol] [atol]`
use trunkrs_core::dynamics::model::Model;
use trunkrs_core::integrator::simulate::simulate;
use trunkrs_core::params::{
    Chain, ContactLaw, MassModel, Obstacle, Sim, SolverSettings, Start, Torque,
};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let rtol = args.first().copied().unwrap_or(1e-6);
    let atol = args.get(1).copied().unwrap_or(1e-7);
    let chain = Chain::uniform(10, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    let obstacles = [Obstacle {
        x: 0.0,
        y: 0.2,
        radius: 0.05,
    }];
    let mu = args.get(2).copied().unwrap_or(1.0);
    let model = Model::new(
        &chain,
        &obstacles,
        ContactLaw {
            friction: mu,
            ..ContactLaw::default()
        },
        [0.0, 0.0],
        Torque::Constant(0.085),
    )
    .unwrap();
    let start = Start::straight(10, -15f64.to_radians());
    let sim = Sim {
        solver: SolverSettings {
            rtol,
            atol,
            method: if std::env::var_os("RADAU").is_some() {
                trunkrs_core::params::Method::Radau5
            } else if std::env::var_os("ESDIRK").is_some() {
                trunkrs_core::params::Method::Esdirk4
            } else {
                trunkrs_core::params::Method::Sdirk4
            },
            ..Default::default()
        },
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let reps = if std::env::var_os("TRUNK_DEBUG").is_some() {
        1
    } else {
        20
    };
    let mut traj = None;
    for _ in 0..reps {
        traj = Some(simulate(&model, &start, &sim).unwrap());
    }
    let el = t0.elapsed().as_secs_f64() / reps as f64;
    let traj = traj.unwrap();
    println!("time per sim {:.3} ms", el * 1e3);
    if std::env::var_os("REF").is_some() {
        let mut tight = sim;
        tight.solver.rtol = 1e-9;
        tight.solver.atol = 1e-11;
        tight.solver.method = trunkrs_core::params::Method::Radau5;
        let r = simulate(&model, &start, &tight).unwrap();
        let t = &traj;
        let err = t
            .tip
            .iter()
            .zip(&r.tip)
            .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        println!("max tip error vs Radau rtol 1e-9: {:.4} mm", err * 1e3);
    }
    println!("{:?}", traj.stats);
    println!("events {}", traj.events.len());
    for e in traj.events.iter().take(30) {
        println!("  {:?}", e);
    }
    let last = traj.tip.last().unwrap();
    println!("tip end {:.6} {:.6}", last[0], last[1]);
    let maxd = traj.max_depth.iter().cloned().fold(0.0, f64::max);
    println!("max depth {:.3e}", maxd);
    for k in (0..traj.len()).step_by(50) {
        println!(
            "t {:.3} tip {:.4} {:.4} nc {} E {:.5e}",
            traj.t[k], traj.tip[k][0], traj.tip[k][1], traj.n_contacts[k], traj.energy[k]
        );
    }
}

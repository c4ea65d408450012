//! Simulate a scenario file and print the solver counters:
//! `cargo run --release -p trunkrs-core --example scenario_probe -- FILE`
use trunkrs_core::batch::{simulate_variant, Variant};
use trunkrs_core::scenario::Scenario;

fn main() {
    let path = std::env::args().nth(1).expect("usage: scenario_probe FILE");
    let sc = Scenario::from_path(std::path::Path::new(&path)).expect("scenario");
    let v = Variant {
        torque: None,
        angle: None,
        obstacles: None,
    };
    let t0 = std::time::Instant::now();
    let traj = simulate_variant(&sc, &v).expect("simulation");
    println!("wall {:.3} ms", t0.elapsed().as_secs_f64() * 1e3);
    println!("{:#?}", traj.stats);
    println!("events {}", traj.events.len());
}

//! Simulate GA-like random variants (constant torque, straight start angle) of a scenario on
//! one thread and print the CPU time per simulation and summed solver counters:
//! `cargo run --release -p trunkrs-core --example batch_probe -- FILE [COUNT] [rtol] [rigid]`
//! (`METHOD=radau5` or `sdirk4` selects the integrator)
use trunkrs_core::batch::{simulate_variant, Variant};
use trunkrs_core::params::ContactModel;
use trunkrs_core::scenario::Scenario;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut sc = Scenario::from_path(std::path::Path::new(&args[1])).expect("scenario");
    let count: usize = args.get(2).map_or(150, |s| s.parse().expect("count"));
    if let Some(r) = args.get(3) {
        sc.sim.solver.rtol = r.parse().expect("rtol");
    }
    if args.get(4).is_some_and(|s| s == "rigid") {
        sc.contact.model = ContactModel::Rigid;
    }
    match std::env::var("METHOD").as_deref() {
        Ok("radau5") => sc.sim.solver.method = trunkrs_core::params::Method::Radau5,
        Ok("sdirk4") => sc.sim.solver.method = trunkrs_core::params::Method::Sdirk4,
        _ => {}
    }
    // A fixed LCG: the same variants for every run.
    let mut state: u64 = 2;
    let mut uniform = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut ok = 0;
    let mut sum = trunkrs_core::stats::SolverStats::default();
    let t0 = std::time::Instant::now();
    for _ in 0..count {
        let sign = if uniform() < 0.5 { -1.0 } else { 1.0 };
        let v = Variant {
            torque: Some(sign * (0.02 + 0.08 * uniform())),
            angle: Some(std::f64::consts::PI * (2.0 * uniform() - 1.0)),
            obstacles: None,
        };
        if let Ok(t) = simulate_variant(&sc, &v) {
            ok += 1;
            let s = &t.stats;
            sum.steps += s.steps;
            sum.steps_free += s.steps_free;
            sum.steps_contact += s.steps_contact;
            sum.rhs_evaluations += s.rhs_evaluations;
            sum.factorizations += s.factorizations;
            sum.newton_iterations_free += s.newton_iterations_free;
            sum.newton_iterations_contact += s.newton_iterations_contact;
            sum.rejected_error += s.rejected_error;
            sum.rejected_newton += s.rejected_newton;
            sum.restarts += s.restarts;
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "{count} variants, {ok} ok: {:.3} ms each; steps {} ({} free) rhs {} factorisations {} \
         newton/step free {:.2} contact {:.2}; rejected error {} newton {}; restarts {}",
        dt / count as f64 * 1e3,
        sum.steps,
        sum.steps_free,
        sum.rhs_evaluations,
        sum.factorizations,
        sum.newton_iterations_free as f64 / sum.steps_free.max(1) as f64,
        sum.newton_iterations_contact as f64 / sum.steps_contact.max(1) as f64,
        sum.rejected_error,
        sum.rejected_newton,
        sum.restarts
    );
}

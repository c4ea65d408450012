//! Compare integrators on one scenario: steps, right-hand sides, time and the largest tip error
//! against Radau5 at rtol 1e-9 (atol 1e-11), for each method and rtol (atol = rtol·1e-2 unless
//! ATOL_FACTOR is set):
//! `cargo run --release -p trunkrs-core --example method_probe -- FILE METHOD[,METHOD] RTOL[,RTOL]`
//! (`MODEL=rigid` switches the contact model; `NOREF=1` skips the reference, for callgrind).
use trunkrs_core::batch::{simulate_scenario, Control};
use trunkrs_core::params::Method;
use trunkrs_core::scenario::Scenario;

fn method(name: &str) -> Method {
    serde_json::from_str(&format!("\"{name}\"")).expect("a method name")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut sc = Scenario::from_path(std::path::Path::new(&args[0])).expect("scenario");
    if std::env::var("MODEL").as_deref() == Ok("rigid") {
        sc.contact.model = trunkrs_core::params::ContactModel::Rigid;
    }
    let factor: f64 = std::env::var("ATOL_FACTOR")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1e-2);
    let control = Control::default();
    let reference = if std::env::var_os("NOREF").is_none() {
        let mut tight = sc.clone();
        tight.sim.solver.rtol = 1e-9;
        tight.sim.solver.atol = 1e-11;
        tight.sim.solver.method = Method::Radau5;
        Some(simulate_scenario(&tight, &control).expect("reference"))
    } else {
        None
    };
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    for m in args[1].split(',') {
        for r in args[2].split(',') {
            let rtol: f64 = r.parse().expect("rtol");
            let mut s = sc.clone();
            s.sim.solver.method = method(m);
            s.sim.solver.rtol = rtol;
            s.sim.solver.atol = rtol * factor;
            let mut best = f64::INFINITY;
            let mut traj = None;
            for _ in 0..reps {
                let t0 = std::time::Instant::now();
                let tr = simulate_scenario(&s, &control).expect("simulation");
                best = best.min(t0.elapsed().as_secs_f64());
                traj = Some(tr);
            }
            let tr = traj.expect("at least one run");
            let err = reference.as_ref().map_or(f64::NAN, |rf| {
                tr.tip
                    .iter()
                    .zip(&rf.tip)
                    .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
                    .fold(0.0, f64::max)
            });
            let st = &tr.stats;
            println!(
                "{m:>9} rtol {rtol:.0e}: err {:.4} mm, best {:.3} ms, steps {} ({} free, {} contact), rejected {} (err {}, newton {}), rhs {}, fact {}, restarts {}",
                err * 1e3,
                best * 1e3,
                st.steps,
                st.steps_free,
                st.steps_contact,
                st.rejected_steps,
                st.rejected_error,
                st.rejected_newton,
                st.rhs_evaluations,
                st.factorizations,
                st.restarts
            );
        }
    }
}

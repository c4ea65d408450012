//! The free N-link chain (N = 10 and 50, 0.5 s, the Fig. 1 chain and torque without the obstacle)
//! integrated by the `diffsol` crate (BDF, ESDIRK34, TR-BDF2; dense nalgebra LU) and by
//! trunkrs-core's own `simulate` (the default ESDIRK4, SDIRK4 and Radau5), each over a sweep of
//! tolerances. Both use
//! the same right-hand side, `trunkrs_core::model::Model::rhs`, so the comparison is of the
//! integrators alone. Every row gives the largest tip error over the 1 ms output grid against a
//! converged trunkrs reference (Radau5, rtol 1e-9, atol 1e-11), so rows can be compared at equal
//! accuracy.
//!
//! diffsol is given the Jacobian as a Jacobian-vector product by a one-sided finite difference of
//! the RHS (f(x) is cached per x), which it assembles into a dense matrix column by column: what a
//! user without an analytic Jacobian writes.
//!
//! Run: `cargo run --release --manifest-path benchmarks/diffsol_compare/Cargo.toml [-- --quick]`

use std::cell::{Cell, RefCell};
use std::time::Instant;

use diffsol::{
    NalgebraLU, NalgebraMat, NalgebraVec, OdeBuilder, OdeEquations, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};
use trunkrs_core::contact::Active;
use trunkrs_core::model::{Model, Workspace};
use trunkrs_core::params::{
    Chain, ContactLaw, MassModel, Method, Sim, SolverSettings, Start, Torque,
};
use trunkrs_core::simulate::simulate;

const DURATION_S: f64 = 0.5;
const OUTPUT_DT_S: f64 = 1e-3;
const ANGLE_RAD: f64 = -0.2618;
const TORQUE_NM: f64 = 0.085;

/// Process CPU time (user + system, all threads), s.
fn cpu_time_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn model(n: usize) -> Model {
    let chain = Chain::uniform(n, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).expect("chain");
    Model::new(
        &chain,
        &[],
        ContactLaw::default(),
        [0.0, 0.0],
        Torque::Constant(TORQUE_NM),
    )
    .expect("model")
}

fn tip(model: &Model, theta: &[f64]) -> [f64; 2] {
    let mut p = [0.0, 0.0];
    for (l, th) in model.lengths.iter().zip(theta) {
        p[0] += l * th.cos();
        p[1] += l * th.sin();
    }
    p
}

fn max_dist(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    assert_eq!(a.len(), b.len(), "tip paths on different grids");
    a.iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max)
}

fn trunkrs_sim(method: Method, rtol: f64, atol: f64) -> Sim {
    Sim {
        duration: DURATION_S,
        output_dt: OUTPUT_DT_S,
        solver: SolverSettings {
            method,
            rtol,
            atol,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// One row of the table.
struct Row {
    n: usize,
    method: String,
    rtol: f64,
    err_m: f64,
    wall_s: f64,
    cpu_s: f64,
    steps: usize,
    rhs: usize,
    jac: usize,
    lu: usize,
    /// Why the run failed, if it did.
    failure: Option<String>,
}

/// Median wall time and mean CPU time per call of `f`, repeated until `budget_s` of wall time or
/// `max_reps` calls (at least 3).
fn time_it<T>(budget_s: f64, max_reps: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let mut walls = Vec::new();
    let c0 = cpu_time_s();
    let start = Instant::now();
    let mut last = None;
    while walls.len() < 3 || (start.elapsed().as_secs_f64() < budget_s && walls.len() < max_reps) {
        let t0 = Instant::now();
        last = Some(f());
        walls.push(t0.elapsed().as_secs_f64());
    }
    let cpu = (cpu_time_s() - c0) / walls.len() as f64;
    walls.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (walls[walls.len() / 2], cpu, last.unwrap())
}

fn trunkrs_row(m: &Model, reference: &[[f64; 2]], method: Method, rtol: f64, budget: f64) -> Row {
    let start = Start::straight(m.n, ANGLE_RAD);
    let sim = trunkrs_sim(method, rtol, rtol * 1e-2);
    let (wall, cpu, traj) = time_it(budget, 200, || simulate(m, &start, &sim));
    let name = match method {
        Method::Esdirk4 => "trunkrs esdirk4 (default)",
        Method::Sdirk4 => "trunkrs sdirk4",
        Method::Radau5 => "trunkrs radau5",
    };
    match traj {
        Ok(t) => Row {
            n: m.n,
            method: name.into(),
            rtol,
            err_m: max_dist(&t.tip, reference),
            wall_s: wall,
            cpu_s: cpu,
            steps: t.stats.steps,
            rhs: t.stats.rhs_evaluations,
            jac: t.stats.jacobian_evaluations,
            lu: t.stats.factorizations,
            failure: None,
        },
        Err(e) => failed_row(m.n, name, rtol, e.to_string()),
    }
}

fn failed_row(n: usize, method: &str, rtol: f64, why: String) -> Row {
    Row {
        n,
        method: method.into(),
        rtol,
        err_m: f64::NAN,
        wall_s: f64::NAN,
        cpu_s: f64::NAN,
        steps: 0,
        rhs: 0,
        jac: 0,
        lu: 0,
        failure: Some(why),
    }
}

/// The diffsol methods compared.
#[derive(Clone, Copy)]
enum DsMethod {
    Bdf,
    Esdirk34,
    TrBdf2,
}

impl DsMethod {
    fn name(self) -> &'static str {
        match self {
            DsMethod::Bdf => "diffsol bdf",
            DsMethod::Esdirk34 => "diffsol esdirk34",
            DsMethod::TrBdf2 => "diffsol tr_bdf2",
        }
    }
}

/// What one diffsol run produced.
struct DsRun {
    tip: Vec<[f64; 2]>,
    steps: usize,
    lu: usize,
}

/// Step `solver` to the end, sampling the tip on the output grid by diffsol's interpolation.
fn drive<'a, Eqn, S>(mut solver: S, m: &Model) -> Result<DsRun, String>
where
    Eqn: OdeEquations<T = f64, V = NalgebraVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    let n = m.n;
    let samples = (DURATION_S / OUTPUT_DT_S + 1e-9).floor() as usize + 1;
    let mut out = Vec::with_capacity(samples);
    out.push(tip(m, &vec![ANGLE_RAD; n]));
    solver
        .set_stop_time(DURATION_S)
        .map_err(|e| e.to_string())?;
    let mut k = 1;
    loop {
        let reason = solver.step().map_err(|e| e.to_string())?;
        let t_now = solver.state().t;
        while k < samples && (k as f64) * OUTPUT_DT_S <= t_now + 1e-12 {
            let tk = ((k as f64) * OUTPUT_DT_S).min(t_now);
            let y = solver.interpolate(tk).map_err(|e| e.to_string())?;
            let v = y.clone_as_vec();
            out.push(tip(m, &v[..n]));
            k += 1;
        }
        if matches!(reason, OdeSolverStopReason::TstopReached) || k >= samples {
            break;
        }
    }
    let st = solver.get_statistics();
    Ok(DsRun {
        tip: out,
        steps: st.number_of_steps,
        lu: st.number_of_linear_solver_setups,
    })
}

/// Scratch shared by the RHS and Jacobian closures (diffsol's closures are `Fn`).
struct Scratch {
    ws: Workspace,
    x: Vec<f64>,
    fx: Vec<f64>,
    xp: Vec<f64>,
    fp: Vec<f64>,
    valid: bool,
}

fn diffsol_once(m: &Model, method: DsMethod, rtol: f64) -> (Result<DsRun, String>, usize, usize) {
    let n = m.n;
    let dim = 2 * n;
    let rhs_calls = Cell::new(0usize);
    let jv_calls = Cell::new(0usize);
    let scratch = RefCell::new(Scratch {
        ws: m.workspace(),
        x: vec![0.0; dim],
        fx: vec![0.0; dim],
        xp: vec![0.0; dim],
        fp: vec![0.0; dim],
        valid: false,
    });
    let none: [Active; 0] = [];
    let rhs = |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
        rhs_calls.set(rhs_calls.get() + 1);
        let mut s = scratch.borrow_mut();
        m.rhs(t, x, &none, y, &mut s.ws);
    };
    // J v by a one-sided difference along v; f(x) is cached, so each product costs one RHS.
    let jv = |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
        jv_calls.set(jv_calls.get() + 1);
        let mut guard = scratch.borrow_mut();
        let s = &mut *guard;
        if !s.valid || s.x != x {
            s.x.copy_from_slice(x);
            rhs_calls.set(rhs_calls.get() + 1);
            m.rhs(t, x, &none, &mut s.fx, &mut s.ws);
            s.valid = true;
        }
        let vmax = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        if vmax == 0.0 {
            y.fill(0.0);
            return;
        }
        let xmax = x.iter().fold(1.0f64, |a, b| a.max(b.abs()));
        let eps = f64::EPSILON.sqrt() * xmax / vmax;
        for ((p, xi), vi) in s.xp.iter_mut().zip(x).zip(v) {
            *p = xi + eps * vi;
        }
        m.rhs(t, &s.xp, &none, &mut s.fp, &mut s.ws);
        for ((yi, fp), fx) in y.iter_mut().zip(&s.fp).zip(&s.fx) {
            *yi = (fp - fx) / eps;
        }
    };
    let problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .rtol(rtol)
        .atol([rtol * 1e-2])
        .h0(1e-6)
        .rhs_implicit(rhs, jv)
        .init(
            |_p, _t, y| {
                for i in 0..n {
                    y[i] = ANGLE_RAD;
                    y[n + i] = 0.0;
                }
            },
            dim,
        )
        .build();
    let problem = match problem {
        Ok(p) => p,
        Err(e) => return (Err(e.to_string()), 0, 0),
    };
    type LS = NalgebraLU<f64>;
    let run = match method {
        DsMethod::Bdf => problem
            .bdf::<LS>()
            .map_err(|e| e.to_string())
            .and_then(|s| drive(s, m)),
        DsMethod::Esdirk34 => problem
            .esdirk34::<LS>()
            .map_err(|e| e.to_string())
            .and_then(|s| drive(s, m)),
        DsMethod::TrBdf2 => problem
            .tr_bdf2::<LS>()
            .map_err(|e| e.to_string())
            .and_then(|s| drive(s, m)),
    };
    (run, rhs_calls.get(), jv_calls.get())
}

fn diffsol_row(m: &Model, reference: &[[f64; 2]], method: DsMethod, rtol: f64, budget: f64) -> Row {
    let (wall, cpu, (run, rhs, jv)) = time_it(budget, 50, || diffsol_once(m, method, rtol));
    match run {
        Ok(r) => Row {
            n: m.n,
            method: method.name().into(),
            rtol,
            err_m: max_dist(&r.tip, reference),
            wall_s: wall,
            cpu_s: cpu,
            steps: r.steps,
            // Every product is one more RHS evaluation.
            rhs: rhs + jv,
            // Each dense Jacobian is assembled from 2N products.
            jac: jv / (2 * m.n),
            lu: r.lu,
            failure: None,
        },
        Err(e) => failed_row(m.n, method.name(), rtol, e),
    }
}

fn print_row(r: &Row) {
    if let Some(why) = &r.failure {
        let why: String = why.chars().take(120).collect();
        println!(
            "| {} | {} | {:.0e} | failed: {} | | | | | | |",
            r.n,
            r.method,
            r.rtol,
            why.replace('|', "/")
        );
        return;
    }
    println!(
        "| {} | {} | {:.0e} | {:.3e} | {:.3} | {:.3} | {} | {} | {} | {} |",
        r.n,
        r.method,
        r.rtol,
        r.err_m * 1e3,
        r.wall_s * 1e3,
        r.cpu_s * 1e3,
        r.steps,
        r.rhs,
        r.jac,
        r.lu
    );
}

/// The cheapest row (by CPU time: single-threaded work, robust to a loaded machine) of a method
/// whose tip error is at most `tol_m`.
fn fastest_within<'r>(rows: &'r [Row], method: &str, tol_m: f64) -> Option<&'r Row> {
    rows.iter()
        .filter(|r| r.method == method && r.failure.is_none() && r.err_m <= tol_m)
        .min_by(|a, b| a.cpu_s.partial_cmp(&b.cpu_s).unwrap())
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let budget = if quick { 0.05 } else { 0.3 };
    let rtols: &[f64] = if quick {
        &[1e-3, 1e-5, 1e-7]
    } else {
        &[1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
    };
    println!(
        "Free chain, 0.5 s (Fig. 1 chain and torque, no obstacle); atol = rtol x 1e-2; tip error \
         = largest distance on the 1 ms grid to trunkrs radau5 at rtol 1e-9, atol 1e-11. Wall: \
         median per simulation; CPU: process CPU time per simulation."
    );
    println!();
    println!(
        "| N | method | rtol | tip error, mm | wall, ms | CPU, ms | steps | RHS evaluations | \
         Jacobians | LU factorisations |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut summary = Vec::new();
    for n in [10usize, 50] {
        let m = model(n);
        let start = Start::straight(n, ANGLE_RAD);
        let reference = simulate(&m, &start, &trunkrs_sim(Method::Radau5, 1e-9, 1e-11))
            .expect("reference")
            .tip;
        let mut rows = Vec::new();
        for &rtol in rtols {
            for method in [Method::Esdirk4, Method::Sdirk4, Method::Radau5] {
                let r = trunkrs_row(&m, &reference, method, rtol, budget);
                print_row(&r);
                rows.push(r);
            }
            for method in [DsMethod::Bdf, DsMethod::Esdirk34, DsMethod::TrBdf2] {
                let r = diffsol_row(&m, &reference, method, rtol, budget);
                print_row(&r);
                rows.push(r);
            }
        }
        summary.push((n, rows));
    }
    println!();
    println!(
        "Cheapest run of each side within each tip accuracy, by CPU time (single-threaded, robust \
         to a loaded machine). Ratio = diffsol CPU / trunkrs CPU: above 1 trunkrs is faster."
    );
    println!();
    println!("| N | tip error ≤ | trunkrs best | diffsol best | diffsol / trunkrs |");
    println!("|---|---|---|---|---|");
    for (n, rows) in &summary {
        for tol in [1e-4, 1e-5, 1e-6] {
            let ours = [
                "trunkrs esdirk4 (default)",
                "trunkrs sdirk4",
                "trunkrs radau5",
            ]
            .iter()
            .filter_map(|k| fastest_within(rows, k, tol))
            .min_by(|a, b| a.cpu_s.partial_cmp(&b.cpu_s).unwrap());
            let theirs = ["diffsol bdf", "diffsol esdirk34", "diffsol tr_bdf2"]
                .iter()
                .filter_map(|k| fastest_within(rows, k, tol))
                .min_by(|a, b| a.cpu_s.partial_cmp(&b.cpu_s).unwrap());
            let cell = |r: Option<&Row>| match r {
                Some(r) => format!(
                    "{:.3} ms CPU, {:.3} ms wall ({} {:.0e})",
                    r.cpu_s * 1e3,
                    r.wall_s * 1e3,
                    r.method,
                    r.rtol
                ),
                None => "none in sweep".into(),
            };
            let ratio = match (ours, theirs) {
                (Some(a), Some(b)) => format!("{:.2}×", b.cpu_s / a.cpu_s),
                _ => "–".into(),
            };
            println!(
                "| {n} | {:.0e} mm | {} | {} | {ratio} |",
                tol * 1e3,
                cell(ours),
                cell(theirs)
            );
        }
    }
}

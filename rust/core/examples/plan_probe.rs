//! Where a plan's time goes: runs `plan` on a scenario with its `[plan]` defaults on one thread,
//! timing every simulation, and prints per generation the simulations, their summed and largest
//! time, and the makespan of that generation on 2 workers in index order (what a parallel loop
//! that hands out points in order gets) against the longest-first order (LPT):
//! `cargo run --release -p trunkrs-core --example plan_probe -- FILE`
//! (`GOAL=0` for the stall-only stop, `SEED=s` for another GA seed, `REFINE=0` without the local
//! refinement).
use std::ops::ControlFlow;
use std::sync::Mutex;
use std::time::Instant;

use trunkrs_core::batch::Control;
use trunkrs_core::plan::{
    effective_settings, plan, screening_scenarios, Hooks, Objective, PlanOptions,
    TorqueAngleProblem,
};
use trunkrs_core::scenario::Scenario;

/// Makespan of `times` on `workers` workers, each taking the next item when free.
fn makespan(times: &[f64], workers: usize) -> f64 {
    let mut free = vec![0.0_f64; workers];
    for &t in times {
        let w = (0..workers)
            .min_by(|&a, &b| free[a].total_cmp(&free[b]))
            .unwrap_or(0);
        free[w] += t;
    }
    free.into_iter().fold(0.0, f64::max)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sc = Scenario::from_path(std::path::Path::new(&args[0])).expect("scenario");
    let mut options = PlanOptions::default();
    if let Ok(g) = std::env::var("GOAL") {
        options.goal = Some(g.parse().expect("GOAL"));
    }
    if let Ok(r) = std::env::var("REFINE") {
        options.refine = Some(r == "1");
    }
    if let Ok(s) = std::env::var("SEED") {
        options.seed = Some(s.parse().expect("SEED"));
    }
    let settings = effective_settings(&sc.plan, &options).expect("settings");
    let (_, screen) = screening_scenarios(&sc, &settings);
    let target = sc.target.expect("target");
    let problem = TorqueAngleProblem::new(&screen, Objective::new(target, &sc.chain.lengths));
    let log: Mutex<Vec<Vec<f64>>> = Mutex::new(Vec::new());
    let external = |xs: &[&[f64]]| -> Vec<Result<(f64, f64), String>> {
        let mut times = Vec::with_capacity(xs.len());
        let out = xs
            .iter()
            .map(|x| {
                let t0 = Instant::now();
                let r = problem
                    .score_gated(x)
                    .map(|(c, g)| (c.cost, g))
                    .map_err(str::to_string);
                times.push(t0.elapsed().as_secs_f64());
                r
            })
            .collect();
        log.lock().unwrap().push(times);
        out
    };
    let t0 = Instant::now();
    let mut gens = 0usize;
    let hooks = Hooks::default()
        .external(Some(&external))
        .control(&Control::default())
        .observer(|_| {
            gens += 1;
            ControlFlow::Continue(())
        });
    let r = plan(&sc, &options, hooks).expect("plan");
    let total = t0.elapsed().as_secs_f64();
    let log = log.into_inner().unwrap();
    let (mut sum, mut ordered, mut lpt) = (0.0, 0.0, 0.0);
    println!("gen  sims  sum_ms  max_ms  mean_ms  2w_index_ms  2w_lpt_ms  ideal_ms");
    for (g, t) in log.iter().enumerate() {
        let s: f64 = t.iter().sum();
        let m = t.iter().copied().fold(0.0, f64::max);
        let mut sorted = t.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        let (a, b) = (makespan(t, 2), makespan(&sorted, 2));
        sum += s;
        ordered += a;
        lpt += b;
        println!(
            "{g:3} {:5} {:7.1} {:7.2} {:7.2} {:11.1} {:10.1} {:9.1}",
            t.len(),
            s * 1e3,
            m * 1e3,
            s / t.len() as f64 * 1e3,
            a * 1e3,
            b * 1e3,
            s / 2.0 * 1e3
        );
    }
    println!(
        "total {total:.3} s; simulations {:.3} s ({} sims, {} gens, stop {:?}, {} verifications, \
         verified {:?}, screen {:?}); 2 workers index order {:.3} s, LPT {:.3} s, ideal {:.3} s",
        sum,
        r.evaluations,
        r.generations,
        r.stop_reason,
        r.verifications,
        r.cost,
        r.screen_cost,
        ordered,
        lpt,
        sum / 2.0
    );
}

//! The generation loop.

use std::ops::ControlFlow;

use crate::error::Result;

use super::operators::{clamp_into, crossover, mutate, reflect_into, tournament};
use super::population::{assess_all, feasible_mean, order, ranks, Outcome};
use super::problem::{Bounds, Problem};
use super::result::{GaResult, GenerationReport, HistoryEntry, StopReason};
use super::rng::{stream, uniform, Purpose};
use super::settings::GaSettings;
use super::stall::StallTracker;

/// Minimises `problem` with the GA described in the module docs.
///
/// `observer` is called on the calling thread once per generation, generation 0 (the initial
/// population) included, after that generation is assessed; `ControlFlow::Break(())` stops the
/// run with [`StopReason::Observer`] and the best so far. Errors only for invalid settings or
/// bounds, before anything is evaluated.
pub fn minimize<P: Problem + ?Sized>(
    problem: &P,
    settings: &GaSettings,
    observer: &mut dyn FnMut(&GenerationReport) -> ControlFlow<()>,
) -> Result<GaResult> {
    settings.validate()?;
    let bounds = Bounds::of(problem)?;
    settings.validate_initial_population(&bounds)?;

    let n = settings.population;
    let n_elite = settings.resolved_elite_count();
    let n_cross = settings.crossover_count();
    let seed = settings.seed;
    let dim = bounds.dim();

    // Generation 0: the given individuals, then uniform in the bounds.
    let given = settings.initial_population.as_deref().unwrap_or(&[]);
    let mut xs: Vec<Vec<f64>> = (0..n)
        .map(|i| match given.get(i) {
            Some(row) => row.clone(),
            None => {
                let mut rng = stream(seed, 0, i, Purpose::Init);
                (0..dim)
                    .map(|j| bounds.lower[j] + uniform(&mut rng) * bounds.width(j))
                    .collect()
            }
        })
        .collect();
    for x in &mut xs {
        finish(problem, &bounds, x);
    }
    let (mut outcomes, mut evaluations, mut failed) = assess_all(problem, &xs);

    let mut best: Option<(Vec<f64>, Outcome)> = None;
    let mut stall = StallTracker::new(settings.stall_tolerance);
    let mut history = Vec::new();
    let mut generation = 0;
    let goal = settings.goal.filter(|&g| g > 0.0);
    // The good-enough stop's latest check: the verified cost of the best so far, and whether
    // it is that of the current best (a new best is checked again).
    let mut verified: Option<f64> = None;
    let mut verified_current = false;
    let mut verifications = 0;

    let stop_reason = loop {
        let ord = order(&outcomes);
        // Best so far, kept separately so it survives even with elite_count = 0. Only a strictly
        // better point replaces it, so ties keep the earliest.
        let top = ord[0];
        let improved = match &best {
            None => true,
            Some((_, b)) => outcomes[top].deb_cmp(b).is_lt(),
        };
        if improved {
            best = Some((xs[top].clone(), outcomes[top]));
            verified_current = false;
        }
        let (best_x, best_out) = best.as_ref().expect("set above");
        stall.update(*best_out);

        // Good-enough stop: a best whose own cost is within the goal is checked once (one
        // verified evaluation on this thread; deterministic, so thread counts agree).
        let mut checked_now = None;
        if let (Some(g), Some(c)) = (goal, best_out.cost()) {
            if c <= g && !verified_current && !problem.cancelled() {
                verified = problem.verified_cost(best_x);
                verified_current = true;
                verifications += 1;
                checked_now = verified;
            }
        }
        let goal_met = verified_current && matches!((goal, verified), (Some(g), Some(v)) if v <= g);

        let (mean_cost, feasible_count) = feasible_mean(&outcomes);
        history.push(HistoryEntry {
            best_cost: best_out.cost(),
            mean_cost,
            verified_cost: checked_now,
        });
        let report = GenerationReport {
            generation,
            best_cost: best_out.cost(),
            best_violation: best_out.violation(),
            mean_cost,
            best_x: best_x.clone(),
            evaluations,
            failed_evaluations: failed,
            feasible_count,
            stall_count: stall.count(),
            verified_cost: verified,
        };
        let flow = observer(&report);

        let target_hit = matches!(
            (settings.target_cost, best_out.cost()),
            (Some(t), Some(c)) if c <= t
        );
        if target_hit {
            break StopReason::TargetReached;
        }
        if goal_met {
            break StopReason::Goal;
        }
        if problem.cancelled() {
            break StopReason::Interrupted;
        }
        if flow.is_break() {
            break StopReason::Observer;
        }
        if stall.count() >= settings.stall_generations {
            break StopReason::Stall;
        }
        if generation >= settings.max_generations {
            break StopReason::Generations;
        }

        // Next generation: elites, then crossover children, then mutation children.
        generation += 1;
        let rank = ranks(&ord);
        let shrink =
            1.0 - settings.mutation_shrink * generation as f64 / settings.max_generations as f64;
        let sigma: Vec<f64> = (0..dim)
            .map(|j| settings.mutation_scale * shrink * bounds.width(j))
            .collect();
        let children: Vec<Vec<f64>> = (n_elite..n)
            .map(|i| {
                let mut sel = stream(seed, generation, i, Purpose::Selection);
                let mut x = if i < n_elite + n_cross {
                    let a = tournament(&mut sel, &rank, settings.tournament_size);
                    let b = tournament(&mut sel, &rank, settings.tournament_size);
                    let mut rng = stream(seed, generation, i, Purpose::Crossover);
                    crossover(settings.crossover, &xs[a], &xs[b], &mut rng)
                } else {
                    let p = tournament(&mut sel, &rank, settings.tournament_size);
                    let mut rng = stream(seed, generation, i, Purpose::Mutation);
                    mutate(&xs[p], &sigma, &mut rng)
                };
                reflect_into(&mut x, &bounds);
                finish(problem, &bounds, &mut x);
                x
            })
            .collect();
        let (child_outcomes, e, f) = assess_all(problem, &children);
        if problem.cancelled() {
            // Cut-short evaluations would score wrongly: keep the last complete generation.
            generation -= 1;
            break StopReason::Interrupted;
        }
        evaluations += e;
        failed += f;

        // Elites keep their scores: they are not evaluated again.
        let mut next_xs: Vec<Vec<f64>> = ord[..n_elite].iter().map(|&i| xs[i].clone()).collect();
        let mut next_out: Vec<Outcome> = ord[..n_elite].iter().map(|&i| outcomes[i]).collect();
        next_xs.extend(children);
        next_out.extend(child_outcomes);
        xs = next_xs;
        outcomes = next_out;
    };

    let (best_x, best_out) = best.expect("generation 0 always sets it");
    let mut recorded = settings.clone();
    recorded.elite_count = Some(n_elite);
    Ok(GaResult {
        best_x,
        best_cost: best_out.cost(),
        best_violation: best_out.violation(),
        generations: generation,
        evaluations,
        failed_evaluations: failed,
        verifications,
        stop_reason,
        seed,
        settings: recorded,
        history,
        version: env!("CARGO_PKG_VERSION"),
    })
}

/// Repair, then clamp: every assessed point is inside the bounds even if `repair` is careless.
fn finish<P: Problem + ?Sized>(problem: &P, bounds: &Bounds, x: &mut [f64]) {
    problem.repair(x);
    clamp_into(x, bounds);
}

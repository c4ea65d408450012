//! The generation loop.

use std::ops::ControlFlow;

use crate::error::Result;

use super::operators::{clamp_into, crossover, mutate, reflect_into, tournament};
use super::population::{assess_all, feasible_mean, order, ranks, Outcome};
use super::problem::{Bounds, Problem};
use super::refine::refine;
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
    let mut xs = initial_population(settings, &bounds);
    for x in &mut xs {
        finish(problem, &bounds, x);
    }
    let mut search = Search::start(problem, settings, bounds, xs);
    let stop_reason = loop {
        let mut ord = order(&search.outcomes);
        search.keep_best(ord[0]);
        if search.refine_best(&ord) {
            ord = order(&search.outcomes);
        }
        search.stall.update(search.best().1);
        let checked_now = search.check_goal();
        let report = search.record(checked_now);
        let flow = observer(&report);
        if let Some(reason) = search.stop_rule(flow) {
            break reason;
        }
        if let Some(reason) = search.next_generation(&ord) {
            break reason;
        }
    };
    Ok(search.into_result(stop_reason))
}

/// Generation 0: the given individuals, then uniform in the bounds.
fn initial_population(settings: &GaSettings, bounds: &Bounds) -> Vec<Vec<f64>> {
    let given = settings.initial_population.as_deref().unwrap_or(&[]);
    (0..settings.population)
        .map(|i| match given.get(i) {
            Some(row) => row.clone(),
            None => {
                let mut rng = stream(settings.seed, 0, i, Purpose::Init);
                (0..bounds.dim())
                    .map(|j| bounds.lower[j] + uniform(&mut rng) * bounds.width(j))
                    .collect()
            }
        })
        .collect()
}

/// The state of a run between generations.
struct Search<'a, P: Problem + ?Sized> {
    problem: &'a P,
    settings: &'a GaSettings,
    bounds: Bounds,
    n_elite: usize,
    n_cross: usize,
    /// The current population and its outcomes.
    xs: Vec<Vec<f64>>,
    outcomes: Vec<Outcome>,
    evaluations: usize,
    failed: usize,
    /// Best so far, kept separately so it survives even with elite_count = 0.
    best: Option<(Vec<f64>, Outcome)>,
    stall: StallTracker,
    history: Vec<HistoryEntry>,
    generation: usize,
    goal: Option<f64>,
    /// The good-enough stop's latest check: the verified cost of the best so far, and whether
    /// it is that of the current best (a new best is checked again).
    verified: Option<f64>,
    verified_current: bool,
    verifications: usize,
    /// Whether the best so far was refined already (a new best from the GA is refined again),
    /// and the evaluations the refinements ran.
    refined_current: bool,
    refinements: usize,
}

impl<'a, P: Problem + ?Sized> Search<'a, P> {
    /// Assess generation 0 (`xs`, already repaired and clamped).
    fn start(problem: &'a P, settings: &'a GaSettings, bounds: Bounds, xs: Vec<Vec<f64>>) -> Self {
        let (outcomes, evaluations, failed) = assess_all(problem, &xs);
        Search {
            problem,
            settings,
            bounds,
            n_elite: settings.resolved_elite_count(),
            n_cross: settings.crossover_count(),
            xs,
            outcomes,
            evaluations,
            failed,
            best: None,
            stall: StallTracker::new(settings.stall_tolerance),
            history: Vec::new(),
            generation: 0,
            goal: settings.goal.filter(|&g| g > 0.0),
            verified: None,
            verified_current: false,
            verifications: 0,
            refined_current: false,
            refinements: 0,
        }
    }

    /// The best so far after this generation, whose best individual is `top`: only a strictly
    /// better point replaces it, so ties keep the earliest.
    fn keep_best(&mut self, top: usize) {
        let improved = match &self.best {
            None => true,
            Some((_, b)) => self.outcomes[top].deb_cmp(b).is_lt(),
        };
        if improved {
            self.best = Some((self.xs[top].clone(), self.outcomes[top]));
            self.verified_current = false;
            self.refined_current = false;
        }
    }

    /// Local refinement ([`GaSettings::refine`]): a best not refined yet, whose cost is within
    /// [`REFINE_TRIGGER`] × the goal but above [`REFINE_AIM`] × the goal, is refined
    /// (`super::refine`); an improved point becomes the best and replaces the worst
    /// individual of the population (ranked by `ord`), so that it is an elite of the next
    /// generation. Whether the population changed.
    fn refine_best(&mut self, ord: &[usize]) -> bool {
        let (Some(g), Some(c)) = (self.goal, self.best().1.cost()) else {
            return false;
        };
        let aim = REFINE_AIM * g;
        let due = self.settings.refine
            && !self.refined_current
            && c > aim
            && c <= REFINE_TRIGGER * g
            && !self.problem.cancelled();
        if !due {
            return false;
        }
        self.refined_current = true;
        let x0 = self.best().0.clone();
        let r = refine(self.problem, &self.bounds, &x0, c, aim);
        self.evaluations += r.evaluations;
        self.failed += r.failed;
        self.refinements += r.evaluations;
        let Some((x, cost)) = r.best else {
            return false;
        };
        let out = Outcome::Feasible { cost };
        self.best = Some((x.clone(), out));
        self.verified_current = false;
        let worst = ord[ord.len() - 1];
        self.xs[worst] = x;
        self.outcomes[worst] = out;
        true
    }

    fn best(&self) -> (&Vec<f64>, Outcome) {
        let (x, out) = self.best.as_ref().expect("set by keep_best");
        (x, *out)
    }

    /// Good-enough stop: a best whose own cost is within the goal is checked once (one
    /// verified evaluation on this thread; deterministic, so thread counts agree). The verified
    /// cost when it was checked now.
    fn check_goal(&mut self) -> Option<f64> {
        let (Some(g), Some(c)) = (self.goal, self.best().1.cost()) else {
            return None;
        };
        let due = c <= g && !self.verified_current && !self.problem.cancelled();
        if !due {
            return None;
        }
        self.verified = self.problem.verified_cost(self.best().0);
        self.verified_current = true;
        self.verifications += 1;
        self.verified
    }

    /// The generation's history entry and report.
    fn record(&mut self, checked_now: Option<f64>) -> GenerationReport {
        let (mean_cost, feasible_count) = feasible_mean(&self.outcomes);
        let (best_x, best_out) = self.best();
        let report = GenerationReport {
            generation: self.generation,
            best_cost: best_out.cost(),
            best_violation: best_out.violation(),
            mean_cost,
            best_x: best_x.clone(),
            evaluations: self.evaluations,
            failed_evaluations: self.failed,
            feasible_count,
            stall_count: self.stall.count(),
            verified_cost: self.verified,
        };
        self.history.push(HistoryEntry {
            best_cost: best_out.cost(),
            mean_cost,
            verified_cost: checked_now,
        });
        report
    }

    /// Why the run stops after this generation (the observer answered `flow`), if it does.
    fn stop_rule(&self, flow: ControlFlow<()>) -> Option<StopReason> {
        let s = self.settings;
        let cost = self.best().1.cost();
        let target_hit = matches!((s.target_cost, cost), (Some(t), Some(c)) if c <= t);
        let goal_met = self.verified_current
            && matches!((self.goal, self.verified), (Some(g), Some(v)) if v <= g);
        if target_hit {
            Some(StopReason::TargetReached)
        } else if goal_met {
            Some(StopReason::Goal)
        } else if self.problem.cancelled() {
            Some(StopReason::Interrupted)
        } else if flow.is_break() {
            Some(StopReason::Observer)
        } else if self.stall.count() >= s.stall_generations {
            Some(StopReason::Stall)
        } else if self.generation >= s.max_generations {
            Some(StopReason::Generations)
        } else {
            None
        }
    }

    /// The children of the next generation from the current one (ranked by `ord`): crossover
    /// children, then mutation children, each repaired and clamped.
    fn breed(&self, ord: &[usize]) -> Vec<Vec<f64>> {
        let (s, g) = (self.settings, self.generation);
        let rank = ranks(ord);
        let shrink = 1.0 - s.mutation_shrink * g as f64 / s.max_generations as f64;
        let sigma: Vec<f64> = (0..self.bounds.dim())
            .map(|j| s.mutation_scale * shrink * self.bounds.width(j))
            .collect();
        (self.n_elite..s.population)
            .map(|i| {
                let mut sel = stream(s.seed, g, i, Purpose::Selection);
                let mut x = if i < self.n_elite + self.n_cross {
                    let a = tournament(&mut sel, &rank, s.tournament_size);
                    let b = tournament(&mut sel, &rank, s.tournament_size);
                    let mut rng = stream(s.seed, g, i, Purpose::Crossover);
                    crossover(s.crossover, &self.xs[a], &self.xs[b], &mut rng)
                } else {
                    let p = tournament(&mut sel, &rank, s.tournament_size);
                    let mut rng = stream(s.seed, g, i, Purpose::Mutation);
                    mutate(&self.xs[p], &sigma, &mut rng)
                };
                reflect_into(&mut x, &self.bounds);
                finish(self.problem, &self.bounds, &mut x);
                x
            })
            .collect()
    }

    /// Breed and assess the next generation: the elites (keeping their scores, not evaluated
    /// again), then the children. `Interrupted` when cancelled meanwhile: the cut-short
    /// evaluations would score wrongly, so the last complete generation stays.
    fn next_generation(&mut self, ord: &[usize]) -> Option<StopReason> {
        self.generation += 1;
        let children = self.breed(ord);
        let (child_outcomes, e, f) = assess_all(self.problem, &children);
        if self.problem.cancelled() {
            self.generation -= 1;
            return Some(StopReason::Interrupted);
        }
        self.evaluations += e;
        self.failed += f;
        let elites = &ord[..self.n_elite];
        let mut next_xs: Vec<Vec<f64>> = elites.iter().map(|&i| self.xs[i].clone()).collect();
        let mut next_out: Vec<Outcome> = elites.iter().map(|&i| self.outcomes[i]).collect();
        next_xs.extend(children);
        next_out.extend(child_outcomes);
        self.xs = next_xs;
        self.outcomes = next_out;
        None
    }

    /// The result of the run that stopped for `stop_reason`.
    fn into_result(self, stop_reason: StopReason) -> GaResult {
        let (best_x, best_out) = self.best.expect("generation 0 always sets it");
        let mut recorded = self.settings.clone();
        recorded.elite_count = Some(self.n_elite);
        GaResult {
            best_x,
            best_cost: best_out.cost(),
            best_violation: best_out.violation(),
            generations: self.generation,
            evaluations: self.evaluations,
            failed_evaluations: self.failed,
            verifications: self.verifications,
            refinements: self.refinements,
            stop_reason,
            seed: self.settings.seed,
            settings: recorded,
            history: self.history,
            version: env!("CARGO_PKG_VERSION"),
        }
    }
}

/// The refinement runs when the best cost is at most this many times the goal.
pub(crate) const REFINE_TRIGGER: f64 = 100.0;
/// The refinement stops at a cost of at most this fraction of the goal (a margin for the
/// verification, whose model and tolerances differ from the search's).
pub(crate) const REFINE_AIM: f64 = 0.5;

/// Repair, then clamp: every assessed point is inside the bounds even if `repair` is careless.
pub(crate) fn finish<P: Problem + ?Sized>(problem: &P, bounds: &Bounds, x: &mut [f64]) {
    problem.repair(x);
    clamp_into(x, bounds);
}

//! What a run reports: per generation to the observer, and at the end.

use serde::{Deserialize, Serialize};

use super::settings::GaSettings;

/// Sent to the observer after each generation (generation 0 = the initial population).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GenerationReport {
    pub generation: usize,
    /// Best feasible cost found so far (`None` while nothing feasible has been found).
    pub best_cost: Option<f64>,
    /// Constraint violation of the best so far (0 when feasible).
    pub best_violation: f64,
    /// Mean cost over this generation's feasible individuals.
    pub mean_cost: Option<f64>,
    /// The best point so far.
    pub best_x: Vec<f64>,
    /// Calls of `Problem::evaluate` so far (infeasible points are not evaluated).
    pub evaluations: usize,
    /// Of those, failed ones so far.
    pub failed_evaluations: usize,
    /// Feasible individuals in this generation.
    pub feasible_count: usize,
    /// Generations since the last significant improvement (see the stall rule).
    pub stall_count: usize,
    /// Verified cost of the best so far ([`super::Problem::verified_cost`]), when the
    /// good-enough stop has checked it (the latest check; `None` before the first).
    pub verified_cost: Option<f64>,
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// `max_generations` reached.
    Generations,
    /// `stall_generations` generations without significant improvement.
    Stall,
    /// A feasible cost ≤ `target_cost` was found.
    TargetReached,
    /// The best point's verified cost is ≤ `goal` (the good-enough stop).
    Goal,
    /// The observer asked to stop; the result holds the best so far.
    Observer,
    /// The problem reported cancellation (Ctrl-C, SIGTERM); the result holds the best of the
    /// generations completed before it.
    Interrupted,
}

/// One generation of the convergence history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    /// Best feasible cost so far.
    pub best_cost: Option<f64>,
    /// Mean feasible cost of this generation.
    pub mean_cost: Option<f64>,
    /// Verified cost of the best so far, when the good-enough stop checked it in this
    /// generation (`None` otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verified_cost: Option<f64>,
}

/// The outcome of [`super::minimize`]. Identical (bit for bit) for a given problem, settings
/// and seed, whatever the number of threads, so it holds no timings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaResult {
    /// Best point found (by the feasibility rules).
    pub best_x: Vec<f64>,
    /// Its cost, `None` if no feasible point was found.
    pub best_cost: Option<f64>,
    /// Its constraint violation (0 when feasible).
    pub best_violation: f64,
    /// Generations run after the initial population.
    pub generations: usize,
    /// Calls of `Problem::evaluate`.
    pub evaluations: usize,
    /// Of those, failed ones.
    pub failed_evaluations: usize,
    /// Calls of `Problem::verified_cost` by the good-enough stop (not counted in
    /// `evaluations`).
    pub verifications: usize,
    /// Of `evaluations`, those of the local refinement ([`super::GaSettings::refine`]).
    pub refinements: usize,
    pub stop_reason: StopReason,
    pub seed: u64,
    /// The settings used, with `elite_count` resolved.
    pub settings: GaSettings,
    /// One entry per generation, generation 0 first (length `generations + 1`).
    pub history: Vec<HistoryEntry>,
    /// Version of trunkrs-core that produced it.
    pub version: &'static str,
}

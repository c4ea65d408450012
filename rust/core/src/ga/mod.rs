//! A generic, real-coded genetic algorithm over bounded variables, with MATLAB `ga`'s structure
//! and defaults (the paper's settings), constraints by feasibility rules, and parallel,
//! reproducible evaluation.
//!
//! # Generation loop
//! Generation 0 is `initial_population` (if given) topped up with points uniform in the bounds.
//! Each later generation of `population` individuals consists of
//! - `elite_count` elites (default ceil(0.05 × population)): the best, copied unchanged and not
//!   evaluated again;
//! - round(`crossover_fraction` × non-elite) crossover children (default fraction 0.8);
//! - the rest mutation children.
//!
//! # Operators, and why
//! - **Ranking by Deb's feasibility rules**: feasible beats infeasible, feasible ones by cost,
//!   infeasible ones by [`Problem::constraint_violation`], ties by index. No penalty weight to
//!   tune, and a constraint such as |τ| ≥ 0.02 N·m is never traded against cost. A failed
//!   evaluation (`None`) is infeasible with the largest violation
//!   ([`FAILED_VIOLATION`]) and counted. Infeasible points are not evaluated at all.
//! - **Binary tournament selection** (`tournament_size` = 2): needs only the rank order, so Deb's
//!   rules apply directly without fitness scaling (MATLAB `ga` uses tournaments for the same
//!   reason when it handles constraints with its penalty algorithm).
//! - **BLX-α crossover** (α = 0.5; MATLAB's scattered crossover is available): a coordinate is
//!   uniform on the parents' interval widened by α of its length each side. Its step follows the
//!   population's spread, which gives fine refinement near convergence in few dimensions, where
//!   scattered crossover can only recombine existing coordinates.
//! - **Gaussian mutation with shrinking scale**: σ = `mutation_scale` × (1 − `mutation_shrink` ×
//!   g / `max_generations`) × (upper − lower), per coordinate (MATLAB's `mutationgaussian`
//!   schedule, with a smaller default scale so that mutation children search around good parents
//!   rather than resample the box).
//! - **Bounds**: children are reflected into the box (the overshoot folded back, as often as
//!   needed), then [`Problem::repair`] is applied, then a hard clamp. Every assessed point is
//!   therefore inside the bounds; reflection rather than clamping avoids piling children onto
//!   the bounds.
//!
//! # Local refinement (with a goal)
//! With [`GaSettings::goal`] and [`GaSettings::refine`], a best point whose cost is within 100 ×
//! the goal (and above half of it) is refined once, before the goal check: a forward-difference
//! gradient, then a secant along it to the cost's zero (module `refine`: a cost that is a
//! distance reaching zero is a V-shaped valley near its zeros). A better point becomes the best
//! and replaces the worst individual, so the GA goes on from it when the goal is not met. Its
//! evaluations are counted in `evaluations` and [`GaResult::refinements`]. MATLAB `ga` has the
//! same idea as `HybridFcn`, run after the GA stops; here it runs as soon as the GA is near.
//! Off by default: without it the GA is the paper's.
//!
//! # Stopping
//! After each generation, in this order: a feasible cost ≤ `target_cost`
//! ([`StopReason::TargetReached`]); the observer returned `Break` ([`StopReason::Observer`]);
//! [`Problem::cancelled`] became true ([`StopReason::Interrupted`], keeping the last complete
//! generation);
//! `stall_generations` consecutive generations without significant improvement
//! ([`StopReason::Stall`]; see below); `max_generations` generations after
//! generation 0 ([`StopReason::Generations`]). A constant cost stops with exactly
//! `generations == stall_generations`.
//!
//! **Stall rule.** The GA keeps a *reference best*, the best at the last significant
//! improvement. After each generation the best so far is compared with it. The improvement is
//! significant when the best became feasible while the reference was not, or both are feasible
//! and `ref_cost − cost > stall_tolerance × max(1, |ref_cost|)`, or both are infeasible and the
//! violation fell by more than `stall_tolerance × max(1, ref_violation)`. A significant
//! improvement resets the stall count and becomes the reference; otherwise the count grows by
//! one. Comparing with the reference, not the previous generation, lets many tiny steps that add
//! up still count; the tolerance is relative above 1 and absolute below, so a cost near zero (a
//! distance in metres) is not held to a vanishing threshold. (MATLAB compares a weighted average
//! relative change of the best over the window with `FunctionTolerance`; both stop after
//! `stall_generations` generations without real progress.)
//!
//! # Reproducibility
//! Every random number comes from a ChaCha8 stream keyed by (seed, generation, individual index,
//! purpose); evaluation runs on rayon's pool but results are collected in index order,
//! sorts are total with index tie-breaks, and sums run on the calling thread in index order. The
//! same problem, settings and seed give a bit-identical [`GaResult`] for any number of threads
//! (on one platform: `ln`/`cos` in the normal sampler come from the platform's libm).

mod engine;
mod operators;
mod population;
mod problem;
mod refine;
mod result;
mod rng;
mod settings;
mod stall;

pub use engine::minimize;
pub use population::FAILED_VIOLATION;
pub use problem::Problem;
pub use result::{GaResult, GenerationReport, HistoryEntry, StopReason};
pub use settings::{Crossover, GaSettings};

#[cfg(test)]
mod tests;

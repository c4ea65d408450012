//! GA settings, their defaults (the paper's, which are MATLAB `ga`'s) and validation.

use crate::error::{Result, TrunkError};
use serde::{Deserialize, Serialize};

use super::problem::Bounds;

/// How two parents make a crossover child.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Crossover {
    /// MATLAB's `crossoverscattered`: each coordinate copied from one parent, chosen by a fair
    /// coin. Kept for comparison with the paper's setup; it cannot create values between the
    /// parents, so it refines slowly in few dimensions.
    Scattered,
    /// BLX-α: each coordinate uniform on the parents' interval widened by `alpha` × its length on
    /// both sides. The spread follows the population's spread, so it explores early and refines
    /// late without a schedule; α = 0.5 roughly preserves the population variance.
    Blend { alpha: f64 },
}

/// GA settings. `Default` gives the paper's (MATLAB `ga`) values; the operator parameters are
/// this implementation's choices (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaSettings {
    /// Individuals per generation (≥ 2). Default 50.
    pub population: usize,
    /// Most generations after the initial population (0 = only evaluate the initial
    /// population). Default 500. Also read as `generations` (the scenario's `[plan]` key).
    #[serde(alias = "generations")]
    pub max_generations: usize,
    /// Stop after this many consecutive generations without a significant improvement of the
    /// best (≥ 1). Default 50.
    pub stall_generations: usize,
    /// An improvement is significant when it exceeds `stall_tolerance × max(1, |reference|)`
    /// (≥ 0). Default 1e-6.
    pub stall_tolerance: f64,
    /// Individuals copied unchanged to the next generation; `None` = ceil(0.05 × population).
    pub elite_count: Option<usize>,
    /// Fraction of the non-elite children made by crossover, the rest by mutation. Default 0.8.
    pub crossover_fraction: f64,
    /// Crossover operator. Default BLX-0.5.
    pub crossover: Crossover,
    /// Individuals per selection tournament (1 ..= population). Default 2 (binary).
    pub tournament_size: usize,
    /// Initial standard deviation of the Gaussian mutation, as a fraction of each variable's
    /// bound width (> 0). Default 0.1.
    pub mutation_scale: f64,
    /// How far that deviation shrinks, linearly, by `max_generations` (0 = never, 1 = to zero;
    /// MATLAB's `Shrink`). Default 0.5.
    pub mutation_shrink: f64,
    /// Seed of every random stream. Default 1.
    pub seed: u64,
    /// Stop as soon as a feasible cost ≤ this is found.
    pub target_cost: Option<f64>,
    /// Good-enough stop: once the best feasible cost is ≤ this, the best point is checked with
    /// [`Problem::verified_cost`] (once per new best), and the run stops when that is ≤ this
    /// too ([`super::StopReason::Goal`]). `None` or 0: no such stop.
    pub goal: Option<f64>,
    /// With a goal: refine the best point locally once its cost is within 100 × the goal
    /// (forward-difference gradient, then a secant along it to the cost's zero; the module
    /// `refine`), its simulations counted in `evaluations` and in `GaResult::refinements`.
    /// Default false (the GA alone, the paper's method).
    pub refine: bool,
    /// Individuals to start from (each of length dim, inside the bounds, at most `population`
    /// rows); the rest of the initial population is uniform in the bounds.
    pub initial_population: Option<Vec<Vec<f64>>>,
}

impl Default for GaSettings {
    fn default() -> Self {
        GaSettings {
            population: 50,
            max_generations: 500,
            stall_generations: 50,
            stall_tolerance: 1e-6,
            elite_count: None,
            crossover_fraction: 0.8,
            crossover: Crossover::Blend { alpha: 0.5 },
            tournament_size: 2,
            mutation_scale: 0.1,
            mutation_shrink: 0.5,
            seed: 1,
            target_cost: None,
            goal: None,
            refine: false,
            initial_population: None,
        }
    }
}

impl GaSettings {
    /// The elite count in use: the explicit one, or ceil(0.05 × population) (MATLAB's default).
    pub fn resolved_elite_count(&self) -> usize {
        self.elite_count
            .unwrap_or_else(|| (0.05 * self.population as f64).ceil() as usize)
    }

    /// Crossover children per generation: round(fraction × non-elite), as MATLAB does.
    pub fn crossover_count(&self) -> usize {
        let non_elite = self.population - self.resolved_elite_count();
        ((self.crossover_fraction * non_elite as f64).round() as usize).min(non_elite)
    }

    /// Checks every setting on its own; errors name the field.
    pub fn validate(&self) -> Result<()> {
        if self.population < 2 {
            return Err(TrunkError::invalid(
                "population",
                self.population,
                "must be >= 2",
            ));
        }
        if self.stall_generations < 1 {
            return Err(TrunkError::invalid(
                "stall_generations",
                self.stall_generations,
                "must be >= 1",
            ));
        }
        if !self.stall_tolerance.is_finite() || self.stall_tolerance < 0.0 {
            return Err(TrunkError::invalid(
                "stall_tolerance",
                self.stall_tolerance,
                "must be finite and >= 0",
            ));
        }
        let elite = self.resolved_elite_count();
        if elite >= self.population {
            return Err(TrunkError::invalid(
                "elite_count",
                elite,
                format!("must be < population ({})", self.population),
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover_fraction) {
            return Err(TrunkError::invalid(
                "crossover_fraction",
                self.crossover_fraction,
                "must be in [0, 1]",
            ));
        }
        if let Crossover::Blend { alpha } = self.crossover {
            if !alpha.is_finite() || alpha < 0.0 {
                return Err(TrunkError::invalid(
                    "crossover.alpha",
                    alpha,
                    "must be finite and >= 0",
                ));
            }
        }
        if self.tournament_size < 1 || self.tournament_size > self.population {
            return Err(TrunkError::invalid(
                "tournament_size",
                self.tournament_size,
                format!("must be in 1..={}", self.population),
            ));
        }
        if !self.mutation_scale.is_finite() || self.mutation_scale <= 0.0 {
            return Err(TrunkError::invalid(
                "mutation_scale",
                self.mutation_scale,
                "must be finite and > 0",
            ));
        }
        if !(0.0..=1.0).contains(&self.mutation_shrink) {
            return Err(TrunkError::invalid(
                "mutation_shrink",
                self.mutation_shrink,
                "must be in [0, 1]",
            ));
        }
        if let Some(g) = self.goal {
            if !(g.is_finite() && g >= 0.0) {
                return Err(TrunkError::invalid("goal", g, "must be finite and >= 0"));
            }
        }
        if let Some(t) = self.target_cost {
            if t.is_nan() {
                return Err(TrunkError::invalid("target_cost", t, "must not be NaN"));
            }
        }
        if let Some(rows) = &self.initial_population {
            if rows.len() > self.population {
                return Err(TrunkError::invalid(
                    "initial_population",
                    format!("{} rows", rows.len()),
                    format!("must have at most population = {} rows", self.population),
                ));
            }
        }
        Ok(())
    }

    /// Checks `initial_population` against the problem's bounds.
    pub(crate) fn validate_initial_population(&self, bounds: &Bounds) -> Result<()> {
        let Some(rows) = &self.initial_population else {
            return Ok(());
        };
        for (r, row) in rows.iter().enumerate() {
            if row.len() != bounds.dim() {
                return Err(TrunkError::invalid(
                    format!("initial_population[{r}]"),
                    format!("length {}", row.len()),
                    format!("must have length dim = {}", bounds.dim()),
                ));
            }
            for (i, &v) in row.iter().enumerate() {
                if !(v >= bounds.lower[i] && v <= bounds.upper[i]) {
                    return Err(TrunkError::invalid(
                        format!("initial_population[{r}][{i}]"),
                        v,
                        format!(
                            "must be finite and within the bounds [{}, {}]",
                            bounds.lower[i], bounds.upper[i]
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

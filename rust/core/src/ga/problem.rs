//! What the GA needs from a problem, and the checked box bounds it works in.

use crate::error::{Result, TrunkError};

/// A bounded minimisation problem. `Sync` because a generation is evaluated in parallel.
///
/// The GA calls `constraint_violation` first and calls `evaluate` only on points that are
/// feasible and inside the bounds, so a simulation is never spent on a point the feasibility
/// rules would reject anyway.
pub trait Problem: Sync {
    /// Number of decision variables (≥ 1).
    fn dim(&self) -> usize;
    /// Lower and upper bounds, each of length `dim()`; `lower[i] <= upper[i]` (equal fixes a
    /// variable). Read once per run.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// Cost to minimise. `None` (or a non-finite value) marks a failed evaluation, e.g. a
    /// solver error: it is counted and scored as infeasible, never aborts the run. Must not
    /// panic.
    fn evaluate(&self, x: &[f64]) -> Option<f64>;
    /// Cost and a violation of constraints that only the evaluation can measure (e.g. a
    /// simulated chain touching a gate), 0 when satisfied. A point with a positive violation
    /// is infeasible (ranked by it, not by its cost) but counts as evaluated, not failed.
    /// Default: [`Problem::evaluate`] with no such constraint.
    fn evaluate_with_violation(&self, x: &[f64]) -> Option<(f64, f64)> {
        self.evaluate(x).map(|c| (c, 0.0))
    }
    /// Evaluate a batch of points with [`Problem::evaluate_with_violation`], in order. Default:
    /// in parallel on rayon's pool. A problem may send the batch elsewhere (e.g. a cluster);
    /// it must return the same values as the default, so that results do not depend on where
    /// they were computed.
    fn evaluate_batch(&self, xs: &[&[f64]]) -> Vec<Option<(f64, f64)>> {
        use rayon::prelude::*;
        xs.par_iter()
            .map(|x| self.evaluate_with_violation(x))
            .collect()
    }
    /// The cost of `x` as the caller will report it, for the good-enough stop
    /// ([`super::GaSettings::goal`]): e.g. a screening problem re-simulates `x` with the
    /// accurate model. `None`: infeasible or failed. Default: [`Problem::evaluate_with_violation`]
    /// (feasible when its violation is 0).
    fn verified_cost(&self, x: &[f64]) -> Option<f64> {
        match self.evaluate_with_violation(x) {
            Some((c, v)) if c.is_finite() && v <= 0.0 => Some(c),
            _ => None,
        }
    }
    /// Total constraint violation, 0 when `x` is feasible. Values ≤ 0 count as feasible;
    /// NaN counts as the largest violation. Must be cheap: it is called for every individual.
    fn constraint_violation(&self, _x: &[f64]) -> f64 {
        0.0
    }
    /// Optionally move `x` to a feasible point nearby (e.g. mirror a torque out of a
    /// forbidden band). Applied to every individual before it is assessed, including the
    /// initial population. It should keep `x` in bounds; the GA clamps afterwards regardless,
    /// because bounds are hard.
    fn repair(&self, _x: &mut [f64]) {}
    /// Whether the caller asked to stop (e.g. Ctrl-C). Checked after every assessed
    /// generation; a generation assessed while it became true is discarded (its evaluations
    /// may have been cut short), except generation 0, which is all there is.
    fn cancelled(&self) -> bool {
        false
    }
}

/// Validated box bounds.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Bounds {
    /// Reads and checks the problem's bounds; errors name `bounds`, `bounds.lower[i]`, ...
    pub fn of<P: Problem + ?Sized>(problem: &P) -> Result<Self> {
        let dim = problem.dim();
        if dim == 0 {
            return Err(TrunkError::invalid(
                "bounds",
                0,
                "the problem has no variables",
            ));
        }
        let (lower, upper) = problem.bounds();
        for (name, v) in [("bounds.lower", &lower), ("bounds.upper", &upper)] {
            if v.len() != dim {
                return Err(TrunkError::invalid(
                    name,
                    format!("length {}", v.len()),
                    format!("must have length dim = {dim}"),
                ));
            }
            if let Some(i) = v.iter().position(|b| !b.is_finite()) {
                return Err(TrunkError::invalid(
                    format!("{name}[{i}]"),
                    v[i],
                    "must be finite",
                ));
            }
        }
        if let Some(i) = (0..dim).find(|&i| lower[i] > upper[i]) {
            return Err(TrunkError::invalid(
                format!("bounds[{i}]"),
                format!("[{}, {}]", lower[i], upper[i]),
                "lower bound exceeds upper bound (empty interval)",
            ));
        }
        Ok(Bounds { lower, upper })
    }

    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    pub fn width(&self, i: usize) -> f64 {
        self.upper[i] - self.lower[i]
    }
}

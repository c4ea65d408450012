//! Step-size control shared by the steppers (ESDIRK4/SDIRK4 in sdirk.rs, Radau IIA in radau.rs,
//! BDF in bdf.rs): the smallest step the time's floating-point resolution allows, the step clipped
//! at the bound, and the factors by which an error norm scales the step after a rejection and
//! after an acceptance. Each stepper keeps its own controller law (the elementary one after
//! rejections, Gustafsson's PI for the DIRKs, SciPy's predictive one for Radau) and its own
//! limits; this type holds the limits and the last accepted step's error, so that the formulas are
//! written once.

/// Limits of the step change and the history of the last accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    /// Smallest factor a rejection scales the step by.
    pub min_factor: f64,
    /// Largest factor an acceptance scales the step by.
    pub max_factor: f64,
    /// Step size and error norm of the last accepted step (None before the first, and after
    /// [`StepControl::forget`]).
    h_old: Option<f64>,
    err_old: Option<f64>,
}

/// Exponent of the PI controller's second factor (Gustafsson), and the cap of that factor.
const PI_EXPONENT: f64 = 0.08;
const PI_CAP: f64 = 2.0;
/// Error norms below this are treated as this in the PI controller (no division by zero).
const PI_FLOOR: f64 = 1e-10;

impl StepControl {
    /// A controller with the given limits and no history.
    pub fn new(min_factor: f64, max_factor: f64) -> Self {
        StepControl {
            min_factor,
            max_factor,
            h_old: None,
            err_old: None,
        }
    }

    /// The smallest step at time `t`, s: ten units of `t`'s floating-point resolution.
    pub fn min_step(t: f64) -> f64 {
        10.0 * (t.abs() * f64::EPSILON).max(1e-300)
    }

    /// The step from `t` of size at most `h` that does not pass `t_bound`: (t_new, its size, and
    /// whether the bound cut it).
    pub fn clip(t: f64, h: f64, t_bound: f64) -> (f64, f64, bool) {
        let cut = t + h > t_bound;
        let t_new = if cut { t_bound } else { t + h };
        (t_new, t_new - t, cut)
    }

    /// The safety factor of a step whose Newton iteration took `iterations` of at most
    /// `max_iterations` (SciPy's Radau and BDF): 0.9 after one, less after more.
    pub fn newton_safety(max_iterations: usize, iterations: usize) -> f64 {
        0.9 * (2 * max_iterations + 1) as f64 / (2 * max_iterations + iterations) as f64
    }

    /// The elementary controller's factor `err^(−1/order)`.
    pub fn elementary(err: f64, order: f64) -> f64 {
        err.powf(-1.0 / order)
    }

    /// Drop the history (the step was clamped to a limit: the last error says nothing about it).
    pub fn forget(&mut self) {
        (self.h_old, self.err_old) = (None, None);
    }

    /// The factor after an error rejection with error norm `err`: `safety · factor`, at least
    /// `min_factor`, and `min_factor` when `err` is not finite.
    pub fn rejected(&self, err: f64, safety: f64, factor: f64) -> f64 {
        if err.is_finite() {
            (safety * factor).max(self.min_factor)
        } else {
            self.min_factor
        }
    }

    /// `factor` capped at `max_factor`.
    pub fn limited(&self, factor: f64) -> f64 {
        self.max_factor.min(factor)
    }

    /// Gustafsson's PI controller for an accepted step with error norm `err` of a method whose
    /// embedded estimate has order `order` − 1: `safety · err^(−1/order) · (err_old / err)^0.08`
    /// (the second factor at most 2), within [`min_factor`, `max_factor`], and at most 1 after a
    /// rejection within the same step (`rejected`). Records `err`.
    pub fn accepted_pi(&mut self, err: f64, order: f64, safety: f64, rejected: bool) -> f64 {
        let mut fac = safety * Self::elementary(err.max(PI_FLOOR), order);
        if let Some(eo) = self.err_old {
            fac *= (eo.max(PI_FLOOR) / err.max(PI_FLOOR))
                .powf(PI_EXPONENT)
                .min(PI_CAP);
        }
        self.err_old = Some(err);
        fac.clamp(
            self.min_factor,
            if rejected { 1.0 } else { self.max_factor },
        )
    }

    /// SciPy's predictive factor for Radau IIA (order 5, error exponent 1/4) at step `h` with
    /// error norm `err`: `min(1, h/h_old · (err_old/err)^(1/4)) · err^(−1/4)`, `max_factor`
    /// when `err` is 0.
    pub fn predictive(&self, h: f64, err: f64) -> f64 {
        let multiplier = match (self.h_old, self.err_old) {
            (Some(ho), Some(eo)) if err != 0.0 => h / ho * (eo / err).powf(0.25),
            _ => 1.0,
        };
        if err == 0.0 {
            return self.max_factor;
        }
        multiplier.min(1.0) * err.powf(-0.25)
    }

    /// The predictive factor of an accepted step `h` with error norm `err` and safety `safety`,
    /// capped at `max_factor`; records `h_start` (the step proposed at its start) and `err`.
    pub fn accepted_predictive(&mut self, h_start: f64, h: f64, err: f64, safety: f64) -> f64 {
        let factor = self.limited(safety * self.predictive(h, err));
        (self.h_old, self.err_old) = (Some(h_start), Some(err));
        factor
    }
}

#[cfg(test)]
mod tests {
    use super::StepControl;

    #[test]
    fn rejections_are_floored_and_acceptances_capped() {
        let c = StepControl::new(0.2, 5.0);
        assert_eq!(c.rejected(f64::NAN, 0.9, 3.0), 0.2);
        assert_eq!(c.rejected(1e6, 0.9, StepControl::elementary(1e6, 4.0)), 0.2);
        let f = c.rejected(2.0, 0.9, StepControl::elementary(2.0, 4.0));
        assert!((f - 0.9 * 2f64.powf(-0.25)).abs() < 1e-15, "{f}");
        let mut c = c;
        assert_eq!(c.accepted_pi(1e-12, 4.0, 0.9, false), 5.0);
        assert_eq!(c.accepted_pi(1e-12, 4.0, 0.9, true), 1.0);
        let (t_new, h, cut) = StepControl::clip(1.0, 0.5, 1.2);
        assert!(cut && t_new == 1.2 && (h - 0.2).abs() < 1e-15);
    }

    #[test]
    fn the_predictive_factor_uses_the_last_step_only_until_forgotten() {
        let mut c = StepControl::new(0.2, 10.0);
        assert_eq!(c.predictive(1e-3, 0.0), 10.0);
        let first = c.predictive(1e-3, 0.5);
        assert_eq!(first, 0.5f64.powf(-0.25));
        c.accepted_predictive(1e-3, 1e-3, 0.1, 0.9);
        // The error grew from 0.1 to 0.5 at the same step: the multiplier shrinks the factor.
        assert!(c.predictive(1e-3, 0.5) < first);
        c.forget();
        assert_eq!(c.predictive(1e-3, 0.5), first);
    }
}

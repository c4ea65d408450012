//! The interface the event-driven simulation loop needs from an integrator, so that the SDIRK and
//! Radau IIA steppers can be swapped (and compared) without touching the loop.

use crate::integrator::system::{StepFailure, System};

/// Continuous output over the last accepted step.
pub trait DenseOutput {
    /// Start of the step, s.
    fn t_old(&self) -> f64;
    /// Whole state at `t` in [t_old, t_new].
    fn eval(&self, t: f64, out: &mut [f64]);
}

/// A one-step integrator with error control and dense output.
pub trait Stepper {
    type Dense: DenseOutput;
    /// Take one accepted step, never past `t_bound`.
    fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure>;
    /// Current time, s.
    fn t(&self) -> f64;
    /// Current state.
    fn y(&self) -> &[f64];
    /// Move the current state out (the stepper is discarded afterwards).
    fn take_y(&mut self) -> Vec<f64>;
    /// Dense output of the last step.
    fn dense(&self) -> Option<&Self::Dense>;
    /// Step size proposed for the next step, s.
    fn next_step(&self) -> f64;
}

impl DenseOutput for crate::integrator::sdirk::Hermite {
    fn t_old(&self) -> f64 {
        self.t_old
    }
    fn eval(&self, t: f64, out: &mut [f64]) {
        crate::integrator::sdirk::Hermite::eval(self, t, out)
    }
}

impl DenseOutput for crate::integrator::radau::Dense {
    fn t_old(&self) -> f64 {
        self.t_old
    }
    fn eval(&self, t: f64, out: &mut [f64]) {
        crate::integrator::radau::Dense::eval(self, t, out)
    }
}

/// Both steppers keep `t`, `y` and `dense` as public fields and have the same inherent methods.
macro_rules! impl_stepper {
    ($stepper:ty, $dense:ty) => {
        impl Stepper for $stepper {
            type Dense = $dense;
            fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure> {
                <$stepper>::step(self, sys, t_bound)
            }
            fn t(&self) -> f64 {
                self.t
            }
            fn y(&self) -> &[f64] {
                &self.y
            }
            fn take_y(&mut self) -> Vec<f64> {
                std::mem::take(&mut self.y)
            }
            fn dense(&self) -> Option<&Self::Dense> {
                self.dense.as_ref()
            }
            fn next_step(&self) -> f64 {
                <$stepper>::next_step(self)
            }
        }
    };
}

impl_stepper!(
    crate::integrator::sdirk::Sdirk,
    crate::integrator::sdirk::Hermite
);
impl_stepper!(
    crate::integrator::radau::Radau,
    crate::integrator::radau::Dense
);
impl_stepper!(
    crate::integrator::bdf::Bdf,
    crate::integrator::bdf::BdfDense
);

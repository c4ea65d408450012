//! The interface the event-driven simulation loop needs from an integrator, so that the SDIRK,
//! Radau IIA and BDF steppers can be swapped (and compared) without touching the loop. Each
//! stepper's file implements it for its own types.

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

/// `Stepper` for a stepper type that keeps `t`, `y` and `dense` as public fields and has inherent
/// `step` and `next_step` methods, and `DenseOutput` for its dense type, which keeps `t_old` as a
/// field and has an inherent `eval` (each stepper's file invokes it for its own types, so that
/// this file uses none of them).
macro_rules! impl_stepper {
    ($stepper:ty, $dense:ty) => {
        impl $crate::integrator::stepper::DenseOutput for $dense {
            fn t_old(&self) -> f64 {
                self.t_old
            }
            fn eval(&self, t: f64, out: &mut [f64]) {
                <$dense>::eval(self, t, out)
            }
        }
        impl $crate::integrator::stepper::Stepper for $stepper {
            type Dense = $dense;
            fn step(
                &mut self,
                sys: &mut $crate::integrator::system::System,
                t_bound: f64,
            ) -> Result<(), $crate::integrator::system::StepFailure> {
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
pub(crate) use impl_stepper;

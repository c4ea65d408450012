//! `[sim] method = "auto"`: a stepper per phase. Between contact events the motion is smooth and
//! the Rosenbrock-W method (rosw.rs) takes four linearly implicit stages per step; with contacts
//! active the L-stable ESDIRK4 (sdirk.rs) with its Newton iteration keeps the frozen-regime
//! contact law under control (the contact normal turns with the iterate, docs/integrator.md).
//! The simulation loop builds a new stepper at every restart (onset, release, regime switch,
//! torque breakpoint), so the choice is made there, from the segment's active set.

use super::rosw::RosW;
use super::system::{StepFailure, System};
use crate::sdirk::{esdirk4, Hermite, Sdirk};
use crate::stepper::Stepper;

/// The stepper of one segment.
pub enum ByPhase {
    /// No active contact: ROS34PW2.
    Smooth(RosW),
    /// At least one active contact: ESDIRK4.
    Contact(Sdirk),
}

impl ByPhase {
    /// Whether a segment with this system is integrated by the Rosenbrock-W method.
    pub fn smooth(sys: &System) -> bool {
        sys.active.is_empty()
    }

    /// Start at (t0, y0), as the steppers' `new`.
    pub fn new(
        sys: &mut System,
        t0: f64,
        y0: Vec<f64>,
        rtol: f64,
        atol: Vec<f64>,
        max_step: f64,
        h0: f64,
    ) -> ByPhase {
        if ByPhase::smooth(sys) {
            ByPhase::Smooth(RosW::new(sys, t0, y0, rtol, atol, max_step, h0))
        } else {
            ByPhase::Contact(
                Sdirk::new(sys, t0, y0, rtol, atol, max_step, h0).with_tableau(esdirk4()),
            )
        }
    }
}

impl Stepper for ByPhase {
    type Dense = Hermite;
    fn step(&mut self, sys: &mut System, t_bound: f64) -> Result<(), StepFailure> {
        match self {
            ByPhase::Smooth(s) => s.step(sys, t_bound),
            ByPhase::Contact(s) => s.step(sys, t_bound),
        }
    }
    fn t(&self) -> f64 {
        match self {
            ByPhase::Smooth(s) => s.t,
            ByPhase::Contact(s) => s.t,
        }
    }
    fn y(&self) -> &[f64] {
        match self {
            ByPhase::Smooth(s) => &s.y,
            ByPhase::Contact(s) => &s.y,
        }
    }
    fn take_y(&mut self) -> Vec<f64> {
        match self {
            ByPhase::Smooth(s) => std::mem::take(&mut s.y),
            ByPhase::Contact(s) => std::mem::take(&mut s.y),
        }
    }
    fn dense(&self) -> Option<&Hermite> {
        match self {
            ByPhase::Smooth(s) => s.dense.as_ref(),
            ByPhase::Contact(s) => s.dense.as_ref(),
        }
    }
    fn next_step(&self) -> f64 {
        match self {
            ByPhase::Smooth(s) => s.next_step(),
            ByPhase::Contact(s) => s.next_step(),
        }
    }
}

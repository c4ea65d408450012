//! Time integration of the chain: the implicit steppers (ESDIRK4, SDIRK4, Radau IIA, BDF and
//! the per-phase choice between BDF and ESDIRK4), the structured O(N)
//! Newton solve they share, and the event-driven simulation loop that locates contact onsets,
//! releases and regime switches on the dense output.

pub mod bdf;
pub mod graze;
pub mod newton;
pub mod phases;
pub mod radau;
pub mod rigid_events;
pub mod sdirk;
pub mod simulate;
pub mod step_control;
pub mod stepper;
pub mod sweep_bound;
pub mod system;
#[cfg(test)]
pub(crate) mod test_chain;

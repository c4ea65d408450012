//! Time integration of the chain: the implicit steppers (ESDIRK4, SDIRK4, Radau IIA, the
//! Rosenbrock-W ROS34PW2 and the per-phase choice between ROS34PW2 and ESDIRK4), the structured O(N)
//! Newton solve they share, and the event-driven simulation loop that locates contact onsets,
//! releases and regime switches on the dense output.

pub mod graze;
pub mod newton;
pub mod phases;
pub mod radau;
pub mod rigid_events;
pub mod rosw;
pub mod sdirk;
pub mod simulate;
pub mod stepper;
pub mod sweep_bound;
pub mod system;

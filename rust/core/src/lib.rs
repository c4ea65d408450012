//! trunkrs-core: simulation and planning of flexible, underactuated multilink ("elephant-trunk")
//! manipulators among circular obstacles. Pure Rust; the Python bindings and the `trunk-plan` binary
//! are thin layers over this crate.
//!
//! Conventions (docs/model.md): absolute link angles from +x, CCW positive; base joint at the
//! origin; SI units everywhere.

// Index loops mirror the equations (several arrays indexed by the same link or state index).
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod ga;

pub use error::{Result, TrunkError};
pub mod batch;
pub mod dynamics;
pub mod integrator;
pub mod params;
pub mod plan;
pub mod scalar;
pub mod scenario;
pub mod stats;
pub mod trajectory;

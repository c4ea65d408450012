//! trunkrs-core: simulation and planning of flexible, underactuated multilink ("elephant-trunk")
//! manipulators among circular obstacles. Pure Rust; the Python bindings and the `trunk-plan` binary
//! are thin layers over this crate.
//!
//! Conventions (design notes §1): absolute link angles from +x, CCW positive; base joint at the
//! origin; SI units everywhere.

// Index loops mirror the equations (several arrays indexed by the same link or state index).
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod ga;
pub mod geometry;

pub use error::{Result, TrunkError};
pub mod aba;
pub mod batch;
pub mod contact;
pub mod model;
pub mod newton;
pub mod params;
pub mod plan;
pub mod radau;
pub mod scalar;
pub mod scenario;
pub mod sdirk;
pub mod simulate;
pub mod stepper;
pub mod trajectory;

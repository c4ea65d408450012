//! Resource caps, checked before anything is allocated or simulated. Each cap names the setting
//! that exceeds it; the ones marked *raisable* take an explicit per-run override (a CLI flag or
//! a keyword argument), the others are hard limits of the implementation. docs/limits.md lists
//! them with their reasons.

use crate::error::{Result, TrunkError};

/// Most links a chain may have (hard). The implicit integrator factorises dense 2N × 2N
/// matrices, so time grows like N³ and memory like N²; 1000 links already take minutes per
/// simulated second.
pub const MAX_LINKS: usize = 1000;

/// Most output samples of one simulation, `duration / output_dt` (hard).
pub const MAX_OUTPUT_SAMPLES: f64 = 1e7;

/// Most stored numbers of one trajectory, samples × (2N + 3) (hard; 8 bytes each, so 0.8 GB).
pub const MAX_OUTPUT_VALUES: f64 = 1e8;

/// Default cap on the simulations one GA run may need, population × (generations + 1)
/// (*raisable*: `max_evaluations`). The paper's 50 × 501 is 25 050.
pub const DEFAULT_MAX_EVALUATIONS: usize = 250_000;

/// Default cap on the grid points of a cost map, angles × torques (*raisable*: `max_points`).
/// The paper's 41 × 41 is 1681.
pub const DEFAULT_MAX_GRID_POINTS: usize = 10_000;

/// Most simulations in one batch call (*raisable* in the same way as the grid cap, which it
/// equals by default).
pub const DEFAULT_MAX_BATCH: usize = DEFAULT_MAX_GRID_POINTS;

/// Check that `count` items fit under `cap`; the error names `key`, the count and how to raise
/// the cap (`raise` is e.g. "--max-points / max_points=").
pub fn check_cap(key: &str, count: Option<usize>, cap: usize, raise: &str) -> Result<()> {
    match count {
        Some(c) if c <= cap => Ok(()),
        Some(c) => Err(TrunkError::invalid(
            key,
            c,
            format!("exceeds the cap of {cap}; raise it explicitly with {raise} if you mean it"),
        )),
        None => Err(TrunkError::invalid(
            key,
            "more than usize::MAX",
            format!("exceeds the cap of {cap}"),
        )),
    }
}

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

/// Largest text input read (a scenario file), bytes (hard: 64 MiB). A scenario is a few
/// kilobytes; the cap stops an endless input such as `/dev/zero` before memory runs out.
pub const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// Most worker threads of one call (hard). More threads than this are never faster on the
/// machines trunkrs targets, and each costs a stack and start-up time (10 000 took minutes).
pub const MAX_THREADS: usize = 256;

/// Check a thread count: `None` (all cores) or 1..=[`MAX_THREADS`]; the error names `key`.
pub fn check_threads(key: &str, threads: Option<usize>) -> Result<()> {
    match threads {
        None => Ok(()),
        Some(0) => Err(TrunkError::invalid(key, 0, "must be >= 1")),
        Some(k) if k > MAX_THREADS => Err(TrunkError::invalid(
            key,
            k,
            format!("exceeds the cap of {MAX_THREADS} threads (docs/limits.md)"),
        )),
        Some(_) => Ok(()),
    }
}

/// Read a UTF-8 text file of at most [`MAX_INPUT_BYTES`]; a missing, oversized, endless or
/// non-UTF-8 input is an [`TrunkError::Io`] naming the path.
pub fn read_text_input(path: &std::path::Path) -> Result<String> {
    use std::io::Read;
    let name = path.display().to_string();
    let io = |message: String| TrunkError::Io {
        path: name.clone(),
        message,
    };
    if path.is_dir() {
        return Err(io("is a directory, not a file".into()));
    }
    let file = std::fs::File::open(path).map_err(|e| io(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(io(format!(
            "larger than the input cap of {MAX_INPUT_BYTES} bytes (docs/limits.md)"
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        io(format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

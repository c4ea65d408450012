//! One error type for the whole core. Every variant names what went wrong and where, so the Python
//! layer can map it to a typed exception without parsing strings.

use thiserror::Error;

/// Errors raised by the trunkrs core.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrunkError {
    /// A user-supplied value is invalid. `key` is the scenario key / argument name (dotted path).
    #[error("invalid value for `{key}`: {value} ({reason})")]
    InvalidInput {
        key: String,
        value: String,
        reason: String,
    },
    /// The scenario text could not be parsed (syntax, unknown key, wrong type).
    #[error("cannot parse scenario {source_name}: {message}")]
    Parse {
        source_name: String,
        message: String,
    },
    /// File could not be read or written.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// The integrator used up its step budget before reaching the end time.
    #[error("solver step budget of {max_steps} steps exhausted at t = {t:.6e} s")]
    StepBudget { max_steps: usize, t: f64 },
    /// The step size collapsed below what floating point can represent at this time.
    #[error("solver step size underflow at t = {t:.6e} s (h = {h:.3e} s)")]
    StepSizeUnderflow { t: f64, h: f64 },
    /// The state became non-finite or left the physically plausible range.
    #[error("simulation diverged at t = {t:.6e} s: {what}")]
    Diverged { t: f64, what: String },
    /// A contact switched on and off too often in too short a time (Zeno-like chattering).
    #[error(
        "contact chattering at t = {t:.6e} s: link {link}, obstacle {obstacle} changed state \
         {events} times within {window:.1e} s (with friction = inf the contact law is ill-posed; \
         use a finite friction coefficient)"
    )]
    Chattering {
        t: f64,
        link: usize,
        obstacle: usize,
        events: usize,
        window: f64,
    },
    /// A long computation was interrupted by the caller (e.g. Ctrl-C).
    #[error("interrupted by the caller")]
    Interrupted,
}

impl TrunkError {
    /// Shorthand for [`TrunkError::InvalidInput`].
    pub fn invalid(
        key: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        TrunkError::InvalidInput {
            key: key.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Result alias used throughout the core.
pub type Result<T> = std::result::Result<T, TrunkError>;

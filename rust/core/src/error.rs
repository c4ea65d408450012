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
    #[error(
        "solver step size underflow at t = {t:.6e} s (h = {h:.3e} s): the error test cannot be \
         met at any representable step, so the problem is too stiff or ill-posed for these \
         settings; try a looser sim.rtol/sim.atol, a larger contact.damping, or fewer links"
    )]
    StepSizeUnderflow { t: f64, h: f64 },
    /// The state became non-finite or left the physically plausible range.
    #[error("simulation diverged at t = {t:.6e} s: {what}")]
    Diverged { t: f64, what: String },
    /// A contact switched on and off too often in too short a time (Zeno-like chattering), as
    /// the integrator reports it (it does not know the friction coefficient).
    #[error(
        "contact chattering at t = {t:.6e} s: link {link}, obstacle {obstacle} changed state \
         {events} times within {window:.1e} s"
    )]
    Chattering {
        t: f64,
        link: usize,
        obstacle: usize,
        events: usize,
        window: f64,
    },
    /// [`TrunkError::Chattering`] with the friction coefficient of the run, so that the message
    /// names the likely cause (see [`TrunkError::with_friction`]).
    #[error(
        "contact chattering at t = {t:.6e} s: link {link}, obstacle {obstacle} changed state \
         {events} times within {window:.1e} s ({})",
        chattering_cause(*friction)
    )]
    ContactChattering {
        t: f64,
        link: usize,
        obstacle: usize,
        events: usize,
        window: f64,
        /// contact.friction of the run (inf = uncapped).
        friction: f64,
    },
    /// A long computation was interrupted by the caller (e.g. Ctrl-C).
    #[error("interrupted by the caller")]
    Interrupted,
}

/// Why a contact chatters, given the friction coefficient.
fn chattering_cause(friction: f64) -> String {
    if friction.is_infinite() {
        "with contact.friction = inf the contact law is ill-posed at a sliding contact; use a \
         finite friction coefficient"
            .to_owned()
    } else {
        format!(
            "contact.friction = {friction}: the contact makes and breaks faster than the solver \
             can resolve; try a larger contact.damping, a smaller sim.max_step or a smaller \
             torque"
        )
    }
}

impl TrunkError {
    /// A [`TrunkError::Chattering`] turned into [`TrunkError::ContactChattering`] carrying
    /// `friction`; any other error is returned unchanged.
    pub fn with_friction(self, friction: f64) -> Self {
        match self {
            TrunkError::Chattering {
                t,
                link,
                obstacle,
                events,
                window,
            } => TrunkError::ContactChattering {
                t,
                link,
                obstacle,
                events,
                window,
                friction,
            },
            other => other,
        }
    }

    /// The same error with `(batch item {index})` added to its reason, for per-item errors.
    pub fn at_item(self, index: usize) -> Self {
        match self {
            TrunkError::InvalidInput { key, value, reason } => TrunkError::InvalidInput {
                key,
                value,
                reason: format!("{reason}; batch item {index}"),
            },
            other => other,
        }
    }

    /// Whether the error is the caller's input (exit status 2), not a solver failure.
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            TrunkError::InvalidInput { .. } | TrunkError::Parse { .. } | TrunkError::Io { .. }
        )
    }

    /// Shorthand for [`TrunkError::InvalidInput`].
    pub fn invalid(
        key: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        TrunkError::InvalidInput {
            key: key.into(),
            value: compact_number(value.to_string()),
            reason: reason.into(),
        }
    }
}

/// A number that `Display` spelt out in full (`1e300` is 301 digits in Rust) in the shortest
/// exact exponent form; any other text is returned as it is.
fn compact_number(text: String) -> String {
    let digits = text.trim_start_matches('-').len();
    match text.parse::<f64>() {
        Ok(v) if digits > 21 && v.is_finite() => format!("{v:e}"),
        _ => text,
    }
}

/// Result alias used throughout the core.
pub type Result<T> = std::result::Result<T, TrunkError>;

//! The exit-status table shared with the `trunkrs` Python CLI (docs/cli.md):
//!
//! | status | meaning |
//! |-------:|---------|
//! | 0 | success |
//! | 1 | internal error (a bug: please report it) |
//! | 2 | invalid input: bad argument, scenario, or output path (nothing was run) |
//! | 3 | solver failure: the simulation could not be completed |
//! | 4 | hardware failure (drive fault, time-out; `trunkrs drive` only) |
//! | 130 | interrupted (Ctrl-C / SIGINT or SIGTERM); `plan` still prints the best so far |

use trunkrs_core::TrunkError;

pub const OK: u8 = 0;
pub const INTERNAL: u8 = 1;
pub const INVALID_INPUT: u8 = 2;
pub const SOLVER_FAILURE: u8 = 3;
pub const INTERRUPTED: u8 = 130;

/// A failure with its exit status.
#[derive(Debug)]
pub struct Failure {
    pub message: String,
    pub code: u8,
}

impl Failure {
    /// An invalid-input failure (status 2).
    pub fn input(message: String) -> Self {
        Failure {
            message,
            code: INVALID_INPUT,
        }
    }

    /// An internal error (status 1).
    pub fn internal(message: String) -> Self {
        Failure {
            message,
            code: INTERNAL,
        }
    }
}

impl From<TrunkError> for Failure {
    fn from(e: TrunkError) -> Self {
        let code = if matches!(e, TrunkError::Interrupted) {
            INTERRUPTED
        } else if e.is_input_error() {
            INVALID_INPUT
        } else {
            SOLVER_FAILURE
        };
        Failure {
            message: e.to_string(),
            code,
        }
    }
}

//! Map core errors onto the Python exception hierarchy of `trunkrs.errors`.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use trunkrs_core::TrunkError;

fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("trunkrs.errors")?.getattr(name)
}

/// Convert a core error to the matching `trunkrs.errors` exception.
pub fn to_py_err(err: TrunkError) -> PyErr {
    Python::attach(|py| {
        let name = match &err {
            TrunkError::InvalidInput { .. } | TrunkError::Parse { .. } => "ScenarioError",
            TrunkError::Io { .. } => "ScenarioError",
            TrunkError::Chattering { .. } | TrunkError::ContactChattering { .. } => {
                "ChatteringError"
            }
            TrunkError::StepBudget { .. }
            | TrunkError::StepSizeUnderflow { .. }
            | TrunkError::Diverged { .. } => "SolverError",
            TrunkError::Interrupted => "InterruptedRun",
        };
        match class(py, name) {
            Ok(cls) => match cls.call1((err.to_string(),)) {
                Ok(inst) => PyErr::from_value(inst),
                Err(e) => e,
            },
            Err(_) => PyRuntimeError::new_err(err.to_string()),
        }
    })
}

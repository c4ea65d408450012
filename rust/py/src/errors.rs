//! Map core errors onto the Python exception hierarchy of `trunkrs.errors`.
//!
//! One enum, [`Error`], carries every error on its way to Python; its `From` impls are the only
//! conversion (as pyca/cryptography's `CryptographyError`). Which class an error becomes depends
//! on its variant and where it arose, never on its text: a [`TrunkError`] from the planner's own
//! checks (its settings, arguments, target and obstacles) is an [`Error::Plan`] and invalid input
//! there is a `PlanError`; everywhere else invalid input is a `ScenarioError`.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use trunkrs_core::TrunkError;

/// The exception classes of `trunkrs.errors` that core errors become.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorClass {
    /// `ScenarioError`: an invalid scenario file or argument.
    Scenario,
    /// `PlanError`: invalid planner settings or arguments.
    Plan,
    /// `SolverError`: the integrator could not finish.
    Solver,
    /// `ChatteringError`: a contact switched too often.
    Chattering,
    /// `InterruptedRun`: the caller interrupted the run.
    Interrupted,
}

impl ErrorClass {
    /// The class name in `trunkrs.errors`.
    pub fn name(self) -> &'static str {
        match self {
            ErrorClass::Scenario => "ScenarioError",
            ErrorClass::Plan => "PlanError",
            ErrorClass::Solver => "SolverError",
            ErrorClass::Chattering => "ChatteringError",
            ErrorClass::Interrupted => "InterruptedRun",
        }
    }

    /// The class of a core error outside the planner.
    fn of(err: &TrunkError) -> ErrorClass {
        match err {
            TrunkError::InvalidInput { .. } | TrunkError::Parse { .. } | TrunkError::Io { .. } => {
                ErrorClass::Scenario
            }
            TrunkError::Chattering { .. } | TrunkError::ContactChattering { .. } => {
                ErrorClass::Chattering
            }
            TrunkError::StepBudget { .. }
            | TrunkError::StepSizeUnderflow { .. }
            | TrunkError::Diverged { .. } => ErrorClass::Solver,
            TrunkError::Interrupted => ErrorClass::Interrupted,
        }
    }
}

/// An error of the bindings.
#[derive(Debug)]
pub enum Error {
    /// A core error outside the planner.
    Core(TrunkError),
    /// A core error of the planner's own checks; invalid input becomes `PlanError`.
    Plan(TrunkError),
    /// A Python exception, passed through unchanged.
    Py(PyErr),
}

impl Error {
    /// The `trunkrs.errors` class of a core error (`None` for a Python exception).
    pub fn class(&self) -> Option<ErrorClass> {
        match self {
            Error::Core(e) => Some(ErrorClass::of(e)),
            Error::Plan(TrunkError::InvalidInput { .. }) => Some(ErrorClass::Plan),
            Error::Plan(e) => Some(ErrorClass::of(e)),
            Error::Py(_) => None,
        }
    }
}

impl From<TrunkError> for Error {
    fn from(e: TrunkError) -> Self {
        Error::Core(e)
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Py(e)
    }
}

impl From<Error> for PyErr {
    fn from(err: Error) -> PyErr {
        let class = err.class();
        let core = match err {
            Error::Py(e) => return e,
            Error::Core(e) | Error::Plan(e) => e,
        };
        let name = class.map_or("ScenarioError", ErrorClass::name);
        Python::attach(|py| {
            let cls = match py.import("trunkrs.errors").and_then(|m| m.getattr(name)) {
                Ok(cls) => cls,
                Err(_) => return PyRuntimeError::new_err(core.to_string()),
            };
            match cls.call1((core.to_string(),)) {
                Ok(inst) => PyErr::from_value(inst),
                Err(e) => e,
            }
        })
    }
}

/// Convert a core error outside the planner to the matching `trunkrs.errors` exception.
pub fn to_py_err(err: TrunkError) -> PyErr {
    Error::Core(err).into()
}

/// Convert an error of the planner's own checks (see [`Error::Plan`]).
pub fn plan_err(err: TrunkError) -> PyErr {
    Error::Plan(err).into()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn invalid() -> TrunkError {
        TrunkError::invalid("plan.population", 1, "must be >= 2")
    }

    #[test]
    fn invalid_input_is_a_plan_error_only_from_the_planner() {
        assert_eq!(Error::Plan(invalid()).class(), Some(ErrorClass::Plan));
        assert_eq!(Error::from(invalid()).class(), Some(ErrorClass::Scenario));
        // The same key outside the planner (a bad [plan] table in a file) is the scenario's.
        assert_eq!(Error::Core(invalid()).class(), Some(ErrorClass::Scenario));
    }

    #[test]
    fn other_core_errors_keep_their_class_inside_the_planner() {
        let budget = TrunkError::StepBudget {
            max_steps: 10,
            t: 0.5,
        };
        let chatter = TrunkError::Chattering {
            t: 0.1,
            link: 1,
            obstacle: 0,
            events: 50,
            window: 1e-3,
        };
        let parse = TrunkError::Parse {
            source_name: "a.toml".into(),
            message: "bad".into(),
        };
        for wrap in [Error::Core as fn(TrunkError) -> Error, Error::Plan] {
            assert_eq!(wrap(budget.clone()).class(), Some(ErrorClass::Solver));
            assert_eq!(wrap(chatter.clone()).class(), Some(ErrorClass::Chattering));
            assert_eq!(
                wrap(chatter.clone().with_friction(0.5)).class(),
                Some(ErrorClass::Chattering)
            );
            assert_eq!(wrap(parse.clone()).class(), Some(ErrorClass::Scenario));
            assert_eq!(
                wrap(TrunkError::Interrupted).class(),
                Some(ErrorClass::Interrupted)
            );
        }
    }

    #[test]
    fn class_names_are_those_of_trunkrs_errors() {
        let names: Vec<&str> = [
            ErrorClass::Scenario,
            ErrorClass::Plan,
            ErrorClass::Solver,
            ErrorClass::Chattering,
            ErrorClass::Interrupted,
        ]
        .into_iter()
        .map(ErrorClass::name)
        .collect();
        let source = include_str!("../../../python/trunkrs/errors.py");
        for n in names {
            assert!(source.contains(&format!("class {n}(")), "{n} missing");
        }
    }
}

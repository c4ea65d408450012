//! Planner bindings (filled in with the planner).

use pyo3::prelude::*;

/// Register the planner functions on the module.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}

//! The scenario as a Python object: parsed and validated in Rust, edited through `replace`.

use crate::{obstacles_from_array, to_py_err};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use trunkrs_core::params::{Start, Torque};
use trunkrs_core::scenario::Scenario;

/// A validated simulation scenario (see the design notes §2 for the TOML schema).
#[pyclass(module = "trunkrs._core", name = "Scenario", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    pub inner: Scenario,
}

#[pymethods]
impl PyScenario {
    /// Parse and validate TOML text; `source_name` appears in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, source_name="<string>"))]
    fn from_toml(text: &str, source_name: &str) -> PyResult<Self> {
        Scenario::from_toml_str(text, source_name)
            .map(|inner| PyScenario { inner })
            .map_err(to_py_err)
    }

    /// Read, parse and validate a scenario file.
    #[staticmethod]
    fn from_path(path: std::path::PathBuf) -> PyResult<Self> {
        Scenario::from_path(&path)
            .map(|inner| PyScenario { inner })
            .map_err(to_py_err)
    }

    /// Canonical TOML text of the scenario (re-parsable).
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The whole scenario as JSON text (infinite friction appears as null).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    /// A validated copy with some values replaced: constant `torque` (N·m), straight start `angle`
    /// (rad), `obstacles` ((K, 3) array of x, y, radius in m), `duration` and `output_dt` (s),
    /// solver `rtol`/`atol`.
    #[pyo3(signature = (*, torque=None, angle=None, obstacles=None, duration=None, output_dt=None, rtol=None, atol=None))]
    #[allow(clippy::too_many_arguments)]
    fn replace(
        &self,
        torque: Option<f64>,
        angle: Option<f64>,
        obstacles: Option<PyReadonlyArray2<f64>>,
        duration: Option<f64>,
        output_dt: Option<f64>,
        rtol: Option<f64>,
        atol: Option<f64>,
    ) -> PyResult<Self> {
        let mut s = self.inner.clone();
        if let Some(t) = torque {
            s.torque = Torque::Constant(t);
        }
        if let Some(a) = angle {
            s.start = Start::straight(s.n(), a);
        }
        if let Some(o) = obstacles {
            s.obstacles = obstacles_from_array(&o)?;
        }
        if let Some(d) = duration {
            s.sim.duration = d;
        }
        if let Some(d) = output_dt {
            s.sim.output_dt = d;
        }
        if let Some(r) = rtol {
            s.sim.solver.rtol = r;
        }
        if let Some(a) = atol {
            s.sim.solver.atol = a;
        }
        s.validate().map_err(to_py_err)?;
        Ok(PyScenario { inner: s })
    }

    /// Number of links N.
    #[getter]
    fn n_links(&self) -> usize {
        self.inner.n()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(n_links={}, obstacles={}, duration={} s)",
            self.inner.n(),
            self.inner.obstacles.len(),
            self.inner.sim.duration
        )
    }
}

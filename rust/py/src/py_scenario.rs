//! The scenario as a Python object: parsed and validated in Rust, edited through `replace`, read
//! through accessors (numpy arrays and plain dicts; never re-parse `to_json()`).

use crate::py_toml::{self, split_key, SECTIONS};
use crate::{obstacles_from_array, to_py_err};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;
use trunkrs_core::batch::Variant;
use trunkrs_core::params::Torque;
use trunkrs_core::scenario::{contact_model_named, Scenario, TargetOverrides};
use trunkrs_core::TrunkError;

/// A value as the Python object of its JSON form (dicts, lists, floats; inf friction is None).
fn py_value<'py, T: Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A validated simulation scenario (docs/scenario.md gives the TOML schema).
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

    /// The scenario as the dict of its TOML document, every default written out (the tables
    /// `chain`, `start`, `torque`, `contact`, `obstacle` (a list), `sim`, `target`, `plan`);
    /// `Scenario.from_dict` takes it back.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_toml::to_py(py, &document(&self.inner)?)
    }

    /// Validate a dict laid out as a scenario file (docs/scenario.md) through the same reader as
    /// a file: a bad key or value is a `ScenarioError` naming it.
    #[staticmethod]
    #[pyo3(signature = (doc, source_name="<dict>"))]
    fn from_dict(doc: &Bound<'_, PyAny>, source_name: &str) -> PyResult<Self> {
        if !doc.is_instance_of::<PyDict>() {
            return Err(to_py_err(TrunkError::invalid(
                "doc",
                doc.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default(),
                "must be a dict laid out as a scenario file",
            )));
        }
        let value = py_toml::from_py(doc, "").map_err(to_py_err)?;
        from_document(value, source_name).map(|inner| PyScenario { inner })
    }

    /// The whole scenario as JSON text (infinite friction appears as null).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    /// A validated copy with some values replaced: constant `torque` (N·m), straight start `angle`
    /// (rad), `obstacles` ((K, 3) array of x, y, radius in m), `duration` and `output_dt` (s),
    /// solver `rtol`/`atol`; `[target]` keys `target` ((x, y) m), `velocity` and `orientation`
    /// (directions), `window` ((t0, t1) s) and `direction_weight` (m); `contact_model`
    /// ("penalty" or "rigid"). Any other key of the file's tables as `SECTION_KEY=value` (or
    /// `**{"SECTION.KEY": value}`), e.g. `contact_friction=1.0`, `chain_links=12`,
    /// `plan_population=80`; `None` removes that key (its default applies). The file's tables are
    /// applied first, then the keywords above; the result is validated as a file is.
    #[pyo3(signature = (*, torque=None, angle=None, obstacles=None, duration=None, output_dt=None, rtol=None, atol=None, target=None, velocity=None, orientation=None, window=None, direction_weight=None, contact_model=None, **keys))]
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
        target: Option<[f64; 2]>,
        velocity: Option<[f64; 2]>,
        orientation: Option<[f64; 2]>,
        window: Option<[f64; 2]>,
        direction_weight: Option<f64>,
        contact_model: Option<String>,
        keys: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let variant = Variant {
            torque,
            angle,
            obstacles: obstacles.as_ref().map(obstacles_from_array).transpose()?,
        };
        let mut s = match keys {
            Some(k) if !k.is_empty() => with_keys(&self.inner, k)?,
            _ => self.inner.clone(),
        };
        if let Some(m) = contact_model {
            // The rule of `contact.model`, shared with `plan_contact_model=`.
            s.contact.model = contact_model_named("contact_model", &m).map_err(to_py_err)?;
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
        // The one validation path shared with simulate, simulate_batch and the CLIs.
        let o = TargetOverrides {
            position: target,
            velocity,
            orientation,
            window,
            direction_weight,
        };
        let s = s.with_target(&o).map_err(to_py_err)?;
        let inner = variant.apply(&s).map_err(to_py_err)?;
        Ok(PyScenario { inner })
    }

    /// Number of links N.
    #[getter]
    fn n_links(&self) -> usize {
        self.inner.n()
    }

    /// Link lengths L_i, m, shape (N,).
    #[getter]
    fn link_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.chain.lengths)
    }

    /// Link masses m_i, kg, shape (N,).
    #[getter]
    fn link_masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.chain.masses)
    }

    /// Link thickness added to every obstacle radius for contact, m.
    #[getter]
    fn thickness(&self) -> f64 {
        self.inner.chain.thickness
    }

    /// The whole chain table as a dict (lengths, masses, com_fractions, inertias, damping,
    /// stiffness, rest_angles, thickness; SI units).
    #[getter]
    fn chain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_value(py, &self.inner.chain)
    }

    /// Obstacles as a (K, 3) array of x, y, radius in m.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .inner
            .obstacles
            .iter()
            .flat_map(|o| [o.x, o.y, o.radius])
            .collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.obstacles.len(), 3])
    }

    /// Planner role of each obstacle: a list of dicts `{movable, avoid}` (file order).
    #[getter]
    fn obstacle_roles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let roles: Vec<_> = (0..self.inner.obstacles.len())
            .map(|i| self.inner.role(i))
            .collect();
        py_value(py, &roles)
    }

    /// The base torque: `{"kind": "constant", "value": N·m}` or
    /// `{"kind": "piecewise", "times": [s], "values": [N·m]}`.
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = pyo3::types::PyDict::new(py);
        match &self.inner.torque {
            Torque::Constant(v) => {
                d.set_item("kind", "constant")?;
                d.set_item("value", *v)?;
            }
            Torque::Piecewise { times, values } => {
                d.set_item("kind", "piecewise")?;
                d.set_item("times", times.clone())?;
                d.set_item("values", values.clone())?;
            }
        }
        Ok(d.into_any())
    }

    /// Start absolute link angles, rad, shape (N,).
    #[getter]
    fn start_angles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.start.angles)
    }

    /// Start angular rates, rad/s, shape (N,).
    #[getter]
    fn start_rates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.start.rates)
    }

    /// Simulation settings: duration, output_dt (s), gravity (m/s²) and solver (method, rtol,
    /// atol, max_step, max_steps).
    #[getter]
    fn sim<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_value(py, &self.inner.sim)
    }

    /// The contact law: stiffness (N/m), damping (N·s/m), friction (None = inf).
    #[getter]
    fn contact<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_value(py, &self.inner.contact)
    }

    /// The planner target (x, y in m; velocity, orientation, window) or None.
    #[getter]
    fn target<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_value(py, &self.inner.target)
    }

    /// The `[plan]` settings as a dict.
    #[getter]
    fn plan<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_value(py, &self.inner.plan)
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

/// The TOML document of a scenario (the core's writer, read back as a value).
fn document(s: &Scenario) -> PyResult<toml::Value> {
    toml::from_str(&s.to_toml_string()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Validate a TOML document through the file reader (text, so errors name the key).
fn from_document(value: toml::Value, source_name: &str) -> PyResult<Scenario> {
    let text = toml::to_string(&value).map_err(|e| {
        to_py_err(TrunkError::invalid(
            "doc",
            "a dict",
            format!("cannot be written as a scenario file: {e}"),
        ))
    })?;
    Scenario::from_toml_str(&text, source_name).map_err(to_py_err)
}

/// `s` with the `SECTION_KEY=value` keywords of `replace` set (or removed, for `None`).
fn with_keys(s: &Scenario, keys: &Bound<'_, PyDict>) -> PyResult<Scenario> {
    let mut doc = document(s)?;
    let Some(root) = doc.as_table_mut() else {
        return Err(PyRuntimeError::new_err("scenario document is not a table"));
    };
    for (k, v) in keys.iter() {
        let name: String = k.extract()?;
        let Some((table, key)) = split_key(&name) else {
            return Err(to_py_err(TrunkError::invalid(
                &name,
                v.repr().map(|r| r.to_string()).unwrap_or_default(),
                format!(
                    "is not a keyword of replace: use torque, angle, obstacles, duration, \
                     output_dt, rtol, atol, target, velocity, orientation, window, \
                     direction_weight, contact_model, or TABLE_KEY for a key of one of the \
                     file's tables ({})",
                    SECTIONS.join(", ")
                ),
            )));
        };
        let entry = root
            .entry(table)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let Some(t) = entry.as_table_mut() else {
            return Err(PyRuntimeError::new_err(format!("[{table}] is not a table")));
        };
        if v.is_none() {
            t.remove(&key);
        } else {
            let value = py_toml::from_py(&v, &format!("{table}.{key}")).map_err(to_py_err)?;
            t.insert(key, value);
        }
    }
    from_document(doc, "Scenario.replace")
}

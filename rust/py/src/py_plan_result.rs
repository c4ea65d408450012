//! `trunkrs._core.PlanResult`: the outcome of `plan` as a typed Python object over the core's
//! [`PlanResult`], with the run's wall time and threads and the scenario planned for. Getters
//! give floats, ints, strings, numpy arrays and plain dicts; `to_dict()` is the JSON form (the
//! core's fields in their order, then `wall_time_s` and `threads`), `summary()` the core's text.

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;
use serde_json::Value;
use trunkrs_core::ga::HistoryEntry;
use trunkrs_core::plan::PlanResult;
use trunkrs_core::TrunkError;

use crate::errors::plan_err;
use crate::py_scenario::PyScenario;

/// A JSON value as a Python object (objects keep their key order).
fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A serialisable value as the Python object of its JSON form.
fn py_value<'py, T: Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    to_py(py, &value)
}

/// A Python object (dicts, lists, numbers, strings, None) as a JSON value; NaN becomes null.
fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, x) in d.iter() {
            m.insert(k.extract::<String>()?, from_py(&x)?);
        }
        return Ok(Value::Object(m));
    }
    if let Ok(b) = obj.extract::<bool>() {
        return Ok(Value::Bool(b));
    }
    if let Ok(u) = obj.extract::<u64>() {
        return Ok(Value::from(u));
    }
    if let Ok(i) = obj.extract::<i64>() {
        return Ok(Value::from(i));
    }
    if let Ok(f) = obj.extract::<f64>() {
        return Ok(serde_json::Number::from_f64(f).map_or(Value::Null, Value::Number));
    }
    if let Ok(s) = obj.extract::<String>() {
        return Ok(Value::String(s));
    }
    let items = obj
        .try_iter()?
        .map(|x| from_py(&x?))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(Value::Array(items))
}

/// The result of a planning run (docs/model.md, "Output formats"): the core's result, identical
/// for any thread count with the same seed, plus `wall_time_s` and `threads`.
#[pyclass(name = "PlanResult", module = "trunkrs._core", frozen)]
pub struct PyPlanResult {
    pub inner: PlanResult,
    /// Wall time of the run, s (NaN for a result read from a file).
    pub wall_time_s: f64,
    /// Threads asked for (`None`: all cores, or unknown).
    pub threads: Option<usize>,
    /// The scenario planned for (`None` for a result read from a file).
    pub scenario: Option<Py<PyScenario>>,
}

fn history(py: Python<'_>, h: &[HistoryEntry], f: fn(&HistoryEntry) -> Option<f64>) -> Py<PyAny> {
    let v: Vec<f64> = h.iter().map(|e| f(e).unwrap_or(f64::NAN)).collect();
    PyArray1::from_vec(py, v).into_any().unbind()
}

impl PyPlanResult {
    /// The JSON form of the core's result.
    fn core_value(&self) -> PyResult<Value> {
        serde_json::to_value(&self.inner).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}

#[pymethods]
impl PyPlanResult {
    /// The result from its dict (`to_dict()`, or a plan JSON file's contents); `wall_time_s`
    /// and `threads` are taken when present. A `PlanError` when it is not a plan result.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let not_a_result = |why: String| {
            plan_err(TrunkError::invalid(
                "plan result",
                "a dict",
                format!("is not a plan result: {why}"),
            ))
        };
        if !d.is_instance_of::<PyDict>() {
            let type_name = d.get_type().name()?;
            return Err(not_a_result(format!("a {type_name}, not a dict")));
        }
        // A key that is not a string, or a value JSON cannot hold, is the same error.
        let value = from_py(d).map_err(|e| not_a_result(e.to_string()))?;
        let inner: PlanResult =
            serde_json::from_value(value.clone()).map_err(|e| not_a_result(e.to_string()))?;
        Ok(PyPlanResult {
            inner,
            wall_time_s: value["wall_time_s"].as_f64().unwrap_or(f64::NAN),
            threads: value["threads"].as_u64().map(|k| k as usize),
            scenario: None,
        })
    }

    /// `"torque_angle"` or `"obstacles"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.kind {
            trunkrs_core::plan::PlanKind::TorqueAngle => "torque_angle",
            trunkrs_core::plan::PlanKind::Obstacles => "obstacles",
        }
    }

    /// Decision variables of the best point by name, in the GA's order.
    #[getter]
    fn variables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for v in &self.inner.variables {
            d.set_item(&v.name, v.value)?;
        }
        Ok(d)
    }

    /// Planned constant base torque, N·m (torque and angle planning).
    #[getter]
    fn torque(&self) -> Option<f64> {
        self.inner.torque
    }

    /// Planned straight start angle, rad (torque and angle planning).
    #[getter]
    fn angle(&self) -> Option<f64> {
        self.inner.angle
    }

    /// The planned layout, (K, 3) of x, y, radius in m, every obstacle in file order, when the
    /// planner moved obstacles; roles in `obstacle_roles`.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.inner
            .obstacles
            .as_ref()
            .map(|obs| {
                let rows: Vec<Vec<f64>> = obs.iter().map(|o| vec![o.x, o.y, o.radius]).collect();
                PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
            })
            .transpose()
    }

    /// Per obstacle of `obstacles`: `{"movable": ..., "avoid": ...}` (placed / gate).
    #[getter]
    fn obstacle_roles<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        let Some(obs) = &self.inner.obstacles else {
            return Ok(None);
        };
        let roles = obs
            .iter()
            .map(|o| {
                let d = PyDict::new(py);
                d.set_item("movable", o.movable)?;
                d.set_item("avoid", o.avoid)?;
                Ok(d)
            })
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, roles).map(Some)
    }

    /// The best point satisfies every constraint, and its re-simulation at the scenario's
    /// tolerances succeeded and touched no gate.
    #[getter]
    fn feasible(&self) -> bool {
        self.inner.feasible
    }

    /// Cost of the best point (Eq. 7, plus direction terms), m, verified at the scenario's
    /// `[sim]` tolerances and `[contact]` model.
    #[getter]
    fn cost(&self) -> Option<f64> {
        self.inner.cost
    }

    /// Minimum tip–target distance of the planned motion, m (verified, as `cost`).
    #[getter]
    fn distance(&self) -> Option<f64> {
        self.inner.distance()
    }

    /// Time of the closest approach, s.
    #[getter]
    fn t_closest(&self) -> Option<f64> {
        self.inner.closest.map(|c| c.t)
    }

    /// Tip position at the closest approach, m.
    #[getter]
    fn tip_closest(&self) -> Option<(f64, f64)> {
        self.inner.closest.map(|c| (c.tip[0], c.tip[1]))
    }

    /// Angle between the desired and the actual tip velocity there, rad.
    #[getter]
    fn velocity_angle(&self) -> Option<f64> {
        self.inner.closest.and_then(|c| c.velocity_angle)
    }

    /// Angle between the desired direction and the last link there, rad.
    #[getter]
    fn orientation_angle(&self) -> Option<f64> {
        self.inner.closest.and_then(|c| c.orientation_angle)
    }

    /// Constraint violation of the best point (0 when feasible).
    #[getter]
    fn violation(&self) -> f64 {
        self.inner.violation
    }

    /// The target aimed at, as a dict of its `[target]` keys.
    #[getter]
    fn target<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_value(py, &self.inner.target)
    }

    /// Generations run after the initial population.
    #[getter]
    fn generations(&self) -> usize {
        self.inner.generations
    }

    /// Simulations run by the GA.
    #[getter]
    fn evaluations(&self) -> usize {
        self.inner.evaluations
    }

    /// Of those, failed ones.
    #[getter]
    fn failed_evaluations(&self) -> usize {
        self.inner.failed_evaluations
    }

    /// Of `evaluations`, the simulations of the local refinement near the goal.
    #[getter]
    fn refinements(&self) -> usize {
        self.inner.refinements
    }

    /// Failed simulations by kind.
    #[getter]
    fn failures(&self) -> std::collections::BTreeMap<String, usize> {
        self.inner.failures.clone()
    }

    /// `generations`, `stall`, `goal`, `target_reached`, `observer` or `interrupted`.
    #[getter]
    fn stop_reason(&self) -> PyResult<String> {
        match serde_json::to_value(self.inner.stop_reason) {
            Ok(Value::String(s)) => Ok(s),
            _ => Err(PyRuntimeError::new_err("stop reason without a name")),
        }
    }

    /// Why the run stopped, in words.
    #[getter]
    fn stop_detail(&self) -> String {
        self.inner.stop_detail.clone()
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// The scenario's `[plan]` with this run's overrides.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_value(py, &self.inner.settings)
    }

    /// The GA settings they map to.
    #[getter]
    fn ga_settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_value(py, &self.inner.ga_settings)
    }

    /// Best cost so far after each generation (generation 0 first), m; NaN = none feasible.
    #[getter]
    fn best_history(&self, py: Python<'_>) -> Py<PyAny> {
        history(py, &self.inner.history, |e| e.best_cost)
    }

    /// Mean feasible cost of each generation, m.
    #[getter]
    fn mean_history(&self, py: Python<'_>) -> Py<PyAny> {
        history(py, &self.inner.history, |e| e.mean_cost)
    }

    /// Per generation, the verified cost of the best point where the good-enough stop checked
    /// it (NaN elsewhere), m.
    #[getter]
    fn verified_history(&self, py: Python<'_>) -> Py<PyAny> {
        history(py, &self.inner.history, |e| e.verified_cost)
    }

    /// Re-simulations of a best point with the scenario's own model by the good-enough stop.
    #[getter]
    fn verifications(&self) -> usize {
        self.inner.verifications
    }

    /// The GA's own cost of the best point, m, at the screening settings.
    #[getter]
    fn screen_cost(&self) -> Option<f64> {
        self.inner.screen_cost
    }

    /// Relative tolerance of the GA's simulations.
    #[getter]
    fn screen_rtol(&self) -> f64 {
        self.inner.screen_rtol
    }

    /// Absolute tolerance of the GA's simulations.
    #[getter]
    fn screen_atol(&self) -> f64 {
        self.inner.screen_atol
    }

    /// Contact model of the GA's simulations, `"penalty"` or `"rigid"`.
    #[getter]
    fn screen_contact_model(&self) -> PyResult<String> {
        match serde_json::to_value(self.inner.screen_contact_model) {
            Ok(Value::String(s)) => Ok(s),
            _ => Err(PyRuntimeError::new_err("contact model without a name")),
        }
    }

    /// Failure kind when the re-simulation of the best point failed.
    #[getter]
    fn verify_failure(&self) -> Option<String> {
        self.inner.verify_failure.clone()
    }

    /// Version of trunkrs-core that produced it.
    #[getter]
    fn version(&self) -> String {
        self.inner.version.clone()
    }

    /// Wall time of the run, s (NaN for a result read from a file).
    #[getter]
    fn wall_time_s(&self) -> f64 {
        self.wall_time_s
    }

    /// Threads asked for (`None`: all cores).
    #[getter]
    fn threads(&self) -> Option<usize> {
        self.threads
    }

    /// The scenario planned for (`None` for a result read from a file).
    #[getter]
    fn scenario(&self, py: Python<'_>) -> Option<Py<PyScenario>> {
        self.scenario.as_ref().map(|s| s.clone_ref(py))
    }

    /// The core's result as a dict (what `trunk-plan plan --json` prints, without the run's
    /// wall time and threads).
    #[getter]
    fn core<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.core_value()?)
    }

    /// The core's result plus `wall_time_s` and `threads` (JSON-ready).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut value = self.core_value()?;
        if let Value::Object(m) = &mut value {
            m.insert("wall_time_s".into(), Value::Null);
            m.insert("threads".into(), self.threads.into());
        }
        let d = to_py(py, &value)?;
        // NaN (a result read from a file without it) stays a float, as JSON writes it.
        d.set_item("wall_time_s", self.wall_time_s)?;
        Ok(d)
    }

    /// JSON text of `to_dict()`; also written (atomically) to `path` if given.
    #[pyo3(signature = (path=None, *, indent=2))]
    fn to_json(
        &self,
        py: Python<'_>,
        path: Option<Bound<'_, PyAny>>,
        indent: usize,
    ) -> PyResult<String> {
        let kwargs = PyDict::new(py);
        kwargs.set_item("indent", indent)?;
        let text: String = py
            .import("json")?
            .call_method("dumps", (self.to_dict(py)?,), Some(&kwargs))?
            .extract()?;
        if let Some(path) = path {
            py.import("trunkrs.outputs")?
                .call_method1("write_text", (path, format!("{text}\n")))?;
        }
        Ok(text)
    }

    /// The trajectory of the best plan: the scenario with the planned torque, start angle and
    /// obstacles. `scenario` defaults to the one planned for; give it for a result read from a
    /// file.
    #[pyo3(signature = (scenario=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        scenario: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let sc = match (scenario, &self.scenario) {
            (Some(s), _) => s,
            (None, Some(s)) => s.bind(py).clone().into_any(),
            (None, None) => {
                return Err(crate::errors::Error::Plan(TrunkError::invalid(
                    "scenario",
                    "None",
                    "this result does not know its scenario: pass simulate(scenario)",
                ))
                .into())
            }
        };
        let kwargs = PyDict::new(py);
        kwargs.set_item("torque", self.inner.torque)?;
        kwargs.set_item("angle", self.inner.angle)?;
        kwargs.set_item("obstacles", self.obstacles(py)?)?;
        py.import("trunkrs.simulation")?
            .call_method("simulate", (sc,), Some(&kwargs))
    }

    /// The summary in words (the core's, as `trunk-plan plan` prints it).
    fn summary(&self, py: Python<'_>) -> String {
        let sc = self
            .scenario
            .as_ref()
            .map(|s| s.bind(py).get().inner.clone());
        self.inner.summary(sc.as_ref(), self.wall_time_s)
    }

    /// The result is frozen: a copy is the same object.
    fn __copy__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    /// The result is frozen and holds no mutable state: a deep copy is the same object.
    fn __deepcopy__(slf: Py<Self>, memo: &Bound<'_, PyAny>) -> Py<Self> {
        let _ = memo;
        slf
    }

    fn __repr__(&self) -> String {
        let opt = |v: Option<f64>| v.map_or_else(|| "None".into(), |x| format!("{x:.6}"));
        format!(
            "PlanResult(kind={:?}, feasible={}, cost={}, distance={}, variables={:?}, \
             generations={}, evaluations={}, stop_reason={:?}, seed={})",
            self.kind(),
            if self.inner.feasible { "True" } else { "False" },
            opt(self.inner.cost),
            opt(self.inner.distance()),
            self.inner
                .variables
                .iter()
                .map(|v| (v.name.as_str(), v.value))
                .collect::<Vec<_>>(),
            self.inner.generations,
            self.inner.evaluations,
            self.stop_reason().unwrap_or_default(),
            self.inner.seed
        )
    }
}

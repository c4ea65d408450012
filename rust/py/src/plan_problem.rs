//! `trunkrs._core.PlanProblem`: the planner's cost as a vectorised function for other
//! optimizers (SciPy, CMA-ES, pymoo, ...) and for evaluating a GA generation on Dask workers.
//! Each call scores an (n, d) array in parallel on rayon's pool with the GIL released, and
//! answers Ctrl-C within a fraction of a second.

use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use trunkrs_core::plan::{Control, CostFunction, PlanKind, PlanOptions, PointScore};
use trunkrs_core::scenario::contact_model_named;
use trunkrs_core::TrunkError;

use crate::errors::plan_err;
use crate::py_scenario::PyScenario;
use crate::run::run_interruptible;
use crate::with_threads;

/// Added to the violation of an infeasible point by `cost` (m): above any distance a feasible
/// motion of a chain shorter than 10 m can have, so every feasible point ranks first.
const INFEASIBLE_COST: f64 = 10.0;
/// The largest violation `cost` adds (m or m·s), and what a failed simulation adds.
const MAX_VIOLATION_COST: f64 = 1000.0;

/// The planner's cost function of one scenario (`kind`: `"torque_angle"`, the variables of
/// `plan`, or `"obstacles"`, those of `plan_obstacles`), with the run's settings: the same
/// keyword options as `plan` (`direction_weight`, `plan_rtol`, `plan_atol`,
/// `plan_contact_model`, `screen`). Points are rows of an (n, d) array in the order of `names`.
#[pyclass(name = "PlanProblem", module = "trunkrs._core", frozen)]
pub struct PyPlanProblem {
    inner: CostFunction,
}

pub(crate) fn kind_named(name: &str) -> PyResult<PlanKind> {
    match name {
        "torque_angle" => Ok(PlanKind::TorqueAngle),
        "obstacles" => Ok(PlanKind::Obstacles),
        other => Err(plan_err(TrunkError::invalid(
            "plan.kind",
            format!("\"{other}\""),
            "must be \"torque_angle\" or \"obstacles\"",
        ))),
    }
}

impl PyPlanProblem {
    /// The rows of `x`, each of length `dim`; an error naming `X` otherwise.
    fn rows(&self, x: &PyReadonlyArray2<f64>) -> PyResult<Vec<Vec<f64>>> {
        let a = x.as_array();
        let dim = self.inner.bounds().0.len();
        if a.ncols() != dim {
            return Err(plan_err(TrunkError::invalid(
                "X",
                format!("an array of shape {:?}", a.shape()),
                format!("must have shape (n, {dim}): one row per point"),
            )));
        }
        Ok(a.rows().into_iter().map(|r| r.to_vec()).collect())
    }

    /// Score the rows of `x` (optionally repaired first), GIL released, interruptible.
    fn scores(
        &self,
        py: Python<'_>,
        x: &PyReadonlyArray2<f64>,
        repair: bool,
        verified: bool,
        threads: Option<usize>,
    ) -> PyResult<(Vec<Vec<f64>>, Vec<PointScore>)> {
        let mut rows = self.rows(x)?;
        if repair {
            for r in &mut rows {
                self.inner.repair(r);
            }
        }
        let control = Control::new();
        let f = &self.inner;
        let pts = &rows;
        let done = run_interruptible(py, &control, None, || {
            with_threads(threads, || f.score(pts, verified, &control))
        })?;
        if let Some(e) = done.stopped_by {
            return Err(e);
        }
        let scores = done.value?;
        Ok((rows, scores))
    }
}

#[pymethods]
impl PyPlanProblem {
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (scenario, kind="torque_angle", direction_weight=None, plan_rtol=None, plan_atol=None, plan_contact_model=None, screen=None))]
    fn new(
        scenario: &PyScenario,
        kind: &str,
        direction_weight: Option<f64>,
        plan_rtol: Option<f64>,
        plan_atol: Option<f64>,
        plan_contact_model: Option<&str>,
        screen: Option<bool>,
    ) -> PyResult<Self> {
        let kind = kind_named(kind)?;
        let options = PlanOptions {
            kind,
            direction_weight,
            rtol: plan_rtol,
            atol: plan_atol,
            contact_model: plan_contact_model
                .map(|m| contact_model_named("plan.contact_model", m))
                .transpose()
                .map_err(plan_err)?,
            screen,
            ..PlanOptions::default()
        };
        let inner = CostFunction::new(&scenario.inner, &options).map_err(plan_err)?;
        Ok(PyPlanProblem { inner })
    }

    /// `"torque_angle"` or `"obstacles"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.kind {
            PlanKind::TorqueAngle => "torque_angle",
            PlanKind::Obstacles => "obstacles",
        }
    }

    /// Variable names in column order (`torque` N·m, `angle` rad, `obstacle[i].x` m, ...).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names()
    }

    /// Number of variables d.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.bounds().0.len()
    }

    /// Lower bounds, (d,) array.
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.bounds().0)
    }

    /// Upper bounds, (d,) array.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.bounds().1)
    }

    /// Bounds as a list of (lower, upper) pairs (SciPy's `bounds=`).
    #[getter]
    fn bounds(&self) -> Vec<(f64, f64)> {
        let (lo, hi) = self.inner.bounds();
        lo.into_iter().zip(hi).collect()
    }

    /// The screening settings of the GA's simulations: `rtol`, `atol`, `contact_model`.
    #[getter]
    fn screening<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let s = &self.inner.screen;
        d.set_item("rtol", s.sim.solver.rtol)?;
        d.set_item("atol", s.sim.solver.atol)?;
        d.set_item(
            "contact_model",
            format!("{:?}", s.contact.model).to_lowercase(),
        )?;
        Ok(d)
    }

    /// The GA's repair of each row (the torque mirrored out of the band |τ| < min_abs_torque),
    /// then a clamp into the bounds; returns a new (n, d) array.
    fn repair<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut rows = self.rows(&x)?;
        for r in &mut rows {
            self.inner.repair(r);
        }
        PyArray2::from_vec2(py, &rows)
            .map_err(|e| plan_err(TrunkError::invalid("X", "", e.to_string())))
    }

    /// Constraint violation of each row before simulation (0: the start pose and layout are
    /// admissible), (n,) array.
    fn violation<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let rows = self.rows(&x)?;
        let v: Vec<f64> = rows.iter().map(|r| self.inner.violation(r)).collect();
        Ok(PyArray1::from_vec(py, v))
    }

    /// The cost of each row, (n,) array, m, for minimisers that need one finite number per
    /// point: a feasible point's cost (Eq. 7, with the target's direction terms), an
    /// infeasible one 10 m + its violation (at most 1000), a failed simulation 1010 m. Rows are
    /// repaired first (`repair=True`, as the GA does) and simulated with the GA's screening
    /// settings, or with the scenario's own model and tolerances (`verified=True`). Runs in
    /// parallel on `threads` threads with the GIL released.
    #[pyo3(signature = (x, threads=None, repair=true, verified=false))]
    fn cost<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        threads: Option<usize>,
        repair: bool,
        verified: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (_, scores) = self.scores(py, &x, repair, verified, threads)?;
        let v = scores
            .iter()
            .map(|s| {
                if s.feasible() {
                    s.cost.unwrap_or(f64::NAN)
                } else {
                    INFEASIBLE_COST + s.violation.min(MAX_VIOLATION_COST)
                }
            })
            .collect();
        Ok(PyArray1::from_vec(py, v))
    }

    /// Every part of each row's score, as a dict of (n,) arrays: `cost` (m, NaN when not
    /// simulated or failed), `violation`, `feasible`, `simulated`, and `failure` (a list of
    /// `None` or a failure kind). Same arguments as `cost`.
    #[pyo3(signature = (x, threads=None, repair=true, verified=false))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        threads: Option<usize>,
        repair: bool,
        verified: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (_, scores) = self.scores(py, &x, repair, verified, threads)?;
        let d = PyDict::new(py);
        let col = |f: &dyn Fn(&PointScore) -> f64| -> Vec<f64> { scores.iter().map(f).collect() };
        d.set_item(
            "cost",
            PyArray1::from_vec(py, col(&|s| s.cost.unwrap_or(f64::NAN))),
        )?;
        d.set_item("violation", PyArray1::from_vec(py, col(&|s| s.violation)))?;
        let feasible: Vec<bool> = scores.iter().map(PointScore::feasible).collect();
        d.set_item("feasible", PyArray1::from_vec(py, feasible))?;
        let simulated: Vec<bool> = scores.iter().map(|s| s.simulated).collect();
        d.set_item("simulated", PyArray1::from_vec(py, simulated))?;
        let failure: Vec<Option<&str>> = scores.iter().map(|s| s.failure).collect();
        d.set_item("failure", failure)?;
        Ok(d)
    }

    /// For the GA's evaluator (`plan(..., evaluator=)`, e.g. on Dask): the rows, taken as
    /// they are (the GA has repaired them and checked their constraints), simulated with the
    /// screening settings; returns `(costs, gate_violations, failures)` as lists.
    #[pyo3(signature = (x, threads=None))]
    #[allow(clippy::type_complexity)]
    fn ga_scores(
        &self,
        py: Python<'_>,
        x: PyReadonlyArray2<'_, f64>,
        threads: Option<usize>,
    ) -> PyResult<(Vec<f64>, Vec<f64>, Vec<Option<String>>)> {
        let (_, scores) = self.scores(py, &x, false, false, threads)?;
        let mut costs = Vec::with_capacity(scores.len());
        let mut gates = Vec::with_capacity(scores.len());
        let mut failures = Vec::with_capacity(scores.len());
        for s in &scores {
            costs.push(s.cost.unwrap_or(f64::NAN));
            gates.push(if s.failure.is_some() {
                0.0
            } else {
                s.violation
            });
            failures.push(s.failure.map(str::to_string));
        }
        Ok((costs, gates, failures))
    }

    fn __repr__(&self) -> String {
        format!(
            "PlanProblem(kind={:?}, dim={}, names={:?})",
            self.kind(),
            self.dim(),
            self.names()
        )
    }
}

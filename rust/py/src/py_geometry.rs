//! The core's chain kinematics and closest approach for Python, so that plots, the twin and the
//! track comparison use the simulator's own formulas rather than copies of them.

use crate::to_py_err;
use numpy::{
    IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use trunkrs_core::dynamics::geometry::joint_positions_into;
use trunkrs_core::plan::cost::Objective;
use trunkrs_core::scenario::Target;
use trunkrs_core::stats::SolverStats;
use trunkrs_core::trajectory::Trajectory;
use trunkrs_core::TrunkError;

fn invalid(field: &str, value: String, why: &str) -> PyErr {
    to_py_err(TrunkError::invalid(field, value, why))
}

/// Joint positions `p_0 = 0, p_i = p_{i-1} + L_i (cos θ_i, sin θ_i)` (m, base at the origin) of
/// absolute link angles `theta` (rad, shape (..., N)) for link `lengths` (m, shape (N,)); shape
/// (..., N+1, 2). The simulator's own kinematics, bit for bit.
#[pyfunction]
pub fn joint_positions<'py>(
    py: Python<'py>,
    lengths: PyReadonlyArray1<'py, f64>,
    theta: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let lengths = lengths.as_slice()?.to_vec();
    let n = lengths.len();
    if n == 0 || lengths.iter().any(|l| !l.is_finite() || *l <= 0.0) {
        return Err(invalid(
            "lengths",
            format!("{lengths:?}"),
            "must be one finite length > 0 (m) per link",
        ));
    }
    let shape = theta.shape().to_vec();
    if shape.last() != Some(&n) {
        return Err(invalid(
            "theta",
            format!("an array of shape {shape:?}"),
            &format!("must have shape (..., {n}): one angle per link"),
        ));
    }
    let flat: Vec<f64> = theta.as_array().iter().copied().collect();
    let rows = flat.len() / n;
    let mut out = Vec::with_capacity(rows * (n + 1) * 2);
    let mut joints = Vec::with_capacity(n + 1);
    for row in flat.chunks_exact(n) {
        joint_positions_into(&lengths, row, &mut joints);
        out.extend(joints.iter().flat_map(|p| [p[0], p[1]]));
    }
    let mut dims = shape[..shape.len() - 1].to_vec();
    dims.extend([n + 1, 2]);
    out.into_pyarray(py).reshape(dims)
}

/// The closest approach of the path `tip` (m, shape (T, 2)) at times `t` (s, shape (T,)) to
/// `target` (m): exact on the straight segments between samples (the planner's Eq. 7 cost),
/// only within `window` = (t0, t1) s if given. A dict `t` (s), `tip` (m), `distance` (m), or
/// None when no part of the path lies in the window.
#[pyfunction]
#[pyo3(signature = (t, tip, target, window=None))]
pub fn closest_approach<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    tip: PyReadonlyArray2<'py, f64>,
    target: [f64; 2],
    window: Option<[f64; 2]>,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let t = t.as_slice()?.to_vec();
    let xy = tip.as_array();
    if xy.ncols() != 2 || xy.nrows() != t.len() {
        return Err(invalid(
            "tip",
            format!("an array of shape {:?}", xy.shape()),
            &format!("must have shape ({}, 2), one point per time", t.len()),
        ));
    }
    if let Some(k) = t.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            &format!("t[{k}]"),
            t[k].to_string(),
            "must be finite",
        ));
    }
    if let Some(k) = t.windows(2).position(|w| w[1] < w[0]) {
        return Err(invalid(
            &format!("t[{}]", k + 1),
            t[k + 1].to_string(),
            "times must not decrease",
        ));
    }
    if let Some(k) = xy.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            &format!("tip[{}]", k / 2),
            format!("{:?}", [xy[[k / 2, 0]], xy[[k / 2, 1]]]),
            "must be finite",
        ));
    }
    if target.iter().any(|v| !v.is_finite()) {
        return Err(invalid("target", format!("{target:?}"), "must be finite"));
    }
    if let Some(w) = window {
        if w.iter().any(|v| v.is_nan()) || w[1] < w[0] {
            return Err(invalid(
                "window",
                format!("{w:?}"),
                "must be (t0, t1) with t0 <= t1",
            ));
        }
    }
    let samples = t.len();
    let traj = Trajectory {
        n: 0,
        tip: xy.rows().into_iter().map(|r| [r[0], r[1]]).collect(),
        t,
        theta: Vec::new(),
        omega: Vec::new(),
        n_contacts: vec![0; samples],
        max_depth: vec![0.0; samples],
        energy: vec![0.0; samples],
        events: Vec::new(),
        stats: SolverStats::default(),
    };
    let target = Target {
        x: target[0],
        y: target[1],
        velocity: None,
        orientation: None,
        window,
        direction_weight: None,
    };
    let Some(c) = Objective::new(target, &[]).closest_approach(&traj) else {
        return Ok(None);
    };
    let d = PyDict::new(py);
    d.set_item("t", c.t)?;
    d.set_item("tip", (c.tip[0], c.tip[1]))?;
    d.set_item("distance", c.distance)?;
    Ok(Some(d))
}

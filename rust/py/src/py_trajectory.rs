//! A core `Trajectory` as a Python dict of numpy arrays (the `trunkrs.Trajectory` wrapper reads it).

use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use trunkrs_core::trajectory::{EventKind, Trajectory};

/// Consumes the trajectory: its vectors become the numpy arrays' buffers without a copy.
pub fn to_dict<'py>(py: Python<'py>, t: Trajectory) -> PyResult<Bound<'py, PyAny>> {
    let d = PyDict::new(py);
    let rows = t.len();
    let n = t.n;
    d.set_item("n", n)?;
    let tip: Vec<f64> = t.tip.iter().flat_map(|p| [p[0], p[1]]).collect();
    let nc: Vec<i64> = t.n_contacts.iter().map(|&c| c as i64).collect();
    d.set_item("theta", t.theta.into_pyarray(py).reshape([rows, n])?)?;
    d.set_item("omega", t.omega.into_pyarray(py).reshape([rows, n])?)?;
    d.set_item("t", t.t.into_pyarray(py))?;
    d.set_item("tip", tip.into_pyarray(py).reshape([rows, 2])?)?;
    d.set_item("n_contacts", nc.into_pyarray(py))?;
    d.set_item("max_depth", t.max_depth.into_pyarray(py))?;
    d.set_item("energy", t.energy.into_pyarray(py))?;
    let ev = PyList::empty(py);
    for e in &t.events {
        let kind = match e.kind {
            EventKind::Onset => "onset",
            EventKind::Release => "release",
        };
        ev.append((e.t, e.link, e.s, e.obstacle, kind))?;
    }
    d.set_item("events", ev)?;
    // Every solver counter, by name (integers stay integers, times are floats).
    let st = PyDict::new(py);
    if let Ok(serde_json::Value::Object(map)) = serde_json::to_value(t.stats) {
        for (k, v) in map {
            if let Some(i) = v.as_u64() {
                st.set_item(k, i)?;
            } else if let Some(x) = v.as_f64() {
                st.set_item(k, x)?;
            }
        }
    }
    d.set_item("stats", st)?;
    Ok(d.into_any())
}

/// The trajectory CSV (docs/model.md) of a trajectory given as arrays (the same bytes the Rust binary writes).
#[pyfunction]
pub fn trajectory_csv(
    t: PyReadonlyArray1<f64>,
    theta: PyReadonlyArray2<f64>,
    omega: PyReadonlyArray2<f64>,
    tip: PyReadonlyArray2<f64>,
    n_contacts: PyReadonlyArray1<i64>,
) -> PyResult<String> {
    let th = theta.as_array();
    let n = th.ncols();
    let rows = th.nrows();
    let om = omega.as_array();
    let tp = tip.as_array();
    let nc = n_contacts.as_array();
    let tt = t.as_array();
    if om.dim() != (rows, n) || tp.dim() != (rows, 2) || nc.len() != rows || tt.len() != rows {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "trajectory arrays have inconsistent shapes",
        ));
    }
    let traj = Trajectory {
        n,
        t: tt.to_vec(),
        theta: th.iter().copied().collect(),
        omega: om.iter().copied().collect(),
        tip: tp.rows().into_iter().map(|r| [r[0], r[1]]).collect(),
        n_contacts: nc.iter().map(|&c| c.max(0) as usize).collect(),
        max_depth: Vec::new(),
        energy: Vec::new(),
        events: Vec::new(),
        stats: Default::default(),
    };
    Ok(traj.to_csv_string())
}

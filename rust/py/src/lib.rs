//! `trunkrs._core`: the thin Python binding of trunkrs-core. Numbers go in as Python floats and
//! lists, trajectories come out as numpy arrays; long work runs with the GIL released; every core
//! error becomes a `trunkrs.errors` exception.

mod errors;
mod plan;
mod plan_problem;
mod py_geometry;
mod py_plan_result;
mod py_scenario;
mod py_toml;
mod py_trajectory;
mod run;

use numpy::PyReadonlyArray2;
use py_scenario::PyScenario;
use pyo3::prelude::*;
use trunkrs_core::batch::{
    prepare_batch, simulate_batch as core_batch, simulate_prepared, simulate_until, Control,
    Variant,
};
use trunkrs_core::params::Obstacle;
use trunkrs_core::scenario::limits::{check_cap, DEFAULT_MAX_BATCH};
use trunkrs_core::TrunkError;

pub(crate) use errors::to_py_err;

/// Obstacles from an (K, 3) array of (x, y, radius) in metres.
pub(crate) fn obstacles_from_array(a: &PyReadonlyArray2<f64>) -> PyResult<Vec<Obstacle>> {
    let v = a.as_array();
    if v.ncols() != 3 {
        return Err(to_py_err(trunkrs_core::TrunkError::invalid(
            "obstacles",
            format!("an array of shape {:?}", v.shape()),
            "must have shape (K, 3): x, y, radius",
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| Obstacle {
            x: r[0],
            y: r[1],
            radius: r[2],
        })
        .collect())
}

/// Run `f` on a rayon pool of `threads` threads (None: the global pool).
pub(crate) fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    trunkrs_core::scenario::limits::check_threads("threads", threads).map_err(to_py_err)?;
    match threads {
        None | Some(0) => Ok(f()),
        Some(k) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(k)
                .build()
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
            Ok(pool.install(f))
        }
    }
}

/// Simulate one scenario, optionally overriding the constant torque (N·m), the straight start
/// angle (rad) or the obstacles ((K, 3) array); the result goes through the scenario's
/// validation (a start pose inside an obstacle is a `ScenarioError`). Returns a dict of numpy
/// arrays. Ctrl-C stops the run within 0.1 s and raises `InterruptedRun` whose `result` is the
/// trajectory up to the last output sample reached.
#[pyfunction]
#[pyo3(signature = (scenario, torque=None, angle=None, obstacles=None))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    torque: Option<f64>,
    angle: Option<f64>,
    obstacles: Option<PyReadonlyArray2<f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let variant = Variant {
        torque,
        angle,
        obstacles: obstacles.as_ref().map(obstacles_from_array).transpose()?,
    };
    let sc = variant.apply(&scenario.inner).map_err(to_py_err)?;
    let control = Control::new();
    let done = run::run_inline(py, &control, |cancelled| simulate_until(&sc, cancelled))?;
    let traj = done.value.map_err(to_py_err)?;
    match done.stopped_by {
        None => py_trajectory::to_dict(py, traj),
        Some(e) => {
            let msg = format!(
                "simulation interrupted at t = {:.4} s; the trajectory so far is in .result",
                traj.t.last().copied().unwrap_or(0.0)
            );
            Err(run::stop_error(py, e, msg, || {
                py_trajectory::to_dict(py, traj)
            }))
        }
    }
}

/// Simulate many variants in parallel. `torques`, `angles` and `obstacle_layouts` are equal-length
/// sequences (or None). Every item is validated like a scenario file before anything runs
/// (errors say `batch item i`). With `raise_on_error`, the first failure is raised; otherwise
/// failed entries are returned as exception instances in place. `progress(done)` is called
/// about every 50 ms with the number of finished simulations. Ctrl-C stops the batch within
/// 0.1 s and raises `InterruptedRun` whose `result` is the list with `None` for unfinished
/// items. At most `max_items` variants (default 10 000) per call.
#[pyfunction]
#[pyo3(signature = (scenario, torques=None, angles=None, obstacle_layouts=None, threads=None, raise_on_error=true, progress=None, max_items=None))]
#[allow(clippy::too_many_arguments)]
fn simulate_batch<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    torques: Option<Vec<f64>>,
    angles: Option<Vec<f64>>,
    obstacle_layouts: Option<Vec<PyReadonlyArray2<f64>>>,
    threads: Option<i64>,
    raise_on_error: bool,
    progress: Option<Bound<'py, PyAny>>,
    max_items: Option<i64>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let threads = run::count_arg("threads", threads, 1)?;
    let max_items = run::count_arg("max_items", max_items, 1)?.unwrap_or(DEFAULT_MAX_BATCH);
    run::check_callable("progress", progress.as_ref())?;
    let lens: Vec<(&str, usize)> = [
        ("torques", torques.as_ref().map(|v| v.len())),
        ("angles", angles.as_ref().map(|v| v.len())),
        (
            "obstacle_layouts",
            obstacle_layouts.as_ref().map(|v| v.len()),
        ),
    ]
    .into_iter()
    .filter_map(|(k, l)| l.map(|l| (k, l)))
    .collect();
    let count = lens.first().map_or(0, |x| x.1);
    if let Some((k, l)) = lens.iter().find(|x| x.1 != count) {
        return Err(to_py_err(trunkrs_core::TrunkError::invalid(
            *k,
            format!("{l} entries"),
            format!("all batch sequences must have the same length ({count})"),
        )));
    }
    check_cap("batch items", Some(count), max_items, "max_items=").map_err(to_py_err)?;
    let layouts = obstacle_layouts
        .map(|v| {
            v.iter()
                .map(obstacles_from_array)
                .collect::<PyResult<Vec<_>>>()
        })
        .transpose()?;
    let variants: Vec<Variant> = (0..count)
        .map(|i| Variant {
            torque: torques.as_ref().map(|v| v[i]),
            angle: angles.as_ref().map(|v| v[i]),
            obstacles: layouts.as_ref().map(|v| v[i].clone()),
        })
        .collect();
    let items = prepare_batch(&scenario.inner, &variants);
    if raise_on_error {
        if let Some(Err(e)) = items.iter().find(|r| r.is_err()) {
            return Err(to_py_err(e.clone()));
        }
    }
    let control = Control::new();
    let done = run::run_interruptible(py, &control, progress.as_ref(), || {
        with_threads(threads, || simulate_prepared(&items, &control))
    })?;
    let results = done.value?;
    let interrupted = done.stopped_by.is_some();
    let mut out = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Ok(t) => out.push(py_trajectory::to_dict(py, t)?),
            Err(TrunkError::Interrupted) if interrupted => out.push(py.None().into_bound(py)),
            Err(e) => {
                let err = to_py_err(e);
                if raise_on_error && !interrupted {
                    return Err(err);
                }
                out.push(err.into_value(py).into_bound(py).into_any());
            }
        }
    }
    match done.stopped_by {
        None => Ok(out),
        Some(e) => {
            let finished = out.iter().filter(|o| !o.is_none()).count();
            let msg = format!(
                "batch interrupted after {finished} of {count} simulations; the finished ones \
                 are in .result (None for the others)"
            );
            Err(run::stop_error(py, e, msg, || {
                Ok(pyo3::types::PyList::new(py, &out)?.into_any())
            }))
        }
    }
}

/// Benchmark helper: run the same batch as `simulate_batch` entirely in Rust (no Python objects
/// built) and return the wall time in seconds, so the binding's overhead can be measured.
#[pyfunction]
#[pyo3(signature = (scenario, torques, angles, threads=None))]
fn batch_wall_time(
    py: Python<'_>,
    scenario: &PyScenario,
    torques: Vec<f64>,
    angles: Vec<f64>,
    threads: Option<usize>,
) -> PyResult<f64> {
    let variants: Vec<Variant> = torques
        .iter()
        .zip(&angles)
        .map(|(&t, &a)| Variant {
            torque: Some(t),
            angle: Some(a),
            obstacles: None,
        })
        .collect();
    let sc = &scenario.inner;
    py.detach(|| {
        with_threads(threads, || {
            let t0 = std::time::Instant::now();
            let out = core_batch(sc, &variants);
            let dt = t0.elapsed().as_secs_f64();
            out.into_iter().find_map(|r| r.err()).map_or(Ok(dt), Err)
        })
    })?
    .map_err(to_py_err)
}

/// Version of the compiled core.
#[pyfunction]
fn core_version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScenario>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(core_version, m)?)?;
    m.add_function(wrap_pyfunction!(batch_wall_time, m)?)?;
    m.add_function(wrap_pyfunction!(py_trajectory::trajectory_csv, m)?)?;
    m.add_function(wrap_pyfunction!(py_geometry::joint_positions, m)?)?;
    m.add_function(wrap_pyfunction!(py_toml::toml_dumps, m)?)?;
    m.add_function(wrap_pyfunction!(py_geometry::closest_approach, m)?)?;
    plan::register(m)?;
    Ok(())
}

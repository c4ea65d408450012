//! Planner bindings: `plan` (either problem, `kind=`) and `cost_map` on `trunkrs._core`.
//!
//! The GA runs on a worker thread (on a rayon pool of `threads` threads) with the GIL released.
//! After each generation the worker hands the generation report to the calling thread and waits
//! for its answer; the calling thread re-acquires the GIL, calls the Python `progress(dict)`
//! callback (if any) and `check_signals()`, and tells the worker to go on or stop. While a
//! generation is being computed the calling thread also checks for signals every 50 ms, so a
//! Ctrl-C stops the run at the end of the current generation. Then
//! `trunkrs.errors.InterruptedRun` is raised with the partial plan result (a `PlanResult`, the
//! best so far) in its `result` attribute. A callback returning `False` stops the run normally
//! (`stop_reason == "observer"`); an exception raised by the callback stops it and is re-raised.
//!
//! A plan comes back as a `trunkrs._core.PlanResult` (typed getters over the core's result); a
//! cost map as a dict of numpy arrays, which `trunkrs.planner` wraps.

use std::ops::ControlFlow;
use std::sync::{mpsc, Mutex};
use std::time::{Duration, Instant};

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use trunkrs_core::ga::GenerationReport;
use trunkrs_core::plan::{self as core_plan, Control, PlanOptions, PlanResult};
use trunkrs_core::scenario::limits::DEFAULT_MAX_GRID_POINTS;
use trunkrs_core::scenario::{contact_model_named, Scenario};
use trunkrs_core::TrunkError;

use crate::errors::plan_err;
use crate::plan_problem::kind_named;
use crate::py_plan_result::PyPlanResult;
use crate::py_scenario::PyScenario;
use crate::run::{check_callable, count_arg, run_interruptible, stop_error};

fn errors_class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("trunkrs.errors")?.getattr(name)
}

fn report_dict<'py>(
    py: Python<'py>,
    r: &GenerationReport,
    max_generations: usize,
    elapsed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("generation", r.generation)?;
    d.set_item("max_generations", max_generations)?;
    d.set_item("best_cost", r.best_cost)?;
    d.set_item("best_violation", r.best_violation)?;
    d.set_item("mean_cost", r.mean_cost)?;
    d.set_item("best_x", r.best_x.clone())?;
    d.set_item("evaluations", r.evaluations)?;
    d.set_item("failed_evaluations", r.failed_evaluations)?;
    d.set_item("feasible_count", r.feasible_count)?;
    d.set_item("stall_count", r.stall_count)?;
    d.set_item("verified_cost", r.verified_cost)?;
    d.set_item("elapsed_s", elapsed)?;
    let rate = if elapsed > 0.0 {
        r.evaluations as f64 / elapsed
    } else {
        0.0
    };
    d.set_item("evaluations_per_s", rate)?;
    Ok(d)
}

/// How the calling thread ended the run.
enum Stop {
    /// Ran to its own end (or the callback returned False).
    Normal,
    /// Ctrl-C (a signal, or KeyboardInterrupt raised inside the callback).
    Interrupted,
    /// The callback (or a signal handler) raised something else: re-raised.
    Raise(PyErr),
}

fn classify(py: Python<'_>, e: PyErr) -> Stop {
    if e.is_instance_of::<PyKeyboardInterrupt>(py) {
        Stop::Interrupted
    } else {
        Stop::Raise(e)
    }
}

/// What the worker thread asks of the calling thread.
enum Ask {
    /// A generation is done: report it, answer whether to go on.
    Report(GenerationReport),
    /// Evaluate these points with the Python evaluator (e.g. on Dask).
    Evaluate(Vec<Vec<f64>>),
}

/// The calling thread's answer.
enum Answer {
    Go(bool),
    Scores(Vec<Result<(f64, f64), String>>),
}

/// The Python evaluator's answer for `n` points: `(costs, gates, failures)` with failures a
/// list of `None` or a failure kind.
fn scores_from_py(value: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<Result<(f64, f64), String>>> {
    let (costs, gates, failures): (Vec<f64>, Vec<f64>, Vec<Option<String>>) = value.extract()?;
    if costs.len() != n || gates.len() != n || failures.len() != n {
        return Err(PyRuntimeError::new_err(format!(
            "the plan evaluator returned {} / {} / {} scores for {n} points",
            costs.len(),
            gates.len(),
            failures.len()
        )));
    }
    Ok((0..n)
        .map(|i| match &failures[i] {
            Some(kind) => Err(kind.clone()),
            None => Ok((costs[i], gates[i])),
        })
        .collect())
}

/// The worker's side of a run: the plan, with an observer and (when `remote`) an evaluator
/// that ask the calling thread through `link`.
fn work(
    scenario: &Scenario,
    options: &PlanOptions,
    threads: Option<usize>,
    control: &Control,
    remote: bool,
    link: Mutex<(mpsc::Sender<Ask>, mpsc::Receiver<Answer>)>,
) -> Result<PlanResult, TrunkError> {
    // The observer and the evaluator both talk to the calling thread, one at a time. `link` is
    // owned here, so the channel closes when the worker ends.
    let ask = |msg: Ask| -> Option<Answer> {
        let guard = link.lock().ok()?;
        guard.0.send(msg).ok()?;
        guard.1.recv().ok()
    };
    let observer = |r: &GenerationReport| match ask(Ask::Report(r.clone())) {
        Some(Answer::Go(true)) => ControlFlow::Continue(()),
        _ => ControlFlow::Break(()),
    };
    let external = |xs: &[&[f64]]| -> Vec<Result<(f64, f64), String>> {
        let pts = xs.iter().map(|x| x.to_vec()).collect();
        match ask(Ask::Evaluate(pts)) {
            Some(Answer::Scores(v)) => v,
            _ => vec![Err("interrupted".to_string()); xs.len()],
        }
    };
    let external: Option<&core_plan::BatchEvaluator<'_>> =
        if remote { Some(&external) } else { None };
    core_plan::in_pool(threads, || {
        let hooks = core_plan::Hooks::default()
            .observer(observer)
            .control(control)
            .external(external);
        core_plan::plan(scenario, options, hooks)
    })
    .and_then(|r| r)
}

/// The calling thread's side of a run: it answers the worker's reports and evaluations with
/// the GIL held, and watches for signals in between.
struct Caller<'py> {
    py: Python<'py>,
    progress: Option<Bound<'py, PyAny>>,
    evaluator: Option<Bound<'py, PyAny>>,
    control: Control,
    started: Instant,
    max_generations: usize,
    stop: Stop,
    /// The run is ending: no more callbacks or evaluations.
    stopping: bool,
}

impl Caller<'_> {
    /// Stop the run because of `e` (a signal or an exception of a callback).
    fn fail(&mut self, e: PyErr) {
        self.stop = classify(self.py, e);
        self.stopping = true;
        self.control.cancel();
    }

    /// Scores of `points` from the Python evaluator (all `interrupted` once stopping).
    fn evaluate(&mut self, points: Vec<Vec<f64>>) -> Vec<Result<(f64, f64), String>> {
        let n = points.len();
        let scored = match (&self.evaluator, self.stopping) {
            (Some(f), false) => f
                .call1((points,))
                .and_then(|v| scores_from_py(&v, n))
                .map_err(Some),
            _ => Err(None),
        };
        scored.unwrap_or_else(|e| {
            match e {
                Some(e) => self.fail(e),
                None => {
                    self.stopping = true;
                    self.control.cancel();
                }
            }
            vec![Err("interrupted".to_string()); n]
        })
    }

    /// Whether the run goes on after `report`: no signal, and the progress callback (if any)
    /// did not return False or raise.
    fn report(&mut self, report: &GenerationReport) -> bool {
        if self.stopping {
            return false;
        }
        if let Err(e) = self.py.check_signals() {
            self.fail(e);
            return false;
        }
        let Some(cb) = &self.progress else {
            return true;
        };
        let elapsed = self.started.elapsed().as_secs_f64();
        let called = report_dict(self.py, report, self.max_generations, elapsed)
            .and_then(|d| cb.call1((d,)));
        match called {
            Ok(v) => {
                let go = !matches!(v.extract::<bool>(), Ok(false));
                self.stopping |= !go;
                go
            }
            Err(e) => {
                self.fail(e);
                false
            }
        }
    }

    /// Answer the worker until it ends (its channel closes).
    fn serve(&mut self, mut ask_rx: mpsc::Receiver<Ask>, answer_tx: mpsc::Sender<Answer>) {
        loop {
            // Wait without the GIL; the receiver travels into the closure and back (it is Send
            // but not Sync).
            let (msg, rx) = self.py.detach(move || {
                let m = ask_rx.recv_timeout(Duration::from_millis(50));
                (m, ask_rx)
            });
            ask_rx = rx;
            // The worker may already have finished; a closed channel is fine.
            match msg {
                Ok(Ask::Evaluate(points)) => {
                    let _ = answer_tx.send(Answer::Scores(self.evaluate(points)));
                }
                Ok(Ask::Report(report)) => {
                    let _ = answer_tx.send(Answer::Go(self.report(&report)));
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if !self.stopping {
                        if let Err(e) = self.py.check_signals() {
                            self.fail(e);
                        }
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
        }
    }
}

fn run<'py>(
    py: Python<'py>,
    planned: Bound<'py, PyScenario>,
    options: PlanOptions,
    threads: Option<usize>,
    progress: Option<Bound<'py, PyAny>>,
    evaluator: Option<Bound<'py, PyAny>>,
) -> PyResult<PyPlanResult> {
    let scenario: &Scenario = &planned.get().inner;
    // Validate the settings up front: clear errors before any thread starts.
    let settings = core_plan::effective_settings(&scenario.plan, &options).map_err(plan_err)?;
    if threads == Some(0) {
        return Err(plan_err(TrunkError::invalid("threads", 0, "must be >= 1")));
    }
    check_callable("progress", progress.as_ref())?;
    check_callable("evaluator", evaluator.as_ref())?;
    // Cancelled on Ctrl-C: the generation being computed stops within a sample of simulated
    // time and is discarded; the result is the best of the completed generations.
    let control = Control::new();
    let worker_control = control.clone();
    let (ask_tx, ask_rx) = mpsc::channel::<Ask>();
    let (answer_tx, answer_rx) = mpsc::channel::<Answer>();
    let remote = evaluator.is_some();
    let mut caller = Caller {
        py,
        progress,
        evaluator,
        control,
        started: Instant::now(),
        max_generations: settings.generations,
        stop: Stop::Normal,
        stopping: false,
    };
    let outcome = std::thread::scope(|s| {
        let link = Mutex::new((ask_tx, answer_rx));
        let options = &options;
        let worker =
            s.spawn(move || work(scenario, options, threads, &worker_control, remote, link));
        caller.serve(ask_rx, answer_tx);
        worker.join()
    });
    let result = match outcome {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => return Err(plan_err(e)),
        Err(_) => return Err(PyRuntimeError::new_err("the planner thread panicked")),
    };
    let result = PyPlanResult {
        inner: result,
        wall_time_s: caller.started.elapsed().as_secs_f64(),
        threads,
        scenario: Some(planned.unbind()),
    };
    deliver(py, result, caller.stop)
}

/// The result of a run that ended by `stop`: returned, the callback's exception re-raised, or
/// `InterruptedRun` carrying it.
fn deliver(py: Python<'_>, result: PyPlanResult, stop: Stop) -> PyResult<PyPlanResult> {
    match stop {
        Stop::Normal => Ok(result),
        Stop::Raise(e) => Err(e),
        Stop::Interrupted => {
            let msg = format!(
                "planning interrupted after {} generations; the best so far is in .result",
                result.inner.generations
            );
            let cls = errors_class(py, "InterruptedRun")?;
            let inst = cls.call1((msg,))?;
            inst.setattr("result", Py::new(py, result)?)?;
            Err(PyErr::from_value(inst))
        }
    }
}

/// Integer arguments arrive as i64 so that a negative value is a `PlanError` naming the
/// argument, not PyO3's bare `OverflowError`.
#[allow(clippy::too_many_arguments)]
fn options(
    seed: Option<i64>,
    generations: Option<i64>,
    population: Option<i64>,
    stall_generations: Option<i64>,
    direction_weight: Option<f64>,
    target_cost: Option<f64>,
    max_evaluations: Option<i64>,
    tolerances: (Option<f64>, Option<f64>),
    contact_model: Option<&str>,
    screen: Option<bool>,
    goal: Option<f64>,
    refine: Option<bool>,
) -> PyResult<PlanOptions> {
    let plan_count = |name: &str, v: Option<i64>, min: i64| -> PyResult<Option<usize>> {
        count_arg(name, v, min).map_err(|_| {
            plan_err(TrunkError::invalid(
                name,
                v.map_or_else(String::new, |k| k.to_string()),
                format!("must be an integer >= {min}"),
            ))
        })
    };
    Ok(PlanOptions {
        seed: plan_count("plan.seed", seed, 0)?.map(|s| s as u64),
        generations: plan_count("plan.generations", generations, 1)?,
        population: plan_count("plan.population", population, 2)?,
        stall_generations: plan_count("plan.stall_generations", stall_generations, 1)?,
        direction_weight,
        target_cost,
        max_evaluations: plan_count("max_evaluations", max_evaluations, 1)?,
        // Ranges are checked by the core (`effective_settings`), errors naming plan.rtol/atol.
        rtol: tolerances.0,
        atol: tolerances.1,
        // The values of `contact.model`; a wrong one is a PlanError naming plan.contact_model.
        contact_model: contact_model
            .map(|m| contact_model_named("plan.contact_model", m))
            .transpose()
            .map_err(plan_err)?,
        screen,
        // Checked by the core (`effective_settings`), errors naming plan.goal.
        goal,
        refine,
        ..PlanOptions::default()
    })
}

fn threads_arg(threads: Option<i64>) -> PyResult<Option<usize>> {
    count_arg("threads", threads, 1).map_err(|_| {
        plan_err(TrunkError::invalid(
            "threads",
            threads.unwrap_or(0),
            "must be an integer >= 1",
        ))
    })
}

/// Plan for the scenario's target: `kind` `"torque_angle"` (paper §4.1), the constant base
/// torque and straight start angle (movable obstacles placed jointly), or `"obstacles"` (paper
/// §4.3), the positions and radii of the movable obstacles for the scenario's fixed torque and
/// start. Returns a `PlanResult`. `plan_rtol` /
/// `plan_atol` override `plan.rtol` / `plan.atol`, the screening tolerances of the GA's
/// simulations, and `plan_contact_model` (`"penalty"` or `"rigid"`) overrides
/// `plan.contact_model`, their contact model; the best point is re-simulated at `[sim]`'s
/// tolerances with `[contact]`'s model (`cost`, `closest`), the GA's own cost of it is
/// `screen_cost`. `screen` overrides `plan.screen` (default screening on or off) and `goal`
/// `plan.goal` (m; the good-enough stop, 0: off); `refine` overrides `plan.refine` (the local
/// refinement near the goal; default: on with a goal and a target without direction terms).
/// `evaluator(points)`, if given, computes each
/// generation's simulations instead of the local pool (e.g. on Dask): a list of points in,
/// `(costs, gate_violations, failures)` out, as `PlanProblem.scores` returns them for the
/// screening settings. `progress(dict)` is
/// called after every generation (keys: generation, max_generations, best_cost, mean_cost,
/// best_x, evaluations, failed_evaluations, feasible_count, stall_count, verified_cost (the
/// good-enough stop's latest verified cost of the best so far, m, or None), elapsed_s,
/// evaluations_per_s); returning False stops the run. Ctrl-C raises
/// `trunkrs.errors.InterruptedRun` whose `result` is the partial result.
#[pyfunction]
#[pyo3(signature = (scenario, kind="torque_angle", threads=None, progress=None, seed=None, generations=None, population=None, stall_generations=None, direction_weight=None, target_cost=None, max_evaluations=None, plan_rtol=None, plan_atol=None, plan_contact_model=None, screen=None, goal=None, refine=None, evaluator=None))]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    scenario: Bound<'py, PyScenario>,
    kind: &str,
    threads: Option<i64>,
    progress: Option<Bound<'py, PyAny>>,
    seed: Option<i64>,
    generations: Option<i64>,
    population: Option<i64>,
    stall_generations: Option<i64>,
    direction_weight: Option<f64>,
    target_cost: Option<f64>,
    max_evaluations: Option<i64>,
    plan_rtol: Option<f64>,
    plan_atol: Option<f64>,
    plan_contact_model: Option<&str>,
    screen: Option<bool>,
    goal: Option<f64>,
    refine: Option<bool>,
    evaluator: Option<Bound<'py, PyAny>>,
) -> PyResult<PyPlanResult> {
    let o = PlanOptions {
        kind: kind_named(kind)?,
        ..options(
            seed,
            generations,
            population,
            stall_generations,
            direction_weight,
            target_cost,
            max_evaluations,
            (plan_rtol, plan_atol),
            plan_contact_model,
            screen,
            goal,
            refine,
        )?
    };
    let threads = threads_arg(threads)?;
    run(py, scenario, o, threads, progress, evaluator)
}

/// The cost landscape (paper Fig. 4a): closest approach for every (torque, angle) of the grid,
/// one parallel batch with the GIL released. Returns a dict: `angles` (A,), `torques` (T,),
/// `distance`, `cost`, `t_closest` (T, A) numpy arrays (NaN where the start pose hits an
/// obstacle, the simulation failed or was not run), and the counts `blocked`, `failed` and
/// `interrupted`. At most `max_points` grid points (default 10 000), checked before anything
/// runs. `progress(done)` is called about every 50 ms with the number of finished grid points.
/// Ctrl-C stops within 0.1 s and raises `InterruptedRun` whose `result` is the partial map.
#[pyfunction]
#[pyo3(signature = (scenario, angles, torques, threads=None, progress=None, max_points=None))]
fn cost_map<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    angles: Vec<f64>,
    torques: Vec<f64>,
    threads: Option<i64>,
    progress: Option<Bound<'py, PyAny>>,
    max_points: Option<i64>,
) -> PyResult<Bound<'py, PyAny>> {
    let threads = threads_arg(threads)?;
    let max_points = count_arg("max_points", max_points, 1)
        .map_err(|_| {
            plan_err(TrunkError::invalid(
                "max_points",
                max_points.unwrap_or(0),
                "must be an integer >= 1",
            ))
        })?
        .unwrap_or(DEFAULT_MAX_GRID_POINTS);
    check_callable("progress", progress.as_ref())?;
    let sc = &scenario.inner;
    let control = Control::new();
    let done = run_interruptible(py, &control, progress.as_ref(), || {
        core_plan::in_pool(threads, || {
            core_plan::cost_map_with(sc, &angles, &torques, max_points, &control)
        })
    })?;
    let map = done.value.and_then(|r| r).map_err(plan_err)?;
    let (rows, cols) = map.shape();
    let d = PyDict::new(py);
    d.set_item("angles", PyArray1::from_slice(py, &map.angles))?;
    d.set_item("torques", PyArray1::from_slice(py, &map.torques))?;
    d.set_item(
        "distance",
        PyArray1::from_slice(py, &map.distance).reshape([rows, cols])?,
    )?;
    d.set_item(
        "cost",
        PyArray1::from_slice(py, &map.cost).reshape([rows, cols])?,
    )?;
    d.set_item(
        "t_closest",
        PyArray1::from_slice(py, &map.t_closest).reshape([rows, cols])?,
    )?;
    d.set_item("blocked", map.blocked)?;
    d.set_item("failed", map.failed)?;
    d.set_item("interrupted", map.interrupted)?;
    match done.stopped_by {
        None => Ok(d.into_any()),
        Some(e) => {
            let msg = format!(
                "cost map interrupted with {} of {} grid points computed; the partial map is \
                 in .result",
                rows * cols - map.interrupted,
                rows * cols
            );
            Err(stop_error(py, e, msg, || Ok(d.into_any())))
        }
    }
}

/// Register the planner functions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(cost_map, m)?)?;
    m.add_class::<crate::plan_problem::PyPlanProblem>()?;
    m.add_class::<PyPlanResult>()?;
    Ok(())
}

//! Long core calls that answer Ctrl-C: the work runs on a worker thread with the GIL released,
//! while the calling (main) thread wakes every 50 ms to run Python's signal handlers and report
//! progress (a single simulation instead runs on the calling thread and polls from inside the
//! core's cancel test, [`run_inline`]). A `KeyboardInterrupt` (or an error raised by the progress callback) cancels the
//! core's [`Control`]; the core checks it at every output sample of every simulation, so the
//! worker returns within a fraction of a second with whatever it finished.

use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use trunkrs_core::batch::Control;

/// How often the calling thread checks for signals and reports progress.
const POLL: Duration = Duration::from_millis(50);

/// The worker's result and, if the run was stopped from Python, the error that stopped it
/// (`KeyboardInterrupt`, or whatever the progress callback raised).
pub(crate) struct Finished<T> {
    pub value: T,
    pub stopped_by: Option<PyErr>,
}

/// Run `work` (which must honour `control`) on a worker thread; every [`POLL`] call
/// `check_signals` and then `progress(control.done())` if given.
pub(crate) fn run_interruptible<T: Send>(
    py: Python<'_>,
    control: &Control,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<Finished<T>> {
    let (tx, rx) = mpsc::channel();
    std::thread::scope(|s| {
        s.spawn(move || {
            // A panic becomes an error below, never a PanicException.
            let _ = tx.send(catch_unwind(AssertUnwindSafe(work)));
        });
        let mut rx = rx;
        let mut stopped_by: Option<PyErr> = None;
        loop {
            // Wait without the GIL; the receiver travels into the closure and back.
            let (msg, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
            rx = back;
            match msg {
                Ok(Ok(value)) => {
                    // A Ctrl-C that arrived while the work was finishing still stops the run,
                    // with everything finished, instead of surfacing later as a bare
                    // KeyboardInterrupt in the caller's code.
                    if stopped_by.is_none() {
                        stopped_by = py.check_signals().err();
                    }
                    return Ok(Finished { value, stopped_by });
                }
                Ok(Err(_)) | Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(PyRuntimeError::new_err(
                        "the trunkrs worker thread panicked",
                    ))
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if stopped_by.is_some() {
                        continue;
                    }
                    let checked = py.check_signals().and_then(|()| match progress {
                        Some(cb) => cb.call1((control.done(),)).map(|_| ()),
                        None => Ok(()),
                    });
                    if let Err(e) = checked {
                        control.cancel();
                        stopped_by = Some(e);
                    }
                }
            }
        }
    })
}

/// Run `work` on the calling thread with the GIL released, for one simulation: a worker thread
/// costs more CPU time to start (about 60 µs) than a short simulation takes. `work` gets a
/// `cancelled` function to ask often (the core asks it before every step); about every [`POLL`]
/// it takes the GIL back and runs Python's signal handlers, and a `KeyboardInterrupt` cancels
/// `control` and makes it return true from then on.
pub(crate) fn run_inline<T: Send>(
    py: Python<'_>,
    control: &Control,
    work: impl FnOnce(&dyn Fn() -> bool) -> T + Send,
) -> PyResult<Finished<T>> {
    let (value, mut stopped_by) = py.detach(|| {
        // (calls since the last clock reading, time of the last signal check)
        let clock = Cell::new((0u32, Instant::now()));
        let stopped: RefCell<Option<PyErr>> = RefCell::new(None);
        let cancelled = || {
            if control.is_cancelled() {
                return true;
            }
            let (calls, last) = clock.get();
            // Read the clock every 64th call only (a step takes microseconds).
            if calls < 63 {
                clock.set((calls + 1, last));
                return false;
            }
            let now = Instant::now();
            if now.duration_since(last) < POLL {
                clock.set((0, last));
                return false;
            }
            clock.set((0, now));
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                control.cancel();
                *stopped.borrow_mut() = Some(e);
                return true;
            }
            false
        };
        let value = catch_unwind(AssertUnwindSafe(|| work(&cancelled)));
        (value, stopped.into_inner())
    });
    let value = value.map_err(|_| PyRuntimeError::new_err("the trunkrs run panicked"))?;
    // As in `run_interruptible`: a Ctrl-C that arrived while the work was finishing still
    // stops the run.
    if stopped_by.is_none() {
        stopped_by = py.check_signals().err();
    }
    Ok(Finished { value, stopped_by })
}

/// An integer argument that must be at least `min`; a negative or too-small value is an
/// invalid-input error naming the argument (instead of PyO3's bare `OverflowError`).
pub(crate) fn count_arg(name: &str, v: Option<i64>, min: i64) -> PyResult<Option<usize>> {
    match v {
        None => Ok(None),
        Some(k) if k < min => Err(invalid(name, k, &format!("must be an integer >= {min}"))),
        Some(k) => usize::try_from(k)
            .map(Some)
            .map_err(|_| invalid(name, k, "too large")),
    }
}

/// An invalid-input error naming `name` (`ScenarioError`; the planner maps its own keys to
/// `PlanError`).
pub(crate) fn invalid(name: &str, value: impl std::fmt::Display, reason: &str) -> PyErr {
    crate::to_py_err(trunkrs_core::TrunkError::invalid(name, value, reason))
}

/// `trunkrs.errors.InterruptedRun(message)` with `.result = partial`.
pub(crate) fn interrupted<'py>(
    py: Python<'py>,
    message: String,
    partial: Bound<'py, PyAny>,
) -> PyResult<PyErr> {
    let cls = py.import("trunkrs.errors")?.getattr("InterruptedRun")?;
    let inst = cls.call1((message,))?;
    inst.setattr("result", partial)?;
    Ok(PyErr::from_value(inst))
}

/// The error that stopped a run: a `KeyboardInterrupt` becomes `InterruptedRun` carrying
/// `partial`; anything else (raised by a progress callback) is re-raised as it is.
pub(crate) fn stop_error<'py>(
    py: Python<'py>,
    stopped_by: PyErr,
    message: String,
    partial: impl FnOnce() -> PyResult<Bound<'py, PyAny>>,
) -> PyErr {
    if !stopped_by.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
        return stopped_by;
    }
    match partial().and_then(|p| interrupted(py, message, p)) {
        Ok(e) | Err(e) => e,
    }
}

/// Check an optional progress callback.
pub(crate) fn check_callable(name: &str, cb: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
    match cb {
        Some(c) if !c.is_callable() => Err(PyValueError::new_err(format!(
            "`{name}` must be callable, not {}",
            c.get_type().name()?
        ))),
        _ => Ok(()),
    }
}

//! SIGINT/SIGTERM → cancel the running computation. The handler only sets an atomic flag (the
//! one thing a signal handler may safely do) and restores the default action, so a second
//! Ctrl-C kills the process at once; a watcher thread turns the flag into `Control::cancel`
//! within 10 ms. Hand-written on `libc` because a 20-line handler does not justify another
//! dependency (the `ctrlc` crate would do the same).

use std::sync::atomic::{AtomicI32, Ordering};
use std::time::Duration;

use trunkrs_core::batch::Control;

/// The signal received (0 = none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    RECEIVED.store(sig, Ordering::SeqCst);
    // SAFETY: signal(2) is async-signal-safe; resetting to the default lets a second signal
    // end the process immediately.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
    }
}

/// Install the handlers and a watcher thread that cancels `control` when a signal arrives.
pub fn install(control: &Control) {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only touches an atomic and calls signal(2).
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
    let control = control.clone();
    std::thread::spawn(move || loop {
        if RECEIVED.load(Ordering::SeqCst) != 0 {
            control.cancel();
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    });
}

/// Name of the signal received, if any.
pub fn received() -> Option<&'static str> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        libc::SIGTERM => Some("SIGTERM"),
        _ => Some("SIGINT"),
    }
}

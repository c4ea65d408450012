//! SIGINT/SIGTERM/SIGHUP → cancel the running computation. The handler only sets an atomic
//! flag (the one thing a signal handler may safely do) and restores the default action, so a
//! second signal kills the process at once; a watcher thread turns the flag into
//! `Control::cancel` within 10 ms. While the input is being read (a scenario from a FIFO or a
//! pipe can block in read(2) for ever, and the kernel restarts that read after the handler)
//! there is nothing to keep, so the watcher ends the process with status 130 at once.
//! Hand-written on `libc` because a 30-line handler does not justify another dependency (the
//! `ctrlc` crate would do the same).

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::time::Duration;

use trunkrs_core::batch::Control;

/// The signal received (0 = none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// True while the input is read (nothing computed yet: a signal ends the process at once).
static READING: AtomicBool = AtomicBool::new(true);

/// The signals that stop a run the way Ctrl-C does (docs/cli.md, "Signals").
const HANDLED: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

extern "C" fn on_signal(sig: libc::c_int) {
    RECEIVED.store(sig, Ordering::SeqCst);
    // SAFETY: signal(2) is async-signal-safe; resetting to the default lets a second signal
    // end the process immediately.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
    }
}

/// Install the handlers and a watcher thread that cancels `control` when a signal arrives.
/// `command` names the sub-command in the message of a signal during the input read.
pub fn install(control: &Control, command: &'static str) {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only touches an atomic and calls signal(2).
    unsafe {
        for sig in HANDLED {
            libc::signal(sig, handler);
        }
    }
    let control = control.clone();
    std::thread::spawn(move || loop {
        if RECEIVED.load(Ordering::SeqCst) != 0 {
            control.cancel();
            if READING.load(Ordering::SeqCst) {
                eprintln!(
                    "trunk-plan {command}: interrupted ({} received while reading the input; \
                     nothing was run)",
                    received().unwrap_or("signal")
                );
                std::process::exit(i32::from(crate::exit::INTERRUPTED));
            }
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    });
}

/// The input has been read: from now on a signal cancels the computation, which then ends
/// with its own message (and `plan` prints the best plan so far).
pub fn input_read() {
    READING.store(false, Ordering::SeqCst);
}

/// Name of the signal received, if any.
pub fn received() -> Option<&'static str> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        libc::SIGTERM => Some("SIGTERM"),
        libc::SIGHUP => Some("SIGHUP"),
        _ => Some("SIGINT"),
    }
}

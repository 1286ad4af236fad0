//! Ctrl-C and SIGTERM: a long command stops at its next time step, keeps every file complete
//! (whole CSV rows, a summary with status `interrupted`) and exits with 128 + the signal
//! number (130 for SIGINT, 143 for SIGTERM).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

static SIGNAL: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Catch SIGINT and SIGTERM from now on (instead of dying at once).
pub fn install() {
    let flag = SIGNAL.get_or_init(|| Arc::new(AtomicUsize::new(0)));
    let stop = STOP.get_or_init(|| Arc::new(AtomicBool::new(false)));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // if a handler cannot be installed the signal keeps its default action: the process
        // dies at once, as it would without this module
        let _ = signal_hook::flag::register_usize(sig, Arc::clone(flag), sig as usize);
        let _ = signal_hook::flag::register(sig, Arc::clone(stop));
    }
}

/// A flag that turns true on the first signal (for library loops that take one).
pub fn stop_flag() -> &'static AtomicBool {
    STOP.get_or_init(|| Arc::new(AtomicBool::new(false)))
}

/// The signal received, if any.
pub fn requested() -> Option<i32> {
    match SIGNAL.get().map(|f| f.load(Ordering::Relaxed)) {
        Some(0) | None => None,
        Some(sig) => Some(sig as i32),
    }
}

/// The signal's name, for messages.
pub fn name(sig: i32) -> &'static str {
    if sig == signal_hook::consts::SIGTERM {
        "SIGTERM"
    } else {
        "SIGINT (Ctrl-C)"
    }
}

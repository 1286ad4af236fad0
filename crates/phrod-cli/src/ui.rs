//! What the command line tells its user besides results: status lines, progress and
//! warnings. `--quiet` silences status and progress; warnings and errors always go to stderr.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

static QUIET: AtomicBool = AtomicBool::new(false);

/// Silence status lines and progress.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether `--quiet` was given.
pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// A status line on stdout (not with `--quiet`).
pub fn status(line: &str) {
    if !quiet() {
        println!("{line}");
    }
}

/// A progress line on stderr (not with `--quiet`).
pub fn progress_line(line: &str) {
    if !quiet() {
        eprintln!("{line}");
    }
}

/// A warning on stderr (always).
pub fn warn(line: &str) {
    eprintln!("warning: {line}");
}

/// Whether progress is drawn as a bar (stderr is a terminal and not `--quiet`).
pub fn interactive() -> bool {
    !quiet() && std::io::stderr().is_terminal()
}

/// Progress of a long job off a terminal: a line at every further tenth of the work.
#[derive(Debug, Default)]
pub struct Tenths {
    printed: usize,
}

impl Tenths {
    /// Report `done` of `total` as a line `[what] 30 % ...` when a new tenth is reached.
    pub fn update(&mut self, what: &str, done: usize, total: usize, detail: &str) {
        if total == 0 || interactive() {
            return;
        }
        let tenth = done * 10 / total;
        if tenth > self.printed {
            self.printed = tenth;
            progress_line(&format!("[{what}] {} % {detail}", tenth * 10));
        }
    }
}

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
        outln!("{line}");
    }
}

/// Set once stdout could not be written: later lines are dropped.
static STDOUT_GONE: AtomicBool = AtomicBool::new(false);
/// Set when that was a failure, not a closed pipe.
static STDOUT_FAILED: AtomicBool = AtomicBool::new(false);

/// Whether a line could not be written to stdout for another reason than a closed pipe (the
/// command then ends with exit code 1).
pub fn stdout_failed() -> bool {
    STDOUT_FAILED.load(Ordering::Relaxed)
}

/// Write a line on stdout. Where stdout is gone (its reader has closed the pipe, as in
/// `phrod modes | head`, or a write failed) the command goes on without it, so that the files
/// it writes are complete: a closed pipe silently, any other failure with one warning and
/// exit code 1 at the end.
pub fn write_line(line: std::fmt::Arguments) {
    use std::io::Write;
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    if let Err(e) = writeln!(std::io::stdout().lock(), "{line}") {
        STDOUT_GONE.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            STDOUT_FAILED.store(true, Ordering::Relaxed);
            warn(&format!(
                "cannot write to stdout ({e}): its further lines are dropped"
            ));
        }
    }
}

/// `println!` through [`write_line`].
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::ui::write_line(format_args!($($arg)*))
    };
}
pub(crate) use outln;

/// Set once stderr could not be written: later lines are dropped.
static STDERR_GONE: AtomicBool = AtomicBool::new(false);

/// Write a line on stderr. Where stderr is gone (its reader closed the pipe, as in
/// `phrod sweep ... 2>&1 | head -1`, or the disk is full) the line is dropped, and so are the
/// later ones: there is nowhere left to say so, and the command goes on (`eprintln!` would
/// panic). The exit code still tells how the command ended.
pub fn write_err_line(line: std::fmt::Arguments) {
    use std::io::Write;
    if STDERR_GONE.load(Ordering::Relaxed) {
        return;
    }
    if writeln!(std::io::stderr().lock(), "{line}").is_err() {
        STDERR_GONE.store(true, Ordering::Relaxed);
    }
}

/// A progress line on stderr (not with `--quiet`).
pub fn progress_line(line: &str) {
    if !quiet() {
        write_err_line(format_args!("{line}"));
    }
}

/// A warning on stderr (always).
pub fn warn(line: &str) {
    write_err_line(format_args!("warning: {line}"));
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

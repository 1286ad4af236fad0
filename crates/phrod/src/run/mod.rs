//! Running a scenario to its end: the one path that `phrod run`, Python's `phrod.run` and a
//! sweep's points share. [`run`] checks the time step ([`crate::analysis::step_accuracy`]),
//! steps a [`Simulation`](crate::simulation::Simulation) through the scenario's duration,
//! hands samples, snapshots, progress, images and warnings to an [`Observer`] as they come,
//! and returns the finished [`RunSummary`] (`summary.json`): its status, cost, energy ledger,
//! tip, controller metrics, step check and every warning. [`run_to`] does the same and writes
//! the result files ([`files`]).
//!
//! ```
//! use phrod::run::{run, Recorder, RunOptions, RunStatus};
//! let scenario = phrod::scenario::Scenario::from_toml(
//!     "[rod]\npreset = \"paper_fiber\"\n[discretization]\ncells = 4\n\
//!      [time]\nduration_s = 1e-3\ndt_s = 1e-4\n[initial]\ntip_force_n = [1e-4, 0, 0]",
//!     "release",
//! )?;
//! let mut samples = Recorder::default();
//! let summary = run(&scenario, &mut samples, &RunOptions::default())?;
//! assert_eq!(summary.status, RunStatus::Completed);
//! assert_eq!(samples.samples.len(), 11);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod control;
pub mod files;
mod observer;
mod stepping;
mod summary;

pub use files::{FileError, ResultFiles};
pub use observer::{Observer, Recorder};
pub use summary::{ControlSummary, EnergySummary, RunStatus, RunSummary, TipSummary};

use crate::scenario::Scenario;
use crate::simulation::{Sample, SimulationError};
use std::path::Path;

/// How [`run`] finishes a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Check the time step and the grid against the modes and drives before the run
    /// (`step_accuracy` and its warnings in the summary; a modal analysis, about as costly
    /// as a few hundred steps). On by default; a caller that runs many variants of one
    /// scenario may check it once.
    pub step_check: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { step_check: true }
    }
}

impl RunOptions {
    /// The run alone, without the time-step check.
    pub const UNCHECKED: RunOptions = RunOptions { step_check: false };
}

/// A run that could not be finished: it could not start, or its files could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The scenario could not start (invalid, preload failed, control rate not a multiple of
    /// the step).
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// A result file could not be written (the files before it are complete).
    #[error(transparent)]
    File(#[from] FileError),
}

/// Size of `trajectory.csv` above which a run warns, MB (at about 20 bytes per number).
const LARGE_TRAJECTORY_MB: f64 = 100.0;

/// Simulate `scenario` to its end, handing what is computed to `observer`, and return the
/// finished summary. A run that starts always returns a summary, whose `status` says whether
/// it completed; its `warnings` are, in order, the time-step check's, a large trajectory's, a
/// diverging loop's that completed, and the run's own. Each is also handed to
/// [`Observer::on_warning`] as soon as it is known.
pub fn run(
    scenario: &Scenario,
    mut observer: impl Observer,
    options: &RunOptions,
) -> Result<RunSummary, SimulationError> {
    let accuracy = options
        .step_check
        .then(|| crate::analysis::step_accuracy(scenario));
    let mut warnings = accuracy
        .as_ref()
        .map_or_else(Vec::new, |a| a.warnings.clone());
    let columns = Sample::columns(scenario.drive.is_some(), scenario.control.is_some());
    let rows = scenario.steps() / scenario.record_every + 1;
    let megabytes = (rows * columns.len() * 20) as f64 / 1e6;
    if megabytes > LARGE_TRAJECTORY_MB {
        warnings.push(format!(
            "trajectory.csv will take about {megabytes:.0} MB ({rows} rows): raise output.record_every (now {}) to thin it",
            scenario.record_every
        ));
    }
    for w in &warnings {
        observer.on_warning(w);
    }
    let mut summary = stepping::time_loop(scenario, &mut observer)?;
    let diverging = summary.control.as_ref().and_then(|c| c.diverging.as_ref());
    let mut late = Vec::new();
    if let (Some(d), RunStatus::Completed) = (diverging, &summary.status) {
        late.push(format!("the run completed but the loop diverges ({d})"));
    }
    let cycle = summary
        .control
        .as_ref()
        .and_then(|c| c.limit_cycle.as_ref());
    if let (Some(c), RunStatus::Completed) = (cycle, &summary.status) {
        late.push(format!(
            "the run completed but the loop does not settle ({c})"
        ));
    }
    late.append(&mut summary.warnings);
    for w in late {
        observer.on_warning(&w);
        warnings.push(w);
    }
    summary.step_accuracy = accuracy;
    summary.warnings = warnings;
    Ok(summary)
}

/// [`run`] with the result files in `dir` (created if missing): `trajectory.csv` and
/// `shapes.csv` as the run goes, the imaged frame's pictures, and `summary.json` at the end
/// (also after a failed step or an interruption, whose status it records). The files of an
/// earlier run in `dir` are removed first.
pub fn run_to(
    dir: &Path,
    scenario: &Scenario,
    observer: impl Observer,
    options: &RunOptions,
) -> Result<RunSummary, RunError> {
    std::fs::create_dir_all(dir).map_err(|e| FileError::Io {
        action: "creating",
        path: dir.to_path_buf(),
        source: e,
    })?;
    let grid = scenario.grid();
    let rest =
        crate::rod::reconstruct::tip_position(&grid, &grid.rest_state(), &Default::default());
    let mut files = ResultFiles::create(
        dir,
        [rest.x, rest.y, rest.z],
        scenario.drive.is_some(),
        scenario.control.is_some(),
    )?;
    let summary = run(scenario, (&mut files, observer), options)?;
    let written = files.finish();
    files::write_json(&dir.join("summary.json"), &summary)?;
    written?;
    Ok(summary)
}

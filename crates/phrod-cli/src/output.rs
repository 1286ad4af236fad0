//! What the CLI adds to a run's files (written by `phrod::run`): progress, interruption,
//! warnings on stderr and the samples kept for the plots; JSON files and the removal of an
//! earlier run's plots.

use anyhow::Result;
use phrod::rod::Shape;
use phrod::run::Observer;
use phrod::simulation::Sample;
use std::ops::ControlFlow;
use std::path::Path;

/// What `phrod run` watches of a run besides its files (which the library writes): progress
/// on a terminal (a bar) or off it (a line per tenth of a long run), Ctrl-C and SIGTERM, the
/// warnings as they come, and the samples, snapshots and images kept for the plots.
pub struct Watch {
    /// Samples kept for plotting.
    pub samples: Vec<Sample>,
    /// Shapes kept for plotting: (time, positions).
    pub snapshots: Vec<(f64, Vec<[f64; 3]>)>,
    /// The images of the imaged frame.
    pub images: Option<phrod::imaging::FrameImages>,
    progress: indicatif::ProgressBar,
    tenths: crate::ui::Tenths,
    /// Runs of fewer steps print no progress lines off a terminal.
    long: bool,
    /// Whether the run's warnings are shown.
    warnings: bool,
    /// Put before each warning of an inner run: the run's name.
    label: String,
}

/// What a run shows while it runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// A run of its own: its progress (a bar, or a line per tenth of a long run off a
    /// terminal) and its warnings.
    Alone,
    /// A run inside a command that reports each run itself (`reproduce`): its warnings only.
    Inner,
    /// A sweep's point: nothing (its warnings stay in its summary.json).
    Quiet,
}

impl Watch {
    /// A watch over the run `name` of `total_steps`, showing what `view` says.
    pub fn new(name: &str, total_steps: usize, view: View) -> Self {
        let alone = view == View::Alone;
        let progress = if alone && crate::ui::interactive() {
            indicatif::ProgressBar::new(total_steps as u64)
        } else {
            indicatif::ProgressBar::hidden()
        };
        progress.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} steps {elapsed_precise} eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Self {
            samples: Vec::new(),
            snapshots: Vec::new(),
            images: None,
            progress,
            tenths: Default::default(),
            long: alone && total_steps >= 50_000,
            warnings: view != View::Quiet,
            // among other runs' lines, a warning names its run
            label: if view == View::Inner {
                format!("{name}: ")
            } else {
                String::new()
            },
        }
    }

    /// Clear the progress bar.
    pub fn finish(&mut self) {
        self.progress.finish_and_clear();
    }
}

impl Observer for Watch {
    fn on_sample(&mut self, s: &Sample) -> ControlFlow<()> {
        self.samples.push(s.clone());
        ControlFlow::Continue(())
    }

    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()> {
        let pts = shape.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
        self.snapshots.push((time, pts));
        ControlFlow::Continue(())
    }

    fn keep_going(&self) -> bool {
        crate::interrupt::requested().is_none()
    }

    fn on_images(&mut self, images: &phrod::imaging::FrameImages) {
        self.images = Some(images.clone());
    }

    fn on_warning(&mut self, warning: &str) {
        if self.warnings {
            let line = format!("{}{warning}", self.label);
            self.progress.suspend(|| crate::ui::warn(&line));
        }
    }

    fn on_progress(&mut self, done: usize, total: usize, t: f64) {
        self.progress.set_position(done as u64);
        if self.long {
            self.tenths.update(
                "run",
                done,
                total,
                &format!("({done} of {total} steps, t = {t:.4} s)"),
            );
        }
    }
}

/// Write pretty JSON and a newline to `path` (as the library writes `summary.json`).
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    Ok(phrod::run::files::write_json(path, value)?)
}

/// Remove the files an earlier run of the same command left in `dir`: each of `files` (full
/// names) and each of `plots` as .png and .svg, so that a folder never mixes two runs. Other
/// files are left alone.
pub fn clean(dir: &Path, files: &[&str], plots: &[&str]) -> Result<()> {
    let names: Vec<String> = files
        .iter()
        .map(|f| f.to_string())
        .chain(
            plots
                .iter()
                .flat_map(|p| [format!("{p}.png"), format!("{p}.svg")]),
        )
        .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    Ok(phrod::run::files::clean(dir, &names)?)
}

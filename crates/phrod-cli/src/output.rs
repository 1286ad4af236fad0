//! Writing a run to disk as it goes: trajectory and shape CSVs (flushed on every exit path, so
//! a failed step keeps what was computed), and the samples kept for the plots.

use anyhow::{Context, Result};
use phrod::rod::Shape;
use phrod::scenario::{Observer, Sample};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::ops::ControlFlow;
use std::path::Path;

/// Streams samples to `trajectory.csv` and snapshots to `shapes.csv`.
pub struct CsvObserver {
    trajectory: csv::Writer<BufWriter<File>>,
    shapes: csv::Writer<BufWriter<File>>,
    rest_tip: [f64; 3],
    /// Samples kept for plotting.
    pub samples: Vec<Sample>,
    /// Shapes kept for plotting: (time, positions).
    pub snapshots: Vec<(f64, Vec<[f64; 3]>)>,
    /// The first write error, if any (the run stops on it).
    pub error: Option<anyhow::Error>,
    progress: indicatif::ProgressBar,
    tenths: crate::ui::Tenths,
    /// Runs of fewer steps print no progress lines off a terminal.
    long: bool,
    /// The column written as an integer (the Newton iteration count).
    count_column: Option<usize>,
    /// Where the images of an imaged frame go.
    dir: std::path::PathBuf,
    /// The images of the imaged frame, once written.
    pub images: Option<phrod::imaging::FrameImages>,
}

impl CsvObserver {
    /// Open the two CSV files in `dir`.
    pub fn create(
        dir: &Path,
        rest_tip: [f64; 3],
        total_steps: usize,
        driven: bool,
        controlled: bool,
        progress: bool,
    ) -> Result<Self> {
        let open = |name: &str| -> Result<csv::Writer<BufWriter<File>>> {
            let path = dir.join(name);
            let f = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
            Ok(csv::Writer::from_writer(BufWriter::new(f)))
        };
        let mut trajectory = open("trajectory.csv")?;
        let header = Sample::columns(driven, controlled);
        // the Newton iteration count is written as an integer
        let count_column = header.iter().position(|c| *c == "newton_iterations");
        trajectory.write_record(&header)?;
        let mut shapes = open("shapes.csv")?;
        shapes.write_record(["time_s", "point", "s_m", "x_m", "y_m", "z_m"])?;
        let progress = if progress && crate::ui::interactive() {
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
        Ok(Self {
            trajectory,
            shapes,
            rest_tip,
            samples: Vec::new(),
            snapshots: Vec::new(),
            error: None,
            progress,
            tenths: Default::default(),
            long: total_steps >= 50_000,
            count_column,
            dir: dir.to_path_buf(),
            images: None,
        })
    }

    /// Flush both files.
    pub fn finish(&mut self) -> Result<()> {
        self.progress.finish_and_clear();
        self.trajectory.flush().context("writing trajectory.csv")?;
        self.shapes.flush().context("writing shapes.csv")?;
        Ok(())
    }

    fn keep<T>(&mut self, r: Result<T, csv::Error>) -> ControlFlow<()> {
        match r {
            Ok(_) => ControlFlow::Continue(()),
            Err(e) => {
                self.error = Some(e.into());
                ControlFlow::Break(())
            }
        }
    }
}

/// A number as the shortest text that reads back as the same double (`NaN`, `inf`, `-inf`
/// for the non-finite), without allocating.
fn num(buf: &mut ryu::Buffer, v: f64) -> &str {
    buf.format(v)
}

impl Observer for CsvObserver {
    fn on_sample(&mut self, s: &Sample) -> ControlFlow<()> {
        let mut buf = ryu::Buffer::new();
        let mut res = Ok(());
        for (i, v) in s.row(self.rest_tip).into_iter().enumerate() {
            res = res.and_then(|()| {
                if Some(i) == self.count_column {
                    self.trajectory.write_field(format!("{v}"))
                } else {
                    self.trajectory.write_field(num(&mut buf, v))
                }
            });
        }
        let res = res.and_then(|()| self.trajectory.write_record(None::<&[u8]>));
        self.samples.push(s.clone());
        self.keep(res)
    }

    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()> {
        let mut pts = Vec::with_capacity(shape.positions.len());
        for (i, (s, p)) in shape.s.iter().zip(&shape.positions).enumerate() {
            let mut buf = ryu::Buffer::new();
            let w = &mut self.shapes;
            let res = w
                .write_field(num(&mut buf, time))
                .and_then(|()| w.write_field(i.to_string()))
                .and_then(|()| {
                    [*s, p.x, p.y, p.z]
                        .into_iter()
                        .try_for_each(|v| w.write_field(num(&mut buf, v)))
                })
                .and_then(|()| w.write_record(None::<&[u8]>));
            if self.keep(res).is_break() {
                return ControlFlow::Break(());
            }
            pts.push([p.x, p.y, p.z]);
        }
        self.snapshots.push((time, pts));
        ControlFlow::Continue(())
    }

    fn keep_going(&self) -> bool {
        crate::interrupt::requested().is_none()
    }

    fn on_images(&mut self, images: &phrod::imaging::FrameImages) {
        if let Err(e) = write_images(&self.dir, images) {
            self.error.get_or_insert(e);
        }
        self.images = Some(images.clone());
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

/// The pictures of an imaged frame as `imaging_*.png` in `dir`.
pub fn write_images(dir: &Path, images: &phrod::imaging::FrameImages) -> Result<()> {
    for (name, image) in [
        ("imaging_target.png", &images.target),
        ("imaging_ideal.png", &images.ideal),
        ("imaging_calibrated.png", &images.calibrated),
        ("imaging_error_ideal.png", &images.ideal_error),
        ("imaging_error_calibrated.png", &images.calibrated_error),
    ] {
        image.write_png(&dir.join(name))?;
    }
    Ok(())
}

/// Write pretty JSON to `path`.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    let mut f = File::create(path).with_context(|| format!("creating {}", path.display()))?;
    f.write_all(text.as_bytes())?;
    f.write_all(b"\n")?;
    Ok(())
}

/// Remove the files an earlier run of the same command left in `dir`: each of `files` (full
/// names) and each of `plots` as .png and .svg, so that a folder never mixes two runs. Other
/// files are left alone.
pub fn clean(dir: &Path, files: &[&str], plots: &[&str]) -> Result<()> {
    let names = files.iter().map(|f| f.to_string()).chain(
        plots
            .iter()
            .flat_map(|p| [format!("{p}.png"), format!("{p}.svg")]),
    );
    for name in names {
        let path = dir.join(&name);
        if path.is_file() {
            std::fs::remove_file(&path)
                .with_context(|| format!("removing the earlier {}", path.display()))?;
        }
    }
    Ok(())
}

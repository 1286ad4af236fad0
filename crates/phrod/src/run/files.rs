//! A run's result files, written as the run goes: `trajectory.csv` (one row per recorded
//! sample, units in the column names), `shapes.csv` (the centerline snapshots), the imaged
//! frame's `imaging_*.png`, and `summary.json` at the end. Every number is the shortest text
//! that reads back as the same double. The files of an earlier run in the folder are removed
//! first, so a folder never mixes two runs; the CSVs are flushed on every exit path, so a
//! failed step keeps what was computed.

use super::Observer;
use crate::rod::Shape;
use crate::simulation::Sample;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// The files a run writes (and removes from an earlier run in the same folder).
pub const FILES: [&str; 8] = [
    "trajectory.csv",
    "shapes.csv",
    "summary.json",
    "imaging_target.png",
    "imaging_ideal.png",
    "imaging_calibrated.png",
    "imaging_error_ideal.png",
    "imaging_error_calibrated.png",
];

/// A result file that could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// A file could not be created, written or removed.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was being done: `creating`, `writing`, `removing the earlier`.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// Why it failed.
        source: std::io::Error,
    },
    /// A picture of the imaged frame could not be written (the error names the file).
    #[error(transparent)]
    Image(#[from] crate::imaging::ImageError),
}

impl FileError {
    fn new(action: &'static str, path: &Path, source: impl Into<std::io::Error>) -> Self {
        FileError::Io {
            action,
            path: path.to_path_buf(),
            source: source.into(),
        }
    }
}

/// Streams samples to `trajectory.csv`, snapshots to `shapes.csv` and the imaged frame to
/// `imaging_*.png` in one folder. The first write error stops the run and is kept
/// ([`ResultFiles::finish`] returns it).
pub struct ResultFiles {
    dir: PathBuf,
    trajectory: csv::Writer<BufWriter<File>>,
    shapes: csv::Writer<BufWriter<File>>,
    rest_tip: [f64; 3],
    /// The column written as an integer (the Newton iteration count).
    count_column: Option<usize>,
    error: Option<FileError>,
}

impl ResultFiles {
    /// Remove an earlier run's files from `dir` and open the two CSVs with their headers:
    /// the columns of [`Sample::columns`] for a run `driven` by the tube and `controlled`;
    /// tip displacements are measured from `rest_tip` (m).
    pub fn create(
        dir: &Path,
        rest_tip: [f64; 3],
        driven: bool,
        controlled: bool,
    ) -> Result<Self, FileError> {
        clean(dir, &FILES)?;
        let open = |name: &str| -> Result<csv::Writer<BufWriter<File>>, FileError> {
            let path = dir.join(name);
            let f = File::create(&path).map_err(|e| FileError::new("creating", &path, e))?;
            Ok(csv::Writer::from_writer(BufWriter::new(f)))
        };
        let header = Sample::columns(driven, controlled);
        let mut trajectory = open("trajectory.csv")?;
        trajectory
            .write_record(&header)
            .map_err(|e| FileError::new("writing", &dir.join("trajectory.csv"), e))?;
        let mut shapes = open("shapes.csv")?;
        shapes
            .write_record(["time_s", "point", "s_m", "x_m", "y_m", "z_m"])
            .map_err(|e| FileError::new("writing", &dir.join("shapes.csv"), e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            trajectory,
            shapes,
            rest_tip,
            count_column: header.iter().position(|c| *c == "newton_iterations"),
            error: None,
        })
    }

    /// Flush both CSVs; the first error of the run, if any.
    pub fn finish(&mut self) -> Result<(), FileError> {
        let flushed = self
            .trajectory
            .flush()
            .map_err(|e| FileError::new("writing", &self.dir.join("trajectory.csv"), e))
            .and_then(|()| {
                self.shapes
                    .flush()
                    .map_err(|e| FileError::new("writing", &self.dir.join("shapes.csv"), e))
            });
        match self.error.take() {
            Some(e) => Err(e),
            None => flushed,
        }
    }

    fn keep(&mut self, file: &str, r: Result<(), csv::Error>) -> ControlFlow<()> {
        match r {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                let path = self.dir.join(file);
                self.error
                    .get_or_insert(FileError::new("writing", &path, e));
                ControlFlow::Break(())
            }
        }
    }
}

impl Observer for ResultFiles {
    fn on_sample(&mut self, s: &Sample) -> ControlFlow<()> {
        let mut buf = ryu::Buffer::new();
        let mut res = Ok(());
        for (i, v) in s.row(self.rest_tip).into_iter().enumerate() {
            res = res.and_then(|()| {
                if Some(i) == self.count_column {
                    self.trajectory.write_field(format!("{v}"))
                } else {
                    self.trajectory.write_field(buf.format(v))
                }
            });
        }
        let res = res.and_then(|()| self.trajectory.write_record(None::<&[u8]>));
        self.keep("trajectory.csv", res)
    }

    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()> {
        for (i, (s, p)) in shape.s.iter().zip(&shape.positions).enumerate() {
            let mut buf = ryu::Buffer::new();
            let w = &mut self.shapes;
            let res = w
                .write_field(buf.format(time))
                .and_then(|()| w.write_field(i.to_string()))
                .and_then(|()| {
                    [*s, p.x, p.y, p.z]
                        .into_iter()
                        .try_for_each(|v| w.write_field(buf.format(v)))
                })
                .and_then(|()| w.write_record(None::<&[u8]>));
            self.keep("shapes.csv", res)?;
        }
        ControlFlow::Continue(())
    }

    fn on_images(&mut self, images: &crate::imaging::FrameImages) {
        for (name, image) in [
            ("imaging_target.png", &images.target),
            ("imaging_ideal.png", &images.ideal),
            ("imaging_calibrated.png", &images.calibrated),
            ("imaging_error_ideal.png", &images.ideal_error),
            ("imaging_error_calibrated.png", &images.calibrated_error),
        ] {
            if let Err(e) = image.write_png(&self.dir.join(name)) {
                self.error.get_or_insert(e.into());
            }
        }
    }
}

/// Write `value` as pretty JSON and a newline to `path`.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), FileError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| FileError::new("writing", path, std::io::Error::other(e)))?;
    let mut f = File::create(path).map_err(|e| FileError::new("creating", path, e))?;
    f.write_all(text.as_bytes())
        .and_then(|()| f.write_all(b"\n"))
        .map_err(|e| FileError::new("writing", path, e))
}

/// Remove each of `files` that an earlier run left in `dir`; other files are left alone.
pub fn clean(dir: &Path, files: &[&str]) -> Result<(), FileError> {
    for name in files {
        let path = dir.join(name);
        if path.is_file() {
            std::fs::remove_file(&path)
                .map_err(|e| FileError::new("removing the earlier", &path, e))?;
        }
    }
    Ok(())
}

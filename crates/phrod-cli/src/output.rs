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
}

impl CsvObserver {
    /// Open the two CSV files in `dir`.
    pub fn create(
        dir: &Path,
        rest_tip: [f64; 3],
        total_steps: usize,
        driven: bool,
        controlled: bool,
    ) -> Result<Self> {
        let open = |name: &str| -> Result<csv::Writer<BufWriter<File>>> {
            let path = dir.join(name);
            let f = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
            Ok(csv::Writer::from_writer(BufWriter::new(f)))
        };
        let mut trajectory = open("trajectory.csv")?;
        let mut header: Vec<&str> = vec![
            "time_s",
            "tip_x_m",
            "tip_y_m",
            "tip_z_m",
            "tip_dx_m",
            "tip_dy_m",
            "tip_dz_m",
            "energy_stored_j",
            "energy_dissipated_j",
            "energy_supplied_j",
            "energy_balance_error_j",
            "newton_iterations",
        ];
        if driven {
            header.extend([
                "piezo_x_m",
                "piezo_y_m",
                "piezo_vx_m_s",
                "piezo_vy_m_s",
                "voltage_x_v",
                "voltage_y_v",
            ]);
        }
        if controlled {
            header.extend(["reference_x_m", "reference_y_m", "closed_loop_energy_j"]);
        }
        trajectory.write_record(&header)?;
        let mut shapes = open("shapes.csv")?;
        shapes.write_record(["time_s", "point", "s_m", "x_m", "y_m", "z_m"])?;
        let progress = indicatif::ProgressBar::new(total_steps as u64);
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

fn num(v: f64) -> String {
    format!("{v:.12e}")
}

impl Observer for CsvObserver {
    fn on_sample(&mut self, s: &Sample) -> ControlFlow<()> {
        let r = self.rest_tip;
        let mut row = vec![
            num(s.time),
            num(s.tip[0]),
            num(s.tip[1]),
            num(s.tip[2]),
            num(s.tip[0] - r[0]),
            num(s.tip[1] - r[1]),
            num(s.tip[2] - r[2]),
            num(s.stored),
            num(s.dissipated),
            num(s.supplied),
            num(s.balance_error),
            s.newton_iterations.to_string(),
        ];
        if let (Some(p), Some(v)) = (s.piezo, s.voltage) {
            row.extend(p.iter().chain(&v).map(|x| num(*x)));
        }
        if let (Some(r), Some(h)) = (s.reference, s.closed_loop_energy) {
            row.extend([num(r[0]), num(r[1]), num(h)]);
        }
        let res = self.trajectory.write_record(&row);
        self.samples.push(s.clone());
        self.keep(res)
    }

    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()> {
        let mut pts = Vec::with_capacity(shape.positions.len());
        for (i, (s, p)) in shape.s.iter().zip(&shape.positions).enumerate() {
            let res = self.shapes.write_record([
                num(time),
                i.to_string(),
                num(*s),
                num(p.x),
                num(p.y),
                num(p.z),
            ]);
            if self.keep(res).is_break() {
                return ControlFlow::Break(());
            }
            pts.push([p.x, p.y, p.z]);
        }
        self.snapshots.push((time, pts));
        ControlFlow::Continue(())
    }

    fn on_progress(&mut self, done: usize, _total: usize) {
        self.progress.set_position(done as u64);
    }
}

/// Write pretty JSON to `path`.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    let mut f = File::create(path).with_context(|| format!("creating {}", path.display()))?;
    f.write_all(text.as_bytes())?;
    f.write_all(b"\n")?;
    Ok(())
}

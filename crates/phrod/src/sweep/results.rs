//! A sweep's results on disk: the record store `points.jsonl` (one JSON line per finished
//! point, appended and flushed as points finish, so that an interrupted sweep keeps every
//! whole line and a rerun skips those points), `results.csv` (one row per point in index
//! order, the same bytes however the points were computed) and `timing.csv`.

use super::{PointStatus, Record, Sweep, SweepError};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::io::{BufRead, Seek, Write};
use std::path::{Path, PathBuf};

/// A number as `results.csv` writes it: the shortest text that reads back to the same f64,
/// in exponent form outside [1e-4, 1e9).
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e9).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A scenario value as a CSV cell (numbers as [`number`], arrays as TOML text).
pub fn toml_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => number(*x),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Array(a) => format!(
            "[{}]",
            a.iter().map(toml_cell).collect::<Vec<_>>().join(", ")
        ),
        other => other.to_string(),
    }
}

/// A metric value as a CSV cell (null as an empty cell).
pub fn json_cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), number),
        Value::String(s) => s.clone(),
        Value::Bool(b) => b.to_string(),
        Value::Array(a) => format!(
            "[{}]",
            a.iter().map(json_cell).collect::<Vec<_>>().join(", ")
        ),
        other => other.to_string(),
    }
}

fn csv_err(e: impl std::fmt::Display) -> SweepError {
    SweepError::Results(format!("writing results.csv: {e}"))
}

/// Write `results.csv`: index, the parameters, the metrics, status and error, one row per
/// record in index order.
pub fn write_csv(sweep: &Sweep, records: &[Record], out: impl Write) -> Result<(), SweepError> {
    let mut w = csv::Writer::from_writer(out);
    let mut header = vec!["index".to_string()];
    header.extend(sweep.parameter_columns());
    header.extend(sweep.metric_columns());
    header.extend(["status".to_string(), "error".to_string()]);
    w.write_record(&header).map_err(csv_err)?;
    let mut sorted: Vec<&Record> = records.iter().collect();
    sorted.sort_by_key(|r| r.index);
    let width = sweep.parameter_columns().len();
    for r in sorted {
        let mut row = vec![r.index.to_string()];
        match sweep.parameters(r.index) {
            Ok(p) => row.extend(p.iter().map(toml_cell)),
            Err(_) => row.extend(std::iter::repeat_n(String::new(), width)),
        }
        row.extend(r.metrics.iter().map(json_cell));
        row.push(r.status.name().to_string());
        row.push(r.error.clone().unwrap_or_default().replace('\n', " "));
        w.write_record(&row).map_err(csv_err)?;
    }
    w.flush().map_err(csv_err)
}

/// Write `timing.csv`: index and wall seconds of every record, in index order.
pub fn write_timing(records: &[Record], mut out: impl Write) -> std::io::Result<()> {
    let mut sorted: Vec<&Record> = records.iter().collect();
    sorted.sort_by_key(|r| r.index);
    writeln!(out, "index,wall_s")?;
    for r in sorted {
        writeln!(out, "{},{}", r.index, number(r.wall_s))?;
    }
    out.flush()
}

/// The record store of one output folder: `points.jsonl`, appended line by line.
#[derive(Debug)]
pub struct Store {
    path: PathBuf,
    file: std::fs::File,
}

impl Store {
    /// Open (or create) the store at `path` and read the records already in it. A last line
    /// cut short by an interruption is dropped from the file.
    pub fn open(path: &Path) -> Result<(Store, Vec<Record>), SweepError> {
        let io = |e: std::io::Error| SweepError::Results(format!("{}: {e}", path.display()));
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(io)?;
        let (records, whole) = read_lines(&mut file, path)?;
        if whole < file.metadata().map_err(io)?.len() {
            file.set_len(whole).map_err(io)?;
        }
        file.seek(std::io::SeekFrom::End(0)).map_err(io)?;
        Ok((
            Store {
                path: path.to_path_buf(),
                file,
            },
            records,
        ))
    }

    /// Append one record (a whole line, flushed).
    pub fn append(&mut self, record: &Record) -> Result<(), SweepError> {
        let line = line(record, &self.path)?;
        self.file
            .write_all(line.as_bytes())
            .and_then(|_| self.file.flush())
            .map_err(|e| SweepError::Results(format!("{}: {e}", self.path.display())))
    }
}

/// A record as one line of the store.
fn line(record: &Record, path: &Path) -> Result<String, SweepError> {
    let mut line = serde_json::to_string(record)
        .map_err(|e| SweepError::Results(format!("{}: {e}", path.display())))?;
    line.push('\n');
    Ok(line)
}

/// Write a store holding exactly `records` (replacing any file at `path`).
pub fn write_store(path: &Path, records: &[Record]) -> Result<(), SweepError> {
    let mut text = String::new();
    for r in records {
        text.push_str(&line(r, path)?);
    }
    std::fs::write(path, text).map_err(|e| SweepError::Results(format!("{}: {e}", path.display())))
}

/// The records of a store and the length of its whole lines.
fn read_lines(file: &mut std::fs::File, path: &Path) -> Result<(Vec<Record>, u64), SweepError> {
    let mut reader = std::io::BufReader::new(&mut *file);
    let mut records = Vec::new();
    let mut whole = 0u64;
    let mut line = String::new();
    let mut number = 0;
    loop {
        line.clear();
        let n = reader
            .read_line(&mut line)
            .map_err(|e| SweepError::Results(format!("{}: {e}", path.display())))?;
        if n == 0 || !line.ends_with('\n') {
            break; // the end, or a line cut short
        }
        number += 1;
        let r: Record = serde_json::from_str(line.trim_end()).map_err(|e| {
            SweepError::Results(format!(
                "{} line {number}: not a point record ({e}); the folder holds something else",
                path.display()
            ))
        })?;
        records.push(r);
        whole += n as u64;
    }
    Ok((records, whole))
}

/// The records of the store at `path` (read only).
pub fn read_store(path: &Path) -> Result<Vec<Record>, SweepError> {
    let mut file = std::fs::File::open(path)
        .map_err(|e| SweepError::Results(format!("{}: {e}", path.display())))?;
    Ok(read_lines(&mut file, path)?.0)
}

/// Statistics of one metric over the points that completed (numbers only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricStats {
    /// The metric's path.
    pub metric: String,
    /// Points with a number for it.
    pub count: usize,
    /// Mean.
    pub mean: Option<f64>,
    /// Sample standard deviation.
    pub std: Option<f64>,
    /// Smallest.
    pub min: Option<f64>,
    /// 5 % quantile.
    pub p05: Option<f64>,
    /// Median.
    pub median: Option<f64>,
    /// 95 % quantile.
    pub p95: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

/// The statistics of every metric over the records with status ok.
pub fn stats(sweep: &Sweep, records: &[Record]) -> Vec<MetricStats> {
    sweep
        .metric_columns()
        .into_iter()
        .enumerate()
        .map(|(m, metric)| {
            let mut v: Vec<f64> = records
                .iter()
                .filter(|r| r.status == PointStatus::Ok)
                .filter_map(|r| r.metrics.get(m).and_then(Value::as_f64))
                .filter(|x| x.is_finite())
                .collect();
            v.sort_by(f64::total_cmp);
            let n = v.len();
            let q = |p: f64| -> Option<f64> {
                // linear interpolation between order statistics
                if n == 0 {
                    return None;
                }
                let h = p * (n - 1) as f64;
                let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
                Some(v[lo] + (h - lo as f64) * (v[hi] - v[lo]))
            };
            let mean = (n > 0).then(|| v.iter().sum::<f64>() / n as f64);
            let std = (n > 1).then(|| {
                let m = mean.unwrap_or(0.0);
                (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
            });
            MetricStats {
                metric,
                count: n,
                mean,
                std,
                min: v.first().copied(),
                p05: q(0.05),
                median: q(0.5),
                p95: q(0.95),
                max: v.last().copied(),
            }
        })
        .collect()
}

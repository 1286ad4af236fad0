//! Parameter studies and Monte Carlo over any scenario key.
//!
//! A sweep file names a base scenario, axes of values for scenario keys (combined as a grid or
//! zipped), random draws (uniform, normal, log-normal; free or Latin hypercube), the task
//! each point runs (`run`, `modes`, `bode`, `statics`) and the metrics to collect from the
//! point's summary by path. [`Sweep`] turns a point's index into its scenario and evaluates
//! it into a [`Record`]; every number of a point (its parameters, its draws, its seed) derives
//! from the sweep's seed and the point's index alone, so that results do not depend on the
//! order, the number of threads or the shard that computed them.
//!
//! ```
//! let spec = r#"
//! [sweep]
//! base = "base.toml"
//! task = "modes"
//! metrics = ["frequencies_hz[0]"]
//! [[axis]]
//! key = "rod.length_m"
//! values = [0.02, 0.04]
//! "#;
//! let base = r#"
//! [rod]
//! preset = "paper_fiber"
//! [discretization]
//! cells = 10
//! "#;
//! let sweep = phrod::sweep::Sweep::from_texts(spec, "sweep.toml", base, std::path::Path::new(".")).unwrap();
//! let short = sweep.evaluate(0, None).unwrap();
//! let long = sweep.evaluate(1, None).unwrap();
//! let f = |r: &phrod::sweep::Record| r.metrics[0].as_f64().unwrap();
//! // f1 ~ 1 / L^2: twice the length, a quarter of the frequency
//! assert!((f(&short) / f(&long) - 4.0).abs() < 0.05);
//! ```

pub mod metric;
pub mod results;
pub mod sample;
pub mod spec;

use crate::run::{run, Observer, RunOptions};
use crate::scenario::overrides::{self, Override};
use crate::scenario::{Scenario, ScenarioError};
use crate::simulation::Sample;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use spec::{Spec, Task};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Most samples of a Latin hypercube (its strata are held in memory: 4 bytes per sample and
/// draw).
pub const MAX_LATIN_SAMPLES: usize = 1_000_000;

/// Why the scenario of a point cannot be built (kept in the point's [`Record`] as text).
#[derive(Debug, thiserror::Error)]
pub enum PointError {
    /// The index is past the sweep's last point.
    #[error("point {index} is not in the sweep (it has {len} points)")]
    OutOfRange {
        /// The index asked.
        index: usize,
        /// The sweep's point count.
        len: usize,
    },
    /// A relative draw of a key the base scenario does not write.
    #[error("the relative draw of `{key}` needs the key in the base scenario (a preset's value cannot be scaled): write it there")]
    NoBaseValue {
        /// The drawn key.
        key: String,
    },
    /// A relative draw of a key that holds no number.
    #[error(
        "the relative draw of `{key}` needs a number or an array of numbers there, found {found}"
    )]
    NotANumber {
        /// The drawn key.
        key: String,
        /// What the base holds there.
        found: String,
    },
    /// The point's scenario does not validate.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// What can go wrong with a sweep as a whole (a point's own failure is in its [`Record`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The sweep file is malformed or has an unknown key.
    #[error("invalid sweep file {file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// What is wrong, with its line.
        message: String,
    },
    /// A field of the sweep file has a value that cannot be used.
    #[error("sweep field `{field}` = {value}: {reason}")]
    Field {
        /// Dotted path of the field.
        field: String,
        /// The value given.
        value: String,
        /// What is expected.
        reason: String,
    },
    /// The base scenario does not accept the swept keys.
    #[error("the base scenario {base}: {message}")]
    Base {
        /// The base scenario's path.
        base: String,
        /// What is wrong.
        message: String,
    },
    /// A metric path is not in a point's summary.
    #[error("metric `{path}` is not in the {task} summary of point {index}: {message}")]
    Metric {
        /// The metric's path.
        path: String,
        /// The task.
        task: &'static str,
        /// The point.
        index: usize,
        /// What the summary has there.
        message: String,
    },
    /// A stop was requested while the point ran; it is not recorded.
    #[error("interrupted")]
    Interrupted,
    /// Reading or writing the results failed.
    #[error("{0}")]
    Results(String),
}

/// How a point ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointStatus {
    /// The task completed; its metrics are collected.
    Ok,
    /// The run completed, but its loop diverges or sits in a limit cycle (summary.json's
    /// `control.diverging` or `control.limit_cycle`): its metrics are collected and its
    /// message kept, but they describe no settled response.
    Warned,
    /// The task failed (an unstable loop, a diverged step, an analysis that cannot be done);
    /// the metrics of a run that failed part way are those of the part it ran.
    Failed,
    /// The point's scenario is invalid (a drawn length below zero, a value out of range).
    Invalid,
}

impl PointStatus {
    /// The status as `results.csv` writes it.
    pub fn name(self) -> &'static str {
        match self {
            PointStatus::Ok => "ok",
            PointStatus::Warned => "warned",
            PointStatus::Failed => "failed",
            PointStatus::Invalid => "invalid",
        }
    }
}

/// Why a completed run's result is unreliable, from its summary: a loop that diverges or
/// sits in a limit cycle.
fn unreliable(summary: &Value) -> Option<String> {
    let control = summary.get("control")?;
    ["diverging", "limit_cycle"]
        .iter()
        .find_map(|k| control.get(*k).and_then(Value::as_str).map(str::to_string))
}

/// What one point produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The point's index.
    pub index: usize,
    /// How it ended.
    pub status: PointStatus,
    /// Why it failed or is invalid.
    pub error: Option<String>,
    /// The metrics, in the order of the sweep file (null where the summary has none).
    pub metrics: Vec<Value>,
    /// Wall time of the point, s (not in `results.csv`, which must not depend on the machine).
    pub wall_s: f64,
}

/// A sweep ready to evaluate: the validated file and the base scenario's text.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The validated sweep file.
    pub spec: Spec,
    spec_text: String,
    spec_table: toml::Table,
    base_text: String,
    base_table: toml::Table,
    /// `base_table` as text, written once: the text every point's overrides apply to.
    base_table_text: String,
    base_name: String,
    base_dir: PathBuf,
    /// The base scenario's file, when the sweep was loaded from one.
    base_path: Option<PathBuf>,
    fingerprint: String,
    /// Per draw, the Latin-hypercube stratum of every sample.
    strata: Vec<Vec<u32>>,
}

/// An observer that keeps nothing and stops when asked to.
struct Quiet<'a> {
    stop: Option<&'a AtomicBool>,
}

impl Observer for Quiet<'_> {
    fn on_sample(&mut self, _: &Sample) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn on_shape(&mut self, _: f64, _: &crate::rod::Shape) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn keep_going(&self) -> bool {
        !self.stop.is_some_and(|s| s.load(Ordering::Relaxed))
    }
}

/// FNV-1a, 64 bits: a stable hash (unlike the standard library's) for the fingerprint.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl Sweep {
    /// Read a sweep file and its base scenario (a path relative to the sweep file's folder).
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        let read = |p: &Path| {
            std::fs::read_to_string(p).map_err(|source| SweepError::Io {
                path: p.display().to_string(),
                source,
            })
        };
        let text = read(path)?;
        let dir = path.parent().unwrap_or_else(|| Path::new("."));
        let spec = Spec::from_toml(&text, &path.display().to_string())?;
        let base_path = dir.join(&spec.base);
        let base = read(&base_path)?;
        let base_dir = base_path.parent().unwrap_or_else(|| Path::new("."));
        let name = base_path
            .file_stem()
            .map_or_else(|| "point".into(), |s| s.to_string_lossy().into_owned());
        let mut sweep = Self::new(spec, &text, &base, &name, base_dir)?;
        sweep.base_path = Some(base_path);
        Ok(sweep)
    }

    /// A sweep from the texts of its file and its base scenario; files named in the base
    /// scenario are read relative to `base_dir`.
    pub fn from_texts(
        spec_text: &str,
        spec_file: &str,
        base_text: &str,
        base_dir: &Path,
    ) -> Result<Sweep, SweepError> {
        let spec = Spec::from_toml(spec_text, spec_file)?;
        Self::new(spec, spec_text, base_text, "point", base_dir)
    }

    fn new(
        spec: Spec,
        spec_text: &str,
        base_text: &str,
        base_name: &str,
        base_dir: &Path,
    ) -> Result<Sweep, SweepError> {
        let base_err = |message: String| SweepError::Base {
            base: spec.base.clone(),
            message,
        };
        let mut base_table: toml::Table = toml::from_str(base_text)
            .map_err(|e| base_err(crate::scenario::toml_message(base_text, &e)))?;
        overrides::apply_to_table(&mut base_table, &spec.set)
            .map_err(|e| base_err(e.to_string()))?;
        // the fingerprint: the parsed sweep file and base (comments and layout do not count);
        // the text parsed as a spec above, so it parses as a table
        let spec_table: toml::Table = toml::from_str(spec_text).unwrap_or_default();
        let base_table_text = toml::to_string(&base_table).unwrap_or_default();
        let canon = format!(
            "{}\n--\n{}",
            toml::to_string(&spec_table).unwrap_or_default(),
            base_table_text
        );
        let fingerprint = format!("{:016x}", fnv1a(canon.as_bytes()));
        let strata = match &spec.random {
            Some(r) if r.latin_hypercube => {
                if r.samples > MAX_LATIN_SAMPLES {
                    return Err(SweepError::Field {
                        field: "random.samples".into(),
                        value: r.samples.to_string(),
                        reason: "a Latin hypercube takes at most 1000000 samples; draw freely (latin_hypercube = false) beyond".into(),
                    });
                }
                (0..r.draws.len())
                    .map(|d| {
                        sample::permutation(
                            r.samples,
                            sample::derive(spec.seed, &[u64::MAX, d as u64]),
                        )
                    })
                    .collect()
            }
            _ => Vec::new(),
        };
        let sweep = Sweep {
            spec,
            spec_text: spec_text.to_string(),
            spec_table,
            base_text: base_text.to_string(),
            base_table,
            base_table_text,
            base_name: base_name.to_string(),
            base_dir: base_dir.to_path_buf(),
            base_path: None,
            fingerprint,
            strata,
        };
        sweep.check_keys()?;
        Ok(sweep)
    }

    /// The swept keys must exist in the scenario schema and relative draws need a number in
    /// the base: checked on the first point, so that a misspelt key fails the sweep at once
    /// rather than every point.
    fn check_keys(&self) -> Result<(), SweepError> {
        let base_err = |message: String| SweepError::Base {
            base: self.spec.base.clone(),
            message,
        };
        let changes = self.changes(0).map_err(|e| base_err(e.to_string()))?;
        match self.build(&changes) {
            Err(e) if e.is_unknown_key() => Err(base_err(e.detail())),
            Err(e @ ScenarioError::NotATable { .. }) => Err(base_err(e.to_string())),
            _ => Ok(()),
        }
    }

    /// A stable hash of the sweep file and the base scenario: results of two runs join only if
    /// their fingerprints agree.
    pub fn fingerprint(&self) -> &str {
        &self.fingerprint
    }

    /// The sweep file's text, as read.
    pub fn spec_text(&self) -> &str {
        &self.spec_text
    }

    /// The sweep file parsed as a table (for records of the run, e.g. `sweep.json`).
    pub fn spec_table(&self) -> &toml::Table {
        &self.spec_table
    }

    /// The base scenario's text, as read (before `sweep.set`).
    pub fn base_text(&self) -> &str {
        &self.base_text
    }

    /// The base scenario's file, when the sweep was read with [`Sweep::load`].
    pub fn base_path(&self) -> Option<&Path> {
        self.base_path.as_deref()
    }

    /// The folder files named in the base scenario are read from.
    pub fn base_dir(&self) -> &Path {
        &self.base_dir
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.spec.points()
    }

    /// Whether the sweep has no points (never: a valid sweep has at least one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The names of the parameter columns (keys, with the unit where the key's name lacks it).
    pub fn parameter_columns(&self) -> Vec<String> {
        let name = |key: &[String], unit: &Option<String>| {
            let path = key.join(".");
            let unit = unit.clone().or_else(|| self.implied_unit(key));
            match unit {
                Some(u) => format!("{path} ({u})"),
                None => path,
            }
        };
        let mut c: Vec<String> = self
            .spec
            .axes
            .iter()
            .map(|a| name(&a.key, &a.unit))
            .collect();
        if let Some(r) = &self.spec.random {
            c.extend(r.draws.iter().map(|d| name(&d.key, &d.unit)));
        }
        if let Some(k) = &self.spec.seed_key {
            c.push(k.join("."));
        }
        c
    }

    /// The unit of a key whose name does not carry one (the controller's K~, read in the unit
    /// the base scenario gives).
    fn implied_unit(&self, key: &[String]) -> Option<String> {
        if key == ["control", "k_tilde"] {
            let unit = overrides::get(&self.base_table, &["control".into(), "k_tilde_unit".into()])
                .and_then(|v| v.as_str())
                .unwrap_or("N/m");
            return Some(unit.to_string());
        }
        None
    }

    /// The names of the metric columns.
    pub fn metric_columns(&self) -> Vec<String> {
        self.spec.metrics.iter().map(|m| m.text.clone()).collect()
    }

    /// The seed of point `index` (what `seed_key` receives): derived from the sweep's seed and
    /// the index, below 2^63 so that TOML holds it.
    pub fn point_seed(&self, index: usize) -> u64 {
        sample::derive(self.spec.seed, &[index as u64]) >> 1
    }

    /// The probability of draw `d` at sample `s`, in (0, 1).
    fn probability(&self, s: usize, d: usize) -> f64 {
        let u = sample::unit(sample::derive(self.spec.seed, &[s as u64, d as u64]));
        match self.strata.get(d) {
            Some(strata) => (strata[s] as f64 + u) / strata.len() as f64,
            None => u,
        }
    }

    /// The overrides that make point `index` from the base, in order: the axes' values, the
    /// draws, the seed. A relative draw whose key holds no number is an error.
    pub fn changes(&self, index: usize) -> Result<Vec<Override>, PointError> {
        let g = index / self.spec.samples();
        let s = index % self.spec.samples();
        let mut changes: Vec<Override> = self
            .spec
            .axes
            .iter()
            .zip(self.spec.axis_indices(g))
            .map(|(a, i)| Override {
                path: a.key.clone(),
                value: a.values[i].clone(),
            })
            .collect();
        if let Some(r) = &self.spec.random {
            let mut table = self.base_table.clone();
            overrides::apply_to_table(&mut table, &changes)?;
            for (d, draw) in r.draws.iter().enumerate() {
                let x = draw.distribution.quantile(self.probability(s, d));
                let value = if draw.relative {
                    let key = draw.key.join(".");
                    let base = overrides::get(&table, &draw.key)
                        .ok_or_else(|| PointError::NoBaseValue { key: key.clone() })?;
                    scale(base, x).ok_or_else(|| PointError::NotANumber {
                        key,
                        found: base.to_string(),
                    })?
                } else {
                    toml::Value::Float(x)
                };
                changes.push(Override {
                    path: draw.key.clone(),
                    value,
                });
            }
        }
        if let Some(k) = &self.spec.seed_key {
            changes.push(Override {
                path: k.clone(),
                value: toml::Value::Integer(self.point_seed(index) as i64),
            });
        }
        Ok(changes)
    }

    /// The parameter values of point `index`, as the scenario file would hold them (one per
    /// [`Sweep::parameter_columns`]).
    pub fn parameters(&self, index: usize) -> Result<Vec<toml::Value>, PointError> {
        Ok(self.changes(index)?.into_iter().map(|c| c.value).collect())
    }

    /// The scenario the base (with the sweep's `set`) and `changes` make: the changes are
    /// applied once, by [`Scenario::from_toml_with`], which names a changed key in its errors.
    fn build(&self, changes: &[Override]) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml_with(
            &self.base_table_text,
            changes,
            "sweep key",
            &self.base_name,
            &self.base_dir,
        )
    }

    /// The scenario of point `index`.
    pub fn scenario(&self, index: usize) -> Result<Scenario, PointError> {
        if index >= self.len() {
            return Err(PointError::OutOfRange {
                index,
                len: self.len(),
            });
        }
        let changes = self.changes(index)?;
        Ok(self.build(&changes)?)
    }

    /// Evaluate point `index` with the built-in task: nothing is written, only the record is
    /// returned. `stop` ends a run at its next step ([`SweepError::Interrupted`]).
    pub fn evaluate(&self, index: usize, stop: Option<&AtomicBool>) -> Result<Record, SweepError> {
        self.evaluate_with(index, |scenario| self.summarize(scenario, stop))
    }

    /// Evaluate point `index` with `summarize` producing its summary (as JSON): a caller that
    /// writes each point's full outputs passes its own.
    pub fn evaluate_with(
        &self,
        index: usize,
        summarize: impl FnOnce(&Scenario) -> Result<Value, String>,
    ) -> Result<Record, SweepError> {
        let start = Instant::now();
        let nulls = vec![Value::Null; self.spec.metrics.len()];
        let scenario = match self.scenario(index) {
            Ok(s) => s,
            Err(e) => {
                return Ok(Record {
                    index,
                    status: PointStatus::Invalid,
                    error: Some(e.to_string()),
                    metrics: nulls,
                    wall_s: start.elapsed().as_secs_f64(),
                })
            }
        };
        let (status, error, summary) = match summarize(&scenario) {
            Err(e) => (PointStatus::Failed, Some(e), None),
            Ok(v) => match v.get("status") {
                Some(Value::String(s)) if s == "interrupted" => {
                    return Err(SweepError::Interrupted)
                }
                Some(Value::Object(m)) if m.contains_key("failed") => (
                    PointStatus::Failed,
                    m["failed"].as_str().map(str::to_string),
                    Some(v),
                ),
                _ => match unreliable(&v) {
                    Some(why) => (PointStatus::Warned, Some(why), Some(v)),
                    None => (PointStatus::Ok, None, Some(v)),
                },
            },
        };
        let mut metrics = nulls;
        if let Some(summary) = &summary {
            for (m, out) in self.spec.metrics.iter().zip(metrics.iter_mut()) {
                match m.lookup(summary) {
                    Ok(v) => *out = v,
                    Err(e) if matches!(status, PointStatus::Ok | PointStatus::Warned) => {
                        return Err(SweepError::Metric {
                            path: m.text.clone(),
                            task: self.spec.task.name(),
                            index,
                            message: e.reason,
                        })
                    }
                    Err(_) => {}
                }
            }
        }
        Ok(Record {
            index,
            status,
            error,
            metrics,
            wall_s: start.elapsed().as_secs_f64(),
        })
    }

    /// The summary of the sweep's task on `scenario`, as JSON: a run's `summary.json`, the
    /// output of `phrod modes --json`, `bode.json` or `phrod statics --json`.
    pub fn summarize(
        &self,
        scenario: &Scenario,
        stop: Option<&AtomicBool>,
    ) -> Result<Value, String> {
        let json = |v: Result<Value, serde_json::Error>| v.map_err(|e| e.to_string());
        match &self.spec.task {
            Task::Run => {
                // the step check (a modal analysis) only where a metric reads it
                let wanted = |k: &str| {
                    self.spec
                        .metrics
                        .iter()
                        .any(|m| m.steps.first() == Some(&metric::Step::Key(k.into())))
                };
                let options = RunOptions {
                    step_check: wanted("step_accuracy") || wanted("warnings"),
                };
                let summary = run(scenario, Quiet { stop }, &options).map_err(|e| e.to_string())?;
                json(serde_json::to_value(&summary))
            }
            Task::Modes { count, preloaded } => {
                let modes =
                    crate::analysis::modes(scenario, *preloaded).map_err(|e| e.to_string())?;
                json(serde_json::to_value(
                    crate::analysis::ModesSummary::new(scenario, &modes, *count)
                        .with_tube(scenario, *count),
                ))
            }
            Task::Bode {
                from_hz,
                to_hz,
                points,
            } => {
                let bode = crate::analysis::bode(scenario, *from_hz, *to_hz, *points)
                    .map_err(|e| e.to_string())?;
                let brief = crate::analysis::BodeSummary::new(scenario, &bode)
                    .ok_or("a frequency response needs the piezo drive: add a [piezo] table")?;
                json(serde_json::to_value(brief))
            }
            Task::Statics => {
                let statics = crate::analysis::statics(scenario).map_err(|e| e.to_string())?;
                json(serde_json::to_value(crate::analysis::StaticsSummary::new(
                    scenario, &statics,
                )))
            }
        }
    }
}

/// `value` (a number or an array of numbers) times `factor`.
fn scale(value: &toml::Value, factor: f64) -> Option<toml::Value> {
    match value {
        toml::Value::Float(x) => Some(toml::Value::Float(x * factor)),
        toml::Value::Integer(i) => Some(toml::Value::Float(*i as f64 * factor)),
        toml::Value::Array(a) => a
            .iter()
            .map(|v| scale(v, factor))
            .collect::<Option<Vec<_>>>()
            .map(toml::Value::Array),
        _ => None,
    }
}

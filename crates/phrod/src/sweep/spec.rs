//! The sweep file: the base scenario, the axes, the random draws, the task and the metrics,
//! read and validated into [`Spec`]. Every field is checked here, where the type lives; an
//! unknown key, an empty axis or a distribution without its parameters is an error that names
//! it.

use super::metric::MetricPath;
use super::SweepError;
use serde::Deserialize;

/// What every point of a sweep computes.
#[derive(Debug, Clone, PartialEq)]
pub enum Task {
    /// A time simulation; metrics read from its `summary.json`.
    Run,
    /// The modes of the linearized rod (`phrod modes --json`).
    Modes {
        /// Modes to report.
        count: usize,
        /// Linearize about the preload of `[initial]`.
        preloaded: bool,
    },
    /// The frequency response (`bode.json`).
    Bode {
        /// Lowest frequency, Hz.
        from_hz: f64,
        /// Highest frequency, Hz.
        to_hz: f64,
        /// Log-spaced frequencies.
        points: usize,
    },
    /// The static equilibrium under `[initial]` (`phrod statics --json`).
    Statics,
}

impl Task {
    /// The task's name in the sweep file.
    pub fn name(&self) -> &'static str {
        match self {
            Task::Run => "run",
            Task::Modes { .. } => "modes",
            Task::Bode { .. } => "bode",
            Task::Statics => "statics",
        }
    }
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Every combination (the first axis varies slowest).
    Grid,
    /// The i-th value of every axis together (all axes of one length).
    Zip,
}

/// How an axis's values were given (for plots: a log axis for `logspace`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spacing {
    /// Listed values.
    Values,
    /// Evenly spaced.
    Linear,
    /// Evenly spaced in the logarithm.
    Log,
}

/// One swept scenario key.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scenario key.
    pub key: Vec<String>,
    /// Its values, as they would stand in the scenario file.
    pub values: Vec<toml::Value>,
    /// How they were given.
    pub spacing: Spacing,
    /// Unit for the column header, when the key's name does not carry it.
    pub unit: Option<String>,
}

/// A probability distribution of a random draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Uniform on [low, high).
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// Normal with mean and standard deviation.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        std: f64,
    },
    /// Log-normal: exp(ln(median) + sigma Z), Z standard normal.
    LogNormal {
        /// Median (> 0).
        median: f64,
        /// Standard deviation of the logarithm (> 0).
        sigma: f64,
    },
}

impl Distribution {
    /// The value at probability `u` in (0, 1): the inverse of the distribution function.
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::Normal { mean, std } => mean + std * super::sample::normal_quantile(u),
            Distribution::LogNormal { median, sigma } => {
                median * (sigma * super::sample::normal_quantile(u)).exp()
            }
        }
    }
}

/// One randomly drawn scenario key.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// Dotted scenario key.
    pub key: Vec<String>,
    /// The distribution.
    pub distribution: Distribution,
    /// The draw multiplies the key's value in the base scenario (every entry of an array by
    /// the same factor) instead of replacing it.
    pub relative: bool,
    /// Unit for the column header.
    pub unit: Option<String>,
}

/// The Monte Carlo part of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Random {
    /// Draws per combination of the axes.
    pub samples: usize,
    /// Stratify every draw's probabilities (Latin hypercube) instead of drawing them freely.
    pub latin_hypercube: bool,
    /// The drawn keys.
    pub draws: Vec<Draw>,
}

/// A validated sweep file.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Name of the sweep.
    pub name: String,
    /// Path of the base scenario as written (relative to the sweep file).
    pub base: String,
    /// What every point computes.
    pub task: Task,
    /// How the axes combine.
    pub combine: Combine,
    /// Overrides applied to every point before its own values.
    pub set: Vec<crate::scenario::overrides::Override>,
    /// The axes.
    pub axes: Vec<Axis>,
    /// The random draws.
    pub random: Option<Random>,
    /// The seed from which every point's draws and seed derive.
    pub seed: u64,
    /// A scenario key that receives every point's own seed (e.g. `control.seed`).
    pub seed_key: Option<Vec<String>>,
    /// The metrics collected from every point's summary.
    pub metrics: Vec<MetricPath>,
}

/// Most points of one sweep.
pub const MAX_POINTS: usize = 10_000_000;
/// Most values of one axis.
pub const MAX_AXIS_VALUES: usize = 1_000_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    sweep: RawSweep,
    #[serde(default)]
    axis: Vec<RawAxis>,
    random: Option<RawRandom>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: Option<String>,
    base: String,
    task: Option<TaskChoice>,
    combine: Option<Combine>,
    #[serde(default)]
    set: Vec<String>,
    seed: Option<u64>,
    seed_key: Option<String>,
    metrics: Vec<String>,
    modes: Option<RawModes>,
    bode: Option<RawBode>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum TaskChoice {
    Run,
    Modes,
    Bode,
    Statics,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModes {
    count: Option<usize>,
    preloaded: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBode {
    from_hz: Option<f64>,
    to_hz: Option<f64>,
    points: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRange {
    from: f64,
    to: f64,
    count: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    key: String,
    values: Option<Vec<toml::Value>>,
    linspace: Option<RawRange>,
    logspace: Option<RawRange>,
    integer: Option<bool>,
    unit: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRandom {
    samples: usize,
    latin_hypercube: Option<bool>,
    draw: Vec<RawDraw>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDraw {
    key: String,
    distribution: DistributionChoice,
    low: Option<f64>,
    high: Option<f64>,
    mean: Option<f64>,
    std: Option<f64>,
    median: Option<f64>,
    sigma: Option<f64>,
    relative: Option<bool>,
    unit: Option<String>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
enum DistributionChoice {
    Uniform,
    Normal,
    #[serde(alias = "log_normal")]
    Lognormal,
}

fn field(field: impl Into<String>, value: impl std::fmt::Display, reason: &str) -> SweepError {
    SweepError::Field {
        field: field.into(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

/// A dotted scenario key (`rod.length_m`).
fn key_path(name: &str, text: &str) -> Result<Vec<String>, SweepError> {
    let path: Vec<String> = text.split('.').map(|k| k.trim().to_string()).collect();
    let plain = |k: &String| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    };
    if path.iter().all(plain) {
        Ok(path)
    } else {
        Err(field(
            name,
            format!("\"{text}\""),
            "must be a dotted scenario key such as \"rod.length_m\"",
        ))
    }
}

fn range(name: &str, r: &RawRange, log: bool) -> Result<Vec<f64>, SweepError> {
    if !(1..=MAX_AXIS_VALUES).contains(&r.count) {
        return Err(field(
            format!("{name}.count"),
            r.count,
            "must lie in 1..=1000000",
        ));
    }
    for (end, v) in [("from", r.from), ("to", r.to)] {
        if !v.is_finite() || (log && v <= 0.0) {
            return Err(field(
                format!("{name}.{end}"),
                v,
                if log {
                    "must be a finite number > 0 (a logspace spaces the logarithms)"
                } else {
                    "must be a finite number"
                },
            ));
        }
    }
    let n = r.count;
    // start + i step (the ends exactly as given), in the logarithm for a logspace
    let (a, b) = if log {
        (r.from.ln(), r.to.ln())
    } else {
        (r.from, r.to)
    };
    let step = if n > 1 { (b - a) / (n - 1) as f64 } else { 0.0 };
    Ok((0..n)
        .map(|i| match (i, log) {
            (0, _) => r.from,
            (i, _) if i + 1 == n => r.to,
            (i, true) => (a + i as f64 * step).exp(),
            (i, false) => a + i as f64 * step,
        })
        .collect())
}

impl Axis {
    fn from_raw(i: usize, raw: RawAxis) -> Result<Axis, SweepError> {
        let name = format!("axis[{i}]");
        let key = key_path(&format!("{name}.key"), &raw.key)?;
        let name = format!("axis `{}`", raw.key);
        let given = [
            raw.values.is_some(),
            raw.linspace.is_some(),
            raw.logspace.is_some(),
        ];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(field(
                name,
                "",
                "needs exactly one of `values`, `linspace` or `logspace`",
            ));
        }
        let integer = raw.integer.unwrap_or(false);
        let numbers = |v: Vec<f64>| -> Result<Vec<toml::Value>, SweepError> {
            v.into_iter()
                .map(|x| {
                    if integer {
                        let r = x.round();
                        if r.abs() > 9.0e15 {
                            return Err(field(&name, x, "is too large for an integer"));
                        }
                        Ok(toml::Value::Integer(r as i64))
                    } else {
                        Ok(toml::Value::Float(x))
                    }
                })
                .collect()
        };
        let (values, spacing) = if let Some(v) = raw.values {
            if integer {
                return Err(field(
                    format!("{name}.integer"),
                    true,
                    "applies to linspace and logspace; write integers in `values` as integers",
                ));
            }
            (v, Spacing::Values)
        } else if let Some(r) = &raw.linspace {
            (
                numbers(range(&format!("{name}.linspace"), r, false)?)?,
                Spacing::Linear,
            )
        } else if let Some(r) = &raw.logspace {
            (
                numbers(range(&format!("{name}.logspace"), r, true)?)?,
                Spacing::Log,
            )
        } else {
            unreachable!("one of the three was checked above")
        };
        if values.is_empty() {
            return Err(field(
                format!("{name}.values"),
                "[]",
                "is empty: an axis needs at least one value",
            ));
        }
        if values.len() > MAX_AXIS_VALUES {
            return Err(field(
                format!("{name}.values"),
                values.len(),
                "holds more than 1000000 values",
            ));
        }
        if let Some(bad) = values.iter().find(|v| !finite(v)) {
            return Err(field(
                format!("{name}.values"),
                bad,
                "must hold finite numbers (or other scenario values)",
            ));
        }
        // an integer axis may round two values onto one: the sweep would repeat points
        if integer {
            let mut seen = values.clone();
            seen.dedup();
            if seen.len() != values.len() {
                return Err(field(
                    format!("{name}.integer"),
                    true,
                    "rounds two values onto the same integer: use fewer values or a wider range",
                ));
            }
        }
        Ok(Axis {
            key,
            values,
            spacing,
            unit: raw.unit,
        })
    }
}

fn finite(v: &toml::Value) -> bool {
    match v {
        toml::Value::Float(x) => x.is_finite(),
        toml::Value::Array(a) => a.iter().all(finite),
        toml::Value::Table(t) => t.values().all(finite),
        _ => true,
    }
}

impl Draw {
    fn from_raw(i: usize, raw: RawDraw) -> Result<Draw, SweepError> {
        let key = key_path(&format!("random.draw[{i}].key"), &raw.key)?;
        let name = format!("random draw `{}`", raw.key);
        let given: [(&str, Option<f64>); 6] = [
            ("low", raw.low),
            ("high", raw.high),
            ("mean", raw.mean),
            ("std", raw.std),
            ("median", raw.median),
            ("sigma", raw.sigma),
        ];
        let (wanted, label): (&[&str], &str) = match raw.distribution {
            DistributionChoice::Uniform => (&["low", "high"], "uniform"),
            DistributionChoice::Normal => (&["mean", "std"], "normal"),
            DistributionChoice::Lognormal => (&["median", "sigma"], "lognormal"),
        };
        for (k, v) in given {
            match (wanted.contains(&k), v) {
                (true, None) => {
                    return Err(field(
                        format!("{name}.{k}"),
                        "nothing",
                        &format!(
                            "is required by a {label} distribution ({})",
                            wanted.join(", ")
                        ),
                    ))
                }
                (false, Some(v)) => {
                    return Err(field(
                        format!("{name}.{k}"),
                        v,
                        &format!(
                            "does not belong to a {label} distribution (it takes {})",
                            wanted.join(", ")
                        ),
                    ))
                }
                (true, Some(v)) if !v.is_finite() => {
                    return Err(field(format!("{name}.{k}"), v, "must be a finite number"))
                }
                _ => {}
            }
        }
        let get = |k: &str| {
            given
                .iter()
                .find(|g| g.0 == k)
                .and_then(|g| g.1)
                .unwrap_or(0.0)
        };
        let distribution = match raw.distribution {
            DistributionChoice::Uniform => {
                let (low, high) = (get("low"), get("high"));
                if high <= low {
                    return Err(field(
                        format!("{name}.high"),
                        high,
                        &format!("must exceed low ({low})"),
                    ));
                }
                Distribution::Uniform { low, high }
            }
            DistributionChoice::Normal => {
                let std = get("std");
                if std <= 0.0 {
                    return Err(field(format!("{name}.std"), std, "must be > 0"));
                }
                Distribution::Normal {
                    mean: get("mean"),
                    std,
                }
            }
            DistributionChoice::Lognormal => {
                let (median, sigma) = (get("median"), get("sigma"));
                if median <= 0.0 {
                    return Err(field(format!("{name}.median"), median, "must be > 0"));
                }
                if sigma <= 0.0 {
                    return Err(field(format!("{name}.sigma"), sigma, "must be > 0"));
                }
                Distribution::LogNormal { median, sigma }
            }
        };
        Ok(Draw {
            key,
            distribution,
            relative: raw.relative.unwrap_or(false),
            unit: raw.unit,
        })
    }
}

impl Task {
    /// The task of `[sweep]` and its table (`[sweep.modes]`, `[sweep.bode]`), validated.
    fn from_raw(s: &RawSweep) -> Result<Task, SweepError> {
        let task = match s.task.unwrap_or(TaskChoice::Run) {
            TaskChoice::Run => Task::Run,
            TaskChoice::Modes => {
                let m = s.modes.as_ref();
                let count = m.and_then(|m| m.count).unwrap_or(10);
                if count == 0 {
                    return Err(field("sweep.modes.count", 0, "must be at least 1"));
                }
                Task::Modes {
                    count,
                    preloaded: m.and_then(|m| m.preloaded).unwrap_or(false),
                }
            }
            TaskChoice::Bode => {
                let b = s.bode.as_ref();
                Task::Bode {
                    from_hz: b.and_then(|b| b.from_hz).unwrap_or(1.0),
                    to_hz: b.and_then(|b| b.to_hz).unwrap_or(5000.0),
                    points: b.and_then(|b| b.points).unwrap_or(400),
                }
            }
            TaskChoice::Statics => Task::Statics,
        };
        for (table, wanted) in [("modes", s.modes.is_some()), ("bode", s.bode.is_some())] {
            if wanted && table != task.name() {
                return Err(field(
                    format!("sweep.{table}"),
                    "a table",
                    &format!(
                        "configures the {table} task, but the task is {}",
                        task.name()
                    ),
                ));
            }
        }
        if let Task::Bode {
            from_hz,
            to_hz,
            points,
        } = task
        {
            if !(from_hz.is_finite() && from_hz > 0.0) {
                return Err(field(
                    "sweep.bode.from_hz",
                    from_hz,
                    "must be finite and > 0",
                ));
            }
            if !(to_hz.is_finite() && to_hz > from_hz) {
                return Err(field(
                    "sweep.bode.to_hz",
                    to_hz,
                    "must be finite and above from_hz",
                ));
            }
            if !(2..=crate::analysis::MAX_FREQUENCIES).contains(&points) {
                return Err(field("sweep.bode.points", points, "must lie in 2..=100000"));
            }
        }
        Ok(task)
    }
}

impl Random {
    /// `[random]` and its `[[random.draw]]` tables, validated.
    fn from_raw(r: RawRandom) -> Result<Random, SweepError> {
        if !(1..=MAX_POINTS).contains(&r.samples) {
            return Err(field(
                "random.samples",
                r.samples,
                "must lie in 1..=10000000",
            ));
        }
        if r.draw.is_empty() {
            return Err(field(
                "random.draw",
                "[]",
                "is empty: add [[random.draw]] tables (key, distribution, its parameters)",
            ));
        }
        let draws = r
            .draw
            .into_iter()
            .enumerate()
            .map(|(i, d)| Draw::from_raw(i, d))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Random {
            samples: r.samples,
            latin_hypercube: r.latin_hypercube.unwrap_or(false),
            draws,
        })
    }
}

impl Spec {
    /// Parse and validate the text of a sweep file (`file` names it in messages).
    pub fn from_toml(text: &str, file: &str) -> Result<Spec, SweepError> {
        let raw: RawSpec = toml::from_str(text).map_err(|e| SweepError::Parse {
            file: file.to_string(),
            message: crate::scenario::toml_message(text, &e),
        })?;
        let s = raw.sweep;
        let task = Task::from_raw(&s)?;
        let set = s
            .set
            .iter()
            .map(|t| {
                t.parse().map_err(|e: crate::scenario::ScenarioError| {
                    field("sweep.set", format!("\"{t}\""), &e.to_string())
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let axes = raw
            .axis
            .into_iter()
            .enumerate()
            .map(|(i, a)| Axis::from_raw(i, a))
            .collect::<Result<Vec<_>, _>>()?;
        let combine = s.combine.unwrap_or(Combine::Grid);
        if combine == Combine::Zip {
            if let Some(a) = axes.iter().find(|a| a.values.len() != axes[0].values.len()) {
                return Err(field(
                    "sweep.combine",
                    "\"zip\"",
                    &format!(
                        "needs axes of one length: `{}` has {} values, `{}` has {}",
                        axes[0].key.join("."),
                        axes[0].values.len(),
                        a.key.join("."),
                        a.values.len()
                    ),
                ));
            }
        }
        let random = raw.random.map(Random::from_raw).transpose()?;
        if axes.is_empty() && random.is_none() {
            return Err(field(
                "axis",
                "nothing",
                "a sweep needs at least one [[axis]] or a [random] table",
            ));
        }
        let seed_key = s
            .seed_key
            .as_deref()
            .map(|k| key_path("sweep.seed_key", k))
            .transpose()?;
        let mut keys: Vec<Vec<String>> = axes.iter().map(|a| a.key.clone()).collect();
        keys.extend(
            random
                .iter()
                .flat_map(|r| r.draws.iter().map(|d| d.key.clone())),
        );
        keys.extend(seed_key.clone());
        for (i, k) in keys.iter().enumerate() {
            if keys[..i].contains(k) {
                return Err(field(
                    "axis",
                    k.join("."),
                    "is swept twice (axes, draws and seed_key must name different keys)",
                ));
            }
        }
        if s.metrics.is_empty() {
            return Err(field(
                "sweep.metrics",
                "[]",
                "is empty: name at least one value of the point's summary, e.g. \"energy.balance_max_rel_error\"",
            ));
        }
        let metrics = s
            .metrics
            .iter()
            .map(|m| m.parse::<MetricPath>())
            .collect::<Result<Vec<_>, _>>()?;
        let spec = Spec {
            name: s.name.unwrap_or_else(|| "sweep".into()),
            base: s.base,
            task,
            combine,
            set,
            axes,
            random,
            seed: s.seed.unwrap_or(1),
            seed_key,
            metrics,
        };
        let total = spec.combinations().checked_mul(spec.samples());
        match total {
            Some(n) if n <= MAX_POINTS => Ok(spec),
            _ => Err(field(
                "axis",
                format!(
                    "{} combinations x {} samples",
                    spec.combinations(),
                    spec.samples()
                ),
                "make more than 10000000 points: split the sweep",
            )),
        }
    }

    /// Combinations of the axes (1 without axes).
    pub fn combinations(&self) -> usize {
        if self.axes.is_empty() {
            return 1;
        }
        match self.combine {
            Combine::Zip => self.axes[0].values.len(),
            Combine::Grid => self
                .axes
                .iter()
                .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
                .unwrap_or(usize::MAX),
        }
    }

    /// Random draws per combination (1 without a `[random]` table).
    pub fn samples(&self) -> usize {
        self.random.as_ref().map_or(1, |r| r.samples)
    }

    /// All points.
    pub fn points(&self) -> usize {
        self.combinations() * self.samples()
    }

    /// The value index of every axis at combination `g` (the first axis varies slowest).
    pub fn axis_indices(&self, g: usize) -> Vec<usize> {
        match self.combine {
            Combine::Zip => vec![g; self.axes.len()],
            Combine::Grid => {
                let mut rest = g;
                let mut idx = vec![0; self.axes.len()];
                for (i, a) in self.axes.iter().enumerate().rev() {
                    idx[i] = rest % a.values.len();
                    rest /= a.values.len();
                }
                idx
            }
        }
    }
}

//! A control design checked under model errors (`phrod margins --uncertainty`): the plant
//! perturbed over the box of `[control.uncertainty]` (its vertices and seeded Latin-hypercube
//! points), the controller kept on the nominal model, and at each point the spectral radius
//! and the gain and phase margins of the sampled loop linearized about rest
//! ([`crate::margins`]). A point is stable when the radius is below 1.
//!
//! A perturbed plant is its scenario's table with the parameter scaled wherever it is given
//! (the tube's per-axis values, every segment's material, every damping value of the fiber)
//! and validated again, so that everything derived from it (the fiber's damping from its
//! first-mode ratio, the tube's equilibrium) follows; the controller's settings are the
//! nominal scenario's, with `[control.model]` set to the nominal tube.

use crate::actuator::PiezoTube;
use crate::control::{Range, Uncertain};
use crate::margins::SampledLoop;
use crate::plant::AnalysisError;
use crate::rod::RodBuilder;
use crate::scenario::{Scenario, ScenarioError};
use crate::sweep::sample;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Why a design check cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum RobustnessError {
    /// A perturbed scenario is invalid.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// The loop could not be linearized.
    #[error("{0}")]
    Analysis(#[from] AnalysisError),
    /// The check failed at one point of the box.
    #[error("at the point {point} of the box: {error}")]
    At {
        /// The point, in words.
        point: String,
        /// What failed there.
        error: Box<RobustnessError>,
    },
    /// The scenario cannot be checked as asked.
    #[error("{field}: {reason}")]
    Setting {
        /// The key.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

fn setting(field: impl Into<String>, reason: impl Into<String>) -> RobustnessError {
    RobustnessError::Setting {
        field: field.into(),
        reason: reason.into(),
    }
}

/// One point of the box.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Point {
    /// "nominal", "vertex" or "random".
    pub kind: &'static str,
    /// Relative deviation (value / nominal - 1) of each bounded parameter, in the box's order.
    pub deviations: Vec<(Uncertain, f64)>,
    /// Measurement delay added to the scenario's, samples.
    pub extra_delay_samples: usize,
}

impl Point {
    /// The point in words: `stiffness +5.0 %, force_factor -5.0 %, delay +1`.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = self
            .deviations
            .iter()
            .map(|(p, d)| format!("{} {:+.1} %", p.key(), 100.0 * d))
            .collect();
        if self.extra_delay_samples > 0 {
            parts.push(format!("delay +{} samples", self.extra_delay_samples));
        }
        if parts.is_empty() {
            "nominal".into()
        } else {
            parts.join(", ")
        }
    }
}

/// The loop at one point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointResult {
    /// Where.
    pub point: Point,
    /// Largest modulus of the closed-loop eigenvalues.
    pub spectral_radius: f64,
    /// Whether the radius is below 1.
    pub stable: bool,
    /// The smaller gain margin of the two axes, dB (None: no phase crossing).
    pub gain_margin_db: Option<f64>,
    /// The phase margin of smaller magnitude of the two axes, degrees (None: no gain
    /// crossing).
    pub phase_margin_deg: Option<f64>,
}

/// The check over the box.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RobustnessReport {
    /// Every point: the nominal first, then the vertices, then the random points.
    pub points: Vec<PointResult>,
    /// Index in `points` of the largest spectral radius.
    pub worst: usize,
    /// Fraction of the points with a stable loop.
    pub stable_fraction: f64,
    /// Whether every point is stable.
    pub robustly_stable: bool,
    /// The smallest gain margin over the stable points, dB.
    pub worst_gain_margin_db: Option<f64>,
    /// The phase margin of smallest magnitude over the stable points, degrees.
    pub worst_phase_margin_deg: Option<f64>,
}

/// The spectral radius over the plane of stiffness and force-factor errors (the other
/// parameters nominal).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StableRegion {
    /// Relative stiffness errors of the columns.
    pub stiffness: Vec<f64>,
    /// Relative force-factor errors of the rows.
    pub force_factor: Vec<f64>,
    /// Spectral radius, a row per force-factor error.
    pub spectral_radius: Vec<Vec<f64>>,
}

/// A controlled scenario and its uncertainty box, ready to be perturbed.
pub struct DesignCheck {
    table: toml::Table,
    dir: PathBuf,
    nominal: Scenario,
    /// (parameter, lowest, highest relative deviation).
    ranges: Vec<(Uncertain, f64, f64)>,
    delay: usize,
    random_points: usize,
    seed: u64,
}

impl DesignCheck {
    /// The check of `nominal`, validated from `text` (overrides applied) in `dir`; it needs
    /// `[piezo]`, `[control]` and `[control.uncertainty]`.
    pub fn new(text: &str, dir: &Path, nominal: &Scenario) -> Result<Self, RobustnessError> {
        let table: toml::Table =
            toml::from_str(text).map_err(|e| setting("scenario", e.to_string()))?;
        let control = nominal
            .control
            .as_ref()
            .ok_or_else(|| setting("control", "a design check needs a [control] table"))?;
        let u = control.uncertainty.as_ref().ok_or_else(|| {
            setting(
                "control.uncertainty",
                "a design check needs a [control.uncertainty] table (docs/scenarios.md)",
            )
        })?;
        let mut ranges = Vec::new();
        for b in &u.bounds {
            let field = format!("control.uncertainty.{}", b.parameter.key());
            let (low, high) = match b.range {
                Range::Relative { low, high } => (low, high),
                Range::Absolute { min, max } => {
                    let v = nominal_value(nominal, &table, b.parameter).ok_or_else(|| {
                        setting(
                            &field,
                            "an absolute bound needs the parameter's nominal value",
                        )
                    })?;
                    (min / v - 1.0, max / v - 1.0)
                }
            };
            check_applies(nominal, &table, b.parameter).map_err(|r| setting(&field, r))?;
            ranges.push((b.parameter, low, high));
        }
        Ok(DesignCheck {
            table,
            dir: dir.to_path_buf(),
            nominal: nominal.clone(),
            ranges,
            delay: u.delay_samples,
            random_points: u.random_points,
            seed: u.seed,
        })
    }

    /// The nominal point, the box's vertices (every combination of the ends of each bound
    /// of nonzero width and of the delay), then the seeded Latin-hypercube points.
    pub fn points(&self) -> Vec<Point> {
        let zero: Vec<(Uncertain, f64)> = self.ranges.iter().map(|r| (r.0, 0.0)).collect();
        let mut points = vec![Point {
            kind: "nominal",
            deviations: zero,
            extra_delay_samples: 0,
        }];
        // dimensions of the vertices: the wide bounds, and the delay if any
        let wide: Vec<usize> = (0..self.ranges.len())
            .filter(|&i| self.ranges[i].2 > self.ranges[i].1)
            .collect();
        let dims = wide.len() + usize::from(self.delay > 0);
        for corner in 0..(1usize << dims) {
            let mut deviations: Vec<(Uncertain, f64)> =
                self.ranges.iter().map(|r| (r.0, r.1)).collect();
            for (bit, &i) in wide.iter().enumerate() {
                if corner >> bit & 1 == 1 {
                    deviations[i].1 = self.ranges[i].2;
                }
            }
            let extra = if self.delay > 0 && corner >> wide.len() & 1 == 1 {
                self.delay
            } else {
                0
            };
            points.push(Point {
                kind: "vertex",
                deviations,
                extra_delay_samples: extra,
            });
        }
        // Latin hypercube: each dimension's n strata in a seeded order, a uniform draw in each
        let n = self.random_points;
        let columns = self.ranges.len() + 1;
        let orders: Vec<Vec<u32>> = (0..columns)
            .map(|d| sample::permutation(n, sample::derive(self.seed, &[d as u64])))
            .collect();
        // (i indexes every dimension's order, not one slice)
        #[allow(clippy::needless_range_loop)]
        for i in 0..n {
            let u = |d: usize| {
                let bits = sample::splitmix64(sample::derive(self.seed, &[d as u64, i as u64]));
                (orders[d][i] as f64 + sample::unit(bits)) / n as f64
            };
            let deviations = self
                .ranges
                .iter()
                .enumerate()
                .map(|(d, r)| (r.0, r.1 + (r.2 - r.1) * u(d)))
                .collect();
            let extra = ((self.delay + 1) as f64 * u(columns - 1)).floor() as usize;
            points.push(Point {
                kind: "random",
                deviations,
                extra_delay_samples: extra.min(self.delay),
            });
        }
        points
    }

    /// The scenario with its plant at `point` and its controller on the nominal model.
    pub fn perturbed(&self, point: &Point) -> Result<Scenario, RobustnessError> {
        let mut table = self.table.clone();
        for &(p, d) in &point.deviations {
            scale(&mut table, &self.nominal, p, 1.0 + d);
        }
        let mut s = Scenario::from_table(&table, &self.nominal.name, &self.dir)?;
        let drive = self
            .nominal
            .drive
            .as_ref()
            .expect("a controlled scenario has [piezo]");
        let mut control = self.nominal.control.clone().expect("checked in new");
        let design: PiezoTube = control.model.clone().unwrap_or_else(|| PiezoTube {
            hysteresis: Default::default(),
            creep: Default::default(),
            ..drive.tube.clone()
        });
        control.model = Some(design);
        control.delay_samples += point.extra_delay_samples;
        s.control = Some(control);
        Ok(s)
    }

    /// The spectral radius of the loop at `point`.
    pub fn spectral_radius(&self, point: &Point) -> Result<f64, RobustnessError> {
        spectral_radius(&self.perturbed(point)?)
    }

    /// The loop at `point`: its spectral radius and margins.
    pub fn evaluate(&self, point: Point) -> Result<PointResult, RobustnessError> {
        let s = self.perturbed(&point)?;
        let lin = SampledLoop::new(&s)?;
        let report = lin.report(lin.k_tilde())?;
        let smallest = |f: &dyn Fn(&crate::margins::AxisMargins) -> Option<f64>| {
            report
                .axes
                .iter()
                .filter_map(f)
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        };
        Ok(PointResult {
            point,
            spectral_radius: report.spectral_radius,
            stable: report.stable,
            gain_margin_db: smallest(&|m| m.gain_margin_db),
            phase_margin_deg: smallest(&|m| m.phase_margin_deg),
        })
    }

    /// Every point of [`Self::points`], in parallel; `progress` is called once per point.
    pub fn run(&self, progress: &(dyn Fn() + Sync)) -> Result<RobustnessReport, RobustnessError> {
        let points = self.points();
        let results: Vec<PointResult> = points
            .into_par_iter()
            .map(|point| {
                let described = point.describe();
                let r = self.evaluate(point).map_err(|e| RobustnessError::At {
                    point: described,
                    error: Box::new(e),
                });
                progress();
                r
            })
            .collect::<Result<_, _>>()?;
        let worst = (0..results.len())
            .max_by(|&a, &b| {
                results[a]
                    .spectral_radius
                    .total_cmp(&results[b].spectral_radius)
            })
            .unwrap_or(0);
        let stable = results.iter().filter(|r| r.stable).count();
        let over_stable = |f: &dyn Fn(&PointResult) -> Option<f64>| {
            results
                .iter()
                .filter(|r| r.stable)
                .filter_map(f)
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        };
        Ok(RobustnessReport {
            stable_fraction: stable as f64 / results.len() as f64,
            robustly_stable: stable == results.len(),
            worst_gain_margin_db: over_stable(&|r| r.gain_margin_db),
            worst_phase_margin_deg: over_stable(&|r| r.phase_margin_deg),
            worst,
            points: results,
        })
    }

    /// The spectral radius on an `n` by `n` grid of stiffness and force-factor errors over
    /// twice the box's widest bound of the two (at least +-10 %), in parallel.
    pub fn stable_region(
        &self,
        n: usize,
        progress: &(dyn Fn() + Sync),
    ) -> Result<StableRegion, RobustnessError> {
        let reach = self
            .ranges
            .iter()
            .filter(|r| matches!(r.0, Uncertain::Stiffness | Uncertain::ForceFactor))
            .map(|r| r.1.abs().max(r.2.abs()))
            .fold(0.05, f64::max);
        let span = (2.0 * reach).min(0.9);
        let axis: Vec<f64> = (0..n)
            .map(|i| -span + 2.0 * span * i as f64 / (n.max(2) - 1) as f64)
            .collect();
        let cells: Vec<(usize, usize)> = (0..n).flat_map(|r| (0..n).map(move |c| (r, c))).collect();
        let radii: Vec<f64> = cells
            .par_iter()
            .map(|&(r, c)| {
                let point = Point {
                    kind: "region",
                    deviations: vec![
                        (Uncertain::Stiffness, axis[c]),
                        (Uncertain::ForceFactor, axis[r]),
                    ],
                    extra_delay_samples: 0,
                };
                let radius = self.spectral_radius(&point);
                progress();
                radius
            })
            .collect::<Result<_, _>>()?;
        Ok(StableRegion {
            stiffness: axis.clone(),
            force_factor: axis,
            spectral_radius: radii.chunks(n).map(|r| r.to_vec()).collect(),
        })
    }
}

/// The spectral radius of a controlled scenario's sampled loop at its own K~ (a perturbed
/// one from [`DesignCheck::perturbed`]).
pub fn spectral_radius(s: &Scenario) -> Result<f64, RobustnessError> {
    let lin = SampledLoop::new(s)?;
    let vals = lin.eigenvalues(lin.k_tilde())?;
    Ok(vals.first().map_or(0.0, |v| v.norm()))
}

/// A TOML number (float or integer) as f64.
fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or(v.as_integer().map(|i| i as f64))
}

/// The nominal value of `p` (axis 1's for the tube's per-axis values).
fn nominal_value(s: &Scenario, table: &toml::Table, p: Uncertain) -> Option<f64> {
    let drive = s.drive.as_ref();
    let tube = drive.map(|d| &d.tube);
    match p {
        Uncertain::Stiffness => tube.map(|t| t.axis1.stiffness),
        Uncertain::ForceFactor => tube.map(|t| t.axis1.force_factor),
        Uncertain::Mass => tube.map(|t| t.mass),
        Uncertain::Damping => tube.map(|t| t.axis1.damping),
        Uncertain::AmplifierGain => drive.map(|d| d.amplifier_gain),
        Uncertain::YoungsModulus => Some(s.rod.youngs_modulus),
        Uncertain::Density => Some(s.rod.density),
        Uncertain::DampingRatio => {
            get(table, &["rod", "damping", "first_mode_damping_ratio"]).and_then(number)
        }
    }
}

/// Why `p` cannot be varied in this scenario, if it cannot.
fn check_applies(s: &Scenario, table: &toml::Table, p: Uncertain) -> Result<(), String> {
    match p {
        Uncertain::DampingRatio => {
            let given = DAMPING_KEYS
                .iter()
                .any(|k| get(table, &["rod", "damping", k]).is_some());
            if given {
                Ok(())
            } else {
                Err("the fiber's damping is not given by value ([rod.damping] \
                     first_mode_damping_ratio or Kelvin-Voigt values): nothing to vary"
                    .into())
            }
        }
        _ if s.drive.is_none() => Err("needs a [piezo] table".into()),
        _ => Ok(()),
    }
}

/// The damping values of `[rod.damping]` that scale together.
const DAMPING_KEYS: [&str; 4] = [
    "first_mode_damping_ratio",
    "kelvin_voigt_shear_extension_n_s",
    "kelvin_voigt_bending_torsion_n_m2_s",
    "air_drag_n_s_per_m2",
];

fn get<'a>(table: &'a toml::Table, path: &[&str]) -> Option<&'a toml::Value> {
    let (last, parents) = path.split_last()?;
    let mut at = table;
    for k in parents {
        at = at.get(*k)?.as_table()?;
    }
    at.get(*last)
}

/// The table at `path`, created if missing.
fn table_at<'a>(table: &'a mut toml::Table, path: &[&str]) -> &'a mut toml::Table {
    let mut at = table;
    for k in path {
        at = at
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("a validated scenario's sections are tables");
    }
    at
}

/// Multiply the number or the numbers of `key` in `t` by `f`; whether it was there.
fn scale_key(t: &mut toml::Table, key: &str, f: f64) -> bool {
    let times = |v: &mut toml::Value| {
        if let Some(x) = number(v) {
            *v = toml::Value::Float(x * f);
        }
    };
    match t.get_mut(key) {
        Some(toml::Value::Array(a)) => {
            a.iter_mut().for_each(times);
            true
        }
        Some(v) => {
            times(v);
            true
        }
        None => false,
    }
}

fn pair(v: [f64; 2]) -> toml::Value {
    toml::Value::Array(vec![toml::Value::Float(v[0]), toml::Value::Float(v[1])])
}

/// Scale `p` by `f` in a scenario's table wherever it is given (the validated `nominal`
/// supplies the values a preset gave).
fn scale(table: &mut toml::Table, nominal: &Scenario, p: Uncertain, f: f64) {
    let tube = nominal.drive.as_ref().map(|d| &d.tube);
    let piezo = |table: &mut toml::Table, key: &str, v: toml::Value| {
        table_at(table, &["piezo"]).insert(key.into(), v);
    };
    match (p, tube) {
        (Uncertain::Stiffness, Some(t)) => piezo(
            table,
            "stiffness_n_per_m",
            pair([t.axis1.stiffness * f, t.axis2.stiffness * f]),
        ),
        (Uncertain::ForceFactor, Some(t)) => piezo(
            table,
            "force_factor_n_per_v",
            pair([t.axis1.force_factor * f, t.axis2.force_factor * f]),
        ),
        (Uncertain::Mass, Some(t)) => piezo(table, "mass_kg", toml::Value::Float(t.mass * f)),
        (Uncertain::Damping, Some(t)) => {
            piezo(
                table,
                "damping_n_s_per_m",
                pair([t.axis1.damping * f, t.axis2.damping * f]),
            );
            scale_key(table_at(table, &["piezo"]), "damping_xy_n_s_per_m", f);
        }
        (Uncertain::AmplifierGain, Some(_)) => {
            let gain = nominal.drive.as_ref().map_or(1.0, |d| d.amplifier_gain);
            piezo(table, "amplifier_gain", toml::Value::Float(gain * f));
        }
        (Uncertain::YoungsModulus, _) | (Uncertain::Density, _) => {
            let (key, also) = if p == Uncertain::Density {
                ("density_kg_m3", None)
            } else {
                ("youngs_modulus_pa", Some("shear_modulus_pa"))
            };
            let rod = table_at(table, &["rod"]);
            if !scale_key(rod, key, f) {
                // the preset's material (the only preset is the paper's fiber)
                let preset = RodBuilder::paper_fiber()
                    .build()
                    .expect("the preset is valid");
                let v = if p == Uncertain::Density {
                    preset.density
                } else {
                    preset.youngs_modulus
                };
                rod.insert(key.into(), toml::Value::Float(v * f));
            }
            let mut tables: Vec<&mut toml::Table> = vec![];
            if let Some(toml::Value::Array(segments)) = rod.get_mut("segment") {
                tables.extend(segments.iter_mut().filter_map(|s| s.as_table_mut()));
            }
            for t in tables {
                scale_key(t, key, f);
                if let Some(k) = also {
                    scale_key(t, k, f);
                }
            }
            if let Some(k) = also {
                scale_key(table_at(table, &["rod"]), k, f);
            }
        }
        (Uncertain::DampingRatio, _) => {
            let damping = table_at(table, &["rod", "damping"]);
            for k in DAMPING_KEYS {
                scale_key(damping, k, f);
            }
        }
        // without a tube there is nothing to scale (refused in `new`)
        (_, None) => {}
    }
}

//! Least-squares identification: parameters of a scenario (Kelvin-Voigt damping, piezo mass,
//! stiffness, damping, force factor, Young's modulus) fitted to measured data by
//! Levenberg-Marquardt (the `levenberg-marquardt` crate), with residuals from full simulations
//! and a forward-difference Jacobian computed in parallel (rayon), one simulation per
//! parameter.
//!
//! Parameters are scaled: positive ones that span decades (damping) in log space, the others
//! relative to their initial value; bounds are enforced by projection. Each signal's residual is
//! divided by the spread of the measurement, so experiments and signals weigh alike. At the
//! optimum the covariance is $s^2 (J^T J)^{-1}$ with $s^2 = \|r\|^2 / (m - n)$; a parameter whose
//! relative standard error exceeds 50 % or whose column of J is (numerically) dependent on the
//! others is reported as not identifiable.

use super::data::{DataSet, Measured, Quantity};
use crate::run::{run, Recorder, RunOptions, RunStatus};
use crate::scenario::Scenario;
use crate::simulation::Sample;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Mutex;

/// A parameter that can be fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ParameterKind {
    /// Bse diagonal entry 0..3, N s.
    ShearExtension(usize),
    /// Bbt diagonal entry 0..3, N m^2 s.
    BendingTorsion(usize),
    /// Tube mass, kg.
    PiezoMass,
    /// Tube stiffness (both axes), N/m.
    PiezoStiffness,
    /// Tube damping (both axes), N s/m.
    PiezoDamping,
    /// Force factor (both axes), N/V.
    PiezoForceFactor,
    /// Young's modulus of the rod, Pa.
    YoungsModulus,
    /// Total stiffness of the tube's slip elements, N/m (each element's width f_i / k_i kept).
    HysteresisStiffness,
    /// Largest slip threshold, N (the others in proportion).
    HysteresisThreshold,
    /// Slip relaxation time, s.
    HysteresisSlipTime,
    /// Total creep compliance, m/N (the elements' shares kept).
    CreepCompliance,
    /// Shortest creep time constant, s (the others in proportion).
    CreepTime,
}

impl ParameterKind {
    /// Parse a name used in configuration files.
    /// Every parameter, in the order of the documentation.
    pub const ALL: [ParameterKind; 16] = [
        Self::ShearExtension(0),
        Self::ShearExtension(1),
        Self::ShearExtension(2),
        Self::BendingTorsion(0),
        Self::BendingTorsion(1),
        Self::BendingTorsion(2),
        Self::PiezoMass,
        Self::PiezoStiffness,
        Self::PiezoDamping,
        Self::PiezoForceFactor,
        Self::YoungsModulus,
        Self::HysteresisStiffness,
        Self::HysteresisThreshold,
        Self::HysteresisSlipTime,
        Self::CreepCompliance,
        Self::CreepTime,
    ];
    /// The parameter of a configuration name.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "kelvin_voigt_shear_x" => Self::ShearExtension(0),
            "kelvin_voigt_shear_y" => Self::ShearExtension(1),
            "kelvin_voigt_extension" => Self::ShearExtension(2),
            "kelvin_voigt_bending_x" => Self::BendingTorsion(0),
            "kelvin_voigt_bending_y" => Self::BendingTorsion(1),
            "kelvin_voigt_torsion" => Self::BendingTorsion(2),
            "piezo_mass_kg" => Self::PiezoMass,
            "piezo_stiffness_n_per_m" => Self::PiezoStiffness,
            "piezo_damping_n_s_per_m" => Self::PiezoDamping,
            "piezo_force_factor_n_per_v" => Self::PiezoForceFactor,
            "youngs_modulus_pa" => Self::YoungsModulus,
            "piezo_hysteresis_stiffness_n_per_m" => Self::HysteresisStiffness,
            "piezo_hysteresis_threshold_n" => Self::HysteresisThreshold,
            "piezo_hysteresis_slip_time_s" => Self::HysteresisSlipTime,
            "piezo_creep_compliance_m_per_n" => Self::CreepCompliance,
            "piezo_creep_time_constant_s" => Self::CreepTime,
            _ => return None,
        })
    }
    /// The configuration name.
    pub fn name(self) -> &'static str {
        match self {
            Self::ShearExtension(0) => "kelvin_voigt_shear_x",
            Self::ShearExtension(1) => "kelvin_voigt_shear_y",
            Self::ShearExtension(_) => "kelvin_voigt_extension",
            Self::BendingTorsion(0) => "kelvin_voigt_bending_x",
            Self::BendingTorsion(1) => "kelvin_voigt_bending_y",
            Self::BendingTorsion(_) => "kelvin_voigt_torsion",
            Self::PiezoMass => "piezo_mass_kg",
            Self::PiezoStiffness => "piezo_stiffness_n_per_m",
            Self::PiezoDamping => "piezo_damping_n_s_per_m",
            Self::PiezoForceFactor => "piezo_force_factor_n_per_v",
            Self::YoungsModulus => "youngs_modulus_pa",
            Self::HysteresisStiffness => "piezo_hysteresis_stiffness_n_per_m",
            Self::HysteresisThreshold => "piezo_hysteresis_threshold_n",
            Self::HysteresisSlipTime => "piezo_hysteresis_slip_time_s",
            Self::CreepCompliance => "piezo_creep_compliance_m_per_n",
            Self::CreepTime => "piezo_creep_time_constant_s",
        }
    }
    /// Whether it is a damping coefficient (fitted in log space by default).
    pub fn is_damping(self) -> bool {
        matches!(
            self,
            Self::ShearExtension(_)
                | Self::BendingTorsion(_)
                | Self::PiezoDamping
                | Self::HysteresisSlipTime
                | Self::CreepTime
        )
    }
    /// Set the parameter in a scenario.
    pub fn apply(self, s: &mut Scenario, v: f64) {
        let drive = s.drive.as_mut();
        match self {
            Self::ShearExtension(i) => s.rod.damping.shear_extension[i] = v,
            Self::BendingTorsion(i) => s.rod.damping.bending_torsion[i] = v,
            Self::YoungsModulus => {
                let ratio = s.rod.shear_modulus / s.rod.youngs_modulus;
                s.rod.youngs_modulus = v;
                s.rod.shear_modulus = ratio * v;
            }
            Self::PiezoMass => {
                if let Some(d) = drive {
                    d.tube.mass = v;
                }
            }
            Self::PiezoStiffness => {
                if let Some(d) = drive {
                    d.tube.axis1.stiffness = v;
                    d.tube.axis2.stiffness = v;
                }
            }
            Self::PiezoDamping => {
                if let Some(d) = drive {
                    d.tube.axis1.damping = v;
                    d.tube.axis2.damping = v;
                }
            }
            Self::PiezoForceFactor => {
                if let Some(d) = drive {
                    d.tube.axis1.force_factor = v;
                    d.tube.axis2.force_factor = v;
                }
            }
            Self::HysteresisStiffness
            | Self::HysteresisThreshold
            | Self::HysteresisSlipTime
            | Self::CreepCompliance
            | Self::CreepTime => {
                if let Some(d) = drive {
                    let t = &mut d.tube;
                    match self {
                        Self::HysteresisStiffness => t.hysteresis.set_total_stiffness(v),
                        Self::HysteresisThreshold => t.hysteresis.set_max_threshold(v),
                        Self::HysteresisSlipTime => t.hysteresis.slip_time = v,
                        Self::CreepCompliance => t.creep.set_compliance(v),
                        _ => t.creep.set_shortest_time(v),
                    }
                    // a compensator that inverts the plant's model keeps its own (identified
                    // or given) model: the parameter is the plant's
                }
            }
        }
    }
    /// Whether the scenario has this parameter (piezo parameters need `[piezo]`, hysteresis
    /// and creep parameters its elements).
    pub fn applies_to(self, s: &Scenario) -> bool {
        let tube = s.drive.as_ref().map(|d| &d.tube);
        match self {
            Self::PiezoMass
            | Self::PiezoStiffness
            | Self::PiezoDamping
            | Self::PiezoForceFactor => tube.is_some(),
            Self::HysteresisStiffness | Self::HysteresisThreshold | Self::HysteresisSlipTime => {
                tube.is_some_and(|t| !t.hysteresis.is_empty())
            }
            Self::CreepCompliance | Self::CreepTime => tube.is_some_and(|t| !t.creep.is_empty()),
            _ => true,
        }
    }
    /// What a scenario needs for this parameter, in words.
    pub fn needs(self) -> &'static str {
        match self {
            Self::HysteresisStiffness | Self::HysteresisThreshold | Self::HysteresisSlipTime => {
                "[piezo.hysteresis]"
            }
            Self::CreepCompliance | Self::CreepTime => "[piezo.creep]",
            _ => "[piezo]",
        }
    }
}

/// A parameter to fit: initial value and bounds (SI), scaling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParameter {
    /// Which.
    pub kind: ParameterKind,
    /// Initial value.
    pub initial: f64,
    /// Lower bound (> 0).
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Fit in log space.
    pub log: bool,
}

impl FitParameter {
    fn scaled(&self, v: f64) -> f64 {
        if self.log {
            v.ln()
        } else {
            v / self.initial
        }
    }
    fn unscaled(&self, t: f64) -> f64 {
        let v = if self.log { t.exp() } else { t * self.initial };
        v.clamp(self.lower, self.upper)
    }
}

/// An experiment: a scenario, its measurements, and whether it is used for fitting.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Name.
    pub name: String,
    /// The scenario simulated.
    pub scenario: Scenario,
    /// The measurements.
    pub data: DataSet,
    /// Used for identification (true) or only for validation.
    pub identification: bool,
}

/// An identification that cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// A simulation failed.
    #[error("experiment `{experiment}`: simulation failed: {reason}")]
    Simulation {
        /// Experiment.
        experiment: String,
        /// Why.
        reason: String,
    },
    /// The data do not fit the experiment.
    #[error("experiment `{experiment}`: {reason}")]
    Data {
        /// Experiment.
        experiment: String,
        /// Why.
        reason: String,
    },
    /// A stop was requested (Ctrl-C) before the fit ended.
    #[error("interrupted after {simulations} simulations")]
    Interrupted {
        /// Simulations run before the stop.
        simulations: usize,
    },
    /// A fit setting out of its range.
    #[error("{field} {reason}")]
    Setting {
        /// The setting, e.g. `fit.fd_step`.
        field: &'static str,
        /// What is expected, with the value given.
        reason: String,
    },
    /// Bad parameter settings.
    #[error("parameter `{name}`: {reason}")]
    Parameter {
        /// Parameter.
        name: String,
        /// Why.
        reason: String,
    },
}

/// Settings of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    /// Maximum residual evaluations (LM's patience is derived from it).
    pub max_evaluations: usize,
    /// Forward-difference step in the scaled parameters.
    pub fd_step: f64,
}

impl FitSettings {
    /// Check the settings: at least one evaluation (at most 100000), a step in (0, 0.5].
    pub fn check(&self) -> Result<(), IdentifyError> {
        if !(1..=100_000).contains(&self.max_evaluations) {
            return Err(IdentifyError::Setting {
                field: "fit.max_evaluations",
                reason: format!("must lie in 1..=100000, got {}", self.max_evaluations),
            });
        }
        if !(self.fd_step.is_finite() && self.fd_step > 0.0 && self.fd_step <= 0.5) {
            return Err(IdentifyError::Setting {
                field: "fit.fd_step",
                reason: format!("must be a number in (0, 0.5], got {}", self.fd_step),
            });
        }
        Ok(())
    }
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            max_evaluations: 100,
            fd_step: 1e-5,
        }
    }
}

/// A fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterResult {
    /// Name.
    pub name: String,
    /// Initial value.
    pub initial: f64,
    /// Identified value.
    pub value: f64,
    /// Standard error.
    pub std_error: f64,
    /// Standard error relative to the value.
    pub relative_std_error: f64,
    /// Whether the data determine it.
    pub identifiable: bool,
    /// Whether the identified value sits on the lower or upper bound: the data push it out
    /// of the range given, and the local linearization gives it no standard error.
    pub at_bound: bool,
}

/// How well an experiment is reproduced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentFit {
    /// Name.
    pub name: String,
    /// "identification" or "validation".
    pub role: String,
    /// Fit percentage per signal, 100 (1 - |y - y_model| / |y - mean(y)|).
    pub fit_percent: Vec<(Quantity, f64)>,
}

/// The result of an identification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// The parameters.
    pub parameters: Vec<ParameterResult>,
    /// Correlation matrix of the estimates.
    pub correlation: Vec<Vec<f64>>,
    /// Fit per experiment.
    pub experiments: Vec<ExperimentFit>,
    /// Why the optimizer stopped.
    pub termination: String,
    /// Residual evaluations by the optimizer.
    pub evaluations: usize,
    /// Simulations run in all.
    pub simulations: usize,
    /// Final sum of squared scaled residuals.
    pub cost: f64,
    /// A TOML fragment with the identified values, to paste into a scenario.
    pub toml_fragment: String,
}

/// Simulate `scenario` and return each measured quantity of `data` at the data's times.
pub fn simulate_outputs(
    scenario: &Scenario,
    data: &DataSet,
    name: &str,
) -> Result<Vec<Vec<f64>>, IdentifyError> {
    let mut s = scenario.clone();
    s.record_every = 1;
    s.shape_snapshots = 0;
    // the fit differences simulations: every step converges to rtol, so that the outputs
    // are smooth in the parameters (an error test relative to the step's truncation error
    // would let them jump by Newton's error where the iteration count changes)
    s.solver.newton_fraction = 0.0;
    let mut keep = Recorder::default();
    let summary =
        run(&s, &mut keep, &RunOptions::UNCHECKED).map_err(|e| IdentifyError::Simulation {
            experiment: name.into(),
            reason: e.to_string(),
        })?;
    if let RunStatus::Failed(reason) = summary.status {
        return Err(IdentifyError::Simulation {
            experiment: name.into(),
            reason: reason.to_string(),
        });
    }
    let samples = keep.samples;
    let rest = summary.rest_tip_position_m;
    let value = |smp: &Sample, q: Quantity| -> f64 {
        match q {
            Quantity::TipX => smp.tip[0] - rest[0],
            Quantity::TipY => smp.tip[1] - rest[1],
            Quantity::PiezoX => smp.piezo.map_or(0.0, |p| p[0]),
            Quantity::PiezoY => smp.piezo.map_or(0.0, |p| p[1]),
        }
    };
    let times: Vec<f64> = samples.iter().map(|s| s.time).collect();
    Ok(data
        .signals
        .iter()
        .map(|sig| {
            data.time
                .iter()
                .map(|&t| {
                    let i = times.partition_point(|&x| x <= t).clamp(1, times.len() - 1);
                    let (t0, t1) = (times[i - 1], times[i]);
                    let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                    (1.0 - w) * value(&samples[i - 1], sig.quantity)
                        + w * value(&samples[i], sig.quantity)
                })
                .collect()
        })
        .collect())
}

/// The standard deviation of `values` about their mean (the scale of a signal's residuals).
pub fn spread(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// Synthetic measurements: simulate `scenario`, sample `quantities` at every time step and add
/// Gaussian noise of `noise` times each signal's spread (seeded).
pub fn synthesize(
    scenario: &Scenario,
    quantities: &[Quantity],
    noise: f64,
    seed: u64,
) -> Result<DataSet, IdentifyError> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(IdentifyError::Setting {
            field: "noise",
            reason: format!(
                "must be a finite number >= 0 (relative to each signal's spread), got {noise}"
            ),
        });
    }
    if let Some(q) = quantities
        .iter()
        .find(|q| matches!(q, Quantity::PiezoX | Quantity::PiezoY) && scenario.drive.is_none())
    {
        return Err(IdentifyError::Data {
            experiment: scenario.name.clone(),
            reason: format!("`{}` needs a [piezo] table in the scenario", q.name()),
        });
    }
    if quantities.is_empty() {
        return Err(IdentifyError::Setting {
            field: "signals",
            reason: "must name at least one of tip_x, tip_y, piezo_x, piezo_y".into(),
        });
    }
    let time: Vec<f64> = (0..=scenario.steps())
        .map(|i| i as f64 * scenario.dt)
        .collect();
    let template = DataSet {
        time: time.clone(),
        signals: quantities
            .iter()
            .map(|q| Measured {
                quantity: *q,
                values: vec![],
            })
            .collect(),
    };
    let clean = simulate_outputs(scenario, &template, &scenario.name)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let signals = quantities
        .iter()
        .zip(clean)
        .map(|(q, v)| {
            let std = (noise * spread(&v)).max(0.0);
            let values = match Normal::new(0.0, std) {
                Ok(n) if std > 0.0 => v.iter().map(|x| x + n.sample(&mut rng)).collect(),
                _ => v,
            };
            Measured {
                quantity: *q,
                values,
            }
        })
        .collect();
    Ok(DataSet { time, signals })
}

/// Fit percentage of `model` to `measured`.
pub fn fit_percent(measured: &[f64], model: &[f64]) -> f64 {
    crate::rod::reference::fit_percent(model, measured)
}

struct Problem<'a> {
    experiments: &'a [Experiment],
    params: &'a [FitParameter],
    theta: DVector<f64>,
    scales: Vec<Vec<f64>>,
    fd_step: f64,
    simulations: Mutex<usize>,
    cache: Mutex<Option<(DVector<f64>, DVector<f64>)>>,
    failure: Mutex<Option<IdentifyError>>,
    progress: &'a (dyn Fn(usize, f64) + Sync),
    stop: Option<&'a std::sync::atomic::AtomicBool>,
}

impl Problem<'_> {
    fn scenario(&self, e: &Experiment, theta: &DVector<f64>) -> Scenario {
        let mut s = e.scenario.clone();
        for (p, t) in self.params.iter().zip(theta.iter()) {
            p.kind.apply(&mut s, p.unscaled(*t));
        }
        s
    }
    fn residuals_at(&self, theta: &DVector<f64>) -> Result<DVector<f64>, IdentifyError> {
        if let Some((t, r)) = self.cache.lock().expect("no poisoning").as_ref() {
            if t == theta {
                return Ok(r.clone());
            }
        }
        let r = self.evaluate(theta, true)?;
        *self.cache.lock().expect("no poisoning") = Some((theta.clone(), r.clone()));
        (self.progress)(
            *self.simulations.lock().expect("no poisoning"),
            r.norm_squared(),
        );
        Ok(r)
    }
    fn record_failure(&self, e: IdentifyError) {
        let mut f = self.failure.lock().expect("no poisoning");
        if f.is_none() {
            *f = Some(e);
        }
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        // project onto the bounds
        self.theta = DVector::from_iterator(
            x.len(),
            x.iter()
                .zip(self.params)
                .map(|(t, p)| p.scaled(p.unscaled(*t))),
        );
    }
    fn params(&self) -> DVector<f64> {
        self.theta.clone()
    }
    fn residuals(&self) -> Option<DVector<f64>> {
        match self.residuals_at(&self.theta) {
            Ok(r) => Some(r),
            Err(e) => {
                self.record_failure(e);
                None
            }
        }
    }
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let base = self
            .residuals_at(&self.theta)
            .map_err(|e| self.record_failure(e))
            .ok()?;
        let columns: Vec<Result<DVector<f64>, IdentifyError>> = (0..self.params.len())
            .into_par_iter()
            .map(|j| {
                let mut t = self.theta.clone();
                // step inward near the upper bound
                let p = &self.params[j];
                let step = if p.unscaled(t[j] + self.fd_step) < p.upper {
                    self.fd_step
                } else {
                    -self.fd_step
                };
                t[j] += step;
                let r = self.evaluate(&t, false)?;
                Ok((r - &base) / step)
            })
            .collect();
        let mut jac = DMatrix::zeros(base.len(), self.params.len());
        for (j, c) in columns.into_iter().enumerate() {
            match c {
                Ok(c) => jac.set_column(j, &c),
                Err(e) => {
                    self.record_failure(e);
                    return None;
                }
            }
        }
        Some(jac)
    }
}

impl Problem<'_> {
    /// The scaled residuals of experiment `k` (index into `experiments`) at `theta`.
    fn experiment_residual(
        &self,
        k: usize,
        e: &Experiment,
        theta: &DVector<f64>,
    ) -> Result<Vec<f64>, IdentifyError> {
        if self
            .stop
            .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
        {
            return Err(IdentifyError::Interrupted {
                simulations: *self.simulations.lock().expect("no poisoning"),
            });
        }
        let out = simulate_outputs(&self.scenario(e, theta), &e.data, &e.name)?;
        *self.simulations.lock().expect("no poisoning") += 1;
        let mut r = Vec::new();
        for (j, (sig, model)) in e.data.signals.iter().zip(&out).enumerate() {
            let scale = self.scales[k][j];
            r.extend(sig.values.iter().zip(model).map(|(y, m)| (m - y) / scale));
        }
        if let Some(i) = r.iter().position(|v| !v.is_finite()) {
            let values: Vec<String> = self
                .params
                .iter()
                .zip(theta.iter())
                .map(|(p, t)| format!("{} = {:e}", p.kind.name(), p.unscaled(*t)))
                .collect();
            return Err(IdentifyError::Data {
                experiment: e.name.clone(),
                reason: format!(
                    "the model gives a non-finite value at data row {} with {}",
                    i + 1,
                    values.join(", ")
                ),
            });
        }
        Ok(r)
    }

    /// All identification residuals at `theta`, the experiments simulated in parallel or not
    /// (the Jacobian already runs its columns in parallel).
    fn evaluate(
        &self,
        theta: &DVector<f64>,
        parallel: bool,
    ) -> Result<DVector<f64>, IdentifyError> {
        let chosen: Vec<(usize, &Experiment)> = self
            .experiments
            .iter()
            .enumerate()
            .filter(|(_, e)| e.identification)
            .collect();
        let parts: Vec<Result<Vec<f64>, IdentifyError>> = if parallel {
            chosen
                .par_iter()
                .map(|(k, e)| self.experiment_residual(*k, e, theta))
                .collect()
        } else {
            chosen
                .iter()
                .map(|(k, e)| self.experiment_residual(*k, e, theta))
                .collect()
        };
        let mut all = Vec::new();
        for p in parts {
            all.extend(p?);
        }
        Ok(DVector::from_vec(all))
    }
}

/// Check that the data cover each experiment and the parameters apply.
pub(crate) fn validate(
    experiments: &[Experiment],
    params: &[FitParameter],
) -> Result<(), IdentifyError> {
    if experiments.is_empty() {
        return Err(IdentifyError::Data {
            experiment: "(all)".into(),
            reason: "no experiment given".into(),
        });
    }
    for (i, e) in experiments.iter().enumerate() {
        let plain = !e.name.is_empty()
            && e.name.len() <= 64
            && !e.name.starts_with('.')
            && e.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if !plain {
            return Err(IdentifyError::Data {
                experiment: crate::scenario::quoted(&e.name),
                reason: "the name must be a plain file name: 1 to 64 letters, digits, '_', '-' or '.', not starting with '.' (it names the output files)".into(),
            });
        }
        if experiments[..i].iter().any(|o| o.name == e.name) {
            return Err(IdentifyError::Data {
                experiment: e.name.clone(),
                reason: "two experiments have this name".into(),
            });
        }
    }
    if params.is_empty() {
        return Err(IdentifyError::Parameter {
            name: "(none)".into(),
            reason: "no parameter to fit: give at least one [[parameter]]".into(),
        });
    }
    for (i, p) in params.iter().enumerate() {
        if params[..i].iter().any(|o| o.kind == p.kind) {
            return Err(IdentifyError::Parameter {
                name: p.kind.name().into(),
                reason: "is listed twice".into(),
            });
        }
    }
    for e in experiments {
        let last = *e.data.time.last().unwrap_or(&0.0);
        if last + e.scenario.dt < e.scenario.duration {
            return Err(IdentifyError::Data {
                experiment: e.name.clone(),
                reason: format!("the data end at t = {last} s, before the experiment's {} s (the CSV is shorter than the experiment)", e.scenario.duration),
            });
        }
        if e.data.time[0] < 0.0 || last > e.scenario.duration + 1e-9 {
            return Err(IdentifyError::Data {
                experiment: e.name.clone(),
                reason: format!(
                    "data times {}..{last} s lie outside the experiment's 0..{} s",
                    e.data.time[0], e.scenario.duration
                ),
            });
        }
        for s in &e.data.signals {
            if matches!(s.quantity, Quantity::PiezoX | Quantity::PiezoY)
                && e.scenario.drive.is_none()
            {
                return Err(IdentifyError::Data {
                    experiment: e.name.clone(),
                    reason: format!(
                        "`{}` measured but the scenario has no [piezo]",
                        s.quantity.name()
                    ),
                });
            }
        }
    }
    if !experiments.iter().any(|e| e.identification) {
        return Err(IdentifyError::Data {
            experiment: "(all)".into(),
            reason: "no experiment has role = \"identification\"".into(),
        });
    }
    for p in params {
        let name = p.kind.name().to_string();
        if !(p.lower > 0.0 && p.lower <= p.initial && p.initial <= p.upper && p.upper.is_finite()) {
            return Err(IdentifyError::Parameter {
                name,
                reason: format!(
                    "needs 0 < lower <= initial <= upper, got {} <= {} <= {}",
                    p.lower, p.initial, p.upper
                ),
            });
        }
        if let Some(e) = experiments.iter().find(|e| !p.kind.applies_to(&e.scenario)) {
            return Err(IdentifyError::Parameter {
                name,
                reason: format!("experiment `{}` has no {}", e.name, p.kind.needs()),
            });
        }
    }
    Ok(())
}

/// Why the optimizer stopped, in words.
fn termination_text(t: &levenberg_marquardt::TerminationReason) -> String {
    use levenberg_marquardt::TerminationReason as T;
    match t {
        T::User(why) => format!("stopped: {why}"),
        T::Numerical(why) => format!("numerical failure: {why}"),
        T::ResidualsZero => "converged: the residuals are zero".into(),
        T::Orthogonal => "converged: the residuals are orthogonal to the Jacobian".into(),
        T::Converged { ftol, xtol } => match (ftol, xtol) {
            (true, true) => "converged: cost and parameters no longer change".into(),
            (true, false) => "converged: the cost no longer changes".into(),
            _ => "converged: the parameters no longer change".into(),
        },
        T::NoImprovementPossible(why) => format!("no further improvement possible: {why}"),
        T::LostPatience => "stopped: the evaluation budget (fit.max_evaluations) is spent".into(),
        T::NoParameters => "no parameters".into(),
        T::NoResiduals => "no residuals".into(),
        T::WrongDimensions(why) => format!("wrong dimensions: {why}"),
    }
}

/// Identify `params` from `experiments`.
pub fn identify(
    experiments: &[Experiment],
    params: &[FitParameter],
    settings: &FitSettings,
) -> Result<FitReport, IdentifyError> {
    identify_with_progress(experiments, params, settings, &|_, _| {})
}

/// As [`identify`], calling `progress(simulations so far, cost)` after every residual evaluation.
pub fn identify_with_progress(
    experiments: &[Experiment],
    params: &[FitParameter],
    settings: &FitSettings,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<FitReport, IdentifyError> {
    identify_with_hooks(experiments, params, settings, progress, None)
}

/// As [`identify_with_progress`], stopping with [`IdentifyError::Interrupted`] at the next
/// simulation once `stop` is set.
pub fn identify_with_hooks(
    experiments: &[Experiment],
    params: &[FitParameter],
    settings: &FitSettings,
    progress: &(dyn Fn(usize, f64) + Sync),
    stop: Option<&std::sync::atomic::AtomicBool>,
) -> Result<FitReport, IdentifyError> {
    settings.check()?;
    validate(experiments, params)?;
    let scales: Vec<Vec<f64>> = experiments
        .iter()
        .map(|e| {
            e.data
                .signals
                .iter()
                .map(|s| match spread(&s.values) {
                    v if v > 0.0 => v,
                    _ => 1.0,
                })
                .collect()
        })
        .collect();
    let theta0 = DVector::from_iterator(params.len(), params.iter().map(|p| p.scaled(p.initial)));
    let problem = Problem {
        experiments,
        params,
        theta: theta0,
        scales,
        fd_step: settings.fd_step,
        simulations: Mutex::new(0),
        cache: Mutex::new(None),
        failure: Mutex::new(None),
        progress,
        stop,
    };
    let lm = LevenbergMarquardt::new()
        .with_patience((settings.max_evaluations / (params.len() + 1)).max(1));
    let (problem, report) = lm.minimize(problem);
    if let Some(e) = problem.failure.lock().expect("no poisoning").take() {
        return Err(e);
    }
    let theta = problem.theta.clone();
    let r = problem.residuals_at(&theta)?;
    let jac = problem.jacobian().ok_or_else(|| IdentifyError::Data {
        experiment: "(all)".into(),
        reason: "Jacobian at the optimum failed".into(),
    })?;
    let (m, n) = (r.len(), params.len());
    let s2 = r.norm_squared() / (m.saturating_sub(n).max(1)) as f64;
    let jtj = jac.transpose() * &jac;
    // covariance in theta; singular or near-singular J^T J means non-identifiable directions
    let svd = jtj.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let cov = svd
        .pseudo_inverse(1e-12 * smax)
        .unwrap_or_else(|_| DMatrix::from_element(n, n, f64::INFINITY))
        * s2;
    let mut results = Vec::new();
    for (j, p) in params.iter().enumerate() {
        let value = p.unscaled(theta[j]);
        let sd_theta = cov[(j, j)].max(0.0).sqrt();
        let std_error = if p.log {
            value * sd_theta
        } else {
            p.initial * sd_theta
        };
        let column_norm = jac.column(j).norm();
        let rel = if value != 0.0 {
            std_error / value.abs()
        } else {
            f64::INFINITY
        };
        let tiny_effect = column_norm <= 1e-8 * jac.norm().max(1e-300);
        let at_bound = value <= p.lower * (1.0 + 1e-9) || value >= p.upper * (1.0 - 1e-9);
        let undetermined = tiny_effect || at_bound;
        results.push(ParameterResult {
            name: p.kind.name().into(),
            initial: p.initial,
            value,
            std_error: if undetermined {
                f64::INFINITY
            } else {
                std_error
            },
            relative_std_error: if undetermined { f64::INFINITY } else { rel },
            identifiable: !undetermined && rel < 0.5,
            at_bound,
        });
    }
    let correlation: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let d = (cov[(i, i)] * cov[(j, j)]).sqrt();
                    if d > 0.0 && d.is_finite() {
                        cov[(i, j)] / d
                    } else if i == j {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    // fit per experiment with the identified parameters (validation ones simulated here)
    let mut fits = Vec::new();
    for e in experiments {
        let out = simulate_outputs(&problem.scenario(e, &theta), &e.data, &e.name)?;
        fits.push(ExperimentFit {
            name: e.name.clone(),
            role: if e.identification {
                "identification".into()
            } else {
                "validation".into()
            },
            fit_percent: e
                .data
                .signals
                .iter()
                .zip(&out)
                .map(|(s, m)| (s.quantity, fit_percent(&s.values, m)))
                .collect(),
        });
    }
    let toml_fragment = toml_fragment(&results, params, &experiments[0].scenario);
    let simulations = *problem.simulations.lock().expect("no poisoning") + experiments.len();
    Ok(FitReport {
        parameters: results,
        correlation,
        experiments: fits,
        termination: termination_text(&report.termination),
        evaluations: report.number_of_evaluations,
        simulations,
        cost: r.norm_squared(),
        toml_fragment,
    })
}

fn toml_fragment(results: &[ParameterResult], params: &[FitParameter], base: &Scenario) -> String {
    let mut damping = base.rod.damping;
    // the hysteresis and creep tables, rescaled by the fitted values
    let mut fitted = base.clone();
    let (mut hysteresis, mut creep) = (false, false);
    let (mut se, mut bt) = (false, false);
    let mut piezo = Vec::new();
    let mut rod = Vec::new();
    for (r, p) in results.iter().zip(params) {
        match p.kind {
            ParameterKind::ShearExtension(i) => {
                damping.shear_extension[i] = r.value;
                se = true;
            }
            ParameterKind::BendingTorsion(i) => {
                damping.bending_torsion[i] = r.value;
                bt = true;
            }
            ParameterKind::YoungsModulus => {
                rod.push(format!("youngs_modulus_pa = {:.6e}", r.value))
            }
            ParameterKind::PiezoMass => piezo.push(format!("mass_kg = {:.6e}", r.value)),
            ParameterKind::PiezoStiffness => {
                piezo.push(format!("stiffness_n_per_m = [{0:.6e}, {0:.6e}]", r.value))
            }
            ParameterKind::PiezoDamping => {
                piezo.push(format!("damping_n_s_per_m = [{0:.6e}, {0:.6e}]", r.value))
            }
            ParameterKind::PiezoForceFactor => piezo.push(format!(
                "force_factor_n_per_v = [{0:.6e}, {0:.6e}]",
                r.value
            )),
            kind @ (ParameterKind::HysteresisStiffness
            | ParameterKind::HysteresisThreshold
            | ParameterKind::HysteresisSlipTime) => {
                kind.apply(&mut fitted, r.value);
                hysteresis = true;
            }
            kind @ (ParameterKind::CreepCompliance | ParameterKind::CreepTime) => {
                kind.apply(&mut fitted, r.value);
                creep = true;
            }
        }
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = String::from(
        "# identified by phrod identify; entries not fitted keep the scenario's values\n",
    );
    if !rod.is_empty() {
        out += &format!("[rod]\n{}\n", rod.join("\n"));
    }
    if se || bt {
        out += "[rod.damping]\n";
        if se {
            out += &format!(
                "kelvin_voigt_shear_extension_n_s = [{:.6e}, {:.6e}, {:.6e}]\n",
                damping.shear_extension[0], damping.shear_extension[1], damping.shear_extension[2]
            );
        }
        if bt {
            out += &format!(
                "kelvin_voigt_bending_torsion_n_m2_s = [{:.6e}, {:.6e}, {:.6e}]\n",
                damping.bending_torsion[0], damping.bending_torsion[1], damping.bending_torsion[2]
            );
        }
    }
    if !piezo.is_empty() {
        out += &format!("[piezo]\n{}\n", piezo.join("\n"));
    }
    if let Some(tube) = fitted.drive.as_ref().map(|d| &d.tube) {
        if hysteresis {
            let h = &tube.hysteresis;
            out += &format!(
                "[piezo.hysteresis]\nstiffness_n_per_m = [{}]\nthreshold_n = [{}]\nslip_time_s = {:.6e}\n",
                list(&h.stiffness),
                list(&h.threshold),
                h.slip_time
            );
        }
        if creep {
            let c = &tube.creep;
            out += &format!(
                "[piezo.creep]\nstiffness_n_per_m = [{}]\ntime_constant_s = [{}]\n",
                list(&c.stiffness),
                list(&c.time_constant)
            );
        }
    }
    out
}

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

use super::data::Quantity;
use super::experiment::{Experiment, IdentifyError};
use super::parameter::{FitParameter, ParameterKind};
use super::simulate::{fit_percent, simulate_outputs, spread};
use crate::scenario::overrides::Override;
use crate::scenario::Scenario;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::Mutex;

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
    /// The identified model's outputs per signal at the data's times (what the fit compares;
    /// not in the JSON report).
    #[serde(skip)]
    pub model: Vec<Vec<f64>>,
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

/// The scenario `base` with `params` at `values`: the values set where the parameters live
/// ([`ParameterKind::apply`]), written to their keys ([`super::parameter::written`]) and the
/// base's file validated again with them, as `--set` would (so a Young's modulus carries the
/// damping and shear modulus its file derives from it). An automatic time step is held at the
/// base's: one chosen per candidate would jump with the parameters and put its jumps into the
/// finite-difference Jacobian.
pub fn candidate(
    base: &Scenario,
    params: &[FitParameter],
    values: &[f64],
) -> Result<Scenario, crate::scenario::ScenarioError> {
    let mut changes = changes_at(base, params, values);
    if base.dt_auto.is_some() {
        changes.push(Override::new("time.dt_s", base.dt));
    }
    base.with(&changes, "identify")
}

/// The keys that carry `params` at `values` in `base`: the values set where the parameters
/// live, then read back as the keys that write them (what a candidate changes and what the
/// identified fragment holds).
fn changes_at(base: &Scenario, params: &[FitParameter], values: &[f64]) -> Vec<Override> {
    let mut fitted = base.clone();
    for (p, v) in params.iter().zip(values) {
        p.kind.apply(&mut fitted, *v);
    }
    let kinds: Vec<ParameterKind> = params.iter().map(|p| p.kind).collect();
    super::parameter::written(&kinds, &fitted)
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
    fn scenario(&self, e: &Experiment, theta: &DVector<f64>) -> Result<Scenario, IdentifyError> {
        let values: Vec<f64> = self
            .params
            .iter()
            .zip(theta.iter())
            .map(|(p, t)| p.unscaled(*t))
            .collect();
        candidate(&e.scenario, self.params, &values).map_err(|err| IdentifyError::Data {
            experiment: e.name.clone(),
            reason: err.to_string(),
        })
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
        let out = simulate_outputs(&self.scenario(e, theta)?, &e.data, &e.name)?;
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
                .map(|(p, t)| format!("{} = {:e}", p.kind.key(), p.unscaled(*t)))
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
                name: p.kind.key().into(),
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
        let name = p.kind.key().to_string();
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
    bounds_are_valid(experiments, params)
}

/// Every bound of every parameter gives each experiment a valid scenario, so that no candidate
/// of the fit is refused half-way (a modulus beyond the rod's range, say).
fn bounds_are_valid(
    experiments: &[Experiment],
    params: &[FitParameter],
) -> Result<(), IdentifyError> {
    let initial: Vec<f64> = params.iter().map(|p| p.initial).collect();
    for (i, p) in params.iter().enumerate() {
        for (bound, v) in [
            ("initial", p.initial),
            ("lower", p.lower),
            ("upper", p.upper),
        ] {
            let mut values = initial.clone();
            values[i] = v;
            for e in experiments {
                candidate(&e.scenario, params, &values).map_err(|err| {
                    IdentifyError::Parameter {
                        name: p.kind.key().into(),
                        reason: format!(
                            "at its {bound} value {v:e}, experiment `{}` is no valid scenario: {err}",
                            e.name
                        ),
                    }
                })?;
            }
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
                    v if v > 0.0 && v.is_finite() => v,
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
    if !r.norm_squared().is_finite() {
        return Err(IdentifyError::Data {
            experiment: "(all)".into(),
            reason: "the residuals at the optimum are not finite (a measured value too large for its unit?)".into(),
        });
    }
    // (an interruption or a failed simulation while the covariance's Jacobian is taken is
    // that error, not a failed Jacobian)
    let jac = problem.jacobian();
    if let Some(e) = problem.failure.lock().expect("no poisoning").take() {
        return Err(e);
    }
    let jac = jac.ok_or_else(|| IdentifyError::Data {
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
    let results = parameter_results(params, &theta, &jac, &cov);
    let correlation = correlation(&cov, n);
    let fits = experiment_fits(&problem, experiments, &theta)?;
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

/// Each parameter's value, standard error and identifiability from the covariance `cov` of
/// the scaled parameters `theta` and the Jacobian `jac` at the optimum.
fn parameter_results(
    params: &[FitParameter],
    theta: &DVector<f64>,
    jac: &DMatrix<f64>,
    cov: &DMatrix<f64>,
) -> Vec<ParameterResult> {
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
            name: p.kind.key().into(),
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
    results
}

/// The correlation matrix of the `n` parameters from their covariance.
fn correlation(cov: &DMatrix<f64>, n: usize) -> Vec<Vec<f64>> {
    (0..n)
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
        .collect()
}

/// The fit per experiment with the identified parameters (validation ones simulated here).
fn experiment_fits(
    problem: &Problem,
    experiments: &[Experiment],
    theta: &DVector<f64>,
) -> Result<Vec<ExperimentFit>, IdentifyError> {
    let mut fits = Vec::new();
    for e in experiments {
        let out = simulate_outputs(&problem.scenario(e, theta)?, &e.data, &e.name)?;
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
            model: out,
        });
    }
    Ok(fits)
}

/// The identified values as a TOML fragment to paste into a scenario: the keys a candidate
/// writes ([`super::parameter::written`]) at the optimum.
fn toml_fragment(results: &[ParameterResult], params: &[FitParameter], base: &Scenario) -> String {
    let values: Vec<f64> = results.iter().map(|r| r.value).collect();
    let mut table = toml::Table::new();
    // (the paths are plain keys into fresh tables: this cannot fail)
    let _ =
        crate::scenario::overrides::apply_to_table(&mut table, &changes_at(base, params, &values));
    format!(
        "# identified by phrod identify; entries not fitted keep the scenario's values\n{}",
        toml::to_string(&table).unwrap_or_default()
    )
}

//! What the plant's frequencies tell before a run: its first modes at rest (a modal analysis,
//! or the Euler-Bernoulli cantilever's beyond [`MAX_MODAL_CELLS`]), the time step that
//! resolves them and the drives (`time.dt_s = "auto"`), and the output regulator's aligned
//! phases. Scenario validation asks these of the plant it assembles.

use super::Plant;
use crate::actuator::PiezoTube;
use crate::control::ClosedLoopSettings;
use crate::integrate::{frequency_bias, omega_dt_at_bias, Method};
use crate::ph::{frequency_response, modal_analysis, Response};
use crate::rod::Rod;

/// Most cells of a modal analysis (a dense eigenproblem of 12 n states: 150 cells take a few
/// seconds).
pub const MAX_MODAL_CELLS: usize = 150;
/// An analysis that cannot be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// A setting out of its range.
    #[error("{field} = {value}: {reason}")]
    Setting {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: String,
        /// What is expected.
        reason: &'static str,
    },
    /// A size beyond what the analysis does in reasonable time.
    #[error("{field} = {value}: {analysis} takes at most {max} ({why})")]
    TooLarge {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: usize,
        /// The analysis.
        analysis: &'static str,
        /// The largest it takes.
        max: usize,
        /// What the size costs.
        why: &'static str,
    },
    /// The computation failed.
    #[error("{0}")]
    Failed(String),
    /// The result holds a non-finite number.
    #[error("the {what} is not finite ({where_}): the model is ill-posed at these parameters")]
    NotFinite {
        /// Which result.
        what: &'static str,
        /// Where in it.
        where_: String,
    },
}

/// The first six frequencies of the plant at rest (the fiber on its tube, coupled, for a
/// scanner), Hz: from a modal analysis, or beyond [`MAX_MODAL_CELLS`] the Euler-Bernoulli
/// cantilever's of each lateral axis (transfer matrix over the segments).
pub fn frequencies_hz(plant: &Plant) -> Vec<f64> {
    modal_frequencies_hz(plant).unwrap_or_else(|| euler_bernoulli_hz(plant.rod().rod()))
}

/// The first six Euler-Bernoulli frequencies of the rod as it is (segments, tip body), both
/// axes, Hz.
pub fn euler_bernoulli_hz(rod: &Rod) -> Vec<f64> {
    let mut hz: Vec<f64> = (0..2)
        .flat_map(|axis| crate::rod::reference::euler_bernoulli_omegas(rod, axis, 3))
        .map(|w| w / (2.0 * std::f64::consts::PI))
        .collect();
    hz.sort_by(f64::total_cmp);
    first_resonances(hz, |f| f)
}

/// The first six frequencies of the discrete system at rest from a modal analysis (none
/// beyond [`MAX_MODAL_CELLS`] or where it fails), Hz.
pub fn modal_frequencies_hz(plant: &Plant) -> Option<Vec<f64>> {
    modal_resonances(plant).map(|m| m.into_iter().map(|(hz, _)| hz).collect())
}

/// [`modal_frequencies_hz`] with each mode's damping ratio: (Hz, 1).
pub fn modal_resonances(plant: &Plant) -> Option<Vec<(f64, f64)>> {
    if plant.rod().nodes() > MAX_MODAL_CELLS {
        return None;
    }
    let x0 = plant.rest_state();
    let u0 = plant.zero_input();
    let modes: Vec<(f64, f64)> = modal_analysis(plant, &x0, &u0, false)
        .ok()?
        .iter()
        .map(|m| (m.frequency_hz, m.damping_ratio))
        .collect();
    Some(first_resonances(modes, |(hz, _)| hz)).filter(|r| !r.is_empty())
}

/// The first six of `modes` (sorted by their frequency `hz`) that are resonances: a stuck
/// slip element or a creep element adds a non-oscillating mode, round-off frequencies far
/// below the others.
fn first_resonances<T: Copy>(mut modes: Vec<T>, hz: impl Fn(T) -> f64) -> Vec<T> {
    let top = modes
        .iter()
        .map(|&m| hz(m))
        .filter(|f| f.is_finite())
        .fold(0.0, f64::max);
    modes.retain(|&m| hz(m).is_finite() && hz(m) > 1e-6 * top);
    modes.truncate(6);
    modes
}

/// The (tip, tube) position rows of each voltage axis over the plant's states at `x0`.
pub fn output_rows(plant: &Plant, x0: &[f64]) -> Result<[Vec<Vec<f64>>; 2], AnalysisError> {
    let [tx, ty, px, py] = plant.position_rows(x0).ok_or(AnalysisError::Setting {
        field: "piezo",
        value: "none".into(),
        reason: "a frequency response needs the piezo drive: add a [piezo] table",
    })?;
    Ok([vec![tx, px], vec![ty, py]])
}

/// The aligned output phases of the output regulator's oscillators (docs/model.md, Output
/// regulation): $\phi = -\pi/2 - \arg G(i\omega)$ at each oscillator's frequency, with $G$ the
/// regulated position (tip, or tube for the matched law) per commanded force with IDA-PBC's
/// loop closed, linearized at rest in continuous time with the true velocity,
/// $G = \rho P_y / (1 + \rho \tilde K P_y - \rho (K + (b - \tilde b) s) P_p)$ ($P_y$, $P_p$:
/// regulated and tube position per force on the tube, $\rho$ the plant's over the model's force
/// factor), times the lag $e^{-i\omega T (1/2 + d)}$ of the hold and the measurement delay.
/// `control` holds the law and its internal model, `tube` the plant's tube (the law's model of
/// it is `control.model`, or the tube itself).
pub fn regulator_phases(
    plant: &Plant,
    control: &ClosedLoopSettings,
    tube: &PiezoTube,
) -> Result<[Vec<f64>; 2], AnalysisError> {
    use faer::c64;
    let setting = |reason: &'static str| AnalysisError::Setting {
        field: "control",
        value: "none".into(),
        reason,
    };
    let c = control;
    let im = c
        .internal_model
        .as_ref()
        .ok_or(setting("aligned phases need law = \"output_regulation\""))?;
    use crate::control::ControllerKind;
    // the law's feedback: the shaped spring (with the integral's K_i / (i w)), the cancelled
    // spring (IDA-PBC only) and the damping injected on the tube
    let (k_tilde, b_tilde, law, integral_time, cancels) = match c.controller {
        ControllerKind::IdaPbc {
            k_tilde,
            b_tilde,
            law,
        } => (k_tilde, b_tilde, law, None, true),
        ControllerKind::Integral {
            k_tilde,
            b_tilde,
            integral_time_s,
            law,
        } => (k_tilde, b_tilde, law, Some(integral_time_s), false),
        _ => return Err(setting("aligned phases need an IDA-PBC or integral law")),
    };
    let model = c.model.as_ref().unwrap_or(tube);
    let x0 = plant.rest_state();
    let u0 = plant.zero_input();
    let rows = output_rows(plant, &x0)?;
    let period = 1.0 / c.rate_hz;
    let mut phases: [Vec<f64>; 2] = Default::default();
    for a in 0..2 {
        let freqs = &im.frequencies_hz[a];
        if freqs.is_empty() {
            continue;
        }
        let (plant_axis, model_axis) = if a == 0 {
            (&tube.axis1, &model.axis1)
        } else {
            (&tube.axis2, &model.axis2)
        };
        let responses = frequency_response(plant, &x0, &u0, a, &rows[a], freqs)
            .map_err(|e| AnalysisError::Failed(format!("frequency response: {e}")))?;
        let per_force = |r: &Response| {
            let (s, c) = r.phase_deg.to_radians().sin_cos();
            c64::new(c, s) * (r.magnitude / plant_axis.force_factor)
        };
        let rho = plant_axis.force_factor / model_axis.force_factor;
        for (i, f) in freqs.iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI * f;
            let (tip, tube) = (per_force(&responses[0][i]), per_force(&responses[1][i]));
            let regulated = if law == crate::control::Law::Tip {
                tip
            } else {
                tube
            };
            let cancelled = if cancels { model_axis.stiffness } else { 0.0 };
            let spring = c64::new(cancelled, w * (model_axis.damping - b_tilde));
            // K~ + K_i / (i w), K_i = (K + K~) / tau_i
            let shaped = match integral_time {
                Some(tau) => c64::new(k_tilde, -(model_axis.stiffness + k_tilde) / (tau * w)),
                None => c64::new(k_tilde, 0.0),
            };
            let one = c64::new(1.0, 0.0);
            let g = regulated * rho / (one + regulated * shaped * rho - spring * tube * rho);
            let lag = -w * period * (0.5 + c.delay_samples as f64);
            let arg = g.im.atan2(g.re) + lag;
            phases[a].push(-std::f64::consts::FRAC_PI_2 - arg);
        }
    }
    Ok(phases)
}

/// A time step chosen from the modes and the drives (`time.dt_s = "auto"`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AutoStep {
    /// The chosen step, s.
    pub dt_s: f64,
    /// The bias allowed, relative.
    pub max_frequency_bias: f64,
    /// How many of the lowest modes were held to it.
    pub modes: usize,
    /// What set the step: `mode 2` or a drive (`voltage.x`, `reference.y`).
    pub limiting: String,
    /// Its frequency, Hz.
    pub limiting_hz: f64,
    /// The bias the run's method gives it at the chosen step, relative (<= the allowed).
    pub predicted_bias: f64,
}

/// What a time step is chosen for: the plant, the sine drives it must resolve, the method,
/// and the span the step must divide.
#[derive(Debug, Clone, Copy)]
pub struct StepDemand<'a> {
    /// The simulated system.
    pub plant: &'a Plant,
    /// The sine drives: (input, Hz).
    pub drives: &'a [(String, f64)],
    /// The time integrator.
    pub method: Method,
    /// The run's duration, s (the longest step).
    pub duration_s: f64,
    /// The control period if a controller runs, s (else the duration): the step divides it.
    pub span_s: f64,
}

/// The largest step at which the `modes` lowest modes at rest and every sine drive keep a
/// frequency bias of at most `max_bias` (the method's warp, [`frequency_bias`]), made a whole
/// divisor of the demand's span (the control period, or the run's duration).
pub fn auto_step(
    demand: &StepDemand,
    max_bias: f64,
    modes: usize,
) -> Result<AutoStep, AnalysisError> {
    let mut candidates: Vec<(String, f64)> = frequencies_hz(demand.plant)
        .into_iter()
        .take(modes)
        .enumerate()
        .map(|(i, f)| (format!("mode {}", i + 1), f))
        .collect();
    candidates.extend(demand.drives.iter().cloned());
    let (limiting, hz) = candidates
        .into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| {
            AnalysisError::Failed("no mode or drive frequency to choose the step from".into())
        })?;
    let w = 2.0 * std::f64::consts::PI * hz;
    let mut dt = (omega_dt_at_bias(demand.method, max_bias) / w).min(demand.duration_s);
    // a whole number of steps per control period, or else over the run
    let span = demand.span_s;
    dt = span / (span / dt).ceil();
    Ok(AutoStep {
        dt_s: dt,
        max_frequency_bias: max_bias,
        modes,
        limiting,
        limiting_hz: hz,
        predicted_bias: frequency_bias(demand.method, w * dt),
    })
}

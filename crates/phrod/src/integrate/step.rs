//! What both time integrators share: their settings, the method's frequency warp, a step's
//! report and errors, the cost counters, and the check of a step's arguments.

use crate::math::lanes::all_finite;
use crate::ph::StepEnergy;

/// Settings of the Newton solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MidpointSettings {
    /// Relative tolerance on the energy norm of the residual, relative to the state's, 1.
    pub rtol: f64,
    /// Relative tolerance on the step's energy-balance error $2\nabla H(x_m)^T r$, relative to
    /// the stored energy, 1. The step converges when both tolerances are met.
    pub energy_rtol: f64,
    /// Absolute tolerance on the energy norm of the residual, sqrt(J).
    pub atol: f64,
    /// Newton iterations allowed per step before the step fails.
    pub max_iterations: usize,
    /// Newton's error allowed, as a fraction of the predictor's error $\|\delta_1\|_E$ (which
    /// is about 12 local truncation errors of the step), 1; 0 converges to `rtol` alone. Used
    /// once the predictor extrapolates two earlier steps.
    pub newton_fraction: f64,
    /// Contraction factor above which a stale Jacobian is refreshed in the first three
    /// iterations of a midpoint step (after them: the smaller of it and 0.05).
    pub refresh_contraction: f64,
    /// gauss4's: the residual's contraction per correction above which its kept Newton matrix
    /// is refreshed within a step. Looser than the midpoint rule's: a refresh (the Jacobian and
    /// a factorization of 24-unknown blocks) costs about 50 of its corrections, and its
    /// simplified Newton iteration, one Jacobian for both stages, contracts by no better than
    /// the stages' spread of the Jacobian, which a refresh does not remove (decision 42 of
    /// docs/decisions.md).
    pub stage_refresh_contraction: f64,
    /// The integration method ([`super::Integrator`] picks the solver by it).
    pub method: Method,
}

/// The time integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The implicit midpoint rule (order 2, one stage).
    #[default]
    Midpoint,
    /// The 2-stage Gauss-Legendre collocation method (order 4).
    Gauss4,
}

impl Method {
    /// The discrete angular frequency of an undamped mode `omega` (rad/s) at step `dt`:
    /// midpoint $\tfrac{2}{\Delta t}\operatorname{atan}(\omega\Delta t/2)$ (bias about
    /// $-(\omega\Delta t)^2/12$), gauss4 [`gauss4_omega`] (about
    /// $-(\omega\Delta t)^4/720$).
    pub fn discrete_omega(self, omega: f64, dt: f64) -> f64 {
        match self {
            Method::Midpoint => 2.0 * (0.5 * omega * dt).atan() / dt,
            Method::Gauss4 => gauss4_omega(omega, dt),
        }
    }
    /// The inverse of [`Self::discrete_omega`]: the continuous angular frequency that the
    /// method runs at `omega` (rad/s, below the Nyquist frequency pi / dt): midpoint
    /// $\tfrac{2}{\Delta t}\tan(\omega\Delta t/2)$; gauss4 the root $\theta/\Delta t$ of
    /// $\tfrac{\tau}{12}\theta^2 + \tfrac12\theta - \tau = 0$, $\tau = \tan(\omega\Delta t/2)$.
    pub fn continuous_omega(self, omega: f64, dt: f64) -> f64 {
        let tau = (0.5 * omega * dt).tan();
        match self {
            Method::Midpoint => 2.0 * tau / dt,
            Method::Gauss4 if tau.abs() < 1e-6 => 2.0 * tau / dt,
            Method::Gauss4 => 6.0 * ((0.25 + tau * tau / 3.0).sqrt() - 0.5) / (tau * dt),
        }
    }
    /// The order of accuracy.
    pub fn order(self) -> u32 {
        match self {
            Method::Midpoint => 2,
            Method::Gauss4 => 4,
        }
    }
    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Midpoint => "midpoint",
            Method::Gauss4 => "gauss4",
        }
    }
}

impl MidpointSettings {
    /// The contraction per correction a kept Jacobian must reach after `k` corrections to be
    /// kept: `refresh_contraction` (a refresh costs about as much as a few dozen residuals),
    /// from the third on the smaller of it and 0.05 (a long step pays for the refresh).
    pub(super) fn kept_contraction(&self, k: usize) -> f64 {
        if k >= 3 {
            self.refresh_contraction.min(0.05)
        } else {
            self.refresh_contraction
        }
    }
}

impl Default for MidpointSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            energy_rtol: 1e-14,
            atol: 1e-30,
            max_iterations: 25,
            newton_fraction: 1e-3,
            refresh_contraction: 0.2,
            stage_refresh_contraction: 0.5,
            method: Method::Midpoint,
        }
    }
}

/// A step that could not be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// Newton did not converge.
    #[error("time step at t = {time} s did not converge: {iterations} Newton iterations, residual {residual:.3e} (tolerance {tolerance:.3e}); try a smaller time step")]
    NoConvergence {
        /// Time at the start of the step, s.
        time: f64,
        /// Iterations done.
        iterations: usize,
        /// Energy norm of the last residual, sqrt(J).
        residual: f64,
        /// The tolerance, sqrt(J).
        tolerance: f64,
    },
    /// The Newton matrix is singular.
    #[error("time step at t = {time} s: singular Newton matrix (zero pivot at row {pivot})")]
    Singular {
        /// Time at the start of the step, s.
        time: f64,
        /// Row of the zero pivot.
        pivot: usize,
    },
    /// A time step that is not a finite positive number.
    #[error("time step must be a finite number > 0, got {dt}")]
    BadTimeStep {
        /// The value given.
        dt: f64,
    },
    /// The state or the inputs are not finite.
    #[error("non-finite state or input at t = {time} s")]
    NotFinite {
        /// Time, s.
        time: f64,
    },
}

/// What one step did.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Newton iterations (linear solves).
    pub iterations: usize,
    /// Whether the Jacobian was recomputed during the step.
    pub refreshed_jacobian: bool,
    /// Final residual, energy norm, sqrt(J).
    pub residual: f64,
    /// The energy flows of the step.
    pub energy: StepEnergy,
    /// Outputs at the midpoint (power conjugate to the inputs).
    pub outputs_mid: Vec<f64>,
}

/// Cost counters of a solver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct SolverStats {
    /// Steps taken.
    pub steps: u64,
    /// Newton iterations (linear solves).
    pub newton_iterations: u64,
    /// Residual evaluations.
    pub residual_evaluations: u64,
    /// Jacobian evaluations and LU factorizations.
    pub factorizations: u64,
    /// Factorizations for which the block-tridiagonal LU declined and the pivoted banded LU
    /// was used.
    pub banded_factorizations: u64,
    /// Steps accepted at the round-off floor of the residual (within `ROUND_OFF_MARGIN` of
    /// the tolerance, no progress with a fresh Jacobian).
    pub round_off_accepts: u64,
    /// Steps accepted by the estimated Newton error (`newton_fraction`) rather than the
    /// residual tolerance.
    pub estimate_accepts: u64,
    /// Steps scaled onto the energy balance (the new state, or the midpoint).
    pub energy_corrections: u64,
}

/// How far above the tolerance a stagnating residual may be accepted as round-off.
pub(super) const ROUND_OFF_MARGIN: f64 = 100.0;

/// A step's arguments: a finite dt > 0, a finite state and finite inputs (each of `inputs`).
pub(super) fn check_step(
    time: f64,
    x: &[f64],
    inputs: &[&[f64]],
    dt: f64,
) -> Result<(), StepError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(StepError::BadTimeStep { dt });
    }
    if !(all_finite(x) && inputs.iter().all(|u| all_finite(u))) {
        return Err(StepError::NotFinite { time });
    }
    Ok(())
}

/// The discrete frequency of an undamped mode of angular frequency `omega` (rad/s) under the
/// 2-stage Gauss method at step `dt`: the phase of its stability function on the imaginary
/// axis, $R(i\theta) = (1 + i\theta/2 - \theta^2/12)/(1 - i\theta/2 - \theta^2/12)$ with
/// $\theta = \omega \Delta t$, per step: $\tfrac{2}{\Delta t} \operatorname{atan2}(\theta/2,
/// 1 - \theta^2/12)$ (bias about $-\theta^4/720$).
pub fn gauss4_omega(omega: f64, dt: f64) -> f64 {
    let theta = omega * dt;
    2.0 * (0.5 * theta).atan2(1.0 - theta * theta / 12.0) / dt
}

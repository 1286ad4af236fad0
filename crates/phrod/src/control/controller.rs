//! Control laws (paper eq. 37-43, docs/model.md, Control), as forces on the tube converted to
//! voltages $V = F / k_f$.
//!
//! - IDA-PBC: $\beta = \tilde K (p^* - p) + K p_{pzt} + (b - \tilde b)\,\dot p_{pzt}$. The
//!   paper feeds back the tip position $p$. With the piezo position instead (the *matched*
//!   variant) the closed loop is exactly $\dot x = (J_{cl} - R_{cl})\nabla H_{cl}$ with
//!   $H_{cl} = H_{rod} + \tfrac{m^2}{2M} + \tfrac{\tilde K}{2}(p_{pzt} - p^*)^2$: the tube's spring
//!   and damper are replaced by $\tilde K$ and $\tilde b$. With the tip position the matching holds
//!   only when the fiber is straight; the mismatch is the force $\tilde K (p_{pzt} - p)$.
//! - Integral (the tube's spring kept): $\beta = \tilde K e + K_i \int e\,dt + (b - \tilde b)
//!   \dot p_{pzt}$, $e = p^* - p$, $K_i = (K + \tilde K)/\tau_i$. Nothing of the model is
//!   cancelled, so a model error changes the loop's stiffness by a few percent instead of
//!   swamping $\tilde K$; the integral removes the static error whatever the error of $K$ or
//!   $k_f$. About a rigid tube the loop is $M s^3 + b_{cl} s^2 + (K + \tilde K) s + K_i$,
//!   stable while $\tau_i > M / b_{cl}$ (Routh). Not passive: stability is the sampled loop's
//!   (`phrod margins`).
//! - PD on the tip error: $F = \tilde K (p^* - p) - \tilde b\,\dot p$.
//! - Static feedforward: $V = K p^* / k_f$.
//! - Output regulation: IDA-PBC plus the internal model's force (`internal_model.rs`) on the
//!   same error $p^* - p$.

use super::estimator::{EstimatorKind, VelocityEstimator};
use super::internal_model::{InternalModel, InternalModelState};
use crate::actuator::PiezoTube;

/// Which position the IDA-PBC's shaped spring acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Law {
    /// The paper's law: the measured tip position.
    Tip,
    /// The matched law: the measured piezo position (passive for every gain).
    Piezo,
}

impl Law {
    /// The fed-back one of the measured `piezo` and `tip` positions.
    pub fn position(self, piezo: f64, tip: f64) -> f64 {
        match self {
            Law::Tip => tip,
            Law::Piezo => piezo,
        }
    }
}

/// A controller type with its gains (SI). In JSON: `{"kind": "ida_pbc", "k_tilde": ..}`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ControllerKind {
    /// IDA-PBC of paper eq. 43.
    #[serde(rename = "idapbc")]
    IdaPbc {
        /// Shaped stiffness K~, N/m.
        k_tilde: f64,
        /// Assigned damping b~, N s/m.
        b_tilde: f64,
        /// Feedback position.
        law: Law,
    },
    /// The tube's spring kept, K~ and integral action on the feedback position's error.
    Integral {
        /// Shaped stiffness K~ added to the tube's, N/m.
        k_tilde: f64,
        /// Assigned damping b~, N s/m.
        b_tilde: f64,
        /// Time constant tau_i of the integral action, s: K_i = (K + K~) / tau_i.
        integral_time_s: f64,
        /// Feedback position.
        law: Law,
    },
    /// PD on the tip error.
    Pd {
        /// Proportional gain, N/m.
        k_tilde: f64,
        /// Derivative gain, N s/m.
        b_tilde: f64,
    },
    /// Static feedforward V = K p* / k_f.
    Feedforward,
}

impl ControllerKind {
    /// The position the law feeds back (IDA-PBC and the integral laws; PD and feedforward
    /// have none of their own).
    pub fn feedback(&self) -> Option<Law> {
        match *self {
            ControllerKind::IdaPbc { law, .. } | ControllerKind::Integral { law, .. } => Some(law),
            ControllerKind::Pd { .. } | ControllerKind::Feedforward => None,
        }
    }
}

/// A sampled controller for both axes.
///
/// ```
/// use phrod::actuator::PiezoTube;
/// use phrod::control::{Controller, ControllerKind, EstimatorKind, Law};
/// let tube = PiezoTube::paper();
/// let kind = ControllerKind::IdaPbc { k_tilde: 2.0, b_tilde: 1.0, law: Law::Tip };
/// let mut c = Controller::new(kind, &tube, EstimatorKind::FilteredDifference { cutoff_hz: 500.0 }, 1e-4);
/// c.reset([0.0; 2], [0.0; 2]);
/// // at rest, 5 um away from the reference: V = K~ (p* - p) / k_f
/// let v = c.update([0.0; 2], [0.0; 2], [5e-6, 0.0], [0.0; 2], ([0.0; 2], [0.0; 2]));
/// assert!((v[0] - 2.0 * 5e-6 / tube.axis1.force_factor).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct Controller {
    /// Kind and gains.
    pub kind: ControllerKind,
    tube: PiezoTube,
    piezo_velocity: [VelocityEstimator; 2],
    tip_velocity: [VelocityEstimator; 2],
    /// Last velocity estimates (piezo x, y), m/s.
    pub last_piezo_velocity: [f64; 2],
    internal_model: Option<InternalModelState>,
    /// The integral law's integrals of the error (x, y), m s.
    integral: [f64; 2],
    period: f64,
}

impl Controller {
    /// A controller sampled every `period` s on `tube`, with the velocity estimator `estimator`.
    pub fn new(
        kind: ControllerKind,
        tube: &PiezoTube,
        estimator: EstimatorKind,
        period: f64,
    ) -> Self {
        let model = |axis: &crate::actuator::PiezoAxis| {
            (tube.mass, axis.stiffness, axis.damping, axis.force_factor)
        };
        let tip_kind = match estimator {
            EstimatorKind::Observer { bandwidth_hz } => EstimatorKind::FilteredDifference {
                cutoff_hz: bandwidth_hz,
            },
            other => other,
        };
        Self {
            kind,
            tube: tube.clone(),
            piezo_velocity: [
                VelocityEstimator::new(estimator, period, model(&tube.axis1)),
                VelocityEstimator::new(estimator, period, model(&tube.axis2)),
            ],
            tip_velocity: [
                VelocityEstimator::new(tip_kind, period, model(&tube.axis1)),
                VelocityEstimator::new(tip_kind, period, model(&tube.axis2)),
            ],
            last_piezo_velocity: [0.0; 2],
            internal_model: None,
            integral: [0.0; 2],
            period,
        }
    }

    /// With the output regulator's internal model `model` (its force adds to the law's, on the
    /// same error), sampled every `period` s.
    pub fn with_internal_model(mut self, model: &InternalModel, period: f64) -> Self {
        self.internal_model = Some(InternalModelState::new(model, period));
        self
    }

    /// The internal model's energy for the errors `e` = p* - p (m), J (0 without one).
    pub fn internal_model_energy(&self, e: [f64; 2]) -> f64 {
        self.internal_model.as_ref().map_or(0.0, |m| m.energy(e))
    }

    /// Start from rest at the given measured positions.
    pub fn reset(&mut self, piezo: [f64; 2], tip: [f64; 2]) {
        for a in 0..2 {
            self.piezo_velocity[a].reset(piezo[a]);
            self.tip_velocity[a].reset(tip[a]);
        }
        if let Some(m) = &mut self.internal_model {
            m.reset();
        }
        self.integral = [0.0; 2];
    }

    /// One sample: measured piezo and tip positions, the reference, the voltages applied over
    /// the last period and the true velocities (for `EstimatorKind::True`). Returns the
    /// voltages to hold until the next sample (before saturation).
    pub fn update(
        &mut self,
        piezo: [f64; 2],
        tip: [f64; 2],
        reference: [f64; 2],
        last_volts: [f64; 2],
        true_velocity: ([f64; 2], [f64; 2]),
    ) -> [f64; 2] {
        let axes = [&self.tube.axis1, &self.tube.axis2];
        let mut volts = [0.0; 2];
        for a in 0..2 {
            let q = self.piezo_velocity[a].update(piezo[a], last_volts[a], true_velocity.0[a]);
            let dtip = self.tip_velocity[a].update(tip[a], last_volts[a], true_velocity.1[a]);
            self.last_piezo_velocity[a] = q;
            let (k, b, kf) = (axes[a].stiffness, axes[a].damping, axes[a].force_factor);
            let force = match self.kind {
                ControllerKind::IdaPbc {
                    k_tilde,
                    b_tilde,
                    law,
                } => {
                    let p = law.position(piezo[a], tip[a]);
                    let regulation = self
                        .internal_model
                        .as_mut()
                        .map_or(0.0, |m| m.update(a, reference[a] - p));
                    k_tilde * (reference[a] - p) + k * piezo[a] + (b - b_tilde) * q + regulation
                }
                ControllerKind::Integral {
                    k_tilde,
                    b_tilde,
                    integral_time_s,
                    law,
                } => {
                    let e = reference[a] - law.position(piezo[a], tip[a]);
                    // backward Euler: the integral includes this sample's error
                    self.integral[a] += self.period * e;
                    let k_integral = (k + k_tilde) / integral_time_s;
                    let regulation = self.internal_model.as_mut().map_or(0.0, |m| m.update(a, e));
                    k_tilde * e + k_integral * self.integral[a] + (b - b_tilde) * q + regulation
                }
                ControllerKind::Pd { k_tilde, b_tilde } => {
                    k_tilde * (reference[a] - tip[a]) - b_tilde * dtip
                }
                ControllerKind::Feedforward => k * reference[a],
            };
            volts[a] = force / kf;
        }
        volts
    }
}

/// The closed-loop energy of paper eq. 42: $H_{cl} = H_{rod} + \sum_a m_a^2/(2M) +
/// \tfrac{\tilde K}{2}|p - p^*|^2$ with `p` the law's feedback position, J.
pub fn closed_loop_energy(
    rod_energy: f64,
    momenta: [f64; 2],
    mass: f64,
    k_tilde: f64,
    p: [f64; 2],
    reference: [f64; 2],
) -> f64 {
    let kinetic = (momenta[0].powi(2) + momenta[1].powi(2)) / (2.0 * mass);
    let spring = 0.5 * k_tilde * ((p[0] - reference[0]).powi(2) + (p[1] - reference[1]).powi(2));
    rod_energy + kinetic + spring
}

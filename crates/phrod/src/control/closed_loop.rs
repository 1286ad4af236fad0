//! The sampled-data loop (docs/model.md, Control): at every control sample the piezo and tip
//! positions are measured (with seeded Gaussian noise per sensor and an optional delay of whole
//! samples), the controller computes the voltages, and a zero-order hold keeps them (after the
//! amplifier's saturation) until the next sample. The plant is integrated with a step that
//! divides the control period, so the hold is exact.

use super::controller::{Controller, ControllerKind};
use super::estimator::EstimatorKind;
use super::reference::Reference;
use crate::actuator::PiezoTube;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::collections::VecDeque;

/// A loop that cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The control period is not a whole number of plant steps.
    #[error(
        "control period 1/rate_hz = {period} s must be a whole multiple of time.dt_s = {dt} s"
    )]
    PeriodNotAMultiple {
        /// 1 / rate_hz, s.
        period: f64,
        /// The plant step, s.
        dt: f64,
    },
}

/// Where a disturbance acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DisturbanceTarget {
    /// A force on the tube (added to k_f V: its work is booked with the electrical supply).
    Piezo,
    /// A force at the fiber tip (global frame; booked on the tip port).
    Tip,
}

/// A force step (no end) or pulse (with a duration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance {
    /// Where it acts.
    pub target: DisturbanceTarget,
    /// Force (x, y), N.
    pub force: [f64; 2],
    /// Start, s.
    pub start: f64,
    /// Duration, s (None: a step).
    pub duration: Option<f64>,
}

impl Disturbance {
    /// The force at time t.
    pub fn at(&self, t: f64) -> [f64; 2] {
        let on = t >= self.start && self.duration.is_none_or(|d| t < self.start + d);
        if on {
            self.force
        } else {
            [0.0; 2]
        }
    }
}

/// Gaussian sensor noise, standard deviations in m, seeded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Piezo position sensor, m.
    pub piezo_std: f64,
    /// Tip position sensor, m.
    pub tip_std: f64,
    /// Seed of the generator.
    pub seed: u64,
}

/// Everything that defines the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopSettings {
    /// The law and its gains.
    pub controller: ControllerKind,
    /// The piezo velocity estimator.
    pub estimator: EstimatorKind,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Sensor noise.
    pub noise: SensorNoise,
    /// Measurement delay, whole samples.
    pub delay_samples: usize,
    /// The tip reference.
    pub reference: Reference,
    /// Disturbances.
    pub disturbances: Vec<Disturbance>,
    /// The tube the law and the estimator are designed on, when it differs from the plant's
    /// (a model error, for robustness studies); `None`: the plant's tube.
    pub model: Option<PiezoTube>,
    /// The output regulator's internal model (with an IDA-PBC law), if any.
    pub internal_model: Option<super::InternalModel>,
    /// The model errors the design is checked against (`phrod margins --uncertainty`).
    pub uncertainty: Option<super::UncertaintyBox>,
}

impl ClosedLoopSettings {
    /// The law as `[control] law` names it (`"output_regulation"` for IDA-PBC with an
    /// internal model, `"integral_matched"` for the integral law on the tube, ...).
    pub fn law_name(&self) -> &'static str {
        use super::Law;
        let regulated = self.internal_model.is_some();
        match (self.controller, regulated) {
            (ControllerKind::IdaPbc { law: Law::Tip, .. }, false) => "idapbc",
            (
                ControllerKind::IdaPbc {
                    law: Law::Piezo, ..
                },
                false,
            ) => "idapbc_matched",
            (ControllerKind::IdaPbc { law: Law::Tip, .. }, true) => "output_regulation",
            (
                ControllerKind::IdaPbc {
                    law: Law::Piezo, ..
                },
                true,
            ) => "output_regulation_matched",
            (ControllerKind::Integral { law: Law::Tip, .. }, false) => "integral",
            (
                ControllerKind::Integral {
                    law: Law::Piezo, ..
                },
                false,
            ) => "integral_matched",
            (ControllerKind::Integral { law: Law::Tip, .. }, true) => "output_regulation_integral",
            (
                ControllerKind::Integral {
                    law: Law::Piezo, ..
                },
                true,
            ) => "output_regulation_integral_matched",
            (ControllerKind::Pd { .. }, _) => "pd",
            (ControllerKind::Feedforward, _) => "feedforward",
        }
    }
}

/// What the loop did at one sample, for recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopRecord {
    /// Reference (x, y), m.
    pub reference: [f64; 2],
    /// Voltages commanded (before saturation), V.
    pub commanded: [f64; 2],
}

/// The running loop.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// The settings.
    pub settings: ClosedLoopSettings,
    controller: Controller,
    substeps: usize,
    rng: StdRng,
    delayed: VecDeque<([f64; 2], [f64; 2])>,
    held: [f64; 2],
    /// The last record.
    pub record: ClosedLoopRecord,
}

impl ClosedLoop {
    /// A loop on `tube` with the plant step `dt`; the control period must be a whole multiple
    /// of dt (to 1e-9).
    pub fn new(
        settings: ClosedLoopSettings,
        tube: &PiezoTube,
        dt: f64,
    ) -> Result<Self, ControlError> {
        let period = 1.0 / settings.rate_hz;
        let ratio = period / dt;
        let substeps = ratio.round() as usize;
        if substeps == 0 || (ratio - substeps as f64).abs() > 1e-9 * ratio {
            return Err(ControlError::PeriodNotAMultiple { period, dt });
        }
        let model = settings.model.as_ref().unwrap_or(tube);
        let mut controller =
            Controller::new(settings.controller, model, settings.estimator, period);
        if let Some(m) = &settings.internal_model {
            controller = controller.with_internal_model(m, period);
        }
        let rng = StdRng::seed_from_u64(settings.noise.seed);
        Ok(Self {
            controller,
            substeps,
            rng,
            delayed: VecDeque::new(),
            held: [0.0; 2],
            record: ClosedLoopRecord {
                reference: [0.0; 2],
                commanded: [0.0; 2],
            },
            settings,
        })
    }

    /// Plant steps per control sample.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Start from rest at the given true positions.
    pub fn reset(&mut self, piezo: [f64; 2], tip: [f64; 2]) {
        self.controller.reset(piezo, tip);
        self.delayed.clear();
    }

    /// Called before plant step `step` at time `t` (start of the step) with the true positions
    /// and velocities; returns the voltages to apply over this step (held between samples).
    /// The tip position is asked for (`tip`, a reconstruction of the whole centerline) only at
    /// sampling instants. `applied` maps commanded to applied voltages (amplifier and
    /// saturation).
    pub fn before_step(
        &mut self,
        step: usize,
        t: f64,
        piezo: [f64; 2],
        tip: impl FnOnce() -> [f64; 2],
        velocities: ([f64; 2], [f64; 2]),
        applied: impl Fn([f64; 2]) -> [f64; 2],
    ) -> [f64; 2] {
        if step.is_multiple_of(self.substeps) {
            let tip = tip();
            let noise = |std: f64, rng: &mut StdRng| -> f64 {
                if std > 0.0 {
                    Normal::new(0.0, std).map(|n| n.sample(rng)).unwrap_or(0.0)
                } else {
                    0.0
                }
            };
            let n = self.settings.noise;
            let measured_piezo = [
                piezo[0] + noise(n.piezo_std, &mut self.rng),
                piezo[1] + noise(n.piezo_std, &mut self.rng),
            ];
            let measured_tip = [
                tip[0] + noise(n.tip_std, &mut self.rng),
                tip[1] + noise(n.tip_std, &mut self.rng),
            ];
            self.delayed.push_back((measured_piezo, measured_tip));
            while self.delayed.len() > self.settings.delay_samples + 1 {
                self.delayed.pop_front();
            }
            let (mp, mt) = self.delayed[0];
            let reference = self.settings.reference.at(t);
            let commanded = self
                .controller
                .update(mp, mt, reference, self.held, velocities);
            self.held = applied(commanded);
            self.record = ClosedLoopRecord {
                reference,
                commanded,
            };
        }
        self.held
    }

    /// The disturbance forces at time t: (on the tube, at the tip), N.
    pub fn disturbances(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let (mut p, mut q) = ([0.0; 2], [0.0; 2]);
        for d in &self.settings.disturbances {
            let f = d.at(t);
            let target = match d.target {
                DisturbanceTarget::Piezo => &mut p,
                DisturbanceTarget::Tip => &mut q,
            };
            target[0] += f[0];
            target[1] += f[1];
        }
        (p, q)
    }

    /// The internal model's energy for the errors `e` = p* - p (m), J (0 without one).
    pub fn internal_model_energy(&self, e: [f64; 2]) -> f64 {
        self.controller.internal_model_energy(e)
    }

    /// The shaped stiffness K~ of the law (0 for feedforward), N/m.
    pub fn k_tilde(&self) -> f64 {
        match self.settings.controller {
            ControllerKind::IdaPbc { k_tilde, .. }
            | ControllerKind::Integral { k_tilde, .. }
            | ControllerKind::Pd { k_tilde, .. } => k_tilde,
            ControllerKind::Feedforward => 0.0,
        }
    }
}

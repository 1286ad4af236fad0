//! Estimators of the unmeasured piezo velocity from sampled positions.
//!
//! - `FilteredDifference`: backward difference $(p_k - p_{k-1})/T$ through a first-order
//!   low-pass filter of cutoff $f_c$, discretized exactly: $v_k = a v_{k-1} + (1-a) d_k$,
//!   $a = e^{-2\pi f_c T}$.
//! - `Observer`: a Luenberger observer of the piezo alone (mass M, stiffness K, damping b,
//!   input force $k_f V$), $\dot{\hat p} = \hat v + l_1 (p - \hat p)$,
//!   $\dot{\hat v} = (k_f V - K \hat p - b \hat v)/M + l_2 (p - \hat p)$, with gains placing
//!   both error poles at $-\omega_o$: $l_1 = 2\omega_o - b/M$, $l_2 = \omega_o^2 - K/M - l_1 b/M$;
//!   driven by the measurement interpolated linearly over the sample period and integrated by
//!   8 explicit midpoint substeps per period (stable for $\omega_o T \le 2$). The fiber's
//!   reaction on the tube is not modelled by the observer (it is 3e-3 of the tube's mass).
//! - `True`: the simulated velocity, for analysis only.

/// Which estimator. In JSON: `{"kind": "filtered_difference", "cutoff_hz": ..}`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EstimatorKind {
    /// Backward difference and first-order low-pass of this cutoff, Hz.
    FilteredDifference {
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
    /// Model-based observer with both error poles at this frequency, Hz.
    Observer {
        /// Error pole frequency, Hz.
        bandwidth_hz: f64,
    },
    /// The true velocity (analysis only).
    True,
}

/// The pole $a = e^{-2\pi f_c T}$ of the first-order low-pass of cutoff `cutoff_hz` sampled
/// every `period` s.
pub fn filter_pole(cutoff_hz: f64, period: f64) -> f64 {
    (-2.0 * std::f64::consts::PI * cutoff_hz * period).exp()
}

/// The state of one axis' estimator.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityEstimator {
    kind: EstimatorKind,
    period: f64,
    last_position: Option<f64>,
    filtered: f64,
    // observer state and model
    p_hat: f64,
    v_hat: f64,
    model: (f64, f64, f64, f64),
    /// The filter's pole e^{-2 pi f_c T} (filtered difference).
    pole: f64,
}

impl VelocityEstimator {
    /// An estimator sampled every `period` s, for a tube of mass, stiffness, damping and force
    /// factor `model` (used by the observer only).
    pub fn new(kind: EstimatorKind, period: f64, model: (f64, f64, f64, f64)) -> Self {
        let pole = match kind {
            EstimatorKind::FilteredDifference { cutoff_hz } => filter_pole(cutoff_hz, period),
            _ => 0.0,
        };
        Self {
            kind,
            period,
            last_position: None,
            filtered: 0.0,
            p_hat: 0.0,
            v_hat: 0.0,
            model,
            pole,
        }
    }

    /// Reset to a known position at rest.
    pub fn reset(&mut self, position: f64) {
        self.last_position = Some(position);
        self.filtered = 0.0;
        self.p_hat = position;
        self.v_hat = 0.0;
    }

    /// Update with the measured position and the voltage applied over the last period;
    /// `true_velocity` is used by `EstimatorKind::True` only. Returns the estimate, m/s.
    pub fn update(&mut self, measured: f64, applied_volts: f64, true_velocity: f64) -> f64 {
        let t = self.period;
        match self.kind {
            EstimatorKind::True => true_velocity,
            EstimatorKind::FilteredDifference { .. } => {
                let d = match self.last_position {
                    Some(p) => (measured - p) / t,
                    None => 0.0,
                };
                self.last_position = Some(measured);
                let a = self.pole;
                self.filtered = a * self.filtered + (1.0 - a) * d;
                self.filtered
            }
            EstimatorKind::Observer { bandwidth_hz } => {
                let (m, k, b, kf) = self.model;
                let wo = 2.0 * std::f64::consts::PI * bandwidth_hz;
                let l1 = 2.0 * wo - b / m;
                let l2 = wo * wo - k / m - l1 * b / m;
                let sub = 8;
                let h = t / sub as f64;
                // the measurement interpolated linearly over the period (first-order hold)
                let previous = self.last_position.unwrap_or(measured);
                self.last_position = Some(measured);
                let rhs = |tau: f64, p: f64, v: f64| {
                    let e = previous + (measured - previous) * tau / t - p;
                    (
                        v + l1 * e,
                        (kf * applied_volts - k * p - b * v) / m + l2 * e,
                    )
                };
                for i in 0..sub {
                    let tau = i as f64 * h;
                    let (dp, dv) = rhs(tau, self.p_hat, self.v_hat);
                    let (dp2, dv2) = rhs(
                        tau + 0.5 * h,
                        self.p_hat + 0.5 * h * dp,
                        self.v_hat + 0.5 * h * dv,
                    );
                    self.p_hat += h * dp2;
                    self.v_hat += h * dv2;
                }
                self.v_hat
            }
        }
    }
}

/// The observer's update as the linear map it is: the coefficients of $(\hat p^+, \hat v^+)$
/// over $(\hat p, \hat v, p_{k-1}, p_k, V)$ (estimate, previous and new measurement, applied
/// voltage), found by running [`VelocityEstimator::update`] on unit inputs, so that an
/// analysis of the loop uses exactly what the loop runs. `None` for the other kinds.
pub fn observer_update_matrix(
    kind: EstimatorKind,
    period: f64,
    model: (f64, f64, f64, f64),
) -> Option<[[f64; 5]; 2]> {
    if !matches!(kind, EstimatorKind::Observer { .. }) {
        return None;
    }
    let columns: [(f64, f64); 5] = std::array::from_fn(|i| {
        let unit = |j: usize| if i == j { 1.0 } else { 0.0 };
        let mut e = VelocityEstimator::new(kind, period, model);
        e.p_hat = unit(0);
        e.v_hat = unit(1);
        e.last_position = Some(unit(2));
        e.update(unit(3), unit(4), 0.0);
        (e.p_hat, e.v_hat)
    });
    Some([columns.map(|c| c.0), columns.map(|c| c.1)])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a ramp p = c t the filtered difference converges to c.
    #[test]
    fn filtered_difference_recovers_a_constant_velocity() {
        let period = 1e-4;
        let c = 1e-3;
        let mut e = VelocityEstimator::new(
            EstimatorKind::FilteredDifference { cutoff_hz: 500.0 },
            period,
            (1e-3, 1.0, 0.0, 1.0),
        );
        e.reset(0.0);
        let mut v = 0.0;
        for i in 1..=2000 {
            v = e.update(c * i as f64 * period, 0.0, c);
        }
        assert!((v - c).abs() < 1e-9 * c, "{v}");
    }

    /// The observer on the simulated tube driven by a zero-order-held 100 Hz voltage (the
    /// situation of the control loop): its velocity follows the true one to 2 % of the peak (the
    /// voltage steps ring the tube at 836 Hz, w_n T = 0.53, and between samples the observer
    /// only sees the linear interpolation of the positions: measured 0.8 %).
    #[test]
    fn observer_tracks_the_tube_velocity() {
        use crate::actuator::{PiezoSystem, PiezoTube};
        use crate::integrate::ImplicitMidpoint;
        let tube = PiezoTube::paper();
        let sys = PiezoSystem::new(tube.clone()).unwrap();
        let period = 1e-4;
        let sub = 10;
        let model = (
            tube.mass,
            tube.axis1.stiffness,
            tube.axis1.damping,
            tube.axis1.force_factor,
        );
        let mut e = VelocityEstimator::new(
            EstimatorKind::Observer {
                bandwidth_hz: 500.0,
            },
            period,
            model,
        );
        e.reset(0.0);
        let mut x = vec![0.0; 4];
        let mut solver = ImplicitMidpoint::default();
        let (mut worst, mut peak) = (0.0f64, 0.0f64);
        for k in 0..2000 {
            let t = k as f64 * period;
            let volts = 50.0 * (2.0 * std::f64::consts::PI * 100.0 * t).sin();
            for j in 0..sub {
                solver
                    .step(
                        &sys,
                        t + j as f64 * period / sub as f64,
                        &mut x,
                        &[volts, 0.0, 0.0, 0.0],
                        period / sub as f64,
                    )
                    .unwrap();
            }
            let v_true = x[1] / tube.mass;
            let v = e.update(x[0], volts, v_true);
            if k > 500 {
                worst = worst.max((v - v_true).abs());
                peak = peak.max(v_true.abs());
            }
        }
        assert!(worst < 2e-2 * peak, "error {worst:e} of peak {peak:e}");
    }
}

//! Step-response and tracking metrics per axis.

use serde::Serialize;

/// Metrics of one axis of a closed-loop run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisMetrics {
    /// 10-90 % rise time of the last step, s (None: no step, or never reached).
    pub rise_time_s: Option<f64>,
    /// 2 % settling time after the last step, s (None: not settled by the end).
    pub settling_time_s: Option<f64>,
    /// Overshoot of the last step, % of the step.
    pub overshoot_percent: f64,
    /// Error at the end (reference minus output, mean over the last 5 % of the samples), m.
    pub steady_state_error_m: f64,
    /// RMS tracking error over the run, m.
    pub rms_error_m: f64,
    /// Largest |tracking error| over the run, m.
    pub max_error_m: f64,
    /// Largest |applied voltage|, V.
    pub peak_voltage_v: f64,
    /// Whether the voltage reached the saturation.
    pub saturated: bool,
}

/// Rise, settling and overshoot of `y(t)` for a step from `y0` to `target` at `t0`.
pub fn step_metrics(
    t: &[f64],
    y: &[f64],
    t0: f64,
    y0: f64,
    target: f64,
) -> (Option<f64>, Option<f64>, f64) {
    let step = target - y0;
    if step == 0.0 || t.is_empty() {
        return (None, None, 0.0);
    }
    let frac = |v: f64| (v - y0) / step;
    let after: Vec<(f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(ti, _)| **ti >= t0)
        .map(|(a, b)| (*a, frac(*b)))
        .collect();
    let cross = |level: f64| {
        after
            .windows(2)
            .find(|w| w[0].1 < level && w[1].1 >= level)
            .map(|w| w[0].0 + (w[1].0 - w[0].0) * (level - w[0].1) / (w[1].1 - w[0].1))
    };
    let rise = match (cross(0.1), cross(0.9)) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let overshoot = after
        .iter()
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max)
        .max(1.0)
        - 1.0;
    // settled: the last time outside the 2 % band, if the run ends inside it
    let settling = match after.last() {
        Some(last) if (last.1 - 1.0).abs() <= 0.02 => Some(
            after
                .iter()
                .rev()
                .find(|p| (p.1 - 1.0).abs() > 0.02)
                .map_or(0.0, |p| p.0 - t0),
        ),
        _ => None,
    };
    (rise, settling, 100.0 * overshoot)
}

/// RMS and largest error of `y` against `r`.
pub fn tracking_metrics(y: &[f64], r: &[f64]) -> (f64, f64) {
    let n = y.len().min(r.len());
    if n == 0 {
        return (0.0, 0.0);
    }
    let sq: f64 = (0..n).map(|i| (r[i] - y[i]).powi(2)).sum();
    let max = (0..n).map(|i| (r[i] - y[i]).abs()).fold(0.0, f64::max);
    ((sq / n as f64).sqrt(), max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order step y = 1 - e^{-t/tau}: rise 10-90 % = tau ln 9, 2 % settling = tau ln 50,
    /// no overshoot.
    #[test]
    fn first_order_step_has_known_metrics() {
        let tau = 0.1;
        let t: Vec<f64> = (0..20001).map(|i| i as f64 * 1e-4).collect();
        let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
        let (rise, settle, over) = step_metrics(&t, &y, 0.0, 0.0, 1.0);
        assert!((rise.unwrap() - tau * 9f64.ln()).abs() < 1e-6, "{rise:?}");
        assert!(
            (settle.unwrap() - tau * 50f64.ln()).abs() < 2e-4,
            "{settle:?}"
        );
        assert_eq!(over, 0.0);
    }

    /// A second-order underdamped step has overshoot exp(-pi zeta / sqrt(1 - zeta^2)).
    #[test]
    fn second_order_step_has_known_overshoot() {
        let (w, z) = (20.0f64, 0.2f64);
        let wd = w * (1.0 - z * z).sqrt();
        let t: Vec<f64> = (0..40001).map(|i| i as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| 1.0 - (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin()))
            .collect();
        let (_, _, over) = step_metrics(&t, &y, 0.0, 0.0, 1.0);
        let exact = 100.0 * (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
        assert!((over - exact).abs() < 1e-3, "{over} vs {exact}");
        let (rms, max) = tracking_metrics(&[1.0, 2.0], &[2.0, 2.0]);
        assert!((rms - 0.5f64.sqrt()).abs() < 1e-15 && max == 1.0);
    }
}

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

/// How one frequency of a periodic reference is tracked in steady state.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrequencyTracking {
    /// The reference frequency, Hz.
    pub frequency_hz: f64,
    /// Amplitude of the reference's component at it, m.
    pub reference_amplitude_m: f64,
    /// Amplitude of the tip's component at it, m.
    pub tip_amplitude_m: f64,
    /// (tip - reference) / reference amplitude, percent.
    pub amplitude_error_percent: f64,
    /// Phase of the tip's component less the reference's, degrees in (-180, 180] (negative:
    /// the tip lags).
    pub phase_error_deg: f64,
}

/// Steady-state tracking of a periodic reference: per frequency, and the RMS error over the
/// window of the fit.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PeriodicTracking {
    /// Start and end of the window, s: the last whole periods of the lowest frequency (up
    /// to three).
    pub window_s: [f64; 2],
    /// Per reference frequency.
    pub frequencies: Vec<FrequencyTracking>,
    /// RMS of reference - tip over the window, m.
    pub rms_error_m: f64,
}

/// The least-squares fit $c_0 + \sum_f (a_f \cos 2\pi f t + b_f \sin 2\pi f t)$ of `y` at
/// times `t`: the complex amplitude $a_f - i b_f$ of each frequency (normal equations).
fn harmonic_fit(t: &[f64], y: &[f64], freqs: &[f64]) -> Option<Vec<(f64, f64)>> {
    let m = 1 + 2 * freqs.len();
    let row = |tk: f64| -> Vec<f64> {
        let mut r = vec![1.0];
        for f in freqs {
            let w = 2.0 * std::f64::consts::PI * f * tk;
            r.push(w.cos());
            r.push(w.sin());
        }
        r
    };
    let mut ata = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut aty = nalgebra::DVector::<f64>::zeros(m);
    for (tk, yk) in t.iter().zip(y) {
        let r = row(*tk);
        for i in 0..m {
            aty[i] += r[i] * yk;
            for j in 0..m {
                ata[(i, j)] += r[i] * r[j];
            }
        }
    }
    let c = ata.lu().solve(&aty)?;
    Some(
        (0..freqs.len())
            .map(|k| (c[1 + 2 * k], c[2 + 2 * k]))
            .collect(),
    )
}

/// Periodic-tracking metrics of tip `y` against reference `r` sampled at `t`, for the
/// reference frequencies `freqs` (Hz): the fit over the last whole periods of the lowest
/// frequency (up to three), None if the record holds less than one period or the fit is
/// singular (frequencies too close for the window).
pub fn periodic_tracking(
    t: &[f64],
    y: &[f64],
    r: &[f64],
    freqs: &[f64],
) -> Option<PeriodicTracking> {
    let mut freqs: Vec<f64> = freqs.iter().copied().filter(|f| *f > 0.0).collect();
    freqs.sort_by(f64::total_cmp);
    freqs.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    let (first, last) = (*t.first()?, *t.last()?);
    let period = 1.0 / freqs.first()?;
    let periods = ((last - first) / period).floor().min(3.0);
    if periods < 1.0 {
        return None;
    }
    let start = last - periods * period;
    let from = t.iter().position(|tk| *tk >= start - 1e-12)?;
    let (tw, yw, rw) = (&t[from..], &y[from..], &r[from..]);
    if tw.len() < 1 + 2 * freqs.len() {
        return None;
    }
    let fy = harmonic_fit(tw, yw, &freqs)?;
    let fr = harmonic_fit(tw, rw, &freqs)?;
    let frequencies = freqs
        .iter()
        .zip(fy.iter().zip(&fr))
        .map(|(f, ((ya, yb), (ra, rb)))| {
            let (amp_y, amp_r) = (ya.hypot(*yb), ra.hypot(*rb));
            // phase of a cos + b sin = A cos(wt - phi): phi = atan2(b, a); the tip's phase
            // less the reference's is -(phi_y - phi_r)
            let mut d = -(yb.atan2(*ya) - rb.atan2(*ra)).to_degrees();
            while d > 180.0 {
                d -= 360.0;
            }
            while d <= -180.0 {
                d += 360.0;
            }
            FrequencyTracking {
                frequency_hz: *f,
                reference_amplitude_m: amp_r,
                tip_amplitude_m: amp_y,
                amplitude_error_percent: if amp_r > 0.0 {
                    100.0 * (amp_y / amp_r - 1.0)
                } else {
                    0.0
                },
                phase_error_deg: d,
            }
        })
        .collect();
    let rms =
        (yw.iter().zip(rw).map(|(a, b)| (b - a).powi(2)).sum::<f64>() / yw.len() as f64).sqrt();
    Some(PeriodicTracking {
        window_s: [start, last],
        frequencies,
        rms_error_m: rms,
    })
}

#[cfg(test)]
mod periodic_tests {
    use super::*;

    /// A tip that follows a two-tone reference at 0.9 and 1.05 of its amplitudes, 20 and 5
    /// degrees late, with an offset: the fit recovers them to round-off.
    #[test]
    fn the_fit_recovers_known_amplitudes_and_phases() {
        let tau = 2.0 * std::f64::consts::PI;
        let t: Vec<f64> = (0..20_000).map(|k| k as f64 * 1e-4).collect();
        let r: Vec<f64> = t
            .iter()
            .map(|t| 3e-6 * (tau * 2.0 * t).sin() + 1e-6 * (tau * 7.0 * t).cos())
            .collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| {
                0.2e-6
                    + 0.9 * 3e-6 * (tau * 2.0 * t - 20f64.to_radians()).sin()
                    + 1.05 * 1e-6 * (tau * 7.0 * t - 5f64.to_radians()).cos()
            })
            .collect();
        let p = periodic_tracking(&t, &y, &r, &[7.0, 2.0, 2.0]).unwrap();
        assert_eq!(p.frequencies.len(), 2);
        let (a, b) = (&p.frequencies[0], &p.frequencies[1]);
        assert_eq!(a.frequency_hz, 2.0);
        assert!((a.amplitude_error_percent + 10.0).abs() < 1e-6, "{a:?}");
        assert!((a.phase_error_deg + 20.0).abs() < 1e-6, "{a:?}");
        assert!((b.amplitude_error_percent - 5.0).abs() < 1e-6, "{b:?}");
        assert!((b.phase_error_deg + 5.0).abs() < 1e-6, "{b:?}");
        assert!((p.window_s[1] - p.window_s[0] - 1.5).abs() < 1e-9);
        // less than a period: nothing
        assert!(periodic_tracking(&t[..1000], &y[..1000], &r[..1000], &[2.0]).is_none());
    }
}

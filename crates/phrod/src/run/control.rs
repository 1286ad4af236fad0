//! The controller's record over a run: its commands (to tell a diverging loop) and the control
//! samples the step and tracking metrics are computed from.

use super::ControlSummary;
use crate::control::{step_metrics, tracking_metrics, AxisMetrics, ClosedLoopSettings};

/// The controller's recent commands, to tell a diverging loop from another failure.
#[derive(Default)]
pub(super) struct CommandHistory {
    /// (time, commanded voltage x, y) at each new control sample, the last `KEEP`.
    samples: std::collections::VecDeque<(f64, [f64; 2])>,
}

impl CommandHistory {
    const KEEP: usize = 4000;

    pub fn add(&mut self, t: f64, v: [f64; 2]) {
        if self.samples.back().is_some_and(|(_, last)| *last == v) {
            return; // the same sample, held
        }
        if self.samples.len() == Self::KEEP {
            self.samples.pop_front();
        }
        self.samples.push_back((t, v));
    }

    /// A sentence on the loop's divergence, if the commanded voltage grew exponentially over
    /// the last samples: four windows whose peaks grow, by 10x in all.
    pub fn instability(&self) -> Option<String> {
        let n = self.samples.len();
        if n < 16 {
            return None;
        }
        let axis = (0..2)
            .max_by(|&a, &b| {
                let peak = |k: usize| {
                    self.samples
                        .iter()
                        .map(|s| s.1[k].abs())
                        .fold(0.0, f64::max)
                };
                peak(a).total_cmp(&peak(b))
            })
            .unwrap_or(0);
        let tail: Vec<(f64, f64)> = self
            .samples
            .iter()
            .skip(n / 2)
            .map(|(t, v)| (*t, v[axis]))
            .collect();
        let w = tail.len() / 4;
        let peaks: Vec<f64> = tail
            .chunks(w)
            .take(4)
            .map(|c| c.iter().map(|s| s.1.abs()).fold(0.0, f64::max))
            .collect();
        let growing = peaks.windows(2).all(|p| p[1] > p[0]);
        let ratio = peaks[peaks.len() - 1] / peaks[0].max(f64::MIN_POSITIVE);
        if !growing || ratio < 10.0 {
            return None;
        }
        let span = tail[tail.len() - 1].0 - tail[0].0;
        let rate = ratio.ln() / (span * (peaks.len() - 1) as f64 / peaks.len() as f64);
        let mean = tail.iter().map(|s| s.1).sum::<f64>() / tail.len() as f64;
        let crossings = tail
            .windows(2)
            .filter(|p| (p[0].1 - mean).signum() != (p[1].1 - mean).signum())
            .count();
        let frequency = crossings as f64 / (2.0 * span);
        let peak = peaks[peaks.len() - 1];
        Some(format!(
            "the closed loop went unstable: the commanded voltage {} grew {ratio:.0}x in the last {span:.3e} s (growth rate {rate:.3e} 1/s, oscillating at about {frequency:.0} Hz) to a peak of {peak:.3e} V; lower control.k_tilde, check control.k_tilde_unit or use the matched law",
            ["x", "y"][axis]
        ))
    }
}

/// One recorded control sample of a run.
#[derive(Debug, Clone, Copy)]
pub(super) struct ControlSample {
    /// Time, s.
    pub time: f64,
    /// Tip position (x, y), m.
    pub tip: [f64; 2],
    /// Reference (x, y), m.
    pub reference: [f64; 2],
    /// Voltages over the last step (x, y), V.
    pub voltage: [f64; 2],
}

/// The control samples of a run, in time order, and the summary computed from them.
#[derive(Default)]
pub(super) struct ControlHistory {
    samples: Vec<ControlSample>,
}

impl ControlHistory {
    pub fn add(&mut self, sample: ControlSample) {
        self.samples.push(sample);
    }

    /// The controller's results: per-axis metrics, the periodic tracking of a periodic
    /// reference, and the diagnosis of a diverging loop. `saturation_v`: the amplifier's limit.
    /// `rest_xy`: the tip's rest position (x, y), m, from which its swing is measured.
    pub fn summary(
        &self,
        settings: &ClosedLoopSettings,
        saturation_v: f64,
        (length_m, rest_xy): (f64, [f64; 2]),
        diverging: Option<String>,
    ) -> ControlSummary {
        let limit_cycle = if diverging.is_some() {
            None
        } else {
            not_settling(&self.samples, (length_m, rest_xy), saturation_v)
        };
        let series = [0, 1].map(|a| AxisSeries::new(&self.samples, a));
        ControlSummary {
            law_name: settings.law_name(),
            law: settings.controller,
            internal_model: settings.internal_model.clone(),
            estimator: settings.estimator,
            rate_hz: settings.rate_hz,
            axes: [0, 1].map(|a| axis_metrics(&series[a], &self.samples, a, saturation_v)),
            periodic: [0, 1].map(|a| {
                let freqs = match &settings.reference {
                    crate::control::Reference::Axes(axes) => axes[a].periodic_frequencies_hz(),
                    _ => Vec::new(),
                };
                if freqs.is_empty() {
                    return None;
                }
                let AxisSeries { t, y, r } = &series[a];
                crate::control::periodic_tracking(t, y, r, &freqs)
            }),
            diverging,
            limit_cycle,
        }
    }
}

/// Share of the fiber's length beyond which a tip has left any scanner's envelope.
const ENVELOPE: f64 = 0.1;

/// A sentence on a loop that completed without settling: its tip beyond [`ENVELOPE`] of the
/// fiber's length, its voltage at the amplifier's saturation for most of the last quarter of
/// the run, or (a reference constant over the last half) an error whose swing does not shrink
/// from the third quarter to the fourth (at least 0.95 of it: a slowly decaying ringing
/// shrinks more), oscillates (crosses its mean at least four times in each) and exceeds 1 %
/// of the reference (a limit cycle).
fn not_settling(
    samples: &[ControlSample],
    (length_m, rest): (f64, [f64; 2]),
    saturation_v: f64,
) -> Option<String> {
    let n = samples.len();
    if n < 8 {
        return None;
    }
    // measured from the rest position: a curved or preloaded fiber's tip rests off the axis
    let far = samples
        .iter()
        .map(|s| (s.tip[0] - rest[0]).hypot(s.tip[1] - rest[1]))
        .fold(0.0, f64::max);
    if far > ENVELOPE * length_m {
        return Some(format!(
            "the tip swung {far:.3e} m from its rest position, more than a tenth of the fiber's {length_m} m: the loop does not hold it"
        ));
    }
    let last = &samples[3 * n / 4..];
    let saturated = last
        .iter()
        .filter(|s| {
            s.voltage
                .iter()
                .any(|v| v.abs() >= saturation_v * (1.0 - 1e-9))
        })
        .count();
    if saturation_v.is_finite() && 2 * saturated > last.len() {
        return Some(format!(
            "the voltage sat at the amplifier's saturation {saturation_v} V in {:.0} % of the last quarter of the run",
            100.0 * saturated as f64 / last.len() as f64
        ));
    }
    let half = &samples[n / 2..];
    let constant = half.iter().all(|s| s.reference == half[0].reference);
    let size = half[0].reference[0].hypot(half[0].reference[1]);
    if !constant || size == 0.0 {
        return None;
    }
    let swing = |part: &[ControlSample], a: usize| {
        let e = part.iter().map(|s| s.tip[a] - s.reference[a]);
        let (lo, hi) = e.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
        hi - lo
    };
    // (an oscillation: the error crosses its mean at least twice per swing, twice over; a
    // transient still on its way to the set point moves one way and crosses it at most once)
    let crossings = |part: &[ControlSample], a: usize| {
        let e: Vec<f64> = part.iter().map(|s| s.tip[a] - s.reference[a]).collect();
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        e.windows(2)
            .filter(|w| (w[0] - mean).signum() != (w[1] - mean).signum())
            .count()
    };
    let (third, fourth) = (&samples[n / 2..3 * n / 4], last);
    for a in 0..2 {
        let (s3, s4) = (swing(third, a), swing(fourth, a));
        let oscillating = crossings(third, a) >= 4 && crossings(fourth, a) >= 4;
        if oscillating && s4 > 0.01 * size && s4 >= 0.95 * s3 {
            return Some(format!(
                "the tip error on {} swings {s4:.3e} m peak to peak over the last quarter of the run ({s3:.3e} m the quarter before) around a set point of {size:.3e} m: a limit cycle, not a settled loop",
                ["x", "y"][a]
            ));
        }
        // a slow real instability: the error grows without oscillating, past the distance
        // the tip started from
        let error = |s: &ControlSample| (s.tip[a] - s.reference[a]).abs();
        let (at, end) = (error(&samples[3 * n / 4]), error(&samples[n - 1]));
        if end > size && end > 1.5 * at {
            return Some(format!(
                "the tip error on {} grew from {at:.3e} m to {end:.3e} m over the last quarter of the run, past the set point's distance {size:.3e} m: the tip runs away from it, not a settled loop",
                ["x", "y"][a]
            ));
        }
    }
    None
}

/// One axis of the recorded control samples: times, tip positions and references.
struct AxisSeries {
    t: Vec<f64>,
    y: Vec<f64>,
    r: Vec<f64>,
}

impl AxisSeries {
    fn new(history: &[ControlSample], a: usize) -> Self {
        AxisSeries {
            t: history.iter().map(|h| h.time).collect(),
            y: history.iter().map(|h| h.tip[a]).collect(),
            r: history.iter().map(|h| h.reference[a]).collect(),
        }
    }
}

/// Step and tracking metrics of one axis.
fn axis_metrics(
    series: &AxisSeries,
    history: &[ControlSample],
    a: usize,
    saturation: f64,
) -> AxisMetrics {
    let AxisSeries { t, y, r } = series;
    let (rms, max) = tracking_metrics(y, r);
    // the last jump of the reference, if it is piecewise constant there
    let last_change = (1..r.len()).rev().find(|&i| r[i] != r[i - 1]);
    let constant_after = last_change.is_some_and(|i| r[i..].iter().all(|v| *v == r[i]));
    let (rise, settling, overshoot) = match last_change {
        Some(i) if constant_after => step_metrics(t, y, t[i - 1], y[i - 1], r[i]),
        None if !r.is_empty() && r[0] != 0.0 => step_metrics(t, y, 0.0, y[0], r[0]),
        _ => (None, None, 0.0),
    };
    let tail = (y.len() / 20).max(1);
    let sse = if y.is_empty() {
        0.0
    } else {
        (0..tail)
            .map(|k| r[r.len() - 1 - k] - y[y.len() - 1 - k])
            .sum::<f64>()
            / tail as f64
    };
    let peak = history
        .iter()
        .map(|h| h.voltage[a].abs())
        .fold(0.0, f64::max);
    AxisMetrics {
        rise_time_s: rise,
        settling_time_s: settling,
        overshoot_percent: overshoot,
        steady_state_error_m: sse,
        rms_error_m: rms,
        max_error_m: max,
        peak_voltage_v: peak,
        saturated: peak >= saturation * (1.0 - 1e-12),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(tip: impl Fn(f64) -> [f64; 2]) -> Vec<ControlSample> {
        (0..400)
            .map(|k| {
                let time = k as f64 * 1e-3;
                ControlSample {
                    time,
                    tip: tip(time),
                    reference: [1e-3, 0.0],
                    voltage: [0.0; 2],
                }
            })
            .collect()
    }

    /// The envelope is measured from the tip's rest position: a tip resting 8 mm off the axis
    /// of a 30 mm fiber (a curved fiber) and held at its set point is no runaway, while the
    /// same 8 mm swing away from a rest on the axis is.
    #[test]
    fn the_envelope_is_measured_from_the_rest_position() {
        let rest = [8e-3, 0.0];
        let held = samples(|_| [rest[0] + 1e-3, 0.0]);
        assert_eq!(not_settling(&held, (0.03, rest), f64::INFINITY), None);
        let away = samples(|_| [8e-3 + 1e-3, 0.0]);
        let warned = not_settling(&away, (0.03, [0.0; 2]), f64::INFINITY);
        assert!(
            warned
                .as_deref()
                .is_some_and(|w| w.contains("from its rest position")),
            "{warned:?}"
        );
    }

    /// A slow real runaway (the error grows like e^(t / 80 ms) past the set point of 1 mm, without
    /// oscillating) is named; a transient settling towards the set point and one that stays
    /// off it (a residual spring) are not.
    #[test]
    fn a_slow_runaway_is_named_and_a_settling_transient_is_not() {
        let away = samples(|t| [1e-3 - 1e-3 * ((t - 0.3) / 0.08).exp(), 0.0]);
        let warned = not_settling(&away, (0.03, [0.0; 2]), f64::INFINITY);
        assert!(
            warned.as_deref().is_some_and(|w| w.contains("runs away")),
            "{warned:?}"
        );
        let settling = samples(|t| [1e-3 * (1.0 - (-t / 0.05).exp()), 0.0]);
        assert_eq!(
            not_settling(&settling, (0.03, [0.0; 2]), f64::INFINITY),
            None
        );
        let stuck = samples(|_| [1e-6, 0.0]);
        assert_eq!(not_settling(&stuck, (0.03, [0.0; 2]), f64::INFINITY), None);
    }
}

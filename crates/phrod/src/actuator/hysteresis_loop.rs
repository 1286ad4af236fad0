//! The loop of tube position against voltage over the last full period of a sine drive: its
//! output range, its width at mid-range of the voltage and the hysteresis, width / range, as
//! piezo tubes are characterized (a linear tube with phase lag phi draws an ellipse of
//! hysteresis sin phi).

/// The loop of one voltage axis.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PiezoLoop {
    /// `x` or `y`.
    pub axis: &'static str,
    /// The drive's (lowest) frequency, Hz.
    pub frequency_hz: f64,
    /// The period the loop is taken over, s.
    pub window_s: [f64; 2],
    /// Largest less smallest tube position over it, m.
    pub output_range_m: f64,
    /// Distance of the rising and falling branches at the mid-range voltage, m.
    pub width_at_mid_m: f64,
    /// Width / range, percent.
    pub hysteresis_percent: f64,
}

/// Collects (time, voltage, position) of one axis over the last `period` and measures the
/// loop.
#[derive(Debug, Clone)]
pub struct LoopRecorder {
    axis: usize,
    frequency_hz: f64,
    period: f64,
    points: std::collections::VecDeque<(f64, f64, f64)>,
}

impl LoopRecorder {
    /// A recorder of `axis` (0: x, 1: y) for a drive of `frequency_hz`.
    pub fn new(axis: usize, frequency_hz: f64) -> Self {
        LoopRecorder {
            axis,
            frequency_hz,
            period: 1.0 / frequency_hz,
            points: Default::default(),
        }
    }

    /// Add a sample: time, the voltages and the tube positions of both axes.
    pub fn add(&mut self, t: f64, volts: [f64; 2], position: [f64; 2]) {
        self.points
            .push_back((t, volts[self.axis], position[self.axis]));
        // keep the first sample at or before t - period, so that the window spans it
        while self.points.get(1).is_some_and(|p| p.0 <= t - self.period) {
            self.points.pop_front();
        }
    }

    /// The loop, if a full period was recorded and the voltage swings.
    pub fn measure(&self) -> Option<PiezoLoop> {
        let (first, last) = (self.points.front()?, self.points.back()?);
        if last.0 - first.0 < self.period * (1.0 - 1e-6) {
            return None;
        }
        let (vmin, vmax) = self
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let (pmin, pmax) = self
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.2), b.max(p.2))
            });
        if vmax - vmin <= 0.0 || pmax - pmin <= 0.0 {
            return None;
        }
        let mid = 0.5 * (vmin + vmax);
        // the position where the voltage crosses mid-range rising and falling (linear
        // interpolation between samples)
        let mut rising = None;
        let mut falling = None;
        let pts: Vec<&(f64, f64, f64)> = self.points.iter().collect();
        for w in pts.windows(2) {
            let (a, b) = (w[0], w[1]);
            if (a.1 - mid) * (b.1 - mid) <= 0.0 && a.1 != b.1 {
                let s = (mid - a.1) / (b.1 - a.1);
                let p = a.2 + s * (b.2 - a.2);
                if b.1 > a.1 {
                    rising.get_or_insert(p);
                } else {
                    falling.get_or_insert(p);
                }
            }
        }
        let width = (rising? - falling?).abs();
        let range = pmax - pmin;
        Some(PiezoLoop {
            axis: ["x", "y"][self.axis],
            frequency_hz: self.frequency_hz,
            window_s: [first.0, last.0],
            output_range_m: range,
            width_at_mid_m: width,
            hysteresis_percent: 100.0 * width / range,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ellipse with phase lag phi: hysteresis 100 sin(phi) %.
    #[test]
    fn an_ellipse_has_the_hysteresis_of_its_phase_lag() {
        let phi = 0.1f64;
        let mut r = LoopRecorder::new(0, 2.0);
        let tau = 2.0 * std::f64::consts::PI;
        for k in 0..20_001 {
            let t = k as f64 * 1e-4;
            r.add(
                t,
                [10.0 * (tau * 2.0 * t).sin(), 0.0],
                [3e-6 * (tau * 2.0 * t - phi).sin(), 0.0],
            );
        }
        let l = r.measure().unwrap();
        assert!(
            (l.hysteresis_percent - 100.0 * phi.sin()).abs() < 1e-4,
            "{l:?}"
        );
        assert!((l.output_range_m - 6e-6).abs() < 1e-12);
        assert!((l.window_s[1] - l.window_s[0] - 0.5).abs() < 1e-9);
    }
}

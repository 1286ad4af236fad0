//! Tip references: per-axis signals (steps, ramps, sines, Lissajous figures, CSV tables), a
//! sequence of 2D set points, and the spiral of paper eq. 44.

use crate::signal::Signal;

/// A 2D tip reference, m.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// One signal per axis (x, y).
    Axes([Signal; 2]),
    /// Set points held from their start times (the first also before its start).
    SetPoints(Vec<(f64, [f64; 2])>),
}

impl Reference {
    /// The reference at time t.
    pub fn at(&self, t: f64) -> [f64; 2] {
        match self {
            Reference::Axes([x, y]) => [x.value(t), y.value(t)],
            Reference::SetPoints(points) => {
                let i = points.partition_point(|(t0, _)| *t0 <= t);
                points[i.saturating_sub(1)].1
            }
        }
    }

    /// The spiral of paper eq. 44: `count` points with radius linear on [0, `radius`] and angle
    /// linear on [0, `max_angle`], each held for `hold` s from `start` s.
    pub fn spiral(count: usize, radius: f64, max_angle: f64, hold: f64, start: f64) -> Self {
        let points = spiral_points(count, radius, max_angle);
        Reference::SetPoints(
            points
                .into_iter()
                .enumerate()
                .map(|(i, p)| (start + i as f64 * hold, p))
                .collect(),
        )
    }
}

/// $x_s = r_s\cos\phi_s$, $y_s = r_s\sin\phi_s$ with $r_s$ and $\phi_s$ linearly distributed on
/// $[0, r]$ and $[0, \phi_{max}]$ (paper eq. 44).
pub fn spiral_points(count: usize, radius: f64, max_angle: f64) -> Vec<[f64; 2]> {
    let last = (count.max(2) - 1) as f64;
    (0..count)
        .map(|i| {
            let f = i as f64 / last;
            let (r, phi) = (radius * f, max_angle * f);
            [r * phi.cos(), r * phi.sin()]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 44 exactly: 100 points, radius 0 to 5 um, angle 0 to 6 pi.
    #[test]
    fn spiral_reproduces_eq_44() {
        let pts = spiral_points(100, 5e-6, 6.0 * std::f64::consts::PI);
        assert_eq!(pts.len(), 100);
        assert_eq!(pts[0], [0.0, 0.0]);
        let last = pts[99];
        assert!(
            (last[0] - 5e-6).abs() < 1e-20 && last[1].abs() < 1e-18,
            "{last:?}"
        );
        for (i, p) in pts.iter().enumerate() {
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            assert!((r - 5e-6 * i as f64 / 99.0).abs() < 1e-18);
            if i > 0 {
                let phi = 6.0 * std::f64::consts::PI * i as f64 / 99.0;
                assert!((p[1].atan2(p[0]) - phi.sin().atan2(phi.cos())).abs() < 1e-12);
            }
        }
        let r = Reference::spiral(100, 5e-6, 6.0 * std::f64::consts::PI, 0.45, 0.0);
        assert_eq!(r.at(0.0), pts[0]);
        assert_eq!(r.at(0.46), pts[1]);
        assert_eq!(r.at(100.0), pts[99]);
    }
}

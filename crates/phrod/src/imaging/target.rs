//! The object a scan images: a built-in resolution chart or a grayscale picture, as an
//! intensity over the square field, (u, v) in [-1, 1]^2 (u to the right, v up).

use super::gray::Gray;

/// The object in the field of view.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A resolution chart drawn by the program: a 36-spoke Siemens star inside radius 0.45
    /// (spokes from 0.11 of the field at its rim to nothing at its center), a gray ring, and
    /// in the four corners bar groups of periods 0.2, 0.1, 0.05 and 0.025 (vertical, then
    /// horizontal, alternately) on a horizontal gray ramp.
    Chart,
    /// A picture, stretched over the field, each of its pixels a uniform square.
    Image {
        /// Where it was read from.
        name: String,
        /// The picture.
        image: Gray,
    },
}

impl Target {
    /// The target's name for the summary.
    pub fn name(&self) -> String {
        match self {
            Target::Chart => "chart".into(),
            Target::Image { name, .. } => name.clone(),
        }
    }

    /// Intensity at (u, v) in [-1, 1]^2; 0 outside.
    pub fn value(&self, u: f64, v: f64) -> f64 {
        if !(-1.0..=1.0).contains(&u) || !(-1.0..=1.0).contains(&v) {
            return 0.0;
        }
        match self {
            Target::Chart => chart(u, v),
            Target::Image { image, .. } => image.nearest(0.5 * (u + 1.0), 0.5 * (1.0 - v)),
        }
    }
}

/// Bars of `period` across `x`: light and dark halves.
fn bars(x: f64, period: f64) -> f64 {
    if (x / period).rem_euclid(1.0) < 0.5 {
        0.9
    } else {
        0.1
    }
}

fn chart(u: f64, v: f64) -> f64 {
    let r = u.hypot(v);
    if r < 0.45 {
        return if (18.0 * v.atan2(u)).sin() >= 0.0 {
            0.95
        } else {
            0.05
        };
    }
    if r < 0.5 {
        return 0.5;
    }
    let corner = u.abs() > 0.55 && v.abs() > 0.55;
    if !corner {
        return 0.25 + 0.5 * 0.5 * (u + 1.0);
    }
    match (u > 0.0, v > 0.0) {
        (false, true) => bars(u, 0.2),
        (true, true) => bars(v, 0.1),
        (false, false) => bars(u, 0.05),
        (true, false) => bars(v, 0.025),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_chart_has_its_star_and_bars() {
        let t = Target::Chart;
        // the star alternates around its center
        let on = t.value(0.3 * (PI / 36.0).cos(), 0.3 * (PI / 36.0).sin());
        let off = t.value(0.3 * (3.0 * PI / 36.0).cos(), 0.3 * (3.0 * PI / 36.0).sin());
        assert!(on > 0.9 && off < 0.1, "{on} {off}");
        // the finest bars alternate every 0.0125
        assert!(t.value(0.8, -0.8 + 0.001) != t.value(0.8, -0.8 + 0.0135));
        assert_eq!(t.value(1.2, 0.0), 0.0);
    }
}

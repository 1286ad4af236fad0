//! A resonant Lissajous scan chosen for a fill factor: two close frequencies N/T and (N+1)/T
//! straddling the resonance, so that the figure closes after exactly one frame T; the
//! smallest N (the shortest frame) whose ideal figure visits the wanted share of the grid.

use serde::Serialize;

/// A Lissajous drive pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LissajousPair {
    /// Frequency of the x axis, N / T, Hz.
    pub x_hz: f64,
    /// Frequency of the y axis, (N + 1) / T, Hz.
    pub y_hz: f64,
    /// Cycles per frame of x and y (N, N + 1).
    pub cycles: [u64; 2],
    /// Frame time T = (N + 1/2) / center, s.
    pub frame_s: f64,
    /// Share of the `pixels` x `pixels` grid that the ideal figure visits.
    pub fill_factor: f64,
}

/// Share of a `pixels` x `pixels` grid over [-1, 1]^2 that the figure
/// (sin(2 pi a t), sin(2 pi b t + pi/2)), t in [0, 1), visits, sampled at 4 points per
/// pixel of path length.
pub fn lissajous_fill_factor(cycles: [u64; 2], pixels: usize) -> f64 {
    let n = pixels.max(1);
    let length = 4.0 * (cycles[0] + cycles[1]) as f64 * n as f64 / 2.0;
    let samples = (4.0 * length).ceil() as usize + 1;
    let mut visited = vec![false; n * n];
    let (a, b) = (cycles[0] as f64, cycles[1] as f64);
    for k in 0..samples {
        let t = k as f64 / samples as f64;
        let x = (2.0 * std::f64::consts::PI * a * t).sin();
        let y = (2.0 * std::f64::consts::PI * b * t + std::f64::consts::FRAC_PI_2).sin();
        let c = (((x + 1.0) / 2.0 * n as f64) as usize).min(n - 1);
        let r = (((1.0 - y) / 2.0 * n as f64) as usize).min(n - 1);
        visited[r * n + c] = true;
    }
    visited.iter().filter(|v| **v).count() as f64 / (n * n) as f64
}

/// The shortest closed Lissajous frame around `center_hz` (the resonance) whose ideal figure
/// visits at least `fill` of a `pixels` x `pixels` grid: N from 1 up to 8 `pixels` (by then
/// the lines are closer than a pixel: a denser figure fills no more), None if none reaches it.
pub fn lissajous_for_fill(center_hz: f64, pixels: usize, fill: f64) -> Option<LissajousPair> {
    if !(center_hz.is_finite() && center_hz > 0.0 && fill > 0.0 && fill <= 1.0 && pixels >= 1) {
        return None;
    }
    let most = 8 * pixels as u64;
    // the fill grows with N about like N / pixels until the lines touch: bisect on the
    // smallest N that reaches it (the fill is not monotone to the pixel, so step down after)
    let reaches = |n: u64| lissajous_fill_factor([n, n + 1], pixels) >= fill;
    let (mut lo, mut hi) = (1_u64, 1_u64);
    while !reaches(hi) {
        if hi >= most {
            return None;
        }
        lo = hi;
        hi = (2 * hi).min(most);
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if reaches(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let n = if reaches(lo) { lo } else { hi };
    let frame_s = (n as f64 + 0.5) / center_hz;
    Some(LissajousPair {
        x_hz: n as f64 / frame_s,
        y_hz: (n + 1) as f64 / frame_s,
        cycles: [n, n + 1],
        frame_s,
        fill_factor: lissajous_fill_factor([n, n + 1], pixels),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_denser_figure_fills_more_and_the_pair_straddles_the_center() {
        let (sparse, dense) = (
            lissajous_fill_factor([3, 4], 64),
            lissajous_fill_factor([40, 41], 64),
        );
        assert!(sparse < 0.3 && dense > 0.9, "{sparse} {dense}");
        let p = lissajous_for_fill(4200.0, 64, 0.9).unwrap();
        assert!(p.fill_factor >= 0.9);
        assert!(p.x_hz < 4200.0 && p.y_hz > 4200.0);
        assert!((p.y_hz - p.x_hz - 1.0 / p.frame_s).abs() < 1e-9 * p.y_hz);
        // one cycle fewer does not reach it
        let n = p.cycles[0];
        assert!(n == 1 || lissajous_fill_factor([n - 1, n], 64) < 0.9);
        assert!(lissajous_for_fill(4200.0, 64, 1.5).is_none());
        // the whole grid is reached within the cap of 8 x 64 cycles
        assert!(lissajous_for_fill(4200.0, 64, 1.0).is_some_and(|p| p.cycles[0] <= 512));
    }
}

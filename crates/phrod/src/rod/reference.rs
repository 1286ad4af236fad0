//! Closed-form reference solutions of the linear Euler-Bernoulli cantilever, for validating
//! the discrete model: natural frequencies, mode shapes and the free vibration after release
//! from a static tip-force deflection (modal superposition).

use super::model::Rod;

/// $\beta_m L$ of the first eight clamped-free modes (roots of $\cos x \cosh x = -1$).
pub const CANTILEVER_BETA_L: [f64; 8] = [
    1.875_104_068_711_961,
    4.694_091_132_974_175,
    7.854_757_438_237_613,
    10.995_540_734_875_467,
    14.137_168_391_046_47,
    17.278_759_532_088_237,
    20.420_352_251_041_25,
    23.561_944_901_806_445,
];

/// Angular frequency of bending mode m (0-based) about the softer axis, rad/s.
pub fn cantilever_omega(rod: &Rod, m: usize) -> f64 {
    let ei = rod.youngs_modulus * rod.second_moments[0].min(rod.second_moments[1]);
    let b = CANTILEVER_BETA_L[m];
    b * b * (ei / (rod.mass_per_length() * rod.length.powi(4))).sqrt()
}

/// Mode shape m at x, normalized so that $\int_0^L \phi^2 dx = L$.
pub fn cantilever_mode(rod: &Rod, m: usize, x: f64) -> f64 {
    let bl = CANTILEVER_BETA_L[m];
    let b = bl / rod.length;
    let sigma = (bl.cosh() + bl.cos()) / (bl.sinh() + bl.sin());
    (b * x).cosh() - (b * x).cos() - sigma * ((b * x).sinh() - (b * x).sin())
}

/// Lateral tip displacement at time t after releasing the cantilever from the static
/// deflection under a tip force P, $w_s(x) = P x^2 (3L - x) / (6EI)$:
/// $w(L,t) = \sum_m a_m \phi_m(L) \cos\omega_m t$, $a_m = \frac1L\int_0^L w_s \phi_m dx$
/// (first `modes` modes, Simpson quadrature on 4000 intervals).
pub fn cantilever_release_tip(rod: &Rod, tip_force: f64, modes: usize, times: &[f64]) -> Vec<f64> {
    let l = rod.length;
    let ei = rod.youngs_modulus * rod.second_moments[0].min(rod.second_moments[1]);
    let ws = |x: f64| tip_force * x * x * (3.0 * l - x) / (6.0 * ei);
    let intervals = 4000;
    let hq = l / intervals as f64;
    let coeffs: Vec<(f64, f64)> = (0..modes.min(CANTILEVER_BETA_L.len()))
        .map(|m| {
            let f = |x: f64| ws(x) * cantilever_mode(rod, m, x);
            let mut sum = f(0.0) + f(l);
            for i in 1..intervals {
                let w = if i % 2 == 1 { 4.0 } else { 2.0 };
                sum += w * f(i as f64 * hq);
            }
            let a = sum * hq / 3.0 / l;
            (a * cantilever_mode(rod, m, l), cantilever_omega(rod, m))
        })
        .collect();
    times
        .iter()
        .map(|&t| coeffs.iter().map(|(a, w)| a * (w * t).cos()).sum())
        .collect()
}

/// Fit percentage $100\,(1 - \|y - y_{ref}\| / \|y_{ref} - \bar y_{ref}\|)$.
pub fn fit_percent(y: &[f64], y_ref: &[f64]) -> f64 {
    let n = y.len().min(y_ref.len());
    if n == 0 {
        return f64::NAN;
    }
    let mean = y_ref[..n].iter().sum::<f64>() / n as f64;
    let num: f64 = (0..n)
        .map(|i| (y[i] - y_ref[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let den: f64 = (0..n)
        .map(|i| (y_ref[i] - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    100.0 * (1.0 - num / den)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn release_series_starts_at_the_static_deflection() {
        let rod = crate::rod::steel().build().unwrap();
        let p = 0.5;
        let w0 = cantilever_release_tip(&rod, p, 8, &[0.0])[0];
        let exact = p * rod.length.powi(3) / (3.0 * rod.youngs_modulus * rod.second_moments[0]);
        // the modal series of the static shape converges like 1/m^4
        assert!((w0 - exact).abs() < 1e-4 * exact, "{w0} vs {exact}");
        // modes are normalized: int phi^2 = L
        let n = 2000;
        let h = rod.length / n as f64;
        let int: f64 = (0..n)
            .map(|i| cantilever_mode(&rod, 1, (i as f64 + 0.5) * h).powi(2) * h)
            .sum();
        assert!((int - rod.length).abs() < 1e-5 * rod.length);
    }

    #[test]
    fn fit_percent_of_identical_signals_is_100() {
        let y = [1.0, 2.0, 0.0, -1.0];
        assert_eq!(fit_percent(&y, &y), 100.0);
        assert!(fit_percent(&[0.0; 4], &y) < 1.0);
    }
}

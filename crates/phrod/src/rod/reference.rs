//! Closed-form reference solutions of the linear Euler-Bernoulli cantilever, for validating
//! the discrete model: natural frequencies, mode shapes and the free vibration after release
//! from a static tip-force deflection (modal superposition).

use super::model::{Rod, BETA1_L};

impl Rod {
    /// First clamped-free Euler-Bernoulli bending frequency about the softer axis, in rad/s:
    /// $\omega_1 = (\beta_1 L)^2 \sqrt{E I / (\rho A L^4)}$ for a uniform rod; for segments
    /// or a tip body the lowest root of the transfer-matrix frequency equation
    /// ([`euler_bernoulli_omegas`]).
    pub fn first_bending_omega(&self) -> f64 {
        if self.is_uniform() {
            let ei = self.youngs_modulus * self.second_moments[0].min(self.second_moments[1]);
            BETA1_L * BETA1_L * (ei / (self.mass_per_length() * self.length.powi(4))).sqrt()
        } else {
            (0..2)
                .filter_map(|axis| euler_bernoulli_omegas(self, axis, 1).first().copied())
                .fold(f64::INFINITY, f64::min)
        }
    }
    /// The same in Hz.
    pub fn first_bending_frequency_hz(&self) -> f64 {
        self.first_bending_omega() / (2.0 * std::f64::consts::PI)
    }
}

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

/// The pieces of uniform Euler-Bernoulli beam that stand for `rod` bending with E I_axis:
/// (length, E I, rho A); a tapered segment is cut into 256 pieces with the properties at
/// each piece's middle (second order in the piece length: about 1e-6 relative).
fn euler_bernoulli_pieces(rod: &Rod, axis: usize) -> Vec<(f64, f64, f64)> {
    let mut pieces = Vec::new();
    let mut start = 0.0;
    let segments: Vec<(f64, usize)> = if rod.segments.is_empty() {
        vec![(rod.length, 1)]
    } else {
        rod.segments
            .iter()
            .map(|s| {
                let cuts = match s.section {
                    super::SegmentSection::Taper { .. } => 256,
                    super::SegmentSection::Uniform(_) => 1,
                };
                (s.length, cuts)
            })
            .collect()
    };
    for (length, cuts) in segments {
        let piece = length / cuts as f64;
        for c in 0..cuts {
            let local = rod.local(start + (c as f64 + 0.5) * piece);
            pieces.push((piece, local.k_bt[axis], local.rho_a));
        }
        start += length;
    }
    pieces
}

/// The clamped-free frequency determinant at angular frequency `omega`: the two clamp
/// solutions (unit moment, unit shear force) carried through the pieces by the Euler-Bernoulli
/// transfer matrix in (w, w', M, V) (Krylov functions S, T, U, V of beta x,
/// $\beta^4 = \rho A \omega^2 / EI$), then the free-end conditions with the tip body,
/// $M = J\omega^2 w'$ and $V = -m\omega^2 w$.
fn frequency_determinant(pieces: &[(f64, f64, f64)], tip: (f64, f64), omega: f64) -> f64 {
    let mut cols = [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    for &(len, ei, rho_a) in pieces {
        let b = (rho_a * omega * omega / ei).sqrt().sqrt();
        let x = b * len;
        let (ch, c, sh, sn) = (x.cosh(), x.cos(), x.sinh(), x.sin());
        let (ks, kt, ku, kv) = (
            (ch + c) / 2.0,
            (sh + sn) / 2.0,
            (ch - c) / 2.0,
            (sh - sn) / 2.0,
        );
        for col in cols.iter_mut() {
            let [w, th, m, v] = *col;
            let (k, g) = (m / ei, v / ei);
            let w1 = ks * w + kt / b * th + ku / (b * b) * k + kv / (b * b * b) * g;
            let th1 = b * kv * w + ks * th + kt / b * k + ku / (b * b) * g;
            let k1 = b * b * ku * w + b * kv * th + ks * k + kt / b * g;
            let g1 = b * b * b * kt * w + b * b * ku * th + b * kv * k + ks * g;
            let next = [w1, th1, ei * k1, ei * g1];
            let scale = next.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            *col = next.map(|v| v / scale);
        }
    }
    let (mass, inertia) = tip;
    let w2 = omega * omega;
    let r = |c: &[f64; 4]| (c[2] - inertia * w2 * c[1], c[3] + mass * w2 * c[0]);
    let (a1, a2) = r(&cols[0]);
    let (b1, b2) = r(&cols[1]);
    a1 * b2 - a2 * b1
}

/// The lowest `count` bending frequencies (rad/s) of `rod` as an Euler-Bernoulli cantilever
/// (no shear, no rotary inertia of the rod) bending with stiffness $E I_{axis}$ (axis 0 or
/// 1): roots of the transfer-matrix frequency equation over its segments with its tip body,
/// bracketed on a grid of 1/50 of the uniform rod's first frequency and bisected to round-off.
/// For a uniform rod without tip body these are the roots of $\cos\beta L\cosh\beta L = -1$.
pub fn euler_bernoulli_omegas(rod: &Rod, axis: usize, count: usize) -> Vec<f64> {
    let pieces = euler_bernoulli_pieces(rod, axis);
    let tip = rod
        .tip_body
        .map_or((0.0, 0.0), |b| (b.mass, b.rotary_inertia[axis]));
    let (mass, _) = rod.stretch_inertia(0.0, rod.length);
    let ei_min = pieces.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let scale = (ei_min / (mass * rod.length.powi(3))).sqrt();
    let step = 0.02 * scale;
    let det = |w: f64| frequency_determinant(&pieces, tip, w);
    let mut roots = Vec::with_capacity(count);
    let (mut lo, mut f_lo) = (step, det(step));
    let mut tries = 0;
    while roots.len() < count && tries < 2_000_000 {
        tries += 1;
        let hi = lo + step;
        let f_hi = det(hi);
        if f_lo == 0.0 || f_lo.signum() != f_hi.signum() {
            let (mut a, mut b, mut fa) = (lo, hi, f_lo);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                let fm = det(m);
                if fm.signum() == fa.signum() && fm != 0.0 {
                    (a, fa) = (m, fm);
                } else {
                    b = m;
                }
            }
            roots.push(0.5 * (a + b));
        }
        (lo, f_lo) = (hi, f_hi);
    }
    roots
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
    fn transfer_matrix_roots_match_the_closed_form_frequency_equations() {
        let rod = crate::rod::steel().build().unwrap();
        let w = euler_bernoulli_omegas(&rod, 0, 3);
        for (m, w) in w.iter().enumerate() {
            let exact = cantilever_omega(&rod, m);
            assert!((w / exact - 1.0).abs() < 1e-10, "mode {m}: {w} vs {exact}");
        }
        // a tip mass of half the rod's mass: roots of
        // 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0
        let mu = 0.5;
        let body = rod.mass_per_length() * rod.length * mu;
        let loaded = crate::rod::steel()
            .tip_body(body, [0.0; 3])
            .build()
            .unwrap();
        let f =
            |b: f64| 1.0 + b.cos() * b.cosh() + mu * b * (b.cos() * b.sinh() - b.sin() * b.cosh());
        let (mut a, mut b) = (1.0, 1.875);
        assert!(f(a).signum() != f(b).signum());
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if f(m).signum() == f(a).signum() {
                a = m;
            } else {
                b = m;
            }
        }
        let ei = rod.youngs_modulus * rod.second_moments[0];
        let exact = a * a * (ei / (rod.mass_per_length() * rod.length.powi(4))).sqrt();
        let w = euler_bernoulli_omegas(&loaded, 0, 1)[0];
        assert!((w / exact - 1.0).abs() < 1e-10, "{w} vs {exact}");
    }

    #[test]
    fn fit_percent_of_identical_signals_is_100() {
        let y = [1.0, 2.0, 0.0, -1.0];
        assert_eq!(fit_percent(&y, &y), 100.0);
        assert!(fit_percent(&[0.0; 4], &y) < 1.0);
    }
}

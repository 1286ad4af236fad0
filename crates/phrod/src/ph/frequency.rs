//! Frequency responses of a [`PortHamiltonian`] system linearized at an equilibrium:
//! $G(i\omega) = c^T (i\omega I - A)^{-1} b$ with $A = \partial f/\partial x$,
//! $b = \partial f/\partial u_k$ (both exact, by dual numbers) and an output row $c$. Each
//! frequency is one banded solve of the real form
//! $\begin{pmatrix} -A & -\omega I \\ \omega I & -A \end{pmatrix}
//!  \begin{pmatrix} z_r \\ z_i \end{pmatrix} = \begin{pmatrix} b \\ 0 \end{pmatrix}$,
//! with real and imaginary parts interleaved so that the band stays narrow.

use super::PortHamiltonian;
use crate::math::banded::{BandedMatrix, SingularPivot};

/// The response of one output at one frequency.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Response {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Magnitude |G| (output unit per input unit).
    pub magnitude: f64,
    /// Phase, degrees, unwrapped along the frequency axis by the caller if needed.
    pub phase_deg: f64,
}

/// Frequency responses of the outputs `c_rows` (each a row over the states) to input `input`,
/// linearized at (x, u).
pub fn frequency_response<S: PortHamiltonian>(
    sys: &S,
    x: &[f64],
    u: &[f64],
    input: usize,
    c_rows: &[Vec<f64>],
    frequencies_hz: &[f64],
) -> Result<Vec<Vec<Response>>, SingularPivot> {
    let n = x.len();
    let bw = sys.half_bandwidth();
    let a = super::state_jacobian(sys, x, u);
    let b = super::input_column(sys, x, u, input);
    let mut result = vec![Vec::with_capacity(frequencies_hz.len()); c_rows.len()];
    for &f in frequencies_hz {
        let w = 2.0 * std::f64::consts::PI * f;
        let mut m = BandedMatrix::zeros(2 * n, 2 * bw + 1, 2 * bw + 1);
        for i in 0..n {
            for j in i.saturating_sub(bw)..=(i + bw).min(n - 1) {
                let aij = a.get(i, j);
                if aij != 0.0 {
                    m.set(2 * i, 2 * j, -aij);
                    m.set(2 * i + 1, 2 * j + 1, -aij);
                }
            }
            m.set(2 * i, 2 * i + 1, -w);
            m.set(2 * i + 1, 2 * i, w);
        }
        let lu = m.factor()?;
        let mut rhs = vec![0.0; 2 * n];
        for i in 0..n {
            rhs[2 * i] = b[i];
        }
        lu.solve_in_place(&mut rhs);
        for (k, c) in c_rows.iter().enumerate() {
            let re: f64 = (0..n).map(|i| c[i] * rhs[2 * i]).sum();
            let im: f64 = (0..n).map(|i| c[i] * rhs[2 * i + 1]).sum();
            result[k].push(Response {
                frequency_hz: f,
                magnitude: re.hypot(im),
                phase_deg: im.atan2(re).to_degrees(),
            });
        }
    }
    Ok(result)
}

/// `count` frequencies spaced logarithmically from `from` to `to`, Hz.
pub fn log_frequencies(from: f64, to: f64, count: usize) -> Vec<f64> {
    let (a, b) = (from.ln(), to.ln());
    (0..count)
        .map(|i| (a + (b - a) * i as f64 / (count.max(2) - 1) as f64).exp())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::{PiezoSystem, PiezoTube};

    /// The piezo alone: G(i w) = (k_f / M) / (w_n^2 - w^2 + 2 i zeta w_n w), and its output
    /// is the position (c = e_1).
    #[test]
    fn second_order_system_matches_its_transfer_function() {
        let tube = PiezoTube::paper();
        let sys = PiezoSystem::new(tube.clone()).unwrap();
        let c = vec![vec![1.0, 0.0, 0.0, 0.0]];
        let freqs = [1.0, 500.0, 836.0, 2000.0];
        let g = frequency_response(&sys, &[0.0; 4], &[0.0; 4], 0, &c, &freqs).unwrap();
        let wn = 2.0 * std::f64::consts::PI * tube.natural_frequency_hz();
        let z = tube.damping_ratio();
        for r in &g[0] {
            let w = 2.0 * std::f64::consts::PI * r.frequency_hz;
            let den_re = wn * wn - w * w;
            let den_im = 2.0 * z * wn * w;
            let mag = tube.axis1.force_factor / tube.mass / den_re.hypot(den_im);
            assert!(
                (r.magnitude - mag).abs() < 1e-10 * mag,
                "{} Hz: {} vs {mag}",
                r.frequency_hz,
                r.magnitude
            );
            let phase = -den_im.atan2(den_re).to_degrees();
            assert!(
                (r.phase_deg - phase).abs() < 1e-8,
                "{} vs {phase}",
                r.phase_deg
            );
        }
    }
}

//! Linearization and modal analysis of a [`PortHamiltonian`] system about an equilibrium.
//!
//! The Jacobian $A = \partial \dot x/\partial x$ is computed exactly (dual numbers) and
//! transformed to energy coordinates $\xi = Q^{1/2} x$, where an undamped linear pH system is
//! skew-symmetric and well scaled: $A_\xi = Q^{1/2} A Q^{-1/2}$. Its eigenvalues
//! $\lambda = -\zeta\omega \pm i\omega\sqrt{1-\zeta^2}$ give the natural frequencies
//! $\omega = |\lambda|$ and damping ratios $\zeta = -\mathrm{Re}\,\lambda / |\lambda|$ (0 where
//! $\mathrm{Re}\,\lambda$ lies within the eigensolver's round-off).

use super::PortHamiltonian;
use faer::Mat;

/// One oscillatory mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Natural frequency, Hz (undamped: |lambda| / 2 pi).
    pub frequency_hz: f64,
    /// Damping ratio, 1.
    pub damping_ratio: f64,
    /// Eigenvalue (re, im), 1/s.
    pub eigenvalue: (f64, f64),
    /// Eigenvector in state coordinates (re, im parts), if requested.
    pub vector: Option<(Vec<f64>, Vec<f64>)>,
}

/// A modal analysis failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModalError {
    /// The eigensolver did not converge.
    #[error("eigenvalue computation did not converge")]
    Eigen,
    /// The linearization point is not finite.
    #[error("linearization point is not finite")]
    NotFinite,
}

/// The Jacobian of the vector field at (x, u) in energy coordinates.
pub fn linearize_energy_coordinates<S: PortHamiltonian>(sys: &S, x: &[f64], u: &[f64]) -> Mat<f64> {
    let jac = super::state_jacobian(sys, x, u);
    let s: Vec<f64> = sys.hessian_diagonal().iter().map(|q| q.sqrt()).collect();
    let n = x.len();
    Mat::from_fn(n, n, |i, j| s[i] * jac.get(i, j) / s[j])
}

/// Real parts of eigenvalues up to this many machine epsilons of the Frobenius norm of
/// $A_\xi$ are reported as 0 (the QR iteration's backward error is a small multiple of
/// $\epsilon \|A_\xi\|_F$; an undamped rod's reach 0.15 to 0.21 of it at 20 cells: test
/// `undamped_modes_have_zero_damping`).
const ROUND_OFF_REAL_PART: f64 = 8.0;

/// Oscillatory modes of the system linearized at (x, u), sorted by frequency. Real (overdamped)
/// eigenvalues are not modes and are left out.
pub fn modal_analysis<S: PortHamiltonian>(
    sys: &S,
    x: &[f64],
    u: &[f64],
    with_vectors: bool,
) -> Result<Vec<Mode>, ModalError> {
    if x.iter().chain(u).any(|v| !v.is_finite()) {
        return Err(ModalError::NotFinite);
    }
    let a = linearize_energy_coordinates(sys, x, u);
    let n = x.len();
    let s: Vec<f64> = sys.hessian_diagonal().iter().map(|q| q.sqrt()).collect();
    // a real part within the eigensolver's backward error is round-off: an undamped mode's
    // damping ratio is then 0, not +-1e-13
    let floor = ROUND_OFF_REAL_PART * f64::EPSILON * a.norm_l2();
    let mut modes = Vec::new();
    let mut push = |re: f64, im: f64, vector: Option<(Vec<f64>, Vec<f64>)>| {
        let re = if re.abs() <= floor { 0.0 } else { re };
        let mag = (re * re + im * im).sqrt();
        modes.push(Mode {
            frequency_hz: mag / (2.0 * std::f64::consts::PI),
            // (+0 for a zero real part, not -0)
            damping_ratio: if re != 0.0 { -re / mag } else { 0.0 },
            eigenvalue: (re, im),
            vector,
        });
    };
    // an eigenvalue is oscillatory when its imaginary part is clearly above round-off
    let is_oscillatory = |re: f64, im: f64| im > 1e-9 * (re * re + im * im).sqrt();
    if with_vectors {
        let eig = a.eigen().map_err(|_| ModalError::Eigen)?;
        let vals = eig.S().column_vector();
        let vecs = eig.U();
        for i in 0..n {
            let l = vals[i];
            if is_oscillatory(l.re, l.im) {
                let re: Vec<f64> = (0..n).map(|r| vecs[(r, i)].re / s[r]).collect();
                let im: Vec<f64> = (0..n).map(|r| vecs[(r, i)].im / s[r]).collect();
                push(l.re, l.im, Some((re, im)));
            }
        }
    } else {
        let vals = crate::math::eigen::eigenvalues(a.as_ref()).map_err(|_| ModalError::Eigen)?;
        for l in vals {
            if is_oscillatory(l.re, l.im) {
                push(l.re, l.im, None);
            }
        }
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(modes)
}

//! Equilibria of a [`PortHamiltonian`] system under constant inputs: $f(x, u) = 0$ by Newton
//! with the exact banded Jacobian.

use super::PortHamiltonian;

/// Newton did not find an equilibrium.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EquilibriumError {
    /// No convergence.
    #[error("equilibrium not found: {iterations} Newton iterations, residual {residual:.3e}")]
    NoConvergence {
        /// Iterations.
        iterations: usize,
        /// Last residual (energy-rate norm).
        residual: f64,
    },
    /// Singular Jacobian (a free rigid motion, for instance).
    #[error("singular Jacobian at row {pivot}: the system has no isolated equilibrium")]
    Singular {
        /// Pivot row.
        pivot: usize,
    },
}

/// The equilibrium reached from `x0` under the constant input `u`; the states of
/// [`PortHamiltonian::held_at_equilibrium`] keep their values of `x0`.
pub fn equilibrium<S: PortHamiltonian>(
    sys: &S,
    x0: &[f64],
    u: &[f64],
) -> Result<Vec<f64>, EquilibriumError> {
    let mut x = x0.to_vec();
    let mut f = vec![0.0; x.len()];
    let mut y = vec![0.0; u.len()];
    let mut first = None;
    let mut previous = f64::INFINITY;
    let held = sys.held_at_equilibrium();
    for it in 0..50 {
        sys.flow(&x, u, &mut f, &mut y);
        held.iter().for_each(|&i| f[i] = 0.0);
        // rates weighted by the state scale: sqrt(sum Q f^2) has units sqrt(J)/s
        let res = sys.energy_norm_sq(&f).sqrt();
        let r0 = *first.get_or_insert(res);
        // converged; or at the round-off floor of the rates (Newton stalls within 1e-8 of the
        // start: a stiff system's rates cannot be evaluated more exactly)
        if res <= 1e-13 * r0 || res == 0.0 || (res > 0.5 * previous && res <= 1e-8 * r0) {
            return Ok(x);
        }
        previous = res;
        if it == 49 {
            return Err(EquilibriumError::NoConvergence {
                iterations: it,
                residual: res,
            });
        }
        let mut jac = super::state_jacobian(sys, &x, u);
        for &i in &held {
            let (kl, ku) = jac.bandwidths();
            for j in i.saturating_sub(kl)..(i + ku + 1).min(x.len()) {
                jac.set(i, j, if i == j { 1.0 } else { 0.0 });
            }
        }
        let lu = jac
            .factor()
            .map_err(|e| EquilibriumError::Singular { pivot: e.index })?;
        let mut delta: Vec<f64> = f.iter().map(|v| -v).collect();
        lu.solve_in_place(&mut delta);
        x.iter_mut().zip(&delta).for_each(|(a, d)| *a += d);
    }
    unreachable!("the loop returns")
}

//! Port-Hamiltonian systems with a quadratic Hamiltonian, and the energy ledger of a run.
//!
//! A system here is $\dot x = (J(x) - R(x))\,\nabla H(x) + g(x)\,u$, $y = g(x)^T \nabla H(x)$
//! (plus the dissipative part of the output where damping acts on a port), with
//! $H(x) = \tfrac12 \sum_i Q_i x_i^2$. For such an $H$ the implicit-midpoint gradient is a
//! discrete gradient, so the energy balance of [`crate::integrate`] is exact.

pub mod coupled;
pub mod equilibrium;
pub mod frequency;
mod ledger;
pub mod modal;

pub use coupled::{Coupled, InterconnectionError};
pub use equilibrium::{equilibrium, EquilibriumError};
pub use frequency::{frequency_response, log_frequencies, Response};
pub use ledger::{EnergyLedger, StepEnergy};
pub use modal::{modal_analysis, ModalError, Mode};

use crate::math::Real;
use std::ops::Range;

/// A named group of input entries (a port), for the energy ledger.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Port {
    /// Name, e.g. "clamp".
    pub name: String,
    /// The input entries of this port.
    pub range: Range<usize>,
}

/// A finite-dimensional port-Hamiltonian system with $H = \frac12 \sum_i Q_i x_i^2$.
pub trait PortHamiltonian {
    /// Number of states.
    fn state_dim(&self) -> usize;
    /// Number of inputs (and outputs).
    fn input_dim(&self) -> usize;
    /// Half bandwidth of $\partial \dot x / \partial x$ in this state ordering.
    fn half_bandwidth(&self) -> usize;
    /// The diagonal Hessian $Q$ of the Hamiltonian.
    fn hessian_diagonal(&self) -> &[f64];
    /// The ports, as groups of input entries.
    fn ports(&self) -> Vec<Port>;
    /// The states that the inputs and outputs of port `port` touch (for the bandwidth of an
    /// interconnection); all states unless the system knows better.
    fn port_state_support(&self, _port: usize) -> Range<usize> {
        0..self.state_dim()
    }
    /// The states an equilibrium leaves where they start (their rates vanish on a whole set of
    /// values, such as a stuck slider's elongation): none unless the system says so.
    fn held_at_equilibrium(&self) -> Vec<usize> {
        Vec::new()
    }
    /// Which piece of a piecewise-defined Jacobian the state `x` lies on (a slider stuck or
    /// slipping, for instance), as a hash: the solver refactors its Newton matrix when the
    /// piece changes. Smooth systems keep the default 0.
    fn jacobian_regime(&self, _x: &[f64]) -> u64 {
        0
    }
    /// Evaluate the dynamics: fill `xdot` and the conjugate outputs `y` (power in = y . u;
    /// every entry of both is written, whatever they held), and return the dissipated power
    /// $\nabla H^T R \nabla H \ge 0$.
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T;

    /// The stored energy $H(x)$.
    fn energy(&self, x: &[f64]) -> f64 {
        0.5 * self.energy_norm_sq(x)
    }
    /// The squared energy norm $\sum_i Q_i r_i^2$ (twice the energy of `r`), summed in
    /// interleaved lanes ([`crate::math::lanes`]).
    fn energy_norm_sq(&self, r: &[f64]) -> f64 {
        crate::math::lanes::weighted_norm_sq(self.hessian_diagonal(), r)
    }
}

/// The Jacobian $\partial f/\partial x$ of `sys` at (x, u), exact (coloured dual-number
/// evaluation), in the system's band.
pub fn state_jacobian<S: PortHamiltonian>(
    sys: &S,
    x: &[f64],
    u: &[f64],
) -> crate::math::banded::BandedMatrix {
    use crate::math::Dual;
    let ud: Vec<Dual> = u.iter().map(|&v| Dual::new(v, 0.0)).collect();
    let mut yd = vec![Dual::default(); u.len()];
    crate::math::banded::banded_jacobian(x, sys.half_bandwidth(), |xd, out| {
        sys.flow(xd, &ud, out, &mut yd);
    })
}

/// The column $\partial f/\partial u_k$ of `sys` at (x, u), exact (one dual-number
/// evaluation).
pub fn input_column<S: PortHamiltonian>(sys: &S, x: &[f64], u: &[f64], k: usize) -> Vec<f64> {
    use crate::math::Dual;
    let xd: Vec<Dual> = x.iter().map(|&v| Dual::new(v, 0.0)).collect();
    let mut ud: Vec<Dual> = u.iter().map(|&v| Dual::new(v, 0.0)).collect();
    ud[k].eps = 1.0;
    let mut out = vec![Dual::default(); x.len()];
    let mut yd = vec![Dual::default(); u.len()];
    sys.flow(&xd, &ud, &mut out, &mut yd);
    out.iter().map(|d| d.eps).collect()
}

//! The piezo-tube-actuated fiber (paper eq. 34-36): the piezo and the discretized rod
//! interconnected power-preservingly through the clamp port. The tube tip's velocity is the
//! rod's clamp velocity input (lateral components; the clamp neither moves axially nor rotates),
//! and the rod's conjugate output, the force the clamp exerts on the rod, acts on the piezo
//! with the opposite sign. The power the piezo gives, $-y_{clamp}\cdot v$, is exactly the power the
//! rod receives, $y_{clamp}\cdot v$, so the interconnection adds no energy and the whole system is
//! again port-Hamiltonian with one energy ledger; it is integrated monolithically.
//!
//! State: `[p1, m1, p2, m2, rod...]` (piezo first keeps the Jacobian banded).
//! Inputs: `[V_x, V_y, rod tip force (3), rod tip moment (3), rod distributed (6n)]`.

use super::piezo::PiezoTube;
use crate::math::Real;
use crate::ph::{Port, PortHamiltonian};
use crate::rod::grid::input;
use crate::rod::RodGrid;

/// Number of piezo states.
pub const PIEZO_STATES: usize = 4;

/// The fiber scanner: piezo tube plus rod.
#[derive(Debug, Clone)]
pub struct FiberScanner {
    rod: RodGrid,
    piezo: PiezoTube,
    q_diag: Vec<f64>,
}

impl FiberScanner {
    /// Interconnect `piezo` and `rod` at the clamp.
    pub fn new(rod: RodGrid, piezo: PiezoTube) -> Result<Self, super::PiezoError> {
        piezo.validate()?;
        let mut q_diag = piezo.hessian_diagonal().to_vec();
        q_diag.extend_from_slice(rod.hessian_diagonal());
        Ok(Self { rod, piezo, q_diag })
    }
    /// The rod.
    pub fn rod(&self) -> &RodGrid {
        &self.rod
    }
    /// The piezo.
    pub fn piezo(&self) -> &PiezoTube {
        &self.piezo
    }
    /// The zero state.
    pub fn rest_state(&self) -> Vec<f64> {
        vec![0.0; self.state_dim()]
    }
    /// A zero input.
    pub fn zero_input(&self) -> Vec<f64> {
        vec![0.0; self.input_dim()]
    }
    /// The rod part of a state.
    pub fn rod_state<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[PIEZO_STATES..]
    }
}

impl PortHamiltonian for FiberScanner {
    fn state_dim(&self) -> usize {
        PIEZO_STATES + self.rod.state_dim()
    }
    fn input_dim(&self) -> usize {
        2 + self.rod.input_dim() - 6
    }
    fn half_bandwidth(&self) -> usize {
        self.rod.half_bandwidth() + PIEZO_STATES
    }
    fn hessian_diagonal(&self) -> &[f64] {
        &self.q_diag
    }
    fn ports(&self) -> Vec<Port> {
        let n = self.input_dim();
        vec![
            Port {
                name: "voltage".into(),
                range: 0..2,
            },
            Port {
                name: "tip".into(),
                range: 2..8,
            },
            Port {
                name: "distributed".into(),
                range: 8..n,
            },
        ]
    }
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T {
        let (xp, xr) = x.split_at(PIEZO_STATES);
        let (dp, dr) = xdot.split_at_mut(PIEZO_STATES);
        // rod inputs: clamp velocity from the piezo, no clamp rotation, then the rod's own ports
        let mut ur = vec![T::cst(0.0); self.rod.input_dim()];
        let (vx, vy) = self.piezo.velocity(xp);
        ur[input::CLAMP_VELOCITY] = vx;
        ur[input::CLAMP_VELOCITY + 1] = vy;
        ur[input::TIP_FORCE..].copy_from_slice(&u[2..]);
        let mut yr = vec![T::cst(0.0); self.rod.input_dim()];
        let d_rod = self.rod.flow(xr, &ur, dr, &mut yr);
        // the clamp pushes the rod with y_clamp; the rod pushes the piezo back with -y_clamp
        let reaction = (-yr[input::CLAMP_VELOCITY], -yr[input::CLAMP_VELOCITY + 1]);
        let d_piezo = self.piezo.flow(xp, [u[0], u[1]], reaction, dp, &mut y[..2]);
        y[2..].copy_from_slice(&yr[input::TIP_FORCE..]);
        d_rod + d_piezo
    }
}

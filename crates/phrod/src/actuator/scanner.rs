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

impl FiberScanner {
    /// The linearized tip position along `axis` (0: x, 1: y) at state `x`, as a row over the
    /// states: $c_j = \partial p_{tip}/\partial x_j$ (exact, by dual numbers through the
    /// reconstruction; the base moves with the tube).
    pub fn tip_output_row(&self, x: &[f64], axis: usize) -> Vec<f64> {
        use crate::math::{Dual, V3};
        use crate::rod::reconstruct::{march, tip_strains, BasePose};
        let n = x.len();
        let mut row = vec![0.0; n];
        let mut xd: Vec<Dual> = x.iter().map(|&v| Dual::new(v, 0.0)).collect();
        for j in 0..n {
            xd[j].eps = 1.0;
            let (px, py) = self.piezo.to_electrode(xd[0], xd[2]);
            let mut tip = Dual::default();
            let rest = tip_strains(&self.rod, V3::<Dual>::zero(), V3::zero());
            march(
                &self.rod,
                &xd[PIEZO_STATES..],
                rest,
                &BasePose::default(),
                |i, p, _| {
                    if i == self.rod.cells() + 1 {
                        tip = p.0[axis];
                    }
                },
            );
            row[j] = (tip + if axis == 0 { px } else { py }).eps;
            xd[j].eps = 0.0;
        }
        row
    }
    /// The tube position along `axis` as a row over the states.
    pub fn piezo_output_row(&self, axis: usize) -> Vec<f64> {
        let mut row = vec![0.0; self.state_dim()];
        let (c, s) = self.piezo.to_electrode(1.0, 0.0);
        let (c2, s2) = self.piezo.to_electrode(0.0, 1.0);
        if axis == 0 {
            row[0] = c;
            row[2] = c2;
        } else {
            row[0] = s;
            row[2] = s2;
        }
        row
    }
}

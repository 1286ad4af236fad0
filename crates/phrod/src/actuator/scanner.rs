//! The piezo-tube-actuated fiber (paper eq. 34-36): the piezo and the discretized rod coupled
//! power-preservingly ([`crate::ph::Coupled`]) through the piezo's force port and the rod's
//! clamp port. The tube tip's velocity is the rod's clamp velocity input (lateral components;
//! the clamp neither moves axially nor rotates), and the rod's conjugate output, the force the
//! clamp exerts on the rod, acts on the piezo with the opposite sign: $u_{clamp} = G v$,
//! $F = -G^T y_{clamp}$ with $G$ the 6 x 2 embedding of (x, y) into the clamp's linear velocity.
//! The composite is again port-Hamiltonian with one energy ledger, integrated monolithically.
//!
//! State: `[tube..., rod...]` (the tube's `[e1, m1, e2, m2]` and its hysteresis and creep
//! elements, if any; the tube first keeps the Jacobian banded).
//! Inputs: `[V_x, V_y, rod tip force (3), rod tip moment (3), rod distributed (6n)]`.

use super::piezo::{PiezoError, PiezoSystem, PiezoTube};
use crate::math::Real;
use crate::ph::{Coupled, Port, PortHamiltonian};
use crate::rod::RodGrid;

/// Port numbers of the coupling.
const PIEZO_FORCE_PORT: usize = 1;
const ROD_CLAMP_PORT: usize = 0;

/// The fiber scanner: piezo tube plus rod.
///
/// ```
/// use phrod::actuator::{FiberScanner, PiezoTube};
/// use phrod::ph::equilibrium;
/// use phrod::rod::{RodBuilder, RodGrid};
/// let rod = RodBuilder::paper_fiber()
///     .build().unwrap();
/// let sys = FiberScanner::new(RodGrid::new(rod, 10).unwrap(), PiezoTube::paper()).unwrap();
/// let mut u = sys.zero_input();
/// u[0] = 100.0; // volts on the x electrodes
/// let x = equilibrium(&sys, &sys.rest_state(), &u).unwrap();
/// let (px, _) = sys.piezo().position(&x);
/// // at rest the fiber carries no force: the tube sits at k_f V / K = 0.137 um/V x 100 V
/// assert!((px - 100.0 * sys.piezo().static_gain()).abs() < 1e-15);
/// assert!((sys.piezo().static_gain() - 0.137e-6).abs() < 0.001e-6);
/// ```
#[derive(Debug, Clone)]
pub struct FiberScanner {
    coupled: Coupled<PiezoSystem, RodGrid>,
}

impl FiberScanner {
    /// Interconnect `piezo` and `rod` at the clamp.
    pub fn new(rod: RodGrid, piezo: PiezoTube) -> Result<Self, PiezoError> {
        let piezo = PiezoSystem::new(piezo)?;
        // clamp linear velocity (x, y, z) and angular velocity (3) from the tube's (x, y)
        let mut g = vec![vec![0.0; 2]; 6];
        g[0][0] = 1.0;
        g[1][1] = 1.0;
        let coupled = Coupled::new(piezo, PIEZO_FORCE_PORT, rod, ROD_CLAMP_PORT, g, None)
            .expect("the piezo force port and the rod clamp port fit by construction");
        Ok(Self { coupled })
    }
    /// The rod.
    pub fn rod(&self) -> &RodGrid {
        self.coupled.second()
    }
    /// The piezo.
    pub fn piezo(&self) -> &PiezoTube {
        &self.coupled.first().tube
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
        self.coupled.second_state(x)
    }
}

impl PortHamiltonian for FiberScanner {
    fn state_dim(&self) -> usize {
        self.coupled.state_dim()
    }
    fn input_dim(&self) -> usize {
        self.coupled.input_dim()
    }
    fn half_bandwidth(&self) -> usize {
        self.coupled.half_bandwidth()
    }
    fn hessian_diagonal(&self) -> &[f64] {
        self.coupled.hessian_diagonal()
    }
    fn ports(&self) -> Vec<Port> {
        self.coupled.ports()
    }
    fn jacobian_regime(&self, x: &[f64]) -> u64 {
        self.coupled.jacobian_regime(x)
    }
    fn held_at_equilibrium(&self) -> Vec<usize> {
        self.coupled.held_at_equilibrium()
    }
    fn port_state_support(&self, port: usize) -> std::ops::Range<usize> {
        self.coupled.port_state_support(port)
    }
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T {
        self.coupled.flow(x, u, xdot, y)
    }
}

impl FiberScanner {
    /// The linearized tip position along `axis` (0: x, 1: y) at state `x`, as a row over the
    /// states: $c_j = \partial p_{tip}/\partial x_j$ (exact, by dual numbers through the
    /// reconstruction; the base moves with the tube).
    pub fn tip_output_row(&self, x: &[f64], axis: usize) -> Vec<f64> {
        // the fiber's own deflection, then the base's motion with the tube
        let mut row = vec![0.0; self.piezo().state_dim()];
        row.extend(crate::rod::reconstruct::tip_position_row(
            self.rod(),
            self.rod_state(x),
            axis,
        ));
        for (r, p) in row.iter_mut().zip(self.piezo_output_row(axis)) {
            *r += p;
        }
        row
    }
    /// The tube position along `axis` as a row over the states.
    pub fn piezo_output_row(&self, axis: usize) -> Vec<f64> {
        let mut row = self.piezo().position_row(axis);
        row.resize(self.state_dim(), 0.0);
        row
    }
}

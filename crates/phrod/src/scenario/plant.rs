//! The system a scenario simulates: the rod alone (clamp fixed) or the piezo-driven fiber.

use crate::actuator::FiberScanner;
use crate::math::Real;
use crate::ph::{Port, PortHamiltonian};
use crate::rod::reconstruct::BasePose;
use crate::rod::RodGrid;

/// The simulated system.
// one plant per run: the size of the variants does not matter
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Plant {
    /// A rod with a fixed clamp.
    Rod(RodGrid),
    /// The fiber on the piezo tube.
    Scanner(FiberScanner),
}

impl Plant {
    /// The rod.
    pub fn rod(&self) -> &RodGrid {
        match self {
            Plant::Rod(g) => g,
            Plant::Scanner(s) => s.rod(),
        }
    }
    /// The rod part of a state.
    pub fn rod_state<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        match self {
            Plant::Rod(_) => x,
            Plant::Scanner(s) => s.rod_state(x),
        }
    }
    /// Where the rod's own ports (tip force, tip moment, distributed) start in the input vector.
    pub fn rod_ports_offset(&self) -> usize {
        match self {
            Plant::Rod(_) => crate::rod::grid::input::TIP_FORCE,
            Plant::Scanner(_) => 2,
        }
    }
    /// The clamp pose (the tube tip for the scanner).
    pub fn base(&self, x: &[f64]) -> BasePose {
        match self {
            Plant::Rod(_) => BasePose::default(),
            Plant::Scanner(s) => {
                let (px, py) = s.piezo().position(x);
                BasePose {
                    position: [px, py, 0.0],
                    ..Default::default()
                }
            }
        }
    }
    /// Piezo position and velocity (x, y, vx, vy) if there is a piezo.
    pub fn piezo_motion(&self, x: &[f64]) -> Option<[f64; 4]> {
        match self {
            Plant::Rod(_) => None,
            Plant::Scanner(s) => {
                let (px, py) = s.piezo().position(x);
                let (vx, vy) = s.piezo().velocity(x);
                Some([px, py, vx, vy])
            }
        }
    }
    /// The state at rest (undeformed, the tube centred).
    pub fn rest_state(&self) -> Vec<f64> {
        match self {
            Plant::Rod(g) => g.rest_state(),
            Plant::Scanner(s) => s.rest_state(),
        }
    }
    /// A zero input vector.
    pub fn zero_input(&self) -> Vec<f64> {
        vec![0.0; self.input_dim()]
    }
}

impl PortHamiltonian for Plant {
    fn state_dim(&self) -> usize {
        match self {
            Plant::Rod(g) => g.state_dim(),
            Plant::Scanner(s) => s.state_dim(),
        }
    }
    fn input_dim(&self) -> usize {
        match self {
            Plant::Rod(g) => g.input_dim(),
            Plant::Scanner(s) => s.input_dim(),
        }
    }
    fn half_bandwidth(&self) -> usize {
        match self {
            Plant::Rod(g) => g.half_bandwidth(),
            Plant::Scanner(s) => s.half_bandwidth(),
        }
    }
    fn hessian_diagonal(&self) -> &[f64] {
        match self {
            Plant::Rod(g) => g.hessian_diagonal(),
            Plant::Scanner(s) => s.hessian_diagonal(),
        }
    }
    fn ports(&self) -> Vec<Port> {
        match self {
            Plant::Rod(g) => g.ports(),
            Plant::Scanner(s) => s.ports(),
        }
    }
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T {
        match self {
            Plant::Rod(g) => g.flow(x, u, xdot, y),
            Plant::Scanner(s) => s.flow(x, u, xdot, y),
        }
    }
}

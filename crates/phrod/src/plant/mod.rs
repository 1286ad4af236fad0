//! The system a scenario simulates: the rod alone (clamp fixed), the piezo-driven fiber, or
//! the fiber's reduced model; and the state it starts from ([`initial`]). It lies below the
//! scenario that assembles it, so validation can ask it for facts without a loop of imports.

pub mod frequencies;
mod initial;

pub use frequencies::{AnalysisError, AutoStep, StepDemand, MAX_MODAL_CELLS};
pub use initial::{initial_state, Preload, PreloadError};

use crate::actuator::{FiberScanner, PiezoTube};
use crate::math::Real;
use crate::ph::{Port, PortHamiltonian};
use crate::reduced::ReducedScanner;
use crate::rod::reconstruct::{reconstruct, tip_position, BasePose};
use crate::rod::statics::dead_load_input;
use crate::rod::{RodGrid, Shape, StaticLoads};

/// The simulated system.
// one plant per run: the size of the variants does not matter
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Plant {
    /// A rod with a fixed clamp.
    Rod(RodGrid),
    /// The fiber on the piezo tube.
    Scanner(FiberScanner),
    /// The structure-preserving reduced model of the fiber on its tube.
    Reduced(Box<ReducedScanner>),
}

impl Plant {
    /// The rod.
    pub fn rod(&self) -> &RodGrid {
        match self {
            Plant::Rod(g) => g,
            Plant::Scanner(s) => s.rod(),
            Plant::Reduced(r) => r.full().rod(),
        }
    }
    /// The full scanner (the reduced model's full model), if the rod is on a tube.
    pub fn scanner(&self) -> Option<&FiberScanner> {
        match self {
            Plant::Rod(_) => None,
            Plant::Scanner(s) => Some(s),
            Plant::Reduced(r) => Some(r.full()),
        }
    }
    /// The piezo tube, if any.
    pub fn tube(&self) -> Option<&PiezoTube> {
        self.scanner().map(|s| s.piezo())
    }
    /// The full model's state of `x`: itself, or the reduced model's lifted state.
    fn full_state<'a>(&self, x: &'a [f64]) -> std::borrow::Cow<'a, [f64]> {
        match self {
            Plant::Reduced(r) => std::borrow::Cow::Owned(r.lift(x)),
            _ => std::borrow::Cow::Borrowed(x),
        }
    }
    /// The rod part of a full model's state.
    fn rod_part<'a>(&self, full: &'a [f64]) -> &'a [f64] {
        match self.scanner() {
            None => full,
            Some(s) => s.rod_state(full),
        }
    }
    /// Where the rod's own ports (tip force, tip moment, distributed) start in the input vector.
    pub fn rod_ports_offset(&self) -> usize {
        match self {
            Plant::Rod(_) => crate::rod::grid::input::TIP_FORCE,
            Plant::Scanner(_) | Plant::Reduced(_) => 2,
        }
    }
    /// The clamp pose of a full model's state (the tube tip on the scanner).
    fn base(&self, full: &[f64]) -> BasePose {
        match self.tube() {
            None => BasePose::default(),
            Some(tube) => {
                let (px, py) = tube.position(full);
                BasePose {
                    position: [px, py, 0.0],
                    ..Default::default()
                }
            }
        }
    }
    /// Tip position, global frame, m (the reduced model's: linear in its state).
    pub fn tip(&self, x: &[f64]) -> [f64; 3] {
        if let Plant::Reduced(r) = self {
            let d = r.tip_displacement(x);
            let rest = r.rest_tip();
            return [rest[0] + d[0], rest[1] + d[1], rest[2]];
        }
        let p = tip_position(self.rod(), self.rod_part(x), &self.base(x));
        [p.x, p.y, p.z]
    }
    /// The centerline and frames (the reduced model's: of its lifted state).
    pub fn shape(&self, x: &[f64]) -> Shape {
        let full = self.full_state(x);
        reconstruct(
            self.rod(),
            self.rod_part(&full),
            [0.0; 3],
            [0.0; 3],
            &self.base(&full),
        )
    }
    /// The rod's load inputs (tip force and moment, distributed) of dead `loads` at state `x`,
    /// into `rod_u` (a rod input vector). The reduced model, linear about rest, takes them in
    /// the rest configuration.
    pub fn rod_load_input(&self, x: &[f64], loads: &StaticLoads, rod_u: &mut [f64]) {
        let rod = self.rod();
        match self {
            Plant::Reduced(r) => dead_load_input(rod, r.rod_rest_state(), loads, rod_u),
            _ => dead_load_input(rod, self.rod_part(x), loads, rod_u),
        }
    }
    /// The tube's states (e1, m1, e2, m2 and its hysteresis and creep elements), if there is
    /// a tube (the reduced model's: lifted).
    pub fn tube_state(&self, x: &[f64]) -> Option<Vec<f64>> {
        match self {
            Plant::Rod(_) => None,
            Plant::Scanner(s) => Some(x[..s.piezo().state_dim()].to_vec()),
            Plant::Reduced(r) => Some(r.tube_state(x)),
        }
    }
    /// The linearized tip and tube positions at state `x` as rows over the plant's states:
    /// tip x, tip y, tube x, tube y (a rod alone: none).
    pub fn position_rows(&self, x: &[f64]) -> Option<[Vec<f64>; 4]> {
        match self {
            Plant::Rod(_) => None,
            Plant::Scanner(s) => Some([
                s.tip_output_row(x, 0),
                s.tip_output_row(x, 1),
                s.piezo_output_row(0),
                s.piezo_output_row(1),
            ]),
            Plant::Reduced(r) => Some(r.output_rows().map(|row| row.to_vec())),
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
            Plant::Reduced(r) => Some(r.piezo_motion(x)),
        }
    }
    /// The state at rest (undeformed, the tube centred).
    pub fn rest_state(&self) -> Vec<f64> {
        match self {
            Plant::Rod(g) => g.rest_state(),
            Plant::Scanner(s) => s.rest_state(),
            Plant::Reduced(r) => r.rest_state(),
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
            Plant::Reduced(r) => r.state_dim(),
        }
    }
    fn input_dim(&self) -> usize {
        match self {
            Plant::Rod(g) => g.input_dim(),
            Plant::Scanner(s) => s.input_dim(),
            Plant::Reduced(r) => r.input_dim(),
        }
    }
    fn jacobian_regime(&self, x: &[f64]) -> u64 {
        match self {
            Plant::Scanner(s) => s.jacobian_regime(x),
            _ => 0,
        }
    }
    fn held_at_equilibrium(&self) -> Vec<usize> {
        match self {
            Plant::Scanner(s) => s.held_at_equilibrium(),
            _ => Vec::new(),
        }
    }
    fn half_bandwidth(&self) -> usize {
        match self {
            Plant::Rod(g) => g.half_bandwidth(),
            Plant::Scanner(s) => s.half_bandwidth(),
            Plant::Reduced(r) => r.half_bandwidth(),
        }
    }
    fn hessian_diagonal(&self) -> &[f64] {
        match self {
            Plant::Rod(g) => g.hessian_diagonal(),
            Plant::Scanner(s) => s.hessian_diagonal(),
            Plant::Reduced(r) => r.hessian_diagonal(),
        }
    }
    fn ports(&self) -> Vec<Port> {
        match self {
            Plant::Rod(g) => g.ports(),
            Plant::Scanner(s) => s.ports(),
            Plant::Reduced(r) => r.ports(),
        }
    }
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T {
        match self {
            Plant::Rod(g) => g.flow(x, u, xdot, y),
            Plant::Scanner(s) => s.flow(x, u, xdot, y),
            Plant::Reduced(r) => r.flow(x, u, xdot, y),
        }
    }
}

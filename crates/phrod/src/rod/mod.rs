//! The Cosserat rod: material and geometry, the staggered-grid port-Hamiltonian
//! discretization, reconstruction of the centerline, statics and modes.

pub mod grid;
mod model;

pub use grid::{GridError, Part, RodGrid};
pub use model::{Damping, Rod, RodBuilder, RodError, BETA1_L};

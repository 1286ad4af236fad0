//! The Cosserat rod: material and geometry, the staggered-grid port-Hamiltonian
//! discretization, reconstruction of the centerline, statics and modes.

mod along;
mod builder;
pub mod grid;
mod layout;
mod model;
pub mod modes;
pub mod profile;
pub mod reconstruct;
pub mod reference;
pub mod scheme;
pub mod statics;

#[cfg(test)]
pub(crate) use builder::steel;
pub use builder::{RodBuilder, SegmentSpec, MAX_SEGMENTS, RANGES};
pub use grid::{GridError, Part, RodGrid};
pub use model::{Damping, Rod, RodError, BETA1_L};
pub use modes::{rod_modes, ModeKind, RodMode};
pub use profile::{Section, Segment, SegmentSection, TipBody};
pub use reconstruct::{reconstruct, BasePose, Shape};
pub use scheme::Scheme;
pub use statics::{solve_statics, Equilibrium, StaticError, StaticLoads, StaticSettings};

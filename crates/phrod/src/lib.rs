//! # phrod
//!
//! Energy-based (port-Hamiltonian) modeling, simulation, identification and control of slender
//! elastic rods, built first for the piezo-tube-actuated optical fiber of scanning fiber
//! endoscopes. See `docs/model.md` for the equations as implemented.
#![warn(missing_docs)]
// one audited exception: the AVX2 dispatch of `math::block_lu` (docs/decisions.md 21)
#![deny(unsafe_code)]

pub mod actuator;
pub mod analysis;
pub mod control;
pub mod electrodes;
pub mod identify;
pub mod imaging;
pub mod integrate;
pub mod linear;
pub mod margins;
pub mod math;
pub mod message;
pub mod ph;
pub mod plant;
pub mod reduced;
pub mod rod;
pub mod run;
pub mod scenario;
pub mod signal;
pub mod simulation;
pub mod sweep;

//! # phrod
//!
//! Energy-based (port-Hamiltonian) modeling, simulation, identification and control of slender
//! elastic rods, built first for the piezo-tube-actuated optical fiber of scanning fiber
//! endoscopes (Perez Ayala, Wu, Rabenorosoa, Le Gorrec, "Energy-based modeling and control of
//! a piezo tube actuated optical fiber", IEEE/ASME Trans. Mechatronics 28(1), 2023,
//! doi:10.1109/TMECH.2022.3199566). See `docs/model.md` for the equations as implemented and
//! `docs/architecture.md` for the layout.
//!
//! ## A tour, floor by floor
//!
//! Each module uses only the ones listed before it.
//!
//! - [`math`], [`signal`], [`message`]: dual numbers, rotations, banded and block LUs; input
//!   signals of time; numbers in messages.
//! - [`ph`]: the [`ph::PortHamiltonian`] trait, ports, power-preserving interconnection, the
//!   energy ledger, modal and frequency analysis; [`imaging`]: the image a scan makes.
//! - [`rod`]: the Cosserat rod, its staggered-grid discretization, statics and modes;
//!   [`integrate`]: the implicit midpoint rule and the 2-stage Gauss method, both with an
//!   exact discrete energy balance.
//! - [`actuator`]: the piezo tube with hysteresis and creep; [`control`]: the laws, estimators
//!   and references; [`reduced`]: the structure-preserving reduced scanner.
//! - [`plant`]: the simulated system and its initial state; [`scenario`]: the TOML files,
//!   validated.
//! - [`analysis`]: statics, modes, Bode, the time-step check; [`simulation`]: the stepping
//!   [`simulation::Simulation`].
//! - [`run`]: a scenario run to its end, its summary and its files; [`linear`]: the plant
//!   linearized; [`electrodes`]: virtual electrodes; [`fmu`]: the scenario as an FMI
//!   co-simulation unit.
//! - [`identify`], [`sweep`], [`margins`]: identification, parameter studies, the sampled
//!   loop's margins; [`kernels`]: the building blocks of a step timed alone.
//! - [`robustness`]: the design check of a loop over the model errors of its plant.
//!
//! ```
//! use phrod::prelude::*;
//! let scenario = Scenario::from_toml(
//!     "[rod]\npreset = \"paper_fiber\"\n[discretization]\ncells = 4\n\
//!      [time]\nduration_s = 1e-3\ndt_s = 1e-4\n[initial]\ntip_force_n = [1e-4, 0, 0]",
//!     "release",
//! )?;
//! let summary = run(&scenario, Recorder::default(), &RunOptions::default())?;
//! assert_eq!(summary.status, RunStatus::Completed);
//! assert!(summary.energy.balance_max_rel_error < 1e-10);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]
// one audited exception: the AVX2 dispatch of `math::block_lu` (docs/decisions.md 21)
#![deny(unsafe_code)]

pub mod actuator;
pub mod analysis;
pub mod control;
pub mod electrodes;
pub mod fmu;
pub mod identify;
pub mod imaging;
pub mod integrate;
pub mod kernels;
pub mod linear;
pub mod margins;
pub mod math;
pub mod message;
pub mod ph;
pub mod plant;
pub mod reduced;
pub mod robustness;
pub mod rod;
pub mod run;
pub mod scenario;
pub mod signal;
pub mod simulation;
pub mod sweep;

/// The names most programs need: a scenario, a run, a stepping simulation, a rod.
pub mod prelude {
    pub use crate::actuator::PiezoTube;
    pub use crate::ph::PortHamiltonian;
    pub use crate::rod::{RodBuilder, RodGrid};
    pub use crate::run::{run, run_to, Observer, Recorder, RunOptions, RunStatus, RunSummary};
    pub use crate::scenario::Scenario;
    pub use crate::simulation::{Sample, Simulation, SimulationBuilder};
}

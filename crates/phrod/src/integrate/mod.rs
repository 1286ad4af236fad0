//! Time integration: the implicit midpoint rule solved by Newton's method with a banded LU
//! (DESIGN.md section 4).

mod midpoint;

pub use midpoint::{ImplicitMidpoint, MidpointSettings, SolverStats, StepError, StepReport};

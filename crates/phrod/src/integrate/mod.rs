//! Time integration: the implicit midpoint rule solved by Newton's method with a
//! block-tridiagonal (or pivoted banded) LU (docs/model.md, Time integration).

mod midpoint;
mod newton_matrix;

pub use midpoint::{ImplicitMidpoint, MidpointSettings, SolverStats, StepError, StepReport};
pub use newton_matrix::{newton_matrix, NewtonMatrix};

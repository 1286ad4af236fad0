//! Small numerical building blocks: scalars with automatic differentiation, 3-vectors,
//! rotations and a banded LU factorization.

pub mod banded;
pub mod block_lu;
pub mod real;
pub mod vec3;

pub use banded::{BandedLu, BandedMatrix, SingularPivot};
pub use block_lu::BlockTridiagonalLu;
pub use real::{Dual, Real};
pub use vec3::{M3, V3};

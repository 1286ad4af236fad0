//! Small numerical building blocks: scalars with automatic differentiation, 3-vectors,
//! rotations, banded and block LU factorizations, general eigenvalues that always end and
//! sums in interleaved lanes.

pub mod banded;
pub mod block_lu;
pub mod eigen;
pub mod hessenberg;
pub mod lanes;
pub mod real;
pub mod vec3;

pub use banded::{BandedLu, BandedMatrix, SingularPivot};
pub use block_lu::BlockTridiagonalLu;
pub use real::{Dual, Real};
pub use vec3::{M3, V3};

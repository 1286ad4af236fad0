//! The factored Newton matrix of the implicit midpoint step, $M = I - \tfrac{\Delta t}{2}
//! \partial f/\partial x$.
//!
//! It is factored in the energy scaling $S = Q^{1/2}$: $\tilde M = S M S^{-1}$, which for a
//! port-Hamiltonian $f = (J - R) Q x + g u$ is $I - \tfrac{\Delta t}{2}(\tilde J - \tilde R)$ with
//! $\tilde J$ skew and $\tilde R \succeq 0$, so its symmetric part is $\succeq I$ and block
//! elimination without pivoting between blocks is safe ([`BlockTridiagonalLu`], the fast path);
//! when that declines, the pivoted [`BandedLu`] is used, and a solve is
//! $x = S^{-1}\tilde M^{-1} S b$.

use crate::math::{BandedLu, BandedMatrix, BlockTridiagonalLu, SingularPivot};
use crate::ph::PortHamiltonian;

/// The unfactored Newton matrix $I - \tfrac{\Delta t}{2}\,\partial f/\partial x$ of `sys` at
/// the midpoint `xm` with inputs `u`: the Jacobian exactly, by coloured dual-number evaluation.
pub fn newton_matrix<S: PortHamiltonian>(sys: &S, xm: &[f64], u: &[f64], dt: f64) -> BandedMatrix {
    let mut m = crate::ph::state_jacobian(sys, xm, u);
    m.scale_add_identity(1.0, -0.5 * dt);
    m
}

/// The factors: the block factors of $\tilde M$ turned back into factors of $M$ (the block
/// elimination commutes with the scaling), or the pivoted factors of $\tilde M$ with $S$.
#[derive(Debug, Clone)]
enum Factors {
    Block(BlockTridiagonalLu),
    Banded { lu: BandedLu, scale: Vec<f64> },
}

/// A factored Newton matrix and the time step it was formed with.
#[derive(Debug, Clone)]
pub struct NewtonMatrix {
    factors: Factors,
    dt: f64,
}

impl NewtonMatrix {
    /// Factor `m` (formed with step `dt`) in the scaling $Q^{1/2}$ of the diagonal Hessian `q`
    /// (entries that are not positive are left unscaled); `pivoted` skips the block path.
    pub fn factor(
        mut m: BandedMatrix,
        q: &[f64],
        dt: f64,
        pivoted: bool,
    ) -> Result<Self, SingularPivot> {
        let scale: Vec<f64> = q
            .iter()
            .map(|&v| {
                if v > 0.0 && v.is_finite() {
                    v.sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        m.scale_similar(&scale);
        let block = if pivoted {
            None
        } else {
            BlockTridiagonalLu::factor(&m)
        };
        let factors = match block {
            Some(mut lu) => {
                lu.unscale(&scale);
                Factors::Block(lu)
            }
            None => Factors::Banded {
                lu: m.factor()?,
                scale,
            },
        };
        Ok(Self { factors, dt })
    }

    /// The time step of the matrix.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Whether the pivoted banded LU is in use (the block factorization declined).
    pub fn is_banded(&self) -> bool {
        matches!(self.factors, Factors::Banded { .. })
    }

    /// Solve $M x = b$ in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        self.solve(b, true);
    }

    /// [`Self::solve_in_place`] without the AVX2 build of the block solve (for comparison in
    /// `phrod bench`; the results are identical).
    pub fn solve_in_place_portable(&self, b: &mut [f64]) {
        self.solve(b, false);
    }

    /// The block factors, when the block path is in use.
    #[cfg(test)]
    pub fn block_factors(&self) -> Option<&BlockTridiagonalLu> {
        match &self.factors {
            Factors::Block(lu) => Some(lu),
            Factors::Banded { .. } => None,
        }
    }

    fn solve(&self, b: &mut [f64], dispatch: bool) {
        match &self.factors {
            Factors::Block(lu) if dispatch => lu.solve_in_place(b),
            Factors::Block(lu) => lu.solve_portable(b),
            Factors::Banded { lu, scale } => {
                b.iter_mut().zip(scale).for_each(|(v, s)| *v *= s);
                lu.solve_in_place(b);
                b.iter_mut().zip(scale).for_each(|(v, s)| *v /= s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ph::PortHamiltonian;
    use crate::rod::RodGrid;

    /// The block and the pivoted factorizations of a rod's Newton matrix solve alike (in the
    /// energy norm), and the block path is the one taken.
    #[test]
    fn block_and_pivoted_solves_agree_on_a_rod() {
        // the steel rod of Fig. 3, lightly damped
        let rod = crate::rod::steel()
            .first_mode_damping_ratio(0.01)
            .build()
            .unwrap();
        let grid = RodGrid::new(rod, 40).unwrap();
        let n = grid.state_dim();
        let x: Vec<f64> = (0..n).map(|i| 1e-4 * (i as f64 * 0.37).sin()).collect();
        let u = grid.zero_input();
        for dt in [1e-5, 1e-4] {
            let m = newton_matrix(&grid, &x, &u, dt);
            let q = grid.hessian_diagonal();
            let fast = NewtonMatrix::factor(m.clone(), q, dt, false).unwrap();
            let pivoted = NewtonMatrix::factor(m, q, dt, true).unwrap();
            assert!(!fast.is_banded() && pivoted.is_banded());
            let rhs: Vec<f64> = (0..n)
                .map(|i| (i as f64 * 1.3).cos() / q[i].sqrt())
                .collect();
            let (mut a, mut b) = (rhs.clone(), rhs);
            fast.solve_in_place(&mut a);
            pivoted.solve_in_place(&mut b);
            let diff =
                grid.energy_norm_sq(&a.iter().zip(&b).map(|(u, v)| u - v).collect::<Vec<_>>());
            let rel = (diff / grid.energy_norm_sq(&b)).sqrt();
            println!("dt {dt}: block vs pivoted solve, relative difference {rel:.2e}");
            // measured 5e-13 and 8e-10: the error grows like eps (omega_max dt)^2 (no pivoting
            // between blocks); 1e-8 is a hundredth of the block path's acceptance bound
            assert!(rel < 1e-8, "dt {dt}: {rel:e}");
        }
    }

    /// The block solve multiplies only the rectangles of L_k and B_k that couple neighbouring
    /// blocks. Without damping the strains of node k couple only to the velocities of nodes
    /// k - 1 and k, so the partition takes blocks of 6 states (velocities, then strains) and
    /// every coupling is 6 x 6; the damping R = A^T B A couples velocities to the velocities of
    /// both neighbours, so the blocks are the nodes' 12 states, L_k = C_k D_{k-1}^-1 is full
    /// and B_k has 6 nonzero rows.
    #[test]
    fn block_factors_keep_the_rods_coupling_pattern() {
        for (zeta, size, lower, upper) in [(0.0, 6, (6, 6), (6, 6)), (0.01, 12, (12, 12), (6, 12))]
        {
            let mut rod = crate::rod::RodBuilder::paper_fiber();
            if zeta > 0.0 {
                rod = rod.first_mode_damping_ratio(zeta);
            }
            let grid = RodGrid::new(rod.build().unwrap(), 10).unwrap();
            let n = grid.state_dim();
            let x: Vec<f64> = (0..n).map(|i| 1e-4 * (i as f64 * 0.37).sin()).collect();
            let m = newton_matrix(&grid, &x, &grid.zero_input(), 1e-4);
            let lu = NewtonMatrix::factor(m, grid.hessian_diagonal(), 1e-4, false).unwrap();
            let block = lu.block_factors().expect("the block path");
            let (sizes, shapes) = (block.block_sizes(), block.coupling_shapes());
            println!("zeta {zeta}: blocks {sizes:?}\n  L, B rectangles {shapes:?}");
            assert_eq!(sizes.iter().sum::<usize>(), n);
            // (the partition may start half a node in: the first blocks and the last differ)
            for k in 3..sizes.len() - 1 {
                assert_eq!(sizes[k], size, "zeta {zeta}, block {k}");
                assert_eq!(shapes[k], [lower, upper], "zeta {zeta}, block {k}");
            }
        }
    }
}

//! A real matrix in Hessenberg form, $A = Q H Q^T$ (faer's Householder reduction, $Q$ formed
//! once), for frequency responses: $(zI - A)^{-1} B = Q (zI - H)^{-1} Q^T B$, where each
//! shifted Hessenberg system is solved by Gaussian elimination with partial pivoting between
//! neighbouring rows in $O(n^2)$ per right-hand side instead of a dense LU's $O(n^3)$.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder::{
    apply_block_householder_sequence_on_the_right_in_place_scratch,
    apply_block_householder_sequence_on_the_right_in_place_with_conj,
};
use faer::linalg::qr::no_pivoting::factor::recommended_block_size;
use faer::{c64, Conj, Mat, MatRef, Par};

/// $A = Q H Q^T$ with $H$ upper Hessenberg and $Q$ orthogonal.
#[derive(Debug, Clone)]
pub struct Hessenberg {
    /// $H$ row by row ($n \times n$, zero below the subdiagonal).
    h: Vec<f64>,
    /// $Q$.
    q: Mat<f64>,
}

impl Hessenberg {
    /// The reduction of the square matrix `a`.
    pub fn new(a: MatRef<'_, f64>) -> Self {
        let n = a.nrows();
        assert_eq!(a.ncols(), n, "a square matrix");
        let mut h = a.to_owned();
        let mut q = Mat::<f64>::identity(n, n);
        if n > 2 {
            let bs = recommended_block_size::<f64>(n - 1, n - 1);
            let mut householder = Mat::<f64>::zeros(bs, n - 1);
            let scratch = hessenberg_in_place_scratch::<f64>(n, bs, Par::Seq, Default::default())
                .or(
                    apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(
                        n - 1,
                        bs,
                        n - 1,
                    ),
                );
            let mut buffer = MemBuffer::new(scratch);
            let stack = MemStack::new(&mut buffer);
            hessenberg_in_place(
                h.as_mut(),
                householder.as_mut(),
                Par::Seq,
                stack,
                Default::default(),
            );
            apply_block_householder_sequence_on_the_right_in_place_with_conj(
                h.as_ref().submatrix(1, 0, n - 1, n - 1),
                householder.as_ref(),
                Conj::No,
                q.as_mut().submatrix_mut(1, 1, n - 1, n - 1),
                Par::Seq,
                stack,
            );
            for j in 0..n {
                for i in j + 2..n {
                    h[(i, j)] = 0.0;
                }
            }
        }
        Self {
            h: (0..n * n).map(|k| h[(k / n, k % n)]).collect(),
            q,
        }
    }

    /// The order $n$.
    pub fn dim(&self) -> usize {
        self.q.nrows()
    }

    /// $Q$.
    pub fn q(&self) -> MatRef<'_, f64> {
        self.q.as_ref()
    }

    /// $(zI - H)^{-1} B$ for `b` with $n$ rows, by elimination of the subdiagonal with the
    /// larger of each pair of neighbouring rows as pivot, then back substitution. `None` if
    /// $zI - H$ is singular to working precision: a pivot within $n\,\epsilon$ of the
    /// largest entry (z an eigenvalue, as a controller's integrator at z = 1). Sizes are
    /// compared in the norm $|re| + |im|$ (no square root).
    pub fn solve_shifted(&self, z: c64, b: MatRef<'_, c64>) -> Option<Mat<c64>> {
        let n = self.dim();
        let m = b.ncols();
        let zero = c64::new(0.0, 0.0);
        // zI - H and the right-hand sides, row by row
        let mut a: Vec<c64> = self.h.iter().map(|&v| c64::new(-v, 0.0)).collect();
        for i in 0..n {
            a[i * n + i] += z;
        }
        let mut x: Vec<c64> = (0..n * m).map(|k| b[(k / m, k % m)]).collect();
        let size = |v: c64| v.re.abs() + v.im.abs();
        let largest = a.iter().fold(0.0f64, |acc, v| acc.max(size(*v)));
        let tiny = n as f64 * f64::EPSILON * largest;
        for k in 0..n.saturating_sub(1) {
            let (below, pivot) = (a[(k + 1) * n + k], a[k * n + k]);
            if size(below) > size(pivot) {
                for j in k..n {
                    a.swap(k * n + j, (k + 1) * n + j);
                }
                for j in 0..m {
                    x.swap(k * m + j, (k + 1) * m + j);
                }
            }
            let pivot = a[k * n + k];
            if size(pivot) <= tiny {
                return None;
            }
            let l = a[(k + 1) * n + k] / pivot;
            a[(k + 1) * n + k] = zero;
            for j in k + 1..n {
                let v = a[k * n + j];
                a[(k + 1) * n + j] -= l * v;
            }
            for j in 0..m {
                let v = x[k * m + j];
                x[(k + 1) * m + j] -= l * v;
            }
        }
        for k in (0..n).rev() {
            let pivot = a[k * n + k];
            if size(pivot) <= tiny {
                return None;
            }
            for j in 0..m {
                let mut acc = x[k * m + j];
                for i in k + 1..n {
                    acc -= a[k * n + i] * x[i * m + j];
                }
                x[k * m + j] = acc / pivot;
            }
        }
        Some(Mat::from_fn(n, m, |i, j| x[i * m + j]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;

    /// A matrix of a delay line (a nilpotent shift), a lightly damped oscillator and dense
    /// couplings, badly scaled: Q H Q^T gives it back, Q is orthogonal, H is Hessenberg, and
    /// the shifted solve equals a dense LU's at points on the unit circle and near an
    /// eigenvalue.
    #[test]
    fn shifted_solves_equal_a_dense_lu() {
        // (a pole is refused: an integrator's 1 x 1 block at z = 1)
        let one = Hessenberg::new(Mat::<f64>::identity(1, 1).as_ref());
        let b = Mat::<c64>::from_fn(1, 1, |_, _| c64::new(1.0, 0.0));
        assert!(one.solve_shifted(c64::new(1.0, 0.0), b.as_ref()).is_none());
        let n = 9;
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            let shift = if i == j + 1 && i < 4 { 1.0 } else { 0.0 };
            let coupling = if i >= 4 {
                ((i * 7 + j * 3) % 11) as f64 - 5.0
            } else {
                0.0
            };
            shift + coupling * 10f64.powi(i as i32 - 4)
        });
        let r = Hessenberg::new(a.as_ref());
        let h = Mat::<f64>::from_fn(n, n, |i, j| r.h[i * n + j]);
        let back = r.q() * &h * r.q().transpose();
        let orth = r.q().transpose() * r.q() - Mat::<f64>::identity(n, n);
        for i in 0..n {
            for j in 0..n {
                assert!((back[(i, j)] - a[(i, j)]).abs() < 1e-9 * (1.0 + a[(i, j)].abs()));
                assert!(orth[(i, j)].abs() < 1e-14);
                if i > j + 1 {
                    assert_eq!(h[(i, j)], 0.0);
                }
            }
        }
        let b = Mat::<c64>::from_fn(n, 3, |i, j| c64::new((i + j) as f64 - 4.0, j as f64));
        let qtb = r.q().transpose().to_owned();
        let qtb = Mat::<c64>::from_fn(n, 3, |i, j| {
            (0..n).fold(c64::new(0.0, 0.0), |acc, k| acc + b[(k, j)] * qtb[(i, k)])
        });
        for z in [
            c64::new(1.0, 0.0),
            c64::new(0.3, 0.95),
            c64::new(-0.999, 0.01),
        ] {
            let y = r.solve_shifted(z, qtb.as_ref()).unwrap();
            let x = Mat::<c64>::from_fn(n, 3, |i, j| {
                (0..n).fold(c64::new(0.0, 0.0), |acc, k| acc + y[(k, j)] * r.q()[(i, k)])
            });
            let m = Mat::<c64>::from_fn(n, n, |i, j| {
                let d = if i == j { z } else { c64::new(0.0, 0.0) };
                d - c64::new(a[(i, j)], 0.0)
            });
            let dense = m.partial_piv_lu().solve(&b);
            for i in 0..n {
                for j in 0..3 {
                    let scale = dense[(i, j)].norm().max(1.0);
                    assert!(
                        (x[(i, j)] - dense[(i, j)]).norm() < 1e-9 * scale,
                        "{z:?} {i} {j}"
                    );
                }
            }
        }
    }
}

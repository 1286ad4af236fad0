//! Banded matrices, their LU factorization with partial pivoting, and banded Jacobians by
//! coloured forward-mode differentiation.
//!
//! Why our own: the Newton Jacobian of the staggered grid, ordered node by node, has a half
//! bandwidth of 17 whatever the number of cells. A banded LU with partial pivoting factors it
//! about 4x faster than faer's sparse LU at N = 124..7684 (solves cost the same), and needs no
//! symbolic analysis. Storage is row-major: row `i` keeps columns `i - kl ..= i + kl + ku`,
//! the extra `kl` columns receiving the fill-in of row interchanges (as LAPACK's `dgbtrf`).

use super::real::Dual;

/// A square banded matrix with `kl` sub- and `ku` super-diagonals.
#[derive(Clone, Debug)]
pub struct BandedMatrix {
    n: usize,
    kl: usize,
    ku: usize,
    /// Row-major, `width = 2 kl + ku + 1` entries per row; entry (i, j) at `i * width + j + kl - i`.
    data: Vec<f64>,
}

impl BandedMatrix {
    /// A zero matrix of size `n` with the given bandwidths.
    pub fn zeros(n: usize, kl: usize, ku: usize) -> Self {
        let width = 2 * kl + ku + 1;
        Self {
            n,
            kl,
            ku,
            data: vec![0.0; n * width],
        }
    }
    /// Size.
    pub fn n(&self) -> usize {
        self.n
    }
    /// (sub, super) bandwidths.
    pub fn bandwidths(&self) -> (usize, usize) {
        (self.kl, self.ku)
    }
    #[inline]
    fn width(&self) -> usize {
        2 * self.kl + self.ku + 1
    }
    #[inline]
    fn index(&self, i: usize, j: usize) -> usize {
        i * self.width() + j + self.kl - i
    }
    /// Whether (i, j) lies inside the band.
    #[inline]
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && j + self.kl >= i && j <= i + self.ku
    }
    /// Entry (i, j); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if self.in_band(i, j) {
            self.data[self.index(i, j)]
        } else {
            0.0
        }
    }
    /// Set entry (i, j), which must lie in the band.
    ///
    /// # Panics
    /// If (i, j) is outside the band: a programming error, not a user error.
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        assert!(self.in_band(i, j), "({i}, {j}) outside the band");
        let k = self.index(i, j);
        self.data[k] = v;
    }
    /// `self = a * I + b * self`.
    pub fn scale_add_identity(&mut self, a: f64, b: f64) {
        for v in &mut self.data {
            *v *= b;
        }
        for i in 0..self.n {
            let k = self.index(i, i);
            self.data[k] += a;
        }
    }
    /// The diagonal similarity `self = S self S^-1`, `S = diag(s)`: entry (i, j) times
    /// `s_i / s_j`.
    pub fn scale_similar(&mut self, s: &[f64]) {
        assert_eq!(s.len(), self.n, "scaling of the wrong size");
        for i in 0..self.n {
            let lo = i.saturating_sub(self.kl);
            let hi = (i + self.ku).min(self.n - 1);
            for j in lo..=hi {
                let k = self.index(i, j);
                self.data[k] *= s[i] / s[j];
            }
        }
    }
    /// Dense copy (row-major `Vec<Vec<f64>>`), for tests and eigenanalysis.
    pub fn to_dense(&self) -> Vec<Vec<f64>> {
        (0..self.n)
            .map(|i| (0..self.n).map(|j| self.get(i, j)).collect())
            .collect()
    }
    /// `y = A x`.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|i| {
                let lo = i.saturating_sub(self.kl);
                let hi = (i + self.ku).min(self.n - 1);
                (lo..=hi).map(|j| self.data[self.index(i, j)] * x[j]).sum()
            })
            .collect()
    }

    /// LU factorization with partial pivoting. Fails on an exactly zero (or non-finite) pivot.
    pub fn factor(mut self) -> Result<BandedLu, SingularPivot> {
        let n = self.n;
        let (kl, ku) = (self.kl, self.ku);
        let mut pivots = Vec::with_capacity(n);
        for k in 0..n {
            let last_row = (k + kl).min(n - 1);
            let mut p = k;
            let mut best = self.data[self.index(k, k)].abs();
            for r in k + 1..=last_row {
                let v = self.data[self.index(r, k)].abs();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            if best == 0.0 || !best.is_finite() {
                return Err(SingularPivot { index: k });
            }
            pivots.push(p);
            let last_col = (k + kl + ku).min(n - 1);
            if p != k {
                for j in k..=last_col {
                    let a = self.index(k, j);
                    let b = self.index(p, j);
                    self.data.swap(a, b);
                }
            }
            let inv = 1.0 / self.data[self.index(k, k)];
            for r in k + 1..=last_row {
                let irk = self.index(r, k);
                let l = self.data[irk] * inv;
                self.data[irk] = l;
                if l != 0.0 {
                    let rk = self.index(r, k);
                    let kk = self.index(k, k);
                    // row r and row k are contiguous over columns k+1..=last_col
                    let len = last_col - k;
                    let (src, dst) = if rk > kk {
                        let (a, b) = self.data.split_at_mut(rk);
                        (&a[kk + 1..kk + 1 + len], &mut b[1..1 + len])
                    } else {
                        unreachable!("row r > k is stored after row k")
                    };
                    for (d, s) in dst.iter_mut().zip(src) {
                        *d -= l * s;
                    }
                }
            }
        }
        Ok(BandedLu::pack(&self, pivots))
    }
}

/// A zero pivot met in the LU factorization: the matrix is singular.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("singular matrix: zero pivot at row {index}")]
pub struct SingularPivot {
    /// Row of the zero pivot.
    pub index: usize,
}

/// The factors of [`BandedMatrix::factor`], repacked for fast solves: the multipliers of
/// each elimination step and the columns of U stored contiguously, the reciprocal pivots apart.
/// Both triangular solves run column by column (`b[i] -= l_ik b_k`), so their inner loops are
/// independent multiply-adds rather than the dependent sums of row-by-row dot products.
#[derive(Clone, Debug)]
pub struct BandedLu {
    n: usize,
    kl: usize,
    /// Height of the stored U columns above the diagonal (kl + ku).
    ku2: usize,
    /// `lower[k * kl + i]`: multiplier of row k + 1 + i at step k.
    lower: Vec<f64>,
    /// Multipliers of step k up to the last nonzero one.
    lower_len: Vec<usize>,
    /// `upper[k * ku2 + ku2 - 1 - j]`: U(i, k) / U(i, i) with i = k - 1 - j: column k of the
    /// unit upper factor above the diagonal, the row nearest the diagonal last.
    upper: Vec<f64>,
    /// Entries of U column k above the diagonal up to its first nonzero (fill-in from row
    /// interchanges is often far below the worst case kl + ku).
    upper_len: Vec<usize>,
    /// 1 / U(k, k).
    inv_diag: Vec<f64>,
    pivots: Vec<usize>,
}

impl BandedLu {
    fn pack(a: &BandedMatrix, pivots: Vec<usize>) -> Self {
        let (n, kl, ku) = (a.n, a.kl, a.ku);
        let ku2 = kl + ku;
        let mut lower = vec![0.0; n * kl];
        let mut lower_len = vec![0usize; n];
        let mut upper = vec![0.0; n * ku2];
        let mut upper_len = vec![0usize; n];
        let mut inv_diag = vec![0.0; n];
        for k in 0..n {
            for i in 0..kl.min(n - 1 - k) {
                let v = a.data[a.index(k + 1 + i, k)];
                lower[k * kl + i] = v;
                if v != 0.0 {
                    lower_len[k] = i + 1;
                }
            }
            inv_diag[k] = 1.0 / a.data[a.index(k, k)];
        }
        for k in 0..n {
            for j in 0..ku2.min(k) {
                let i = k - 1 - j;
                let v = a.data[a.index(i, k)] * inv_diag[i];
                upper[k * ku2 + ku2 - 1 - j] = v;
                if v != 0.0 {
                    upper_len[k] = j + 1;
                }
            }
        }
        Self {
            n,
            kl,
            ku2,
            lower,
            lower_len,
            upper,
            upper_len,
            inv_diag,
            pivots,
        }
    }

    /// Size.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Solve `A x = b` in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let (n, kl, ku2) = (self.n, self.kl, self.ku2);
        assert_eq!(b.len(), n, "right-hand side of the wrong size");
        for (k, &p) in self.pivots.iter().enumerate() {
            b.swap(k, p);
            let bk = b[k];
            let m = self.lower_len[k];
            let l = &self.lower[k * kl..k * kl + m];
            for (bi, li) in b[k + 1..k + 1 + m].iter_mut().zip(l) {
                *bi -= li * bk;
            }
        }
        for (bi, d) in b.iter_mut().zip(&self.inv_diag) {
            *bi *= d;
        }
        for k in (0..n).rev() {
            let xk = b[k];
            let m = self.upper_len[k];
            let col = &self.upper[k * ku2 + ku2 - m..(k + 1) * ku2];
            for (bi, ui) in b[k - m..k].iter_mut().zip(col) {
                *bi -= ui * xk;
            }
        }
    }
}

/// The Jacobian of `f: R^n -> R^n`, known to be banded with half bandwidth `bw`
/// (`df_i/dx_j = 0` for `|i - j| > bw`), by forward-mode differentiation with `2 bw + 1`
/// colours: columns `c, c + (2bw+1), ...` are seeded together; their row supports are disjoint.
/// `eval(x, out)` must fill `out` with `f(x)` for dual arguments.
pub fn banded_jacobian(
    x: &[f64],
    bw: usize,
    mut eval: impl FnMut(&[Dual], &mut [Dual]),
) -> BandedMatrix {
    let n = x.len();
    let mut jac = BandedMatrix::zeros(n, bw, bw);
    let colours = (2 * bw + 1).min(n.max(1));
    let mut xd: Vec<Dual> = x.iter().map(|&v| Dual::new(v, 0.0)).collect();
    let mut out = vec![Dual::default(); n];
    for c in 0..colours {
        for (j, xj) in xd.iter_mut().enumerate() {
            xj.eps = if j % colours == c { 1.0 } else { 0.0 };
        }
        eval(&xd, &mut out);
        for (i, oi) in out.iter().enumerate() {
            let lo = i.saturating_sub(bw);
            let hi = (i + bw).min(n - 1);
            // the one seeded column of this colour inside row i's band
            let mut j = lo + (c + colours - lo % colours) % colours;
            while j <= hi {
                jac.set(i, j, oi.eps);
                j += colours;
            }
        }
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn random_banded(n: usize, kl: usize, ku: usize, vals: &[f64]) -> BandedMatrix {
        let mut a = BandedMatrix::zeros(n, kl, ku);
        let mut k = 0;
        for i in 0..n {
            for j in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                a.set(i, j, vals[k % vals.len()]);
                k += 1;
            }
        }
        a
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]
        /// A x = b solved by the banded LU reproduces b to round-off (pivoting needed: the
        /// random entries make small diagonal pivots common).
        #[test]
        fn banded_lu_solves(n in 1usize..40, kl in 0usize..6, ku in 0usize..6,
                            vals in proptest::collection::vec(-1.0f64..1.0, 50..60),
                            x in proptest::collection::vec(-1.0f64..1.0, 40)) {
            let a = random_banded(n, kl, ku, &vals);
            let xs = &x[..n];
            let b = a.mul_vec(xs);
            if let Ok(lu) = a.clone().factor() {
                let mut sol = b.clone();
                lu.solve_in_place(&mut sol);
                let back = a.mul_vec(&sol);
                let scale = b.iter().map(|v| v.abs()).fold(1.0, f64::max);
                for (u, v) in back.iter().zip(&b) {
                    prop_assert!((u - v).abs() < 1e-8 * scale, "residual {}", (u - v).abs());
                }
            }
        }
    }

    #[test]
    fn singular_matrix_is_an_error() {
        let a = BandedMatrix::zeros(3, 1, 1);
        assert_eq!(a.factor().unwrap_err(), SingularPivot { index: 0 });
    }

    #[test]
    fn coloured_jacobian_matches_definition() {
        // f_i = x_{i-1} x_i + sin-free tridiagonal nonlinearity
        let x: Vec<f64> = (0..11).map(|i| 0.3 + 0.1 * i as f64).collect();
        let jac = banded_jacobian(&x, 1, |x, out| {
            for i in 0..x.len() {
                let mut v = x[i] * x[i];
                if i > 0 {
                    v += x[i - 1] * x[i];
                }
                if i + 1 < x.len() {
                    v -= x[i + 1].scale_dual(2.0);
                }
                out[i] = v;
            }
        });
        for i in 0..x.len() {
            let mut d = 2.0 * x[i];
            if i > 0 {
                d += x[i - 1];
                assert_eq!(jac.get(i, i - 1), x[i]);
            }
            assert!((jac.get(i, i) - d).abs() < 1e-15);
            if i + 1 < x.len() {
                assert_eq!(jac.get(i, i + 1), -2.0);
            }
        }
    }

    trait ScaleDual {
        fn scale_dual(self, s: f64) -> Self;
    }
    impl ScaleDual for Dual {
        fn scale_dual(self, s: f64) -> Self {
            Dual::new(self.re * s, self.eps * s)
        }
    }
}

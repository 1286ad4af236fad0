//! Block-tridiagonal LU of a banded matrix, for fast repeated solves.
//!
//! The rows and columns are split into consecutive blocks such that block $k$ couples only to
//! blocks $k-1$ and $k+1$ (found from the matrix's nonzero pattern; for the rod grid they are
//! the nodes):
//! $$M = \begin{pmatrix} D_0 & B_0 & \\ C_1 & D_1 & B_1 \\ & \ddots & \ddots & \ddots \end{pmatrix}
//! = L U,\qquad L_k = C_k \hat D_{k-1}^{-1},\quad \hat D_0 = D_0,\quad \hat D_k = D_k - L_k B_{k-1},$$
//! with $L$ unit block lower bidiagonal and $U$ block upper bidiagonal ($\hat D_k$, $B_k$).
//! The solve is $y_k = b_k - L_k y_{k-1}$, then $x_k = \hat D_k^{-1}(y_k - B_k x_{k+1})$ with the
//! inverses $\hat D_k^{-1}$ stored explicitly: every operation is a small dense matrix-vector
//! product with independent rows, where the banded triangular solves are a chain of dependent
//! multiply-adds, one per row (measured in `phrod bench`).
//!
//! There is no pivoting between blocks (each block is inverted with partial pivoting), so the
//! factorization checks itself on a test vector and declines when it is not accurate; the
//! caller then falls back to the pivoted [`super::BandedLu`]. For the implicit-midpoint Newton
//! matrix $I - \tfrac{\Delta t}{2}(J - R)Q$ scaled to $Q^{1/2} M Q^{-1/2} = I + S_{skew} +
//! S_{psd}$, every leading block and Schur complement has a symmetric part $\succeq I$, so no
//! block is singular.

use super::banded::BandedMatrix;
use std::ops::Range;

/// Largest block size accepted: the two gauss4 stages of a mixed element of order 4 (2 x 24
/// states) are one block.
pub const MAX_BLOCK: usize = 48;

/// Largest relative error of the self-check solve for which the factors are accepted.
///
/// Without pivoting between blocks, the Schur complements subtract products of size
/// $(\omega_{max}\Delta t)^2$ to leave entries of size $\omega_{max}\Delta t$, so the solve error
/// grows like $\varepsilon(\omega_{max}\Delta t)^2$ (measured 1e-8 for the fiber at n = 20,
/// dt = 1e-4 s, where the pivoted LU reaches 1e-13). A chord Newton iteration with factors of
/// relative error $\delta$ still contracts by about $\delta$ per iteration, far below the
/// tolerated contraction (0.05), so 1e-6 costs no iterations; beyond it the pivoted LU is used.
pub const CHECK_TOLERANCE: f64 = 1e-6;

/// The block-tridiagonal factors of a banded matrix.
#[derive(Clone, Debug)]
pub struct BlockTridiagonalLu {
    n: usize,
    /// Block k is `starts[k]..starts[k + 1]`.
    starts: Vec<usize>,
    /// Per block k, column-major: $\hat D_k^{-1}$, the nonzero part of $L_k$ (k >= 1) and
    /// that of $B_k$ (k < last), at the offsets `offsets[k]`.
    data: Vec<f64>,
    offsets: Vec<[usize; 3]>,
    /// The rows and columns (within the blocks) that hold the nonzero entries of $L_k$ and
    /// $B_k$: only those are stored and multiplied (for the damped rod $B_k$ has half its
    /// rows, $L_k = C_k \hat D_{k-1}^{-1}$ is full).
    lower: Vec<Patch>,
    upper: Vec<Patch>,
}

/// The rectangle of a block that holds its nonzero entries: `rows` x `cols`, both ranges
/// within the block (empty for a zero block).
#[derive(Clone, Debug, Default)]
struct Patch {
    rows: Range<usize>,
    cols: Range<usize>,
}

impl Patch {
    /// All of `m`.
    fn full(m: &Small) -> Self {
        Self {
            rows: 0..m.rows,
            cols: 0..m.cols,
        }
    }
    /// The smallest rectangle holding the nonzero entries of `m`.
    fn of(m: &Small) -> Self {
        let row = |i: &usize| (0..m.cols).any(|j| m.at(*i, j) != 0.0);
        let col = |j: &usize| (0..m.rows).any(|i| m.at(i, *j) != 0.0);
        match (
            (0..m.rows).find(row),
            (0..m.rows).rev().find(row),
            (0..m.cols).find(col),
            (0..m.cols).rev().find(col),
        ) {
            (Some(r0), Some(r1), Some(c0), Some(c1)) => Self {
                rows: r0..r1 + 1,
                cols: c0..c1 + 1,
            },
            _ => Self::default(),
        }
    }
}

impl BlockTridiagonalLu {
    /// Factor `a`, or `None` when no block partition with blocks of at most [`MAX_BLOCK`]
    /// exists, a block is singular, or the factors do not solve a test system to
    /// [`CHECK_TOLERANCE`].
    pub fn factor(a: &BandedMatrix) -> Option<Self> {
        let n = a.n();
        let starts = partition(a)?;
        let blocks = starts.len() - 1;
        let sub = |r: usize, c: usize| {
            Small::from_banded(a, starts[r]..starts[r + 1], starts[c]..starts[c + 1])
        };
        let mut data = Vec::new();
        let mut offsets = Vec::with_capacity(blocks);
        let (mut lower, mut upper) = (Vec::with_capacity(blocks), Vec::with_capacity(blocks));
        let mut prev_inv: Option<Small> = None;
        for k in 0..blocks {
            let mut d = sub(k, k);
            let mut offset = [0; 3];
            offset[1] = data.len();
            let mut patch = Patch::default();
            if let Some(prev) = &prev_inv {
                let l = sub(k, k - 1).mul(prev);
                d.sub_assign(&l.mul(&sub(k - 1, k)));
                patch = Patch::of(&l);
                l.push_columns(&mut data, &patch);
            }
            lower.push(patch);
            offset[2] = data.len();
            let mut patch = Patch::default();
            if k + 1 < blocks {
                let b = sub(k, k + 1);
                patch = Patch::of(&b);
                b.push_columns(&mut data, &patch);
            }
            upper.push(patch);
            let inv = d.inverse()?;
            offset[0] = data.len();
            inv.push_columns(&mut data, &Patch::full(&inv));
            offsets.push(offset);
            prev_inv = Some(inv);
        }
        let lu = Self {
            n,
            starts,
            data,
            offsets,
            lower,
            upper,
        };
        // a-posteriori accuracy: solve M x = M t for a fixed test vector t
        let t: Vec<f64> = (0..n).map(|i| 1.0 + 0.5 * (i as f64 * 0.7).sin()).collect();
        let mut x = a.mul_vec(&t);
        lu.solve_in_place(&mut x);
        let err = x
            .iter()
            .zip(&t)
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max);
        (err <= CHECK_TOLERANCE).then_some(lu)
    }

    /// Size.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Turn factors of $S M S^{-1}$, $S = \mathrm{diag}(s)$, into factors of $M$: the block
    /// factorization commutes with the diagonal similarity, every stored entry $(i, j)$ is
    /// multiplied by $s_j / s_i$.
    pub fn unscale(&mut self, s: &[f64]) {
        assert_eq!(s.len(), self.n, "scaling of the wrong size");
        let st = &self.starts;
        let blocks = st.len() - 1;
        for k in 0..blocks {
            let rows = st[k]..st[k + 1];
            // (offset, row range, column range) of the three stored blocks
            let shift = |r: &Range<usize>, start: usize| start + r.start..start + r.end;
            let mut parts = vec![(self.offsets[k][0], rows.clone(), rows.clone())];
            if k > 0 {
                let p = &self.lower[k];
                parts.push((
                    self.offsets[k][1],
                    shift(&p.rows, rows.start),
                    shift(&p.cols, st[k - 1]),
                ));
            }
            if k + 1 < blocks {
                let p = &self.upper[k];
                parts.push((
                    self.offsets[k][2],
                    shift(&p.rows, rows.start),
                    shift(&p.cols, st[k + 1]),
                ));
            }
            for (offset, rr, cc) in parts {
                let m = rr.len();
                for (jj, j) in cc.enumerate() {
                    for (ii, i) in rr.clone().enumerate() {
                        self.data[offset + jj * m + ii] *= s[j] / s[i];
                    }
                }
            }
        }
    }

    /// The block sizes.
    pub fn block_sizes(&self) -> Vec<usize> {
        self.starts.windows(2).map(|w| w[1] - w[0]).collect()
    }

    /// The shapes (rows, columns) of the stored nonzero rectangles of $L_k$ (k >= 1) and of
    /// $B_k$ (k < last), per block.
    pub fn coupling_shapes(&self) -> Vec<[(usize, usize); 2]> {
        let shape = |p: &Patch| (p.rows.len(), p.cols.len());
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(l, u)| [shape(l), shape(u)])
            .collect()
    }

    /// Solve `M x = b` in place.
    #[allow(unsafe_code)]
    pub fn solve_in_place(&self, b: &mut [f64]) {
        assert_eq!(b.len(), self.n, "right-hand side of the wrong size");
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above. Measured reason
            // (docs/decisions.md 21): 1.27 us against 1.49 us per solve of the fiber scanner.
            unsafe { self.solve_avx2(b) };
            return;
        }
        self.solve_portable(b);
    }

    /// [`Self::solve_portable`] compiled for AVX2 (the same operations in the same order, on
    /// 4-wide vectors: the results are identical).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(unsafe_code)]
    unsafe fn solve_avx2(&self, b: &mut [f64]) {
        self.solve_portable(b);
    }

    /// The portable build of the solve.
    #[inline(always)]
    pub(crate) fn solve_portable(&self, b: &mut [f64]) {
        let blocks = self.starts.len() - 1;
        let s = &self.starts;
        // forward: y_k = b_k - L_k y_{k-1}
        for k in 1..blocks {
            let (done, rest) = b.split_at_mut(s[k]);
            let p = &self.lower[k];
            let prev = &done[s[k - 1]..s[k]];
            mul(
                &self.data[self.offsets[k][1]..],
                &prev[p.cols.clone()],
                &mut rest[p.rows.clone()],
                Update::Subtract,
            );
        }
        // backward: x_k = D_k^-1 (y_k - B_k x_{k+1})
        for k in (0..blocks).rev() {
            let (head, later) = b.split_at_mut(s[k + 1]);
            let own = &mut head[s[k]..];
            if k + 1 < blocks {
                let p = &self.upper[k];
                mul(
                    &self.data[self.offsets[k][2]..],
                    &later[p.cols.clone()],
                    &mut own[p.rows.clone()],
                    Update::Subtract,
                );
            }
            mul_in_place(&self.data[self.offsets[k][0]..], own);
        }
    }
}

/// The cheapest partition into consecutive blocks, each coupled (through nonzero entries)
/// only to its neighbours, with blocks of at most [`MAX_BLOCK`]: `None` if there is none.
/// Block k + 1 ends after the last index that block k couples to; the first block's size is
/// chosen to minimize the solve cost, the sum of the squared block sizes.
fn partition(a: &BandedMatrix) -> Option<Vec<usize>> {
    let n = a.n();
    if n == 0 {
        return None;
    }
    let (kl, ku) = a.bandwidths();
    // reach[i]: the largest index coupled to i (by row or by column)
    let reach: Vec<usize> = (0..n)
        .map(|i| {
            (i + 1..=(i + ku.max(kl)).min(n - 1))
                .filter(|&j| a.get(i, j) != 0.0 || a.get(j, i) != 0.0)
                .max()
                .unwrap_or(i)
        })
        .collect();
    let build = |first: usize| -> Vec<usize> {
        let mut starts = vec![0, first];
        while *starts.last().expect("nonempty") < n {
            let k = starts.len() - 1;
            let block = starts[k - 1]..starts[k];
            let furthest = block.map(|i| reach[i]).max().unwrap_or(0);
            starts.push((furthest + 1).max(starts[k] + 1).min(n));
        }
        starts
    };
    (1..=n.min(MAX_BLOCK))
        .map(build)
        .filter(|s| s.windows(2).all(|w| w[1] - w[0] <= MAX_BLOCK))
        .min_by_key(|s| s.windows(2).map(|w| (w[1] - w[0]).pow(2)).sum::<usize>())
}

/// A small dense row-major matrix, for the factorization of the blocks (a few dozen entries:
/// faer's general kernels cost more in set-up than in arithmetic at this size).
#[derive(Clone, Debug)]
struct Small {
    rows: usize,
    cols: usize,
    v: Vec<f64>,
}

impl Small {
    fn from_banded(a: &BandedMatrix, rows: Range<usize>, cols: Range<usize>) -> Self {
        let mut v = Vec::with_capacity(rows.len() * cols.len());
        for i in rows.clone() {
            v.extend(cols.clone().map(|j| a.get(i, j)));
        }
        Self {
            rows: rows.len(),
            cols: cols.len(),
            v,
        }
    }
    #[inline]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.v[i * self.cols + j]
    }
    fn mul(&self, other: &Small) -> Small {
        let mut v = vec![0.0; self.rows * other.cols];
        for i in 0..self.rows {
            let out = &mut v[i * other.cols..(i + 1) * other.cols];
            for k in 0..self.cols {
                let a = self.at(i, k);
                if a != 0.0 {
                    let row = &other.v[k * other.cols..(k + 1) * other.cols];
                    out.iter_mut().zip(row).for_each(|(o, b)| *o += a * b);
                }
            }
        }
        Small {
            rows: self.rows,
            cols: other.cols,
            v,
        }
    }
    fn sub_assign(&mut self, other: &Small) {
        self.v.iter_mut().zip(&other.v).for_each(|(a, b)| *a -= b);
    }
    /// The inverse by Gauss-Jordan elimination with partial pivoting; `None` if singular.
    fn inverse(&self) -> Option<Small> {
        let m = self.rows;
        let mut a = self.v.clone();
        let mut inv = vec![0.0; m * m];
        for i in 0..m {
            inv[i * m + i] = 1.0;
        }
        for c in 0..m {
            let p = (c..m).max_by(|&i, &j| a[i * m + c].abs().total_cmp(&a[j * m + c].abs()))?;
            let pivot = a[p * m + c];
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            if p != c {
                for j in 0..m {
                    a.swap(p * m + j, c * m + j);
                    inv.swap(p * m + j, c * m + j);
                }
            }
            let scale = 1.0 / pivot;
            for j in 0..m {
                a[c * m + j] *= scale;
                inv[c * m + j] *= scale;
            }
            for r in (0..m).filter(|&r| r != c) {
                let f = a[r * m + c];
                if f != 0.0 {
                    for j in 0..m {
                        a[r * m + j] -= f * a[c * m + j];
                        inv[r * m + j] -= f * inv[c * m + j];
                    }
                }
            }
        }
        inv.iter().all(|v| v.is_finite()).then_some(Small {
            rows: m,
            cols: m,
            v: inv,
        })
    }
    /// Append the entries of `patch`, column by column.
    fn push_columns(&self, dst: &mut Vec<f64>, patch: &Patch) {
        for j in patch.cols.clone() {
            dst.extend(patch.rows.clone().map(|i| self.at(i, j)));
        }
    }
}

/// How [`mul`] writes its product.
#[derive(Clone, Copy)]
enum Update {
    /// `y = A x`.
    Assign,
    /// `y -= A x`.
    Subtract,
}

/// The product `A x` of the column-major `A` with `x.len()` columns and `$rows` rows, bound to
/// `$acc` for `$then`: in register accumulators for the sizes the rod's blocks have (6 and 12
/// states, 24 for gauss4's two stages), in a block-sized array otherwise. The product is
/// formed before `$then` runs, so `$then` may overwrite `x`.
macro_rules! with_product {
    ($a:expr, $x:expr, $rows:expr, |$acc:ident| $then:expr) => {
        match $rows {
            0 => {}
            12 => {
                let $acc = columns_times::<12>($a, $x);
                $then
            }
            6 => {
                let $acc = columns_times::<6>($a, $x);
                $then
            }
            24 => {
                let $acc = columns_times::<24>($a, $x);
                $then
            }
            48 => {
                let $acc = columns_times::<48>($a, $x);
                $then
            }
            rows => {
                let $acc = columns_times_any($a, $x, rows);
                $then
            }
        }
    };
}

/// `y = A x` or `y -= A x` for the column-major `A` with `x.len()` columns and `y.len()` rows.
#[inline(always)]
fn mul(a: &[f64], x: &[f64], y: &mut [f64], update: Update) {
    with_product!(a, x, y.len(), |acc| write(y, acc, update))
}

/// `y = A y` for the square column-major `A`.
#[inline(always)]
fn mul_in_place(a: &[f64], y: &mut [f64]) {
    with_product!(a, y, y.len(), |acc| write(y, acc, Update::Assign))
}

/// Two independent sets of accumulators (even and odd columns): the dependent additions per
/// entry, which bound the solve's latency (each block's product waits on the previous
/// block's), are half the column count.
#[inline(always)]
fn columns_times<const R: usize>(a: &[f64], x: &[f64]) -> [f64; R] {
    let (mut even, mut odd) = ([0.0; R], [0.0; R]);
    for (cols, xj) in a.chunks_exact(2 * R).zip(x.chunks_exact(2)) {
        for i in 0..R {
            even[i] += cols[i] * xj[0];
            odd[i] += cols[R + i] * xj[1];
        }
    }
    if x.len() % 2 == 1 {
        let (col, xj) = (&a[(x.len() - 1) * R..x.len() * R], x[x.len() - 1]);
        for i in 0..R {
            even[i] += col[i] * xj;
        }
    }
    for i in 0..R {
        even[i] += odd[i];
    }
    even
}

#[inline(always)]
fn columns_times_any(a: &[f64], x: &[f64], rows: usize) -> [f64; MAX_BLOCK] {
    let mut acc = [0.0; MAX_BLOCK];
    for (col, xj) in a.chunks_exact(rows).zip(x) {
        for (ai, ci) in acc.iter_mut().zip(col) {
            *ai += ci * xj;
        }
    }
    acc
}

#[inline(always)]
fn write<const R: usize>(y: &mut [f64], acc: [f64; R], update: Update) {
    for (yi, ai) in y.iter_mut().zip(acc) {
        match update {
            Update::Assign => *yi = ai,
            Update::Subtract => *yi -= ai,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A diagonally weighted banded matrix (block LU without inter-block pivoting applies).
    fn test_matrix(n: usize, bw: usize, vals: &[f64]) -> BandedMatrix {
        let mut a = BandedMatrix::zeros(n, bw, bw);
        let mut k = 0;
        for i in 0..n {
            for j in i.saturating_sub(bw)..=(i + bw).min(n - 1) {
                let d = if i == j { 4.0 + bw as f64 } else { 0.0 };
                a.set(i, j, d + vals[k % vals.len()]);
                k += 1;
            }
        }
        a
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, rng_seed: proptest::test_runner::RngSeed::Fixed(11), ..ProptestConfig::default() })]
        /// The block LU solves what the pivoted banded LU solves, to round-off, for every size
        /// and bandwidth (partial last blocks included).
        #[test]
        fn block_lu_matches_banded_lu(n in 1usize..60, bw in 0usize..8,
                                      vals in proptest::collection::vec(-1.0f64..1.0, 50..60),
                                      rhs in proptest::collection::vec(-1.0f64..1.0, 60)) {
            let a = test_matrix(n, bw, &vals);
            let block = BlockTridiagonalLu::factor(&a).expect("diagonally dominant: accepted");
            let banded = a.clone().factor().unwrap();
            let mut x1 = rhs[..n].to_vec();
            let mut x2 = x1.clone();
            block.solve_in_place(&mut x1);
            banded.solve_in_place(&mut x2);
            for (u, v) in x1.iter().zip(&x2) {
                prop_assert!((u - v).abs() < 1e-12, "{u} vs {v}");
            }
        }
    }

    /// The AVX2 build of the solve and the portable one give identical results (same
    /// operations in the same order).
    #[test]
    fn dispatched_and_portable_solves_are_identical() {
        let vals: Vec<f64> = (0..57).map(|i| (i as f64 * 0.77).cos()).collect();
        let a = test_matrix(50, 6, &vals);
        let block = BlockTridiagonalLu::factor(&a).unwrap();
        let rhs: Vec<f64> = (0..50).map(|i| (i as f64 * 0.3).sin()).collect();
        let (mut x1, mut x2) = (rhs.clone(), rhs);
        block.solve_in_place(&mut x1);
        block.solve_portable(&mut x2);
        assert_eq!(x1, x2);
    }

    /// Factors of S M S^-1 turned back by `unscale` solve M itself.
    #[test]
    fn unscaled_factors_solve_the_original_matrix() {
        let vals: Vec<f64> = (0..57).map(|i| (i as f64 * 0.91).sin()).collect();
        let a = test_matrix(40, 5, &vals);
        let s: Vec<f64> = (0..40).map(|i| 10f64.powi(i % 7 - 3)).collect();
        let mut scaled = a.clone();
        scaled.scale_similar(&s);
        let mut block = BlockTridiagonalLu::factor(&scaled).unwrap();
        block.unscale(&s);
        let rhs: Vec<f64> = (0..40).map(|i| (i as f64 * 0.3).cos()).collect();
        let (mut x1, mut x2) = (rhs.clone(), rhs);
        block.solve_in_place(&mut x1);
        a.factor().unwrap().solve_in_place(&mut x2);
        for (u, v) in x1.iter().zip(&x2) {
            assert!((u - v).abs() < 1e-12 * (1.0 + v.abs()), "{u} vs {v}");
        }
    }

    #[test]
    fn partition_follows_the_coupling() {
        // couplings i <-> i + 1 only within pairs (0,1), (2,3), ... and between 1 and 2, 3 and 4:
        // a chain, so blocks of one are tridiagonal; bandwidth 2 entries that are zero do not
        // force larger blocks
        let mut a = BandedMatrix::zeros(6, 2, 2);
        for i in 0..6 {
            a.set(i, i, 2.0);
            if i + 1 < 6 {
                a.set(i, i + 1, -1.0);
                a.set(i + 1, i, -1.0);
            }
        }
        let lu = BlockTridiagonalLu::factor(&a).unwrap();
        assert_eq!(lu.block_sizes(), vec![1; 6]);
        // a coupling 0 <-> 2 forces the first two indices together or 2 into block 1
        a.set(0, 2, 0.5);
        let lu = BlockTridiagonalLu::factor(&a).unwrap();
        let sizes = lu.block_sizes();
        assert_eq!(sizes.iter().sum::<usize>(), 6);
        assert!(sizes[0] + sizes[1] >= 3, "{sizes:?}");
    }

    #[test]
    fn needs_pivoting_between_blocks_is_declined() {
        // [[0, 1], [1, 0]]: the cheapest partition has a singular first 1 x 1 block
        let mut a = BandedMatrix::zeros(2, 1, 1);
        a.set(0, 1, 1.0);
        a.set(1, 0, 1.0);
        assert!(BlockTridiagonalLu::factor(&a).is_none());
        assert!(a.factor().is_ok());
    }
}

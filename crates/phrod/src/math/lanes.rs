//! Sums over a state vector in interleaved partial sums.
//!
//! A sequential floating-point sum waits on each addition (four cycles or so), so a sum over
//! a few hundred entries costs a microsecond whatever else the loop does; `LANES`
//! independent partial sums let the additions overlap and the compiler vectorize them (the
//! result differs from the sequential sum by rounding only).

/// The number of interleaved partial sums.
const LANES: usize = 4;

/// $\sum_{i < n} f(i)$ for `K` sums at once, in `LANES` interleaved partial sums per sum.
#[inline(always)]
pub fn lane_sums<const K: usize>(n: usize, mut f: impl FnMut(usize) -> [f64; K]) -> [f64; K] {
    #[inline(always)]
    fn add<const K: usize>(sums: &mut [f64; K], terms: [f64; K]) {
        for k in 0..K {
            sums[k] += terms[k];
        }
    }
    let (mut s0, mut s1, mut s2, mut s3) = ([0.0; K], [0.0; K], [0.0; K], [0.0; K]);
    let full = n / LANES * LANES;
    let mut i = 0;
    while i < full {
        add(&mut s0, f(i));
        add(&mut s1, f(i + 1));
        add(&mut s2, f(i + 2));
        add(&mut s3, f(i + 3));
        i += LANES;
    }
    while i < n {
        add(&mut s0, f(i));
        i += 1;
    }
    add(&mut s0, s1);
    add(&mut s2, s3);
    add(&mut s0, s2);
    s0
}

/// $\sum_i q_i a_i^2$, the energy norm squared of `a` for the diagonal Hessian `q`.
#[inline]
pub fn weighted_norm_sq(q: &[f64], a: &[f64]) -> f64 {
    let n = q.len().min(a.len());
    let (q, a) = (&q[..n], &a[..n]);
    lane_sums(n, |i| [q[i] * a[i] * a[i]])[0]
}

/// $\sum_i a_i b_i$ over the common length.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    lane_sums(n, |i| [a[i] * b[i]])[0]
}

/// Whether every entry of `v` is finite: $\sum_i 0 \cdot v_i$ is 0 for finite entries and NaN
/// when one is infinite or NaN (a vectorized scan, where a short-circuiting one is not).
#[inline]
pub fn all_finite(v: &[f64]) -> bool {
    lane_sums(v.len(), |i| [0.0 * v[i]])[0] == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The interleaved sums equal the sequential ones to rounding, for every length (the
    /// remainder after the full groups of lanes included).
    #[test]
    fn lane_sums_match_sequential_sums() {
        for n in 0..23 {
            let q: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
            let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
            let sequential: f64 = q.iter().zip(&a).map(|(q, a)| q * a * a).sum();
            let [norm, plain] = lane_sums(n, |i| [q[i] * a[i] * a[i], a[i]]);
            assert!((weighted_norm_sq(&q, &a) - sequential).abs() <= 1e-14 * sequential.max(1.0));
            assert!((norm - sequential).abs() <= 1e-14 * sequential.max(1.0));
            assert!((plain - a.iter().sum::<f64>()).abs() <= 1e-14 * n as f64);
        }
    }

    /// `all_finite` finds an infinite or NaN entry at every position.
    #[test]
    fn all_finite_finds_every_non_finite_entry() {
        for n in 0..11 {
            let v: Vec<f64> = (0..n).map(|i| 1e300 * (i as f64 - 4.5)).collect();
            assert!(all_finite(&v));
            for i in 0..n {
                for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                    let mut w = v.clone();
                    w[i] = bad;
                    assert!(!all_finite(&w), "{n} entries, {bad} at {i}");
                }
            }
        }
    }
}

//! The random numbers of a sweep: seeds derived from a point's index, uniform probabilities,
//! Latin-hypercube strata and the normal quantile that turns a probability into a draw. All
//! from SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014), so that a point's numbers depend on the sweep's seed and the point's index
//! only, the same on every machine, thread count and shard.

/// SplitMix64's output function of one state.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed derived from `seed` and a sequence of indices (point, draw, ...).
pub fn derive(seed: u64, indices: &[u64]) -> u64 {
    indices
        .iter()
        .fold(splitmix64(seed), |h, &i| splitmix64(h ^ splitmix64(i)))
}

/// A probability in (0, 1) from 64 random bits: (k + 1/2) / 2^52 with k the top 52 bits
/// (every such value is a double, the largest 1 - 2^-53).
pub fn unit(bits: u64) -> f64 {
    ((bits >> 12) as f64 + 0.5) / (1u64 << 52) as f64
}

/// A random permutation of 0..n (Fisher-Yates driven by SplitMix64 from `seed`).
pub fn permutation(n: usize, seed: u64) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    let mut state = seed;
    for i in (1..n).rev() {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        // multiply-shift: an index in 0..=i without modulo bias worth speaking of (i < 2^32)
        let j = ((splitmix64(state) >> 32) * (i as u64 + 1)) >> 32;
        p.swap(i, j as usize);
    }
    p
}

/// The standard normal quantile Phi^-1(u) for u in (0, 1): P. J. Acklam's rational
/// approximations (central region |u - 1/2| <= 0.47575, tails in sqrt(-2 ln u)), relative error
/// below 1.2e-9, ample for drawing parameters.
pub fn normal_quantile(u: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        let t = (-2.0 * q.ln()).sqrt();
        (((((C[0] * t + C[1]) * t + C[2]) * t + C[3]) * t + C[4]) * t + C[5])
            / ((((D[0] * t + D[1]) * t + D[2]) * t + D[3]) * t + 1.0)
    };
    if u <= 0.0 {
        f64::NEG_INFINITY
    } else if u >= 1.0 {
        f64::INFINITY
    } else if u < LOW {
        tail(u)
    } else if u > 1.0 - LOW {
        -tail(1.0 - u)
    } else {
        let q = u - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_matches_tabulated_values() {
        // Phi^-1 from tables (to 15 digits)
        for (u, z) in [
            (0.5, 0.0),
            (0.975, 1.959_963_984_540_054),
            (0.841_344_746_068_543, 1.0),
            (0.001, -3.090_232_306_167_813_6),
            (1e-9, -5.997_807_015_007_686),
            (0.9, 1.281_551_565_544_601),
        ] {
            let got = normal_quantile(u);
            assert!(
                (got - z).abs() <= 2e-9 * z.abs().max(1.0),
                "Phi^-1({u}) = {got}, expected {z}"
            );
            assert!((normal_quantile(1.0 - u) + got).abs() < 1e-8 * got.abs().max(1.0));
        }
    }

    #[test]
    fn permutation_is_a_permutation_and_deterministic() {
        let p = permutation(1000, 7);
        let mut s = p.clone();
        s.sort_unstable();
        assert_eq!(s, (0..1000).collect::<Vec<u32>>());
        assert_eq!(p, permutation(1000, 7));
        assert_ne!(p, permutation(1000, 8));
    }

    #[test]
    fn unit_stays_inside_the_open_interval() {
        assert!(unit(0) > 0.0 && unit(u64::MAX) < 1.0);
        // the mean of many draws is 1/2 within 4 standard errors (1/sqrt(12 n))
        let n = 100_000;
        let mean = (0..n).map(|i| unit(derive(3, &[i]))).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 4.0 / (12.0 * n as f64).sqrt());
    }
}

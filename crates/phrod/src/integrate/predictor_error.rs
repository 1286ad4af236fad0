//! The error of a step's predictor, extrapolated from the last steps' errors.
//!
//! A predictor $\hat z_n$ (for gauss4, the last step's collocation polynomial continued) has
//! the error $e_n = \hat z_n - z_n$ against the step's solution. Where the motion is resolved
//! by the step, $e_n$ is itself a smooth function of time, so the last steps' errors predict
//! the next one: with the backward differences $\nabla^0 e_n = e_n$,
//! $\nabla^{j+1} e_n = \nabla^j e_n - \nabla^j e_{n-1}$, the extrapolation of order m is
//! $e_{n+1} \approx \sum_{j<m} \nabla^j e_n$ (order 1 repeats the last error, order 2
//! extrapolates linearly, ...), and the predictor corrected by it has the error
//! $e_{n+1} - \sum_{j<m} \nabla^j e_n = \nabla^m e_{n+1}$. So the table of differences, updated
//! with each step's error, holds the error that every order would have made on that step, and
//! the next step uses the order whose error was the smallest (order 0, the predictor alone,
//! where the step does not resolve the motion and the differences grow with the order).
//! An error that oscillates at a frequency the step barely resolves defeats every order; it
//! follows a two-term recurrence $e_{n+1} = c_1 e_n + c_2 e_{n-1}$ instead (one mode:
//! $c_1 = 2\cos\theta$, $c_2 = -1$), fitted by least squares and used when it would have
//! predicted the last step clearly better than the best order.

/// Orders 0 to `DIFFERENCES - 1`: the differences kept per entry.
const DIFFERENCES: usize = 5;

/// The backward differences of the predictor's error per entry, and the order they choose.
#[derive(Debug, Default, Clone)]
pub(super) struct PredictorErrors {
    /// $\nabla^j e_n$, j = 0..`DIFFERENCES`, per entry.
    table: Vec<[f64; DIFFERENCES]>,
    /// The number of steps whose errors the table holds (at most `DIFFERENCES`).
    steps: usize,
    /// The order for the next prediction.
    order: usize,
    /// Instead of an order: the two-term recurrence $e_{n+1} \approx c_1 e_n + c_2 e_{n-1}$
    /// fitted to the last errors, when it would have predicted the last step better
    /// (decision 45).
    recurrence: Option<[f64; 2]>,
}

/// How much smaller (in the squared norm) the recurrence's error on the last step must be
/// than the best order's for the next step to use it (a quarter: half the norm; both are one
/// step's measurement, and the smaller of two noisy errors favours the luckier).
const RECURRENCE_MARGIN_SQ: f64 = 0.25;

/// The inner products $\langle e_{n-i}, e_{n-j} \rangle$, 0 <= i <= j <= 3, of the last four
/// errors (the upper triangle: [`fit`] and [`misfit_sq`] read no other).
type Gram = [[f64; 4]; 4];

/// The coefficients $(c_1, c_2)$ that fit $e_{k} \approx c_1 e_{k+1} + c_2 e_{k+2}$ (indices
/// counting back from the newest error) by least squares, from the Gram matrix; none where
/// the two older errors are nearly parallel (the fit is ill-posed).
fn fit(g: &Gram, k: usize) -> Option<[f64; 2]> {
    let (a, b, c) = (g[k + 1][k + 1], g[k + 1][k + 2], g[k + 2][k + 2]);
    let det = a * c - b * b;
    if det.is_nan() || det <= 1e-10 * a * c {
        return None;
    }
    let (r1, r2) = (g[k][k + 1], g[k][k + 2]);
    Some([(r1 * c - r2 * b) / det, (a * r2 - b * r1) / det])
}
/// $\|e_k - c_1 e_{k+1} - c_2 e_{k+2}\|^2$ from the Gram matrix.
fn misfit_sq(g: &Gram, k: usize, [c1, c2]: [f64; 2]) -> f64 {
    g[k][k] - 2.0 * c1 * g[k][k + 1] - 2.0 * c2 * g[k][k + 2]
        + c1 * c1 * g[k + 1][k + 1]
        + 2.0 * c1 * c2 * g[k + 1][k + 2]
        + c2 * c2 * g[k + 2][k + 2]
}

impl PredictorErrors {
    /// Forget the errors (a new step size, a new start).
    pub(super) fn reset(&mut self) {
        self.steps = 0;
        self.order = 0;
        self.recurrence = None;
    }

    /// The order the next prediction is corrected with (0: not corrected).
    #[cfg(test)]
    pub(super) fn order(&self) -> usize {
        self.order
    }

    /// Correct the predictor `z` by the extrapolated error: $z \leftarrow z - \sum_{j<m}
    /// \nabla^j e_n$, or by the recurrence's, $z \leftarrow z - (c_1 e_n + c_2 e_{n-1})$.
    pub(super) fn correct(&self, z: &mut [f64]) {
        if self.table.len() != z.len() {
            return;
        }
        if let Some([c1, c2]) = self.recurrence {
            // e_n = nabla^0, e_{n-1} = nabla^0 - nabla^1
            for (zi, d) in z.iter_mut().zip(&self.table) {
                *zi -= c1 * d[0] + c2 * (d[0] - d[1]);
            }
            return;
        }
        let m = self.order;
        if m == 0 {
            return;
        }
        for (zi, d) in z.iter_mut().zip(&self.table) {
            *zi -= d[..m].iter().sum::<f64>();
        }
    }

    /// Learn a step's error: `predicted` is the uncorrected predictor, `solved` the step's
    /// solution, `weight(i)` the energy weight of entry i. Chooses the next order: the one
    /// whose error on this step, $\|\nabla^m e_n\|$ in the weighted norm, was the smallest.
    pub(super) fn learn(
        &mut self,
        predicted: &[f64],
        solved: &[f64],
        weight: impl Fn(usize) -> f64,
    ) {
        let n = predicted.len().min(solved.len());
        if self.table.len() != n {
            self.table = vec![[0.0; DIFFERENCES]; n];
            self.steps = 0;
        }
        self.steps = (self.steps + 1).min(DIFFERENCES);
        let valid = self.steps;
        // every difference is formed (those of orders the table does not hold yet, from
        // entries not written since a reset, are not read by this step's valid differences or
        // by later ones), and the norms are summed in two interleaved sets, even and odd
        // entries (a sequential sum waits on each addition)
        let (table, predicted, solved) = (&mut self.table[..n], &predicted[..n], &solved[..n]);
        // per entry also the last four errors' weighted products (e_n, e_{n-1}, e_{n-2},
        // e_{n-3} from the differences)
        let mut gram: Gram = [[0.0; 4]; 4];
        let mut difference = |i: usize, row: &mut [f64; DIFFERENCES]| -> [f64; DIFFERENCES] {
            let mut next = [0.0; DIFFERENCES];
            next[0] = predicted[i] - solved[i];
            for j in 1..DIFFERENCES {
                next[j] = next[j - 1] - row[j - 1];
            }
            *row = next;
            let w = weight(i);
            let [d0, d1, d2, d3, _] = next;
            let e = [
                d0,
                d0 - d1,
                d0 - 2.0 * d1 + d2,
                d0 - 3.0 * d1 + 3.0 * d2 - d3,
            ];
            for a in 0..4 {
                for b in a..4 {
                    gram[a][b] += w * e[a] * e[b];
                }
            }
            next.map(|d| w * d * d)
        };
        let (mut even, mut odd) = ([0.0; DIFFERENCES], [0.0; DIFFERENCES]);
        let mut pairs = table.chunks_exact_mut(2);
        for (k, pair) in pairs.by_ref().enumerate() {
            let a = difference(2 * k, &mut pair[0]);
            let b = difference(2 * k + 1, &mut pair[1]);
            for j in 0..DIFFERENCES {
                even[j] += a[j];
                odd[j] += b[j];
            }
        }
        if let [row] = pairs.into_remainder() {
            let a = difference(n - 1, row);
            for j in 0..DIFFERENCES {
                even[j] += a[j];
            }
        }
        let norms: [f64; DIFFERENCES] = std::array::from_fn(|j| even[j] + odd[j]);
        // (a non-finite norm is never the smallest: the order falls back to one that is)
        self.order = (0..valid)
            .filter(|&m| norms[m].is_finite())
            .min_by(|&a, &b| norms[a].total_cmp(&norms[b]))
            .unwrap_or(0);
        // the recurrence fitted on the three errors before the last would have predicted the
        // last with this error; if that beats the best order, the next step uses the
        // recurrence fitted on the newest three
        self.recurrence = None;
        if valid >= 4 {
            let tested = fit(&gram, 1).map(|c| misfit_sq(&gram, 0, c));
            if tested.is_some_and(|e| e.is_finite() && e < RECURRENCE_MARGIN_SQ * norms[self.order])
            {
                self.recurrence = fit(&gram, 0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A predictor whose error is a polynomial of degree d in the step number is corrected
    /// exactly from order d + 1 on (the higher differences vanish too, to rounding), and such
    /// an order is chosen once the table holds d + 2 steps.
    #[test]
    fn polynomial_errors_are_extrapolated_exactly() {
        for degree in 0..4usize {
            let error = |n: usize, i: usize| {
                let t = n as f64 * 0.1 + i as f64;
                (0..=degree).map(|p| t.powi(p as i32)).sum::<f64>()
            };
            let mut table = PredictorErrors::default();
            let solution = [0.3, -1.2, 4.0];
            for n in 0..8 {
                let predicted: Vec<f64> = (0..3).map(|i| solution[i] + error(n, i)).collect();
                if n >= degree + 2 {
                    assert!(table.order() > degree, "degree {degree}, step {n}");
                    let mut z = predicted.clone();
                    table.correct(&mut z);
                    for (a, b) in z.iter().zip(&solution) {
                        assert!(
                            (a - b).abs() < 1e-9 * error(n, 2),
                            "degree {degree}: {a} vs {b}"
                        );
                    }
                }
                table.learn(&predicted, &solution, |_| 1.0);
            }
        }
    }

    /// An error that oscillates from step to step at a frequency the step does not resolve
    /// well (0.9 rad per step: every order's extrapolation misses by about the error itself)
    /// follows a two-term recurrence, e_{n+1} = 2 cos(theta) e_n - e_{n-1}: once four steps are
    /// held the recurrence is chosen and predicts the next error to rounding.
    #[test]
    fn oscillating_errors_follow_their_recurrence() {
        let theta: f64 = 0.9;
        let error = |n: usize, i: usize| {
            let phase = n as f64 * theta + i as f64;
            (1.0 + i as f64) * phase.cos()
        };
        let mut table = PredictorErrors::default();
        let solution = [0.3, -1.2, 4.0];
        for n in 0..10 {
            let predicted: Vec<f64> = (0..3).map(|i| solution[i] + error(n, i)).collect();
            if n >= 5 {
                let [c1, c2] = table.recurrence.expect("the recurrence");
                assert!((c1 - 2.0 * theta.cos()).abs() < 1e-8 && (c2 + 1.0).abs() < 1e-8);
                let mut z = predicted.clone();
                table.correct(&mut z);
                for (a, b) in z.iter().zip(&solution) {
                    assert!((a - b).abs() < 1e-9, "step {n}: {a} vs {b}");
                }
            }
            table.learn(&predicted, &solution, |_| 1.0);
        }
        table.reset();
        assert!(table.recurrence.is_none());
    }

    /// An error that alternates in sign from step to step (a mode the step does not resolve)
    /// grows under every extrapolation: the predictor stays uncorrected.
    #[test]
    fn alternating_errors_keep_the_predictor() {
        let mut table = PredictorErrors::default();
        for n in 0..10 {
            let e = if n % 2 == 0 { 1.0 } else { -1.0 };
            table.learn(&[e, 2.0 * e], &[0.0, 0.0], |_| 1.0);
            assert_eq!(table.order(), 0, "step {n}");
        }
        table.reset();
        assert_eq!(table.order(), 0);
        let mut z = [5.0];
        table.correct(&mut z);
        assert_eq!(z, [5.0]);
    }
}

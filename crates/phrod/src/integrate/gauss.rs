//! The 2-stage Gauss-Legendre collocation method (order 4):
//! $X_i = x + \Delta t \sum_j a_{ij} f(X_j, u)$, $x^+ = x + \Delta t \sum_i b_i f(X_i, u)$ with
//! $c_{1,2} = \tfrac12 \mp \tfrac{\sqrt3}{6}$, $a = \begin{pmatrix} 1/4 & 1/4 - \sqrt3/6 \\
//! 1/4 + \sqrt3/6 & 1/4 \end{pmatrix}$, $b = (1/2, 1/2)$.
//!
//! For a quadratic Hamiltonian the collocation polynomial $p(t)$ makes
//! $\tfrac{d}{dt} H(p)$ a polynomial of degree 3, which the 2-point Gauss rule integrates
//! exactly: $H(x^+) - H(x) = \Delta t \sum_i b_i \nabla H(X_i)^T f(X_i)
//! = \Delta t \sum_i b_i (y_i^T u - \nabla H(X_i)^T R \nabla H(X_i))$, the ledger's supply and
//! dissipation from the stage values: the energy balance is exact, as for the midpoint rule.
//!
//! The stage system is solved by a simplified Newton iteration on the stage increments
//! $Z_i = X_i - x$ with the matrix $I - \Delta t\,(a \otimes J)$, $J = \partial f/\partial x$
//! at the stages' mean. The unknowns are interleaved per state (`[Z_1[k], Z_2[k]]`), so that
//! the matrix keeps the rod's block-tridiagonal structure with 2 x 12 unknowns per node and is
//! factored by the same block LU (or the pivoted banded LU) as the midpoint's. The predictor
//! continues the last step's collocation polynomial (`continued_stages`), less that
//! continuation's error extrapolated from the last steps' at the order that predicted the
//! last step best (`PredictorErrors`; decision 41); an iterate is
//! accepted when the stage residual's energy norm is within `rtol` of the state's, or when its
//! estimated error (the chord's remembered contraction times the last correction) is, with
//! `newton_fraction` > 0 (decision 40 of docs/decisions.md). The new state is
//! $x^+ = x + \sqrt3 (Z_2 - Z_1)$ ($d = b^T a^{-1}$: the same as the $b$-form at convergence,
//! and not amplifying the residual on stiff components). The inputs are held over the step,
//! as with the midpoint rule.

use super::chord::{ChordStep, ContractionMemory, SlowStepRefresh};
use super::newton_matrix::NewtonMatrix;
use super::predictor_error::PredictorErrors;
use super::step::{
    check_step, MidpointSettings, SolverStats, StepError, StepReport, ROUND_OFF_MARGIN,
};
use crate::math::lanes::{dot, lane_sums};
use crate::math::BandedMatrix;
use crate::ph::{PortHamiltonian, StepEnergy};

const SQRT3: f64 = 1.732_050_807_568_877_2;
/// The Butcher matrix.
const A: [[f64; 2]; 2] = [[0.25, 0.25 - SQRT3 / 6.0], [0.25 + SQRT3 / 6.0, 0.25]];
/// The nodes.
/// The stage times, fractions of the step.
pub const C: [f64; 2] = [0.5 - SQRT3 / 6.0, 0.5 + SQRT3 / 6.0];

/// The Lagrange basis on the nodes $0, c_1, c_2$ (fractions of a step) at `tau`:
/// $L_i(\tau) = \tau(\tau - c_j)/(c_i(c_i - c_j))$, $j \ne i$. The collocation polynomial of a
/// step is $p(\tau) = x + Z_1 L_1(\tau) + Z_2 L_2(\tau)$, and $p(1) = x^+$.
fn stage_basis(tau: f64) -> [f64; 2] {
    [
        tau * (tau - C[1]) / (C[0] * (C[0] - C[1])),
        tau * (tau - C[0]) / (C[1] * (C[1] - C[0])),
    ]
}

/// The next step's stage increments predicted from the last step's `z` (interleaved) by
/// continuing its collocation polynomial: $Z_i' = p(1 + s c_i) - p(1)$, with `s` the ratio of
/// the steps (the polynomial's error, $O(\Delta t^3)$, is the predictor's).
fn continued_stages(z: &[f64], s: f64, next: &mut Vec<f64>) {
    let end = stage_basis(1.0);
    let w = C.map(|c| {
        let l = stage_basis(1.0 + s * c);
        [l[0] - end[0], l[1] - end[1]]
    });
    next.clear();
    next.extend(
        z.chunks_exact(2)
            .flat_map(|zk| w.map(|wi| wi[0] * zk[0] + wi[1] * zk[1])),
    );
}

/// The 2-stage Gauss-Legendre integrator and what it keeps between steps.
#[derive(Debug, Default, Clone)]
pub struct GaussLegendre4 {
    settings: MidpointSettings,
    lu: Option<NewtonMatrix>,
    regime: u64,
    stats: SolverStats,
    /// The last step's stage increments (interleaved) and its dt, for the predictor.
    last: Option<(Vec<f64>, f64)>,
    /// The chord's contraction as last measured.
    contraction: ContractionMemory,
    /// When a kept Newton matrix that makes steps slow is refreshed.
    slow_refresh: SlowStepRefresh,
    /// The continued polynomial's errors on the last steps, which correct the next one.
    predictor_errors: PredictorErrors,
    /// Buffers kept between steps: the start state, a stage state, the predictor's, the
    /// uncorrected predictor.
    x0: Vec<f64>,
    stage_x: Vec<f64>,
    spare: Vec<f64>,
    continued: Vec<f64>,
    port_ranges: Option<Vec<std::ops::Range<usize>>>,
    /// The stage evaluation's buffers.
    scratch: Stages,
}

/// One evaluation of the stage residual (its buffers are reused from step to step).
#[derive(Debug, Default, Clone)]
struct Stages {
    /// `[Z_1[k], Z_2[k]]` residuals, interleaved.
    r: Vec<f64>,
    /// The stage flows.
    f: [Vec<f64>; 2],
    /// The stage outputs.
    y: [Vec<f64>; 2],
    /// The stage dissipation rates, W.
    dissipation: [f64; 2],
    /// $\sum_k Q_k (r_{1,k}^2 + r_{2,k}^2)$ and $\max_i \sum_k Q_k X_{i,k}^2$.
    r_norm_sq: f64,
    stage_norm_sq: f64,
}

impl Stages {
    /// The stage residuals $Z_i - \Delta t \sum_j a_{ij} f(x_0 + Z_j, u_j)$ of the increments
    /// `z` (interleaved), with the stage states formed in `x`.
    fn evaluate<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        x0: &[f64],
        z: &[f64],
        u: [&[f64]; 2],
        dt: f64,
        x: &mut [f64],
    ) {
        let n = x0.len();
        let q = &sys.hessian_diagonal()[..n];
        self.stage_norm_sq = 0.0;
        for i in 0..2 {
            // the stage state and its energy norm in one pass
            let stage_norm_sq = {
                let (x, x0) = (&mut x[..n], &x0[..n]);
                lane_sums(n, |k| {
                    let v = x0[k] + z[2 * k + i];
                    x[k] = v;
                    [q[k] * v * v]
                })[0]
            };
            self.stage_norm_sq = self.stage_norm_sq.max(stage_norm_sq);
            self.f[i].resize(n, 0.0);
            self.y[i].resize(u[i].len(), 0.0);
            self.dissipation[i] = sys.flow(x, u[i], &mut self.f[i], &mut self.y[i]);
        }
        self.r.resize(2 * n, 0.0);
        let ([f1, f2], r) = (&self.f, &mut self.r);
        for (k, rk) in r.chunks_exact_mut(2).enumerate() {
            for (i, ri) in rk.iter_mut().enumerate() {
                *ri = z[2 * k + i] - dt * (A[i][0] * f1[k] + A[i][1] * f2[k]);
            }
        }
        // (a separate pass: the closure of one that also summed was not inlined)
        let r = &self.r[..2 * n];
        self.r_norm_sq = lane_sums(n, |k| {
            [q[k] * (r[2 * k] * r[2 * k] + r[2 * k + 1] * r[2 * k + 1])]
        })[0];
    }
}

impl GaussLegendre4 {
    /// A solver with the given settings (tolerances, iteration limit, refresh policy).
    pub fn new(settings: MidpointSettings) -> Self {
        Self {
            settings,
            ..Default::default()
        }
    }
    /// The cost counters so far.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }
    /// Forget the factorization and the predictor.
    pub fn invalidate(&mut self) {
        self.lu = None;
        self.last = None;
        self.port_ranges = None;
        self.contraction = ContractionMemory::default();
        self.slow_refresh = SlowStepRefresh::default();
        self.predictor_errors.reset();
    }

    /// Factor $I - \Delta t (a \otimes J)$ with J at `xbar`, interleaved by state.
    fn refactor<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        xbar: &[f64],
        u: &[f64],
        dt: f64,
        time: f64,
        pivoted: bool,
    ) -> Result<(), StepError> {
        self.stats.factorizations += 1;
        self.regime = sys.jacobian_regime(xbar);
        let jac = crate::ph::state_jacobian(sys, xbar, u);
        let n = xbar.len();
        let (kl, ku) = jac.bandwidths();
        let mut m = BandedMatrix::zeros(2 * n, 2 * kl + 1, 2 * ku + 1);
        for row in 0..n {
            for col in row.saturating_sub(kl)..(row + ku + 1).min(n) {
                let v = jac.get(row, col);
                for (i, a) in A.iter().enumerate() {
                    for (j, aij) in a.iter().enumerate() {
                        let identity = if row == col && i == j { 1.0 } else { 0.0 };
                        m.set(2 * row + i, 2 * col + j, identity - dt * aij * v);
                    }
                }
            }
        }
        let q: Vec<f64> = sys
            .hessian_diagonal()
            .iter()
            .flat_map(|&v| [v, v])
            .collect();
        let lu = NewtonMatrix::factor(m, &q, dt, pivoted).map_err(|e| StepError::Singular {
            time,
            pivot: e.index / 2,
        })?;
        if lu.is_banded() {
            self.stats.banded_factorizations += 1;
        }
        self.lu = Some(lu);
        Ok(())
    }

    /// Advance `x` by one step of length `dt` from time `time` with the inputs `u` held over
    /// the step. On error `x` is left unchanged.
    pub fn step<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        time: f64,
        x: &mut [f64],
        u: &[f64],
        dt: f64,
    ) -> Result<StepReport, StepError> {
        self.step_with_stage_inputs(sys, time, x, u, [u, u], dt)
    }

    /// [`Self::step`] with the inputs at the stage times `time + C_i dt` (`stage_u`, each as
    /// long as `u`; order 4
    /// in a time-varying input): the stages' flows and the supply use them, the Newton matrix
    /// `u`. The supply is $\Delta t \sum_i b_i\, y_i \cdot u_i$.
    pub fn step_with_stage_inputs<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        time: f64,
        x: &mut [f64],
        u: &[f64],
        stage_u: [&[f64]; 2],
        dt: f64,
    ) -> Result<StepReport, StepError> {
        check_step(time, x, &[u, stage_u[0], stage_u[1]], dt)?;
        let n = x.len();
        let mut x0 = std::mem::take(&mut self.x0);
        x0.clear();
        x0.extend_from_slice(x);
        let norm0_sq = sys.energy_norm_sq(&x0);
        let (mut z, continued) = self.predict(n, dt);
        let mut stage_x = std::mem::take(&mut self.stage_x);
        stage_x.resize(n, 0.0);
        let test = StageTest {
            x0: &x0,
            q: &sys.hessian_diagonal()[..n],
            stage_u,
            dt,
            norm0_sq,
            scale0: norm0_sq.sqrt(),
            settings: self.settings,
        };
        let mut st = std::mem::take(&mut self.scratch);
        let it = self.iterate(sys, time, u, &mut z, &mut st, &mut stage_x, &test)?;
        self.stats.steps += 1;
        // (a step accepted at the round-off floor keeps its state as it is)
        let accepted = it.accepted.unwrap_or_else(|| {
            let (_, after, dissipated) = test.balance(&st, &z);
            Accepted {
                rescale: 1.0,
                after,
                dissipated,
            }
        });
        let mut after = accepted.after;
        if accepted.rescale != 1.0 {
            self.stats.energy_corrections += 1;
            after *= accepted.rescale * accepted.rescale;
        }
        for (k, xk) in x.iter_mut().enumerate() {
            *xk = accepted.rescale * (x0[k] + SQRT3 * (z[2 * k + 1] - z[2 * k]));
        }
        let ranges = self
            .port_ranges
            .get_or_insert_with(|| sys.ports().into_iter().map(|p| p.range).collect());
        let y_mean: Vec<f64> = st.y[0]
            .iter()
            .zip(&st.y[1])
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        let supplied = ranges
            .iter()
            .map(|r| {
                0.5 * dt
                    * (0..2)
                        .map(|s| dot(&st.y[s][r.clone()], &stage_u[s][r.clone()]))
                        .sum::<f64>()
            })
            .collect();
        if !continued.is_empty() {
            self.predictor_errors
                .learn(&continued, &z, |i| test.q[i / 2]);
        }
        self.continued = continued;
        if let Some((old, _)) = self.last.replace((z, dt)) {
            self.spare = old;
        }
        self.x0 = x0;
        self.stage_x = stage_x;
        self.scratch = st;
        Ok(StepReport {
            iterations: it.iterations,
            refreshed_jacobian: it.refreshed,
            residual: it.res,
            energy: StepEnergy {
                before: 0.5 * norm0_sq,
                after,
                dissipated: accepted.dissipated,
                supplied,
            },
            outputs_mid: y_mean,
        })
    }

    /// The predictor: the last step's collocation polynomial continued over this step, less
    /// its error extrapolated from the last steps' (at this dt); with the uncorrected
    /// continuation (empty at a first step).
    fn predict(&mut self, n: usize, dt: f64) -> (Vec<f64>, Vec<f64>) {
        let mut continued = std::mem::take(&mut self.continued);
        continued.clear();
        let z = match &self.last {
            Some((z, h)) if z.len() == 2 * n => {
                let mut next = std::mem::take(&mut self.spare);
                continued_stages(z, dt / h, &mut next);
                if *h != dt {
                    self.predictor_errors.reset();
                }
                continued.extend_from_slice(&next);
                self.predictor_errors.correct(&mut next);
                next
            }
            _ => {
                self.predictor_errors.reset();
                vec![0.0; 2 * n]
            }
        };
        (z, continued)
    }

    /// The simplified Newton iteration on the stage increments `z` from the predictor until
    /// `test` accepts them (or the residual is at its round-off floor); the matrix refreshed
    /// when it is stale or slow.
    #[allow(clippy::too_many_arguments)]
    fn iterate<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        time: f64,
        u: &[f64],
        z: &mut [f64],
        st: &mut Stages,
        stage_x: &mut [f64],
        test: &StageTest,
    ) -> Result<StageIterate, StepError> {
        let (n, q, dt, settings) = (test.x0.len(), test.q, test.dt, test.settings);
        self.stats.residual_evaluations += 2;
        st.evaluate(sys, test.x0, z, test.stage_u, dt, stage_x);
        let (mut res, mut tol, mut accepted) = test.check(st, z);
        if self.lu.as_ref().is_some_and(|lu| lu.dt() != dt) {
            self.contraction = ContractionMemory::default();
        }
        let missing = self.lu.as_ref().is_none_or(|lu| lu.dt() != dt);
        let mut refreshed = false;
        if missing || accepted.is_none() {
            // no matrix for this dt, the system's piecewise Jacobian changed its piece, or the
            // kept matrix converges but slowly (then its contraction is measured afresh)
            let bar = test.xbar(z);
            let stale = missing || sys.jacobian_regime(&bar) != self.regime;
            let slow = !stale && self.slow_refresh.due();
            if slow {
                self.contraction = ContractionMemory::default();
            }
            if stale || slow {
                self.refactor(sys, &bar, u, dt, time, false)?;
                refreshed = true;
            }
        }
        let mut fresh = refreshed;
        // the error test: the iterate's error, estimated as the next correction from the
        // chord's contraction, within the residual's tolerance (the stiff components'
        // residual overstates their error by about omega dt)
        let estimate = settings.newton_fraction > 0.0;
        let memory = self.contraction;
        let mut chord = ChordStep::new(res);
        let mut refreshed_in_loop = false;
        let mut accepted_at = 0;
        while accepted.is_none() {
            if chord.corrections() >= settings.max_iterations || !res.is_finite() {
                return Err(StepError::NoConvergence {
                    time,
                    iterations: chord.corrections(),
                    residual: res,
                    tolerance: tol,
                });
            }
            let lu = self.lu.as_ref().expect("factorization present");
            // the correction -M^-1 r in r's storage (the next evaluation overwrites it)
            lu.solve_in_place(&mut st.r);
            let correction = {
                let (z, d) = (&mut z[..2 * n], &st.r[..2 * n]);
                lane_sums(n, |k| {
                    z[2 * k] -= d[2 * k];
                    z[2 * k + 1] -= d[2 * k + 1];
                    [q[k] * (d[2 * k] * d[2 * k] + d[2 * k + 1] * d[2 * k + 1])]
                })[0]
                    .sqrt()
            };
            self.stats.newton_iterations += 1;
            let previous = res;
            self.stats.residual_evaluations += 2;
            st.evaluate(sys, test.x0, z, test.stage_u, dt, stage_x);
            (res, tol, accepted) = test.check(st, z);
            chord.corrected(correction, res);
            let slow = res.is_nan() || res > settings.stage_refresh_contraction * previous;
            // (a remembered contraction is trusted only while the residual falls as a kept
            // Jacobian's should; from the third correction on the estimate is this step's own
            // measured contraction, which holds where the residual, inflated by omega dt on the
            // stiff components, falls slowly: a refresh there would not buy a correction)
            let measured = chord.corrections() >= 3 && res.is_finite();
            if accepted.is_none()
                && estimate
                && (!slow || measured)
                && !refreshed_in_loop
                && chord.estimated_error(&memory).is_some_and(|e| e <= tol)
            {
                accepted = test.settle(st, z, tol);
                if accepted.is_some() {
                    accepted_at = chord.corrections();
                }
            }
            if accepted.is_none() && slow {
                if fresh && res > 0.5 * previous && res <= ROUND_OFF_MARGIN * tol {
                    // at the round-off floor of the stage residual
                    self.stats.round_off_accepts += 1;
                    break;
                }
                let pivoted = fresh || self.lu.as_ref().is_some_and(|lu| lu.is_banded());
                self.refactor(sys, &test.xbar(z), u, dt, time, pivoted)?;
                refreshed = true;
                refreshed_in_loop = true;
                fresh = true;
            } else {
                fresh = false;
            }
        }
        self.contraction
            .learn(&chord, refreshed_in_loop, accepted_at);
        let iterations = chord.corrections();
        self.slow_refresh
            .record(iterations, refreshed_in_loop, estimate);
        if accepted_at > 0 {
            self.stats.estimate_accepts += 1;
        }
        Ok(StageIterate {
            res,
            accepted,
            iterations,
            refreshed,
        })
    }
}

/// A step's acceptance test on its stages: the start `x0`, the energy weights `q`, the stage
/// inputs, and the settings' tolerances.
struct StageTest<'a> {
    x0: &'a [f64],
    q: &'a [f64],
    stage_u: [&'a [f64]; 2],
    dt: f64,
    /// $\sum_k Q_k x_{0,k}^2$ and its square root, the start's energy norm.
    norm0_sq: f64,
    scale0: f64,
    settings: MidpointSettings,
}

/// An accepted step: the scaling of the new state that closes the energy balance, the
/// unscaled $H(x^+)$ and the dissipated energy.
#[derive(Debug, Clone, Copy)]
struct Accepted {
    rescale: f64,
    after: f64,
    dissipated: f64,
}

/// Where a step's iteration stopped: the residual norm, the acceptance (none at the round-off
/// floor), the corrections and whether the matrix was refreshed.
struct StageIterate {
    res: f64,
    accepted: Option<Accepted>,
    iterations: usize,
    refreshed: bool,
}

impl StageTest<'_> {
    /// The step's energy-balance error with the current stages, with $H(x^+)$ and the
    /// dissipated energy (the new state $x_0 + \sqrt3 (Z_2 - Z_1)$ is formed entry by entry,
    /// not stored).
    fn balance(&self, st: &Stages, z: &[f64]) -> (f64, f64, f64) {
        let (n, x0, q, dt) = (self.x0.len(), self.x0, self.q, self.dt);
        let after = 0.5
            * lane_sums(n, |k| {
                let x1 = x0[k] + SQRT3 * (z[2 * k + 1] - z[2 * k]);
                [q[k] * x1 * x1]
            })[0];
        let supplied: f64 = (0..2)
            .map(|i| 0.5 * dt * dot(&st.y[i], self.stage_u[i]))
            .sum();
        let dissipated = 0.5 * dt * (st.dissipation[0] + st.dissipation[1]);
        let error = after - 0.5 * self.norm0_sq + dissipated - supplied;
        (error, after, dissipated)
    }

    /// The step accepted if the balance is within its tolerance or closed by
    /// $x^+ \leftarrow s\,x^+$ with $s^2 H(x^+) = H(x) + \text{supply} - \text{dissipation}$
    /// (the ledger kept at the stages; H is quadratic), when that moves $x^+$ by no more than
    /// the residual's tolerance `tol`.
    fn settle(&self, st: &Stages, z: &[f64], tol: f64) -> Option<Accepted> {
        let s = self.scale0.max(st.stage_norm_sq.sqrt());
        let energy_tol = 0.5 * self.settings.energy_rtol * s * s + self.settings.atol * s;
        let (error, after, dissipated) = self.balance(st, z);
        if error.abs() <= energy_tol {
            return Some(Accepted {
                rescale: 1.0,
                after,
                dissipated,
            });
        }
        let scale = ((after - error) / after).sqrt();
        let accepted = scale.is_finite() && (scale - 1.0).abs() * (2.0 * after).sqrt() <= tol;
        accepted.then_some(Accepted {
            rescale: scale,
            after,
            dissipated,
        })
    }

    /// (residual energy norm, its tolerance, the acceptance if the residual is within it)
    fn check(&self, st: &Stages, z: &[f64]) -> (f64, f64, Option<Accepted>) {
        let s = self.scale0.max(st.stage_norm_sq.sqrt());
        let res = st.r_norm_sq.sqrt();
        let tol = self.settings.rtol * s + self.settings.atol;
        if res > tol {
            return (res, tol, None);
        }
        (res, tol, self.settle(st, z, tol))
    }

    /// The stages' mean $x_0 + (Z_1 + Z_2)/2$, where the Newton matrix is formed.
    fn xbar(&self, z: &[f64]) -> Vec<f64> {
        (0..self.x0.len())
            .map(|k| self.x0[k] + 0.5 * (z[2 * k] + z[2 * k + 1]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::gauss4_omega;
    use super::*;

    #[test]
    fn butcher_tableau_is_gauss_legendre() {
        // the order conditions up to 4 with b = (1/2, 1/2): sum b c = 1/2, b c^2 = 1/3,
        // b c^3 = 1/4, b a c = 1/6
        let b = [0.5, 0.5];
        let bc: f64 = (0..2).map(|i| b[i] * C[i]).sum();
        let bc2: f64 = (0..2).map(|i| b[i] * C[i] * C[i]).sum();
        let bc3: f64 = (0..2).map(|i| b[i] * C[i].powi(3)).sum();
        let bac: f64 = (0..2)
            .map(|i| b[i] * (A[i][0] * C[0] + A[i][1] * C[1]))
            .sum();
        for (v, e) in [(bc, 0.5), (bc2, 1.0 / 3.0), (bc3, 0.25), (bac, 1.0 / 6.0)] {
            assert!((v - e).abs() < 1e-15, "{v} {e}");
        }
        // row sums are the nodes, and d = b^T a^-1 = (-sqrt 3, sqrt 3)
        for i in 0..2 {
            assert!((A[i][0] + A[i][1] - C[i]).abs() < 1e-15);
        }
        let det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
        let d = [
            0.5 * (A[1][1] - A[1][0]) / det,
            0.5 * (A[0][0] - A[0][1]) / det,
        ];
        assert!((d[0] + SQRT3).abs() < 1e-14 && (d[1] - SQRT3).abs() < 1e-14);
    }

    #[test]
    fn discrete_frequency_is_fourth_order() {
        let omega = 2.0 * std::f64::consts::PI * 100.0;
        for dt in [1e-4, 5e-5] {
            let theta: f64 = omega * dt;
            let bias = gauss4_omega(omega, dt) / omega - 1.0;
            assert!((bias + theta.powi(4) / 720.0).abs() < 0.05 * theta.powi(4) / 720.0);
        }
    }
}

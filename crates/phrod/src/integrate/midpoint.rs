//! Implicit midpoint: $x^+ = x + \Delta t\, f(x_m, u_m)$, $x_m = (x + x^+)/2$.
//!
//! Newton solves for $x_m$: $F(x_m) = x_m - x - \tfrac{\Delta t}{2} f(x_m, u_m) = 0$ with the
//! Jacobian $I - \tfrac{\Delta t}{2}\,\partial f/\partial x$, computed exactly by coloured
//! dual-number evaluation and factored in the energy scaling ([`super::newton_matrix`]). The
//! factorization is kept across
//! iterations and steps while the iteration contracts fast (a chord method), and refreshed
//! when it does not. A step has converged when the energy norm $\|r\|_E^2 = \sum_i Q_i r_i^2$ of
//! the residual is below `rtol` of the state's, or when the estimated error of the iterate,
//! $\hat\theta\,\|\delta_k\|_E$ (the chord's contraction times the last correction), is below
//! `newton_fraction` of the first correction $\|\delta_1\|_E$, the predictor's error (about
//! 12 local truncation errors of the step, so Newton's error stays a small fraction of the
//! method's own). The step's energy-balance error is exactly
//! $H^+ - H - \Delta t(-D + y^T u) = 2\,\nabla H(x_m)^T r$ (for a quadratic $H$ the midpoint
//! gradient is a discrete gradient); when it exceeds `energy_rtol`, the new state is scaled,
//! $x^+ \leftarrow s\,x^+$ with $s^2 H(x^+) = H(x) + \Delta t(y^T u - D)$ (the ledger kept at
//! $x_m$), if that moves it by no more than Newton's tolerance; otherwise the midpoint is
//! scaled, $x_m \leftarrow t\,x_m$ with $t = 1 - 2\nabla H(x_m)^T r / (2\|x_m\|_E^2 + \Delta t\,D)$,
//! and the residual evaluated again (exact for constant $R$ and $G$, a move of at most $\|r\|_E$).

use super::chord::{ChordStep, ContractionMemory, SlowStepRefresh};
use super::newton_matrix::{newton_matrix, NewtonMatrix};
use super::step::{
    check_step, MidpointSettings, SolverStats, StepError, StepReport, ROUND_OFF_MARGIN,
};
use crate::math::lanes::{dot, lane_sums};
use crate::ph::{PortHamiltonian, StepEnergy};

/// Energy scalings tried per step.
const ENERGY_CORRECTIONS: usize = 3;

/// The implicit-midpoint integrator. It does not own the state; it keeps what it learns of one
/// system (factorization, ports) until [`ImplicitMidpoint::invalidate`].
///
/// ```
/// use phrod::integrate::ImplicitMidpoint;
/// use phrod::ph::PortHamiltonian;
/// use phrod::rod::{RodBuilder, RodGrid};
/// let rod = RodBuilder::paper_fiber()
///     .build().unwrap();
/// let grid = RodGrid::new(rod, 10).unwrap();
/// let mut x = grid.rest_state();
/// x[grid.index(3, phrod::rod::grid::X2)] = 1e-6; // a small momentum kick
/// let u = grid.zero_input();
/// let mut solver = ImplicitMidpoint::default();
/// let h0 = grid.energy(&x);
/// for i in 0..100 {
///     solver.step(&grid, i as f64 * 1e-4, &mut x, &u, 1e-4).unwrap();
/// }
/// assert!((grid.energy(&x) - h0).abs() < 1e-10 * h0); // undamped: energy conserved
/// ```
#[derive(Debug, Default, Clone)]
pub struct ImplicitMidpoint {
    settings: MidpointSettings,
    lu: Option<NewtonMatrix>,
    stats: SolverStats,
    /// The increment x+ - x of the last step and its dt, for the predictor.
    last_increment: Option<(Vec<f64>, f64)>,
    /// The increment of the step before it, with its dt.
    previous_increment: Option<(Vec<f64>, f64)>,
    /// The system's Jacobian regime where the factorization was formed
    /// ([`PortHamiltonian::jacobian_regime`]).
    regime: u64,
    /// Relative residual level at which Newton stagnated (round-off floor), 0 until seen.
    floor_ratio: f64,
    /// The chord's contraction as last measured.
    contraction: ContractionMemory,
    /// When a kept Jacobian that makes steps slow is refreshed.
    slow_refresh: SlowStepRefresh,
    /// The input ranges of the system's ports (asked once, not at every step).
    port_ranges: Option<Vec<std::ops::Range<usize>>>,
    /// Scratch vectors: midpoint, residual (and correction).
    xm: Vec<f64>,
    r: Vec<f64>,
}

impl ImplicitMidpoint {
    /// A solver with the given settings.
    pub fn new(settings: MidpointSettings) -> Self {
        Self {
            settings,
            lu: None,
            stats: SolverStats::default(),
            last_increment: None,
            previous_increment: None,
            regime: 0,
            floor_ratio: 0.0,
            contraction: ContractionMemory::default(),
            slow_refresh: SlowStepRefresh::default(),
            port_ranges: None,
            xm: Vec::new(),
            r: Vec::new(),
        }
    }
    /// The cost counters so far.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }
    /// The settings.
    pub fn settings(&self) -> MidpointSettings {
        self.settings
    }
    /// Forget what the solver keeps of the system (the factorization, the predictor, the
    /// ports): after a change of the system's parameters, or to integrate another system.
    pub fn invalidate(&mut self) {
        self.lu = None;
        self.port_ranges = None;
        self.last_increment = None;
        self.previous_increment = None;
        self.floor_ratio = 0.0;
        self.contraction = ContractionMemory::default();
        self.slow_refresh = SlowStepRefresh::default();
    }

    fn refactor<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        xm: &[f64],
        u: &[f64],
        dt: f64,
        time: f64,
        pivoted: bool,
    ) -> Result<(), StepError> {
        self.stats.factorizations += 1;
        self.regime = sys.jacobian_regime(xm);
        let m = newton_matrix(sys, xm, u, dt);
        let lu = NewtonMatrix::factor(m, sys.hessian_diagonal(), dt, pivoted).map_err(|e| {
            StepError::Singular {
                time,
                pivot: e.index,
            }
        })?;
        if lu.is_banded() {
            self.stats.banded_factorizations += 1;
        }
        self.lu = Some(lu);
        Ok(())
    }

    /// Advance `x` by one step of length `dt` from time `time` with the inputs `u` held over
    /// the step (their midpoint value). On error `x` is left unchanged.
    pub fn step<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        time: f64,
        x: &mut [f64],
        u: &[f64],
        dt: f64,
    ) -> Result<StepReport, StepError> {
        check_step(time, &[], &[u], dt)?;
        let n = x.len();
        let Some(Prediction {
            mut xm,
            norm0_sq,
            extrapolated,
        }) = self.predict(sys, x, dt)
        else {
            return Err(StepError::NotFinite { time });
        };
        let mut r = std::mem::take(&mut self.r);
        r.resize(n, 0.0);
        let mut y = vec![0.0; u.len()];
        if self.lu.as_ref().is_some_and(|lu| lu.dt() != dt) {
            self.floor_ratio = 0.0;
            self.contraction = ContractionMemory::default();
        }
        let tolerance = Tolerance {
            scale0: norm0_sq.sqrt(),
            rtol: self.settings.rtol,
            atol: self.settings.atol,
            floor_ratio: self.floor_ratio,
        };
        // the Newton error test: corrections' energy norms and the contractions measured
        let newton_fraction = if extrapolated {
            self.settings.newton_fraction
        } else {
            0.0
        };
        let mut buffers = Buffers {
            xm: &mut xm,
            r: &mut r,
            y: &mut y,
        };
        let mut it = self.iterate(
            sys,
            time,
            x,
            u,
            dt,
            &mut buffers,
            tolerance,
            newton_fraction,
        )?;
        let rescale = self.close_balance(
            sys,
            x,
            u,
            dt,
            &mut buffers,
            &mut it,
            tolerance,
            norm0_sq,
            newton_fraction,
        );
        let report = self.finish(sys, x, &xm, u, dt, y, &it, rescale, tolerance.scale0);
        self.xm = xm;
        self.r = r;
        Ok(report)
    }

    /// The predictor $x_m$ (half the last increment, scaled to this dt: first order in dt;
    /// or, after two steps at this dt, the next increment extrapolated linearly,
    /// $2 d_1 - d_2$: second order, the predictor error $O(\Delta t^3)$) and the start's
    /// energy norm, in one pass; `None` if the start is not finite.
    fn predict<S: PortHamiltonian>(&mut self, sys: &S, x: &[f64], dt: f64) -> Option<Prediction> {
        let n = x.len();
        let q = &sys.hessian_diagonal()[..n];
        let mut xm = std::mem::take(&mut self.xm);
        xm.resize(n, 0.0);
        // whether the predictor extrapolates two steps (its error then is a multiple of the
        // local truncation error, and the Newton error test may use it)
        let mut extrapolated = false;
        let [norm0_sq, finite] = {
            let (x, xm) = (&x[..n], &mut xm[..n]);
            match (&self.last_increment, &self.previous_increment) {
                (Some((inc, h)), Some((prev, h2)))
                    if inc.len() == n && prev.len() == n && *h == dt && *h2 == dt =>
                {
                    extrapolated = true;
                    let (d1, d2) = (&inc[..n], &prev[..n]);
                    lane_sums(n, |i| {
                        xm[i] = x[i] + d1[i] - 0.5 * d2[i];
                        [q[i] * x[i] * x[i], 0.0 * x[i]]
                    })
                }
                (Some((inc, h)), _) if inc.len() == n => {
                    let (c, d1) = (0.5 * dt / h, &inc[..n]);
                    lane_sums(n, |i| {
                        xm[i] = x[i] + c * d1[i];
                        [q[i] * x[i] * x[i], 0.0 * x[i]]
                    })
                }
                _ => lane_sums(n, |i| {
                    xm[i] = x[i];
                    [q[i] * x[i] * x[i], 0.0 * x[i]]
                }),
            }
        };
        // (0 x_i sums to 0 for finite entries, NaN otherwise)
        if finite != 0.0 {
            self.xm = xm;
            return None;
        }
        Some(Prediction {
            xm,
            norm0_sq,
            extrapolated,
        })
    }

    /// One residual evaluation at `buffers.xm`, counted.
    fn residual<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        x: &[f64],
        u: &[f64],
        dt: f64,
        buffers: &mut Buffers,
    ) -> ResidualSums {
        self.stats.residual_evaluations += 1;
        midpoint_residual(sys, x, buffers.xm, u, dt, buffers.r, buffers.y)
    }

    /// The chord-Newton iteration from the predicted midpoint until the residual test, the
    /// error estimate or the round-off floor accepts it; the factorization refreshed when it
    /// is stale or slow.
    #[allow(clippy::too_many_arguments)]
    fn iterate<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        time: f64,
        x: &[f64],
        u: &[f64],
        dt: f64,
        buffers: &mut Buffers,
        tolerance: Tolerance,
        newton_fraction: f64,
    ) -> Result<Iterate, StepError> {
        let n = x.len();
        let q = &sys.hessian_diagonal()[..n];
        let settings = self.settings;
        let mut sums = self.residual(sys, x, u, dt, buffers);
        let (mut res, mut tol, mut converged) = tolerance.check(&sums);
        // no matrix for this dt, the system's piecewise Jacobian changed its piece, or the kept
        // matrix converges but slowly (then its contraction is measured afresh)
        let stale = self.lu.as_ref().is_none_or(|lu| lu.dt() != dt)
            || (!converged && sys.jacobian_regime(buffers.xm) != self.regime);
        let slow = !stale && !converged && self.slow_refresh.due();
        if slow {
            self.contraction = ContractionMemory::default();
        }
        let mut refreshed = false;
        if stale || slow {
            self.refactor(sys, buffers.xm, u, dt, time, false)?;
            refreshed = true;
        }
        let mut fresh_jacobian = refreshed;
        let memory = self.contraction;
        let mut chord = ChordStep::new(res);
        let mut refreshed_in_loop = false;
        let mut accepted_at = 0;
        while !converged {
            if chord.corrections() >= settings.max_iterations || !res.is_finite() {
                return Err(StepError::NoConvergence {
                    time,
                    iterations: chord.corrections(),
                    residual: res,
                    tolerance: tol,
                });
            }
            let lu = self.lu.as_ref().expect("factorization present");
            // the correction -M^-1 r, solved in r's storage (the next residual overwrites it),
            // applied and measured in one pass
            lu.solve_in_place(buffers.r);
            let correction = {
                let (xm, r) = (&mut buffers.xm[..n], &buffers.r[..n]);
                lane_sums(n, |i| {
                    xm[i] -= r[i];
                    [q[i] * r[i] * r[i]]
                })[0]
                    .sqrt()
            };
            self.stats.newton_iterations += 1;
            let previous = res;
            sums = self.residual(sys, x, u, dt, buffers);
            (res, tol, converged) = tolerance.check(&sums);
            chord.corrected(correction, res);
            let slow =
                res.is_nan() || res > settings.kept_contraction(chord.corrections()) * previous;
            // (only while the residual falls as a kept Jacobian's should)
            if !converged && !slow && newton_fraction > 0.0 && !refreshed_in_loop {
                // the iterate's error: the next correction, estimated by the contraction
                if chord
                    .estimated_error(&memory)
                    .is_some_and(|e| e <= newton_fraction * chord.first_correction())
                {
                    converged = true;
                    accepted_at = chord.corrections();
                }
            }
            if !converged && slow {
                if fresh_jacobian && res > 0.5 * previous && res <= ROUND_OFF_MARGIN * tol {
                    // Newton with a fresh Jacobian no longer makes progress, within a small
                    // factor of the tolerance: the residual is at its round-off floor (stiff
                    // systems at large dt/h amplify the rounding of f)
                    self.stats.round_off_accepts += 1;
                    // remember the floor so that later steps stop there without a refresh
                    let scale = tolerance.scale0.max(sums.xm_norm_sq.sqrt());
                    self.floor_ratio = self.floor_ratio.max(2.0 * res / scale);
                    break;
                }
                // a Jacobian refreshed at every slow iteration is Newton's method proper; if a
                // fresh block factorization was slow, its accuracy is suspect: pivot
                let pivoted = fresh_jacobian || self.lu.as_ref().is_some_and(|lu| lu.is_banded());
                self.refactor(sys, buffers.xm, u, dt, time, pivoted)?;
                refreshed = true;
                refreshed_in_loop = true;
                fresh_jacobian = true;
            } else {
                fresh_jacobian = false;
            }
        }
        // what this step measured of the contraction, and the uses of what it relied on
        self.contraction
            .learn(&chord, refreshed_in_loop, accepted_at);
        self.slow_refresh.record(
            chord.corrections(),
            refreshed_in_loop,
            newton_fraction > 0.0,
        );
        if accepted_at > 0 {
            self.stats.estimate_accepts += 1;
        }
        Ok(Iterate {
            sums,
            res,
            tol,
            chord,
            refreshed,
        })
    }

    /// The energy balance: the step's error is exactly $E = 2 \nabla H(x_m)^T r$. The scaling
    /// of the new state that closes it (1 if it holds), or the midpoint scaled in place.
    #[allow(clippy::too_many_arguments)]
    fn close_balance<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        x: &[f64],
        u: &[f64],
        dt: f64,
        buffers: &mut Buffers,
        it: &mut Iterate,
        tolerance: Tolerance,
        norm0_sq: f64,
        newton_fraction: f64,
    ) -> f64 {
        let n = x.len();
        let q = &sys.hessian_diagonal()[..n];
        let settings = self.settings;
        let energy_tol = {
            let s = tolerance.scale0.max(it.sums.xm_norm_sq.sqrt());
            (0.5 * settings.energy_rtol).max(2.0 * tolerance.floor_ratio) * s * s
                + settings.atol * s
        };
        let error = 2.0 * it.sums.xm_dot_r;
        // first remedy, free: scale the new state, x+ <- s x+ with s^2 H(x+) = H(x) + dt (y . u
        // - D), the ledger kept at x_m (H is quadratic); taken when the shift |s - 1| |x+|,
        // about |E| / |x+|, stays within the tolerance Newton was held to
        if error.abs() <= energy_tol {
            return 1.0;
        }
        let after_sq = it.sums.new_state_norm_sq(norm0_sq).unwrap_or_else(|| {
            let xm = &buffers.xm[..n];
            lane_sums(n, |i| {
                let v = 2.0 * xm[i] - x[i];
                [q[i] * v * v]
            })[0]
        });
        let power = dot(buffers.y, u) - it.sums.dissipation;
        let target = 0.5 * norm0_sq + dt * power;
        let s = (target / (0.5 * after_sq)).sqrt();
        let limit = it.tol.max(newton_fraction * it.chord.first_correction());
        self.stats.energy_corrections += 1;
        if s.is_finite() && (s - 1.0).abs() * after_sq.sqrt() <= limit {
            return s;
        }
        // second remedy: scale x_m, which moves it by at most |r| (exact for constant R and G,
        // else to second order: repeated), one evaluation each
        for _ in 0..ENERGY_CORRECTIONS {
            let error = 2.0 * it.sums.xm_dot_r;
            let denominator = 2.0 * it.sums.xm_norm_sq + dt * it.sums.dissipation;
            if error.abs() <= energy_tol || denominator.is_nan() || denominator <= 0.0 {
                break;
            }
            let t = 1.0 - error / denominator;
            buffers.xm.iter_mut().for_each(|a| *a *= t);
            it.sums = self.residual(sys, x, u, dt, buffers);
            (it.res, _, _) = tolerance.check(&it.sums);
        }
        1.0
    }

    /// $x^+ = s\,(2 x_m - x)$ into `x`, its increment kept for the predictor, and the step's
    /// report.
    #[allow(clippy::too_many_arguments)]
    fn finish<S: PortHamiltonian>(
        &mut self,
        sys: &S,
        x: &mut [f64],
        xm: &[f64],
        u: &[f64],
        dt: f64,
        y: Vec<f64>,
        it: &Iterate,
        rescale: f64,
        scale0: f64,
    ) -> StepReport {
        let n = x.len();
        let q = &sys.hessian_diagonal()[..n];
        self.stats.steps += 1;
        let before = 0.5 * scale0 * scale0;
        // the last increment becomes the previous one; the previous one's storage is reused
        let mut increment = match self.previous_increment.take() {
            Some((v, _)) if v.len() == n => v,
            _ => vec![0.0; n],
        };
        self.previous_increment = self.last_increment.take();
        // x+ = s (2 x_m - x), its increment and its energy in one pass
        let after = {
            let (x, inc, xm) = (&mut x[..n], &mut increment[..n], &xm[..n]);
            0.5 * lane_sums(n, |i| {
                let start = x[i];
                let v = rescale * (2.0 * xm[i] - start);
                x[i] = v;
                inc[i] = v - start;
                [q[i] * v * v]
            })[0]
        };
        self.last_increment = Some((increment, dt));
        let ranges = self
            .port_ranges
            .get_or_insert_with(|| sys.ports().into_iter().map(|p| p.range).collect());
        let supplied = ranges
            .iter()
            .map(|r| dt * dot(&y[r.clone()], &u[r.clone()]))
            .collect();
        StepReport {
            iterations: it.chord.corrections(),
            refreshed_jacobian: it.refreshed,
            residual: it.res,
            energy: StepEnergy {
                before,
                after,
                dissipated: dt * it.sums.dissipation,
                supplied,
            },
            outputs_mid: y,
        }
    }
}

/// What the predictor gives a step: the first midpoint, the start's energy norm squared and
/// whether it extrapolated two steps.
struct Prediction {
    xm: Vec<f64>,
    norm0_sq: f64,
    extrapolated: bool,
}

/// The midpoint, the residual and the outputs a step works in.
struct Buffers<'a> {
    xm: &'a mut Vec<f64>,
    r: &'a mut Vec<f64>,
    y: &'a mut Vec<f64>,
}

/// A step's residual test: the energy norm of the residual within `rtol` (or the remembered
/// round-off floor, `floor_ratio`) of the state's, plus `atol`.
#[derive(Debug, Clone, Copy)]
struct Tolerance {
    /// The start's energy norm.
    scale0: f64,
    rtol: f64,
    atol: f64,
    floor_ratio: f64,
}

impl Tolerance {
    /// (residual energy norm, its tolerance, whether it holds)
    fn check(&self, sums: &ResidualSums) -> (f64, f64, bool) {
        let s = self.scale0.max(sums.xm_norm_sq.sqrt());
        let res = sums.r_norm_sq.sqrt();
        let tol = self.rtol.max(self.floor_ratio) * s + self.atol;
        (res, tol, res <= tol)
    }
}

/// Where a step's Newton iteration stopped: the last residual's sums, its norm and
/// tolerance, the chord's record, and whether the factorization was refreshed.
struct Iterate {
    sums: ResidualSums,
    res: f64,
    tol: f64,
    chord: ChordStep,
    refreshed: bool,
}

/// What one residual evaluation returns besides the residual: the dissipated power at $x_m$
/// and the energy products that the convergence test needs.
struct ResidualSums {
    dissipation: f64,
    /// $\sum_i Q_i x_{m,i}^2$.
    xm_norm_sq: f64,
    /// $\sum_i Q_i r_i^2$.
    r_norm_sq: f64,
    /// $\nabla H(x_m)^T r = \sum_i Q_i x_{m,i} r_i$.
    xm_dot_r: f64,
    /// $\sum_i Q_i x_{m,i} x_{0,i}$ (with the other two norms, the energy of the new state
    /// $2 x_m - x_0$ without a pass of its own).
    xm_dot_x0: f64,
}

impl ResidualSums {
    /// $\sum_i Q_i (2 x_{m,i} - x_{0,i})^2$ from the sums and $\sum_i Q_i x_{0,i}^2$
    /// (`x0_norm_sq`): $4 \|x_m\|^2 - 4 \langle x_m, x_0 \rangle + \|x_0\|^2$, whose terms are
    /// each at most about four times the result for a step that moves the state by less than
    /// its size, so the rounding stays near 1e-15 of it; `None` where the result is below a
    /// thousandth of the terms (a new state near zero: the cancellation would cost digits).
    fn new_state_norm_sq(&self, x0_norm_sq: f64) -> Option<f64> {
        let result = 4.0 * (self.xm_norm_sq - self.xm_dot_x0) + x0_norm_sq;
        (result > 1e-3 * (4.0 * self.xm_norm_sq + x0_norm_sq)).then_some(result)
    }
}

/// $r = x_m - x_0 - \tfrac{\Delta t}{2} f(x_m, u)$ into `r`, the outputs into `y`.
fn midpoint_residual<S: PortHamiltonian>(
    sys: &S,
    x0: &[f64],
    xm: &[f64],
    u: &[f64],
    dt: f64,
    r: &mut [f64],
    y: &mut [f64],
) -> ResidualSums {
    let dissipation = sys.flow(xm, u, r, y);
    let n = r.len();
    let (q, x0, xm, r) = (
        &sys.hessian_diagonal()[..n],
        &x0[..n],
        &xm[..n],
        &mut r[..n],
    );
    // (two passes: one that also summed would hold too many registers to vectorize)
    for ((ri, a), b) in r.iter_mut().zip(xm).zip(x0) {
        *ri = a - b - 0.5 * dt * *ri;
    }
    let r = &r[..n];
    let [xm_norm_sq, r_norm_sq, xm_dot_r, xm_dot_x0] = lane_sums(n, |i| {
        let (qr, qxm) = (q[i] * r[i], q[i] * xm[i]);
        [qxm * xm[i], qr * r[i], qr * xm[i], qxm * x0[i]]
    });
    ResidualSums {
        dissipation,
        xm_norm_sq,
        r_norm_sq,
        xm_dot_r,
        xm_dot_x0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The new state's energy from the residual pass's sums equals the direct sum to rounding
    /// for a step that moves the state by a fraction of its size, and is not used where the
    /// new state is near zero (the terms cancel).
    #[test]
    fn new_state_energy_from_the_sums() {
        let q = [2.0, 0.5, 3.0, 1.0];
        let x0 = [0.3, -1.2, 0.7, 0.05];
        let sums = |xm: &[f64; 4]| ResidualSums {
            dissipation: 0.0,
            xm_norm_sq: (0..4).map(|i| q[i] * xm[i] * xm[i]).sum(),
            r_norm_sq: 0.0,
            xm_dot_r: 0.0,
            xm_dot_x0: (0..4).map(|i| q[i] * xm[i] * x0[i]).sum(),
        };
        let x0_norm_sq: f64 = (0..4).map(|i| q[i] * x0[i] * x0[i]).sum();
        let direct =
            |xm: &[f64; 4]| -> f64 { (0..4).map(|i| q[i] * (2.0 * xm[i] - x0[i]).powi(2)).sum() };
        let moved = [0.31, -1.18, 0.69, 0.06];
        let e = sums(&moved).new_state_norm_sq(x0_norm_sq).unwrap();
        assert!((e - direct(&moved)).abs() <= 1e-14 * direct(&moved));
        // x+ = 2 x_m - x0 = 1e-3 x0: left to the direct pass
        let collapsed = x0.map(|v| 0.5 * (1.0 + 1e-3) * v);
        assert!(sums(&collapsed).new_state_norm_sq(x0_norm_sq).is_none());
    }
}

//! The chord iteration's bookkeeping, shared by the midpoint and the Gauss-Legendre solvers:
//! what a step measures of the kept Jacobian's contraction, what is remembered of it between
//! steps, the iterate's error estimated from it (docs/model.md, Time integration), and when a
//! kept Jacobian that makes steps slow is refreshed.

/// Uses of a remembered contraction after which it is measured again (one more iteration).
const REMEASURE_AFTER: u32 = 10;
/// Safety factor on a remembered contraction.
const CONTRACTION_SAFETY: f64 = 2.0;
/// How much the residual's first-iteration contraction may grow over the one remembered with
/// the first correction's before the memory is not trusted.
const RESIDUAL_RATIO_GROWTH: f64 = 4.0;
/// Steps in a row that took two or more corrections with a kept Jacobian after which it is
/// refreshed at the next step's start: one refresh (a Jacobian and a factorization, about 300
/// us at 20 cells for the midpoint rule) costs about as much as 150 extra corrections (a solve
/// and a flow, 2 us; for gauss4 about 50 of its own), so a kept matrix that has drifted from
/// the state (a release decaying from its preload) pays for a refresh within a few hundred
/// steps.
const REFRESH_AFTER_SLOW_STEPS: u32 = 64;
/// Steps taken in one correction between two such refreshes for which the first paid for
/// itself (about its cost in corrections); if fewer were, the wait doubles.
const REFRESH_PAYBACK_STEPS: u32 = 128;

/// What one step's chord iteration measured: the energy norms of its corrections, their ratios
/// and the residual's contraction over the first correction.
#[derive(Debug, Clone, Copy)]
pub(super) struct ChordStep {
    corrections: usize,
    first_residual: f64,
    first: f64,
    last: f64,
    /// $\|\delta_k\|/\|\delta_{k-1}\|$ of the last correction.
    ratio: f64,
    /// $\|r_1\|/\|r_0\|$ (infinite until the first correction).
    residual_ratio: f64,
    measured_first: Option<f64>,
    measured_later: Option<f64>,
}

impl ChordStep {
    /// A step whose predictor left the residual norm `first_residual`.
    pub(super) fn new(first_residual: f64) -> Self {
        Self {
            corrections: 0,
            first_residual,
            first: 0.0,
            last: 0.0,
            ratio: f64::INFINITY,
            residual_ratio: f64::INFINITY,
            measured_first: None,
            measured_later: None,
        }
    }
    /// Count a correction of energy norm `correction`, after which the residual norm is
    /// `residual`.
    pub(super) fn corrected(&mut self, correction: f64, residual: f64) {
        self.corrections += 1;
        self.ratio = correction / self.last;
        match self.corrections {
            1 => {
                self.first = correction;
                self.residual_ratio = residual / self.first_residual;
            }
            2 => self.measured_first = Some(self.ratio),
            _ => {
                let ratio = self.ratio;
                self.measured_later = Some(self.measured_later.map_or(ratio, |m| m.max(ratio)));
            }
        }
        self.last = correction;
    }
    /// Corrections so far.
    pub(super) fn corrections(&self) -> usize {
        self.corrections
    }
    /// Energy norm of the first correction (the predictor's error).
    pub(super) fn first_correction(&self) -> f64 {
        self.first
    }
    /// The iterate's error estimated as the next correction, $\hat\theta \|\delta_k\|$, with the
    /// contraction from `memory` (or this step's), when that contracts by less than 1/2.
    pub(super) fn estimated_error(&self, memory: &ContractionMemory) -> Option<f64> {
        memory
            .contraction(self.corrections, self.ratio, self.residual_ratio)
            .filter(|theta| *theta < 0.5)
            .map(|theta| theta * self.last)
    }
}

/// What the chord iteration's contraction was when last measured: the error estimates of
/// iterates accepted after one or two corrections.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct ContractionMemory {
    /// $\|\delta_2\|/\|\delta_1\|$ and $\|r_1\|/\|r_0\|$ of the last step that measured them.
    first: Option<(f64, f64)>,
    /// Acceptances that used `first` since it was measured.
    first_uses: u32,
    /// The largest $\|\delta_k\|/\|\delta_{k-1}\|$, $k \ge 3$, of the last step that measured it.
    later: Option<f64>,
    /// Acceptances that used `later` since it was measured.
    later_uses: u32,
}

impl ContractionMemory {
    /// The contraction that estimates the error of iterate `k` as the next correction:
    /// after one correction the remembered first ratio (unless used `REMEASURE_AFTER` times
    /// or the residual's first contraction `residual_ratio` grew past
    /// `RESIDUAL_RATIO_GROWTH` times the remembered one), after two the remembered later
    /// ratio, both with `CONTRACTION_SAFETY`; after more, this step's `ratio`
    /// $\|\delta_k\|/\|\delta_{k-1}\|$ as $\theta/(1-\theta)$.
    fn contraction(&self, k: usize, ratio: f64, residual_ratio: f64) -> Option<f64> {
        match k {
            1 => self
                .first
                .filter(|(_, rho)| {
                    self.first_uses < REMEASURE_AFTER
                        && residual_ratio <= RESIDUAL_RATIO_GROWTH * rho
                })
                .map(|(theta, _)| CONTRACTION_SAFETY * theta),
            2 => self
                .later
                .filter(|_| self.later_uses < REMEASURE_AFTER)
                .map(|theta| CONTRACTION_SAFETY * theta),
            _ => (ratio < 0.5).then(|| ratio / (1.0 - ratio)),
        }
    }
    /// Keep what a step measured: its first ratio (with its residual's first contraction)
    /// and its largest later ratio.
    fn record(&mut self, first: Option<f64>, later: Option<f64>, residual_ratio: f64) {
        if let Some(theta) = first {
            self.first = Some((theta, residual_ratio));
            self.first_uses = 0;
        }
        if let Some(theta) = later {
            self.later = Some(theta);
            self.later_uses = 0;
        }
    }
    /// Count a step accepted after `k` corrections by a remembered contraction.
    fn used(&mut self, k: usize) {
        match k {
            1 => self.first_uses += 1,
            2 => self.later_uses += 1,
            _ => {}
        }
    }
    /// Learn from a finished step: keep what it measured unless its Jacobian was refreshed
    /// within it, and count its acceptance by the estimate after `accepted_at` corrections
    /// (0: not accepted by it).
    pub(super) fn learn(&mut self, step: &ChordStep, refreshed_in_loop: bool, accepted_at: usize) {
        if !refreshed_in_loop {
            self.record(
                step.measured_first,
                step.measured_later,
                step.residual_ratio,
            );
        }
        self.used(accepted_at);
    }
}

/// When to refresh a kept Jacobian that still converges, but in two or more corrections per
/// step where a fresh one would take one.
#[derive(Debug, Clone, Copy)]
pub(super) struct SlowStepRefresh {
    /// Steps in a row that took two or more corrections.
    slow: u32,
    /// Slow steps after which to refresh (doubled when a refresh did not pay).
    after: u32,
    /// Steps taken in one correction since the last such refresh, if there was one.
    fast_since_refresh: Option<u32>,
}

impl Default for SlowStepRefresh {
    fn default() -> Self {
        Self {
            slow: 0,
            after: REFRESH_AFTER_SLOW_STEPS,
            fast_since_refresh: None,
        }
    }
}

impl SlowStepRefresh {
    /// Whether the next step should start with a fresh Jacobian (and counts it as done).
    pub(super) fn due(&mut self) -> bool {
        if self.slow < self.after {
            return false;
        }
        self.slow = 0;
        if self
            .fast_since_refresh
            .is_some_and(|fast| fast < REFRESH_PAYBACK_STEPS)
        {
            // the last refresh did not pay for itself: wait twice as long from now on
            self.after = self.after.saturating_mul(2);
        }
        self.fast_since_refresh = Some(0);
        true
    }
    /// Count a step: `corrections` taken, `refreshed_in_loop` whether it refreshed itself,
    /// `estimated` whether the Newton error test was on (without it every step takes two or
    /// more corrections, and a refresh cannot change that).
    pub(super) fn record(&mut self, corrections: usize, refreshed_in_loop: bool, estimated: bool) {
        let fast = corrections <= 1;
        self.slow = if fast || refreshed_in_loop || !estimated {
            0
        } else {
            self.slow + 1
        };
        if let Some(n) = self.fast_since_refresh.as_mut().filter(|_| fast) {
            *n = n.saturating_add(1);
        }
    }
}

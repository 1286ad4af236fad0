//! The controller as the discrete linear system the simulation runs:
//! $c_{k+1} = A_c c_k + B_c m_k$, $u_k = C_c c_k + D_c m_k$ over the measurements
//! $m_k = (p_{pzt}, p_{tip}, \dot p_{pzt}, \dot p_{tip})$ (x and y each).
//!
//! The state: the delay line ($d$ periods of the four positions), then per axis the tube's
//! estimator (filtered difference: previous position, filtered velocity; observer:
//! $\hat p$, $\hat v$, previous position, applied voltage of the last period) and the tip's
//! (previous position, filtered velocity), then the output regulator's oscillators
//! $(w, v)$ per frequency, and last the integral law's integrals of the error.

use super::{cexp, AnalysisError, MEASUREMENTS};
use crate::actuator::{PiezoAxis, PiezoTube};
use crate::control::{
    filter_pole, observer_update_matrix, ClosedLoopSettings, ControllerKind, EstimatorKind,
    InternalModel, Law,
};
use crate::math::hessenberg::Hessenberg;
use crate::scenario::Scenario;
use faer::{c64, Mat};

/// The controller as a discrete linear system (see the module doc).
pub(super) struct LinearController {
    pub(super) ac: Mat<f64>,
    pub(super) bc: Mat<f64>,
    pub(super) cc: Mat<f64>,
    pub(super) dc: Mat<f64>,
    /// The frequencies of each axis's poles on the unit circle, Hz: 0 for an integral law,
    /// each of its internal-model oscillators'.
    poles_hz: [Vec<f64>; 2],
}

/// A linear combination of the controller's states (`c`) and the measurements (`m`).
#[derive(Debug, Clone)]
struct Row {
    c: Vec<f64>,
    m: Vec<f64>,
}

impl Row {
    fn zero(nc: usize) -> Self {
        Self {
            c: vec![0.0; nc],
            m: vec![0.0; MEASUREMENTS],
        }
    }
    /// State `k` of the controller.
    fn state(nc: usize, k: usize) -> Self {
        let mut row = Self::zero(nc);
        row.c[k] = 1.0;
        row
    }
    /// Measurement `o`, undelayed (the true value).
    fn measurement(nc: usize, o: usize) -> Self {
        let mut row = Self::zero(nc);
        row.m[o] = 1.0;
        row
    }
    /// `k` times the row.
    fn scaled(&self, k: f64) -> Self {
        Self {
            c: self.c.iter().map(|x| k * x).collect(),
            m: self.m.iter().map(|x| k * x).collect(),
        }
    }
    /// Add `w` times `other`.
    fn add(&mut self, w: f64, other: &Row) {
        for (a, b) in self.c.iter_mut().zip(&other.c) {
            *a += w * b;
        }
        for (a, b) in self.m.iter_mut().zip(&other.m) {
            *a += w * b;
        }
    }
    /// The filtered difference of this position with states (previous, filtered) at `base`:
    /// $v = \alpha f + (1 - \alpha)/T\,(p - s)$; then $s^+ = p$, $f^+ = v$.
    fn filtered(&self, base: usize, alpha: f64, period: f64) -> Self {
        let k = (1.0 - alpha) / period;
        let mut row = self.scaled(k);
        row.c[base] -= k;
        row.c[base + 1] += alpha;
        row
    }
}

/// Where each part of the controller's state lies (see the module doc).
#[derive(Debug, Clone, Copy)]
struct Layout {
    /// Delay, sampling periods.
    delay: usize,
    /// States of the tube's estimator and of the tip's, per axis.
    tube: usize,
    tip: usize,
    /// Oscillators of the output regulator, per axis.
    oscillators: [usize; 2],
    /// Integrals of the error (2 for the integral law, else 0).
    integrals: usize,
}

impl Layout {
    fn delay_states(&self) -> usize {
        4 * self.delay
    }
    fn per_axis(&self) -> usize {
        self.tube + self.tip
    }
    fn estimator_states(&self) -> usize {
        2 * self.per_axis()
    }
    fn integral_base(&self) -> usize {
        self.delay_states()
            + self.estimator_states()
            + 2 * (self.oscillators[0] + self.oscillators[1])
    }
    fn states(&self) -> usize {
        self.integral_base() + self.integrals
    }
    fn tube_base(&self, a: usize) -> usize {
        self.delay_states() + self.per_axis() * a
    }
    fn tip_base(&self, a: usize) -> usize {
        self.tube_base(a) + self.tube
    }
    /// The first oscillator state of axis `a`.
    fn oscillator_base(&self, a: usize) -> usize {
        self.delay_states()
            + self.estimator_states()
            + 2 * if a == 0 { 0 } else { self.oscillators[0] }
    }
    /// Position `j` of 0..4 (tube x, y, tip x, y) as the law sees it, `delay` periods old.
    fn delayed(&self, j: usize) -> Row {
        let mut row = Row::zero(self.states());
        if self.delay == 0 {
            row.m[j] = 1.0;
        } else {
            row.c[4 * (self.delay - 1) + j] = 1.0;
        }
        row
    }
}

/// What every axis's rows are built from.
struct Design<'a> {
    settings: &'a ClosedLoopSettings,
    k_tilde: f64,
    period: f64,
    amplifier: f64,
    /// The filtered difference's pole (None: true velocities).
    tip_filter: Option<f64>,
    /// The tube's observer per axis, as the linear map it is.
    observers: [Option<[[f64; 5]; 2]>; 2],
    layout: Layout,
}

/// The matrices being assembled.
struct Assembly {
    ac: Mat<f64>,
    bc: Mat<f64>,
    cc: Mat<f64>,
    dc: Mat<f64>,
}

impl Assembly {
    /// State `row`'s next value: `next` added to its rows of $A_c$ and $B_c$.
    fn set_next(&mut self, row: usize, next: &Row) {
        for (j, v) in next.c.iter().enumerate() {
            self.ac[(row, j)] += v;
        }
        for (j, v) in next.m.iter().enumerate() {
            self.bc[(row, j)] += v;
        }
    }
}

impl LinearController {
    /// The scenario's law with K~ = `k_tilde` (N/m).
    pub(super) fn new(scenario: &Scenario, k_tilde: f64) -> Result<Self, AnalysisError> {
        let settings = scenario.control.as_ref().ok_or(AnalysisError::Setting {
            field: "control",
            value: "none".into(),
            reason: "margins need a [control] table",
        })?;
        let drive = scenario.drive.as_ref().ok_or(AnalysisError::Setting {
            field: "piezo",
            value: "none".into(),
            reason: "margins need a [piezo] table",
        })?;
        let model = settings.model.as_ref().unwrap_or(&drive.tube);
        let period = 1.0 / settings.rate_hz;
        // the tip's estimator: a filtered difference (also under the observer, at the
        // observer's bandwidth, as the controller runs it) or the true velocity
        let tip_filter = match settings.estimator {
            EstimatorKind::FilteredDifference { cutoff_hz } => Some(filter_pole(cutoff_hz, period)),
            EstimatorKind::Observer { bandwidth_hz } => Some(filter_pole(bandwidth_hz, period)),
            EstimatorKind::True => None,
        };
        let observers = [&model.axis1, &model.axis2].map(|axis| {
            observer_update_matrix(
                settings.estimator,
                period,
                (model.mass, axis.stiffness, axis.damping, axis.force_factor),
            )
        });
        let observer = observers[0].is_some();
        let im = settings.internal_model.as_ref();
        let layout = Layout {
            delay: settings.delay_samples,
            tube: if observer {
                4
            } else if tip_filter.is_some() {
                2
            } else {
                0
            },
            tip: if tip_filter.is_some() { 2 } else { 0 },
            oscillators: im.map_or([0, 0], |m| [0, 1].map(|a| m.frequencies_hz[a].len())),
            integrals: match settings.controller {
                ControllerKind::Integral { .. } => 2,
                _ => 0,
            },
        };
        let nc = layout.states();
        let mut assembly = Assembly {
            ac: Mat::zeros(nc, nc),
            bc: Mat::zeros(nc, MEASUREMENTS),
            cc: Mat::zeros(2, nc),
            dc: Mat::zeros(2, MEASUREMENTS),
        };
        // the delay line: each period's positions shift one slot
        let d = layout.delay;
        for j in 0..4 {
            if d > 0 {
                assembly.bc[(j, j)] = 1.0;
                for s in 1..d {
                    assembly.ac[(4 * s + j, 4 * (s - 1) + j)] = 1.0;
                }
            }
        }
        let design = Design {
            settings,
            k_tilde,
            period,
            amplifier: drive.amplifier_gain,
            tip_filter,
            observers,
            layout,
        };
        for a in 0..2 {
            design.axis(&mut assembly, model, a);
        }
        let Assembly { ac, bc, cc, dc } = assembly;
        let integrator = (layout.integrals > 0).then_some(0.0);
        let poles_hz = [0, 1].map(|a| {
            let oscillators = im
                .into_iter()
                .flat_map(|m| m.frequencies_hz[a].iter().copied());
            integrator.into_iter().chain(oscillators).collect()
        });
        Ok(LinearController {
            ac,
            bc,
            cc,
            dc,
            poles_hz,
        })
    }

    /// The controller in Hessenberg coordinates, for its frequency response.
    pub(super) fn frequency_form(&self) -> ControllerResponse {
        let hessenberg = Hessenberg::new(self.ac.as_ref());
        let q = hessenberg.q();
        let qtb = q.transpose() * &self.bc;
        ControllerResponse {
            qtb: Mat::from_fn(qtb.nrows(), qtb.ncols(), |i, j| c64::new(qtb[(i, j)], 0.0)),
            cq: &self.cc * q,
            dc: self.dc.clone(),
            poles_hz: self.poles_hz.clone(),
            hessenberg,
        }
    }
}

/// The controller as $A_c = Q H Q^T$, with $Q^T B_c$ and $C_c Q$.
pub(super) struct ControllerResponse {
    hessenberg: Hessenberg,
    qtb: Mat<c64>,
    cq: Mat<f64>,
    dc: Mat<f64>,
    poles_hz: [Vec<f64>; 2],
}

impl ControllerResponse {
    /// The frequencies of the controller's poles on the unit circle in axis `a`'s loop, Hz.
    pub(super) fn poles_hz(&self, a: usize) -> &[f64] {
        &self.poles_hz[a]
    }

    /// $K(z) = C_c Q (zI - H)^{-1} Q^T B_c + D_c$ at $z = e^{i\omega T}$: input `a` per
    /// measurement `o` (`None` where z is a pole of the controller).
    pub(super) fn at(&self, w: f64, period: f64) -> Option<Mat<c64>> {
        let nc = self.hessenberg.dim();
        let z = cexp(c64::new(0.0, w * period));
        let mut k = Mat::from_fn(2, MEASUREMENTS, |i, j| c64::new(self.dc[(i, j)], 0.0));
        if nc > 0 {
            let x = self.hessenberg.solve_shifted(z, self.qtb.as_ref())?;
            for i in 0..2 {
                for j in 0..MEASUREMENTS {
                    let mut acc = c64::new(0.0, 0.0);
                    for l in 0..nc {
                        acc += c64::new(self.cq[(i, l)], 0.0) * x[(l, j)];
                    }
                    k[(i, j)] += acc;
                }
            }
        }
        Some(k)
    }
}

impl Design<'_> {
    /// Axis `a`'s rows: its estimators' next values, its law's voltage (the plant's B takes
    /// the commanded voltage, amplifier gain included), its regulator's and integral's next
    /// values, and the observer's record of the applied voltage.
    fn axis(&self, asm: &mut Assembly, model: &PiezoTube, a: usize) {
        let axis = if a == 0 { &model.axis1 } else { &model.axis2 };
        let layout = self.layout;
        let (p, z) = (layout.delayed(a), layout.delayed(2 + a));
        let (q, t) = self.estimates(asm, a, &p, &z);
        // F as a combination of the delayed positions and the estimates
        let mut f = Row::zero(layout.states());
        let regulated = self.law(asm, a, axis, [&p, &z, &q, &t], &mut f);
        if let (Some(m), Some(o)) = (self.settings.internal_model.as_ref(), regulated) {
            self.regulator(asm, a, m, o, &mut f);
        }
        let gain = 1.0 / axis.force_factor;
        for (j, v) in f.c.iter().enumerate() {
            asm.cc[(a, j)] = gain * v;
        }
        for (j, v) in f.m.iter().enumerate() {
            asm.dc[(a, j)] = gain * v;
        }
        // the observer's voltage of the last period: the applied (amplified) output
        if self.observers[0].is_some() {
            asm.set_next(layout.tube_base(a) + 3, &f.scaled(self.amplifier * gain));
        }
    }

    /// The velocity estimates the law uses of the tube (`q`) and the tip (`t`) from the
    /// delayed positions `p` and `z`, with the estimators' next values set.
    fn estimates(&self, asm: &mut Assembly, a: usize, p: &Row, z: &Row) -> (Row, Row) {
        let layout = self.layout;
        let nc = layout.states();
        let (tube_base, tip_base) = (layout.tube_base(a), layout.tip_base(a));
        // an observer output, row . (p^, v^, previous, measured, V), over (states, measured)
        let observed = |row: &[f64; 5]| {
            let mut r = p.scaled(row[3]);
            for (k, at) in [(0, 0), (1, 1), (2, 2), (4, 3)] {
                r.c[tube_base + at] += row[k];
            }
            r
        };
        let q = match (self.observers[a], self.tip_filter) {
            (Some(o), _) => observed(&o[1]),
            (None, Some(alpha)) => p.filtered(tube_base, alpha, self.period),
            (None, None) => Row::measurement(nc, 4 + a),
        };
        let t = match self.tip_filter {
            Some(alpha) => z.filtered(tip_base, alpha, self.period),
            None => Row::measurement(nc, 6 + a),
        };
        match self.observers[a] {
            Some(o) => {
                asm.set_next(tube_base, &observed(&o[0]));
                asm.set_next(tube_base + 1, &q);
                asm.set_next(tube_base + 2, p);
                // (the applied voltage's row is the output's, set with it)
            }
            None if layout.tube > 0 => {
                asm.set_next(tube_base, p);
                asm.set_next(tube_base + 1, &q);
            }
            None => {}
        }
        if layout.tip > 0 {
            asm.set_next(tip_base, z);
            asm.set_next(tip_base + 1, &t);
        }
        (q, t)
    }

    /// The law's force on axis `a` added to `f` from the delayed positions and the estimates
    /// `[p, z, q, t]`; the position it regulates (IDA-PBC and integral laws), on which the
    /// output regulator takes its error.
    fn law<'r>(
        &self,
        asm: &mut Assembly,
        a: usize,
        axis: &PiezoAxis,
        [p, z, q, t]: [&'r Row; 4],
        f: &mut Row,
    ) -> Option<&'r Row> {
        let k_tilde = self.k_tilde;
        // the position the law feeds back
        let fed_back = |law: Law| if law == Law::Tip { z } else { p };
        match self.settings.controller {
            ControllerKind::IdaPbc { b_tilde, law, .. } => {
                let o = fed_back(law);
                f.add(-k_tilde, o);
                f.add(axis.stiffness, p);
                f.add(axis.damping - b_tilde, q);
                Some(o)
            }
            ControllerKind::Integral {
                b_tilde,
                integral_time_s,
                law,
                ..
            } => {
                let o = fed_back(law);
                f.add(-k_tilde, o);
                f.add(axis.damping - b_tilde, q);
                // e = -p: z+ = z + T e, F += K_i z+ with K_i = (K + K~) / tau_i
                let at = self.layout.integral_base() + a;
                let mut integral = o.scaled(-self.period);
                integral.c[at] += 1.0;
                asm.set_next(at, &integral);
                f.add((axis.stiffness + k_tilde) / integral_time_s, &integral);
                Some(o)
            }
            ControllerKind::Pd { b_tilde, .. } => {
                f.add(-k_tilde, z);
                f.add(-b_tilde, t);
                None
            }
            ControllerKind::Feedforward => None,
        }
    }

    /// The internal model on $e = -p$ (`o` the regulated position; see internal_model.rs):
    /// $u = w + e$, $(w, v)^+ = (c u + s v - e, -s u + c v)$,
    /// $F \mathrel{+}= k (\cos\varphi\, u + \sin\varphi\, v)$.
    fn regulator(&self, asm: &mut Assembly, a: usize, m: &InternalModel, o: &Row, f: &mut Row) {
        let nc = self.layout.states();
        let k = m.stiffness_n_per_m;
        let first = self.layout.oscillator_base(a);
        for (i, freq) in m.frequencies_hz[a].iter().enumerate() {
            let angle = 2.0 * std::f64::consts::PI * freq * self.period;
            let (c, sn) = (angle.cos(), angle.sin());
            let (w, v) = (first + 2 * i, first + 2 * i + 1);
            let row = |cw: f64, cv: f64, ce: f64| {
                let mut r = o.scaled(-ce);
                r.c[w] += cw;
                r.c[v] += cv;
                r
            };
            // e = -p: w+ = c w + s v + (c - 1) e, v+ = -s w + c v - s e
            asm.set_next(w, &row(c, sn, c - 1.0));
            asm.set_next(v, &row(-sn, c, -sn));
            let phi = m.phases_rad[a].get(i).copied().unwrap_or(0.0);
            let (co, so) = (phi.cos(), phi.sin());
            f.add(k * co, &Row::state(nc, w));
            f.add(-k * co, o);
            f.add(k * so, &Row::state(nc, v));
        }
    }
}

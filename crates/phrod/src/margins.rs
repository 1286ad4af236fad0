//! The sampled control loop linearized: the plant discretized exactly with a zero-order hold
//! at the control period T, the controller as the discrete linear system the simulation runs
//! (law, filtered-difference or true velocity, measurement delay), the closed loop's
//! eigenvalues, and the gain and phase margins and the sensitivity peak of each axis.
//!
//! Plant (about rest): $x_{k+1} = A_d x_k + B_d u_k$ with $A_d = e^{AT}$,
//! $B_d = \int_0^T e^{As} ds\, B$, computed in energy coordinates from the eigenvectors of
//! $A_\xi = Q^{1/2} A Q^{-1/2}$ ($A_d = V e^{\Lambda T} V^{-1}$,
//! $B_d = V \varphi(\Lambda) V^{-1} B$, $\varphi(\lambda) = (e^{\lambda T} - 1)/\lambda$). The
//! measurements $m_k = (p_{pzt}, p_{tip}, \dot p_{pzt}, \dot p_{tip})$ are rows of the state.
//! Controller: $c_{k+1} = A_c c_k + B_c m_k + E r_k$, $u_k = C_c c_k + D_c m_k + F r_k$,
//! applied at once over the period (the simulation's order). Closed loop:
//! $A_{cl} = \begin{pmatrix} A_d + B_d D_c C_m & B_d C_c \\ B_c C_m & A_c \end{pmatrix}$, stable
//! when every eigenvalue lies inside the unit circle. Loop gain of axis a, broken at its
//! voltage with the other axis open: $L_a(z) = -K_{aa}(z) P_{aa}(z)$.

use crate::analysis::AnalysisError;
use crate::control::{filter_pole, observer_update_matrix, ControllerKind, EstimatorKind, Law};
use crate::linear::{linearize, Linearization};
use crate::scenario::Scenario;
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};

/// Measurements: tube position (x, y), tip position (x, y), their true velocities.
const MEASUREMENTS: usize = 8;

/// The plant sampled at the control period, in modal form for fast frequency responses.
struct SampledPlant {
    /// Real A_d, B_d, C_m (measurement rows), in energy coordinates.
    ad: Mat<f64>,
    bd: Mat<f64>,
    cm: Mat<f64>,
    /// e^{lambda T} and phi(lambda) of each mode, C_m V and V^-1 B.
    mu: Vec<c64>,
    phi: Vec<c64>,
    cv: Mat<c64>,
    vb: Mat<c64>,
    period: f64,
}

fn cexp(z: c64) -> c64 {
    let m = z.re.exp();
    c64::new(m * z.im.cos(), m * z.im.sin())
}

impl SampledPlant {
    fn new(lin: &Linearization, period: f64) -> Result<Self, AnalysisError> {
        let n = lin.q.len();
        let s: Vec<f64> = lin.q.iter().map(|q| q.sqrt()).collect();
        let axi = Mat::from_fn(n, n, |i, j| s[i] * lin.a[(i, j)] / s[j]);
        let eig = axi.eigen().map_err(|_| {
            AnalysisError::Failed("eigenvalues of the plant did not converge".into())
        })?;
        let lambda: Vec<c64> = eig.S().column_vector().iter().copied().collect();
        let v = eig.U().to_owned();
        let lu = v.partial_piv_lu();
        let bxi = Mat::from_fn(n, lin.b.ncols(), |i, k| c64::new(s[i] * lin.b[(i, k)], 0.0));
        let vb = lu.solve(&bxi);
        let vinv = lu.solve(Mat::<c64>::identity(n, n));
        // measurement rows: tube and tip positions (the linearization's outputs are tip x,
        // tip y, tube x, tube y), then their derivatives C A
        let order = [2, 3, 0, 1];
        let mut rows: Vec<Vec<f64>> = order
            .iter()
            .map(|&o| (0..n).map(|j| lin.c[(o, j)]).collect())
            .collect();
        for o in order {
            let d: Vec<f64> = (0..n)
                .map(|j| (0..n).map(|i| lin.c[(o, i)] * lin.a[(i, j)]).sum())
                .collect();
            rows.push(d);
        }
        let cv = Mat::from_fn(MEASUREMENTS, n, |o, k| {
            (0..n).fold(c64::new(0.0, 0.0), |acc, j| {
                acc + v[(j, k)] * (rows[o][j] / s[j])
            })
        });
        // modes that decay by 1e-30 within one period are zero after it (and their
        // subnormal remainders would slow every later eigenvalue computation a hundredfold)
        let mu: Vec<c64> = lambda
            .iter()
            .map(|l| {
                let m = cexp(*l * period);
                if m.norm() < 1e-30 {
                    c64::new(0.0, 0.0)
                } else {
                    m
                }
            })
            .collect();
        let phi: Vec<c64> = lambda
            .iter()
            .zip(&mu)
            .map(|(l, m)| {
                if l.norm() * period < 1e-8 {
                    c64::new(period, 0.0)
                } else {
                    (*m - c64::new(1.0, 0.0)) / *l
                }
            })
            .collect();
        // kept in energy coordinates (xi = S x, well scaled for the closed loop's eigenvalues):
        // A_d = V e^{LT} V^-1, B_d = V phi V^-1 S B, C_m S^-1
        let mut ad = Mat::zeros(n, n);
        let mut bd = Mat::zeros(n, lin.b.ncols());
        for i in 0..n {
            for k in 0..n {
                let mut acc = c64::new(0.0, 0.0);
                for j in 0..n {
                    acc += v[(i, j)] * mu[j] * vinv[(j, k)];
                }
                ad[(i, k)] = if acc.re.abs() < 1e-200 { 0.0 } else { acc.re };
            }
            for c in 0..lin.b.ncols() {
                let mut acc = c64::new(0.0, 0.0);
                for j in 0..n {
                    acc += v[(i, j)] * phi[j] * vb[(j, c)];
                }
                bd[(i, c)] = acc.re;
            }
        }
        let cm = Mat::from_fn(MEASUREMENTS, n, |o, j| rows[o][j] / s[j]);
        Ok(SampledPlant {
            ad,
            bd,
            cm,
            mu,
            phi,
            cv,
            vb,
            period,
        })
    }

    /// P(z) = C_m (z I - A_d)^-1 B_d at z = e^{i w T}: measurement `o` per input `u`.
    fn response(&self, w: f64, o: usize, u: usize) -> c64 {
        let z = cexp(c64::new(0.0, w * self.period));
        (0..self.mu.len()).fold(c64::new(0.0, 0.0), |acc, j| {
            acc + self.cv[(o, j)] * self.phi[j] * self.vb[(j, u)] / (z - self.mu[j])
        })
    }
}

/// The controller as a discrete linear system (see the module doc).
struct LinearController {
    ac: Mat<f64>,
    bc: Mat<f64>,
    cc: Mat<f64>,
    dc: Mat<f64>,
}

impl LinearController {
    /// The scenario's law with K~ = `k_tilde` (N/m).
    fn new(scenario: &Scenario, k_tilde: f64) -> Result<Self, AnalysisError> {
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
        let d = settings.delay_samples;
        // the tip's estimator: a filtered difference (also under the observer, at the
        // observer's bandwidth, as the controller runs it) or the true velocity
        let tip_filter = match settings.estimator {
            EstimatorKind::FilteredDifference { cutoff_hz } => Some(filter_pole(cutoff_hz, period)),
            EstimatorKind::Observer { bandwidth_hz } => Some(filter_pole(bandwidth_hz, period)),
            EstimatorKind::True => None,
        };
        let amplifier = drive.amplifier_gain;
        // the tube's observer per axis, as the linear map it is
        let observers = [&model.axis1, &model.axis2].map(|axis| {
            observer_update_matrix(
                settings.estimator,
                period,
                (model.mass, axis.stiffness, axis.damping, axis.force_factor),
            )
        });
        let observer = observers[0].is_some();
        // state layout: delay line (d x 4 positions), then per axis: the tube's estimator
        // (filtered difference: previous position, filtered velocity; observer: p^, v^,
        // previous position, applied voltage of the last period), the tip's (previous
        // position, filtered velocity), then the output regulator's oscillators (w, v)
        let nd = 4 * d;
        let tube_n = if observer {
            4
        } else if tip_filter.is_some() {
            2
        } else {
            0
        };
        let tip_n = if tip_filter.is_some() { 2 } else { 0 };
        let per_axis = tube_n + tip_n;
        let ne = 2 * per_axis;
        let im = settings.internal_model.as_ref();
        let oscillators = im.map_or([0, 0], |m| [0, 1].map(|a| m.frequencies_hz[a].len()));
        // the integral law's integrals of the error, one per axis, last
        let integral_base = nd + ne + 2 * (oscillators[0] + oscillators[1]);
        let integrals = match settings.controller {
            ControllerKind::Integral { .. } => 2,
            _ => 0,
        };
        let nc = integral_base + integrals;
        let mut ac = Mat::zeros(nc, nc);
        let mut bc = Mat::zeros(nc, MEASUREMENTS);
        let mut cc = Mat::zeros(2, nc);
        let mut dc = Mat::zeros(2, MEASUREMENTS);
        // the delayed positions as (row of C_c over c, row of D_c over m): position j of 0..4
        let delayed = |j: usize| -> (Vec<f64>, Vec<f64>) {
            let mut c = vec![0.0; nc];
            let mut m = vec![0.0; MEASUREMENTS];
            if d == 0 {
                m[j] = 1.0;
            } else {
                c[4 * (d - 1) + j] = 1.0;
            }
            (c, m)
        };
        for j in 0..4 {
            if d > 0 {
                bc[(j, j)] = 1.0;
                for s in 1..d {
                    ac[(4 * s + j, 4 * (s - 1) + j)] = 1.0;
                }
            }
        }
        // a state's next value: the row (c over the states, m over the measurements) added
        let mut set_next = |row: usize, c: &[f64], m: &[f64]| {
            for j in 0..nc {
                ac[(row, j)] += c[j];
            }
            for j in 0..MEASUREMENTS {
                bc[(row, j)] += m[j];
            }
        };
        for a in 0..2 {
            let axis = if a == 0 { &model.axis1 } else { &model.axis2 };
            // the plant's B takes the commanded voltage (amplifier gain included)
            let gain = 1.0 / axis.force_factor;
            let (pc, pm) = delayed(a);
            let (zc, zm) = delayed(2 + a);
            let unit = |k: usize| {
                let mut c = vec![0.0; nc];
                c[k] = 1.0;
                c
            };
            // filtered difference of position (xc, xm) with states (previous, filtered) at
            // `base`: v = f al + (1 - al)/T (p - s); s+ = p; f+ = v
            let filtered = |xc: &[f64], xm: &[f64], base: usize, al: f64| {
                let k = (1.0 - al) / period;
                let mut c: Vec<f64> = xc.iter().map(|x| k * x).collect();
                let m: Vec<f64> = xm.iter().map(|x| k * x).collect();
                c[base] -= k;
                c[base + 1] += al;
                (c, m)
            };
            let truth = |o: usize| {
                let mut m = vec![0.0; MEASUREMENTS];
                m[o] = 1.0;
                (vec![0.0; nc], m)
            };
            let tube_base = nd + per_axis * a;
            let tip_base = tube_base + tube_n;
            // an observer output, row . (p^, v^, previous, measured, V), over (states, measured)
            let observed = |row: &[f64; 5]| {
                let mut c: Vec<f64> = pc.iter().map(|x| row[3] * x).collect();
                let m: Vec<f64> = pm.iter().map(|x| row[3] * x).collect();
                for (k, at) in [(0, 0), (1, 1), (2, 2), (4, 3)] {
                    c[tube_base + at] += row[k];
                }
                (c, m)
            };
            let (qc, qm) = match (observers[a], tip_filter) {
                (Some(o), _) => observed(&o[1]),
                (None, Some(al)) => filtered(&pc, &pm, tube_base, al),
                (None, None) => truth(4 + a),
            };
            let (tc, tm) = match tip_filter {
                Some(al) => filtered(&zc, &zm, tip_base, al),
                None => truth(6 + a),
            };
            match observers[a] {
                Some(o) => {
                    let (c, m) = observed(&o[0]);
                    set_next(tube_base, &c, &m);
                    set_next(tube_base + 1, &qc, &qm);
                    set_next(tube_base + 2, &pc, &pm);
                    // (the applied voltage's row is the output's, set below)
                }
                None if tube_n > 0 => {
                    set_next(tube_base, &pc, &pm);
                    set_next(tube_base + 1, &qc, &qm);
                }
                None => {}
            }
            if tip_n > 0 {
                set_next(tip_base, &zc, &zm);
                set_next(tip_base + 1, &tc, &tm);
            }
            // F as a combination of the delayed positions and the estimates
            let mut fc = vec![0.0; nc];
            let mut fm = [0.0; MEASUREMENTS];
            let mut add = |w: f64, c: &[f64], m: &[f64]| {
                for j in 0..nc {
                    fc[j] += w * c[j];
                }
                for j in 0..MEASUREMENTS {
                    fm[j] += w * m[j];
                }
            };
            // the position the law feeds back (IDA-PBC and integral laws)
            let fed_back = |law: Law| {
                if law == Law::Tip {
                    (&zc, &zm)
                } else {
                    (&pc, &pm)
                }
            };
            let regulated = match settings.controller {
                ControllerKind::IdaPbc { b_tilde, law, .. } => {
                    let (oc, om) = fed_back(law);
                    add(-k_tilde, oc, om);
                    add(axis.stiffness, &pc, &pm);
                    add(axis.damping - b_tilde, &qc, &qm);
                    Some((oc, om))
                }
                ControllerKind::Integral {
                    b_tilde,
                    integral_time_s,
                    law,
                    ..
                } => {
                    let (oc, om) = fed_back(law);
                    add(-k_tilde, oc, om);
                    add(axis.damping - b_tilde, &qc, &qm);
                    // e = -p: z+ = z + T e, F += K_i z+ with K_i = (K + K~) / tau_i
                    let z = integral_base + a;
                    let mut rc: Vec<f64> = oc.iter().map(|x| -period * x).collect();
                    rc[z] += 1.0;
                    let rm: Vec<f64> = om.iter().map(|x| -period * x).collect();
                    set_next(z, &rc, &rm);
                    add((axis.stiffness + k_tilde) / integral_time_s, &rc, &rm);
                    Some((oc, om))
                }
                ControllerKind::Pd { b_tilde, .. } => {
                    add(-k_tilde, &zc, &zm);
                    add(-b_tilde, &tc, &tm);
                    None
                }
                ControllerKind::Feedforward => None,
            };
            // internal model on e = -p (see internal_model.rs): u = w + e,
            // (w, v)+ = (c u + s v - e, -s u + c v), F += k (cos phi u + sin phi v)
            if let (Some(m), Some((oc, om))) = (im, regulated) {
                let k = m.stiffness_n_per_m;
                let first = nd + ne + 2 * if a == 0 { 0 } else { oscillators[0] };
                for (i, f) in m.frequencies_hz[a].iter().enumerate() {
                    let angle = 2.0 * std::f64::consts::PI * f * period;
                    let (c, sn) = (angle.cos(), angle.sin());
                    let (w, v) = (first + 2 * i, first + 2 * i + 1);
                    let row = |cw: f64, cv: f64, ce: f64| {
                        let mut rc: Vec<f64> = oc.iter().map(|x| -ce * x).collect();
                        let rm: Vec<f64> = om.iter().map(|x| -ce * x).collect();
                        rc[w] += cw;
                        rc[v] += cv;
                        (rc, rm)
                    };
                    // e = -p: w+ = c w + s v + (c - 1) e, v+ = -s w + c v - s e
                    let (wc, wm) = row(c, sn, c - 1.0);
                    let (vc, vm) = row(-sn, c, -sn);
                    set_next(w, &wc, &wm);
                    set_next(v, &vc, &vm);
                    let phi = m.phases_rad[a].get(i).copied().unwrap_or(0.0);
                    let (co, so) = (phi.cos(), phi.sin());
                    add(k * co, &unit(w), &[0.0; MEASUREMENTS]);
                    add(-k * co, oc, om);
                    add(k * so, &unit(v), &[0.0; MEASUREMENTS]);
                }
            }
            for j in 0..nc {
                cc[(a, j)] = gain * fc[j];
            }
            for j in 0..MEASUREMENTS {
                dc[(a, j)] = gain * fm[j];
            }
            // the observer's voltage of the last period: the applied (amplified) output
            if observer {
                let vc: Vec<f64> = fc.iter().map(|x| amplifier * gain * x).collect();
                let vm: Vec<f64> = fm.iter().map(|x| amplifier * gain * x).collect();
                set_next(tube_base + 3, &vc, &vm);
            }
        }
        Ok(LinearController { ac, bc, cc, dc })
    }

    /// K(z) = C_c (z I - A_c)^-1 B_c + D_c at z = e^{i w T}: input `a` per measurement `o`.
    fn response(&self, w: f64, period: f64) -> Mat<c64> {
        let nc = self.ac.nrows();
        let z = cexp(c64::new(0.0, w * period));
        let mut k = Mat::from_fn(2, MEASUREMENTS, |i, j| c64::new(self.dc[(i, j)], 0.0));
        if nc > 0 {
            let m = Mat::from_fn(nc, nc, |i, j| {
                let d = if i == j { z } else { c64::new(0.0, 0.0) };
                d - c64::new(self.ac[(i, j)], 0.0)
            });
            let b = Mat::from_fn(nc, MEASUREMENTS, |i, j| c64::new(self.bc[(i, j)], 0.0));
            let x = m.partial_piv_lu().solve(&b);
            for i in 0..2 {
                for j in 0..MEASUREMENTS {
                    let mut acc = c64::new(0.0, 0.0);
                    for l in 0..nc {
                        acc += c64::new(self.cc[(i, l)], 0.0) * x[(l, j)];
                    }
                    k[(i, j)] += acc;
                }
            }
        }
        k
    }
}

/// The margins of one axis' loop.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AxisMargins {
    /// Gain margin, dB (None: the phase never crosses -180 degrees).
    pub gain_margin_db: Option<f64>,
    /// Its frequency, Hz.
    pub gain_margin_hz: Option<f64>,
    /// Phase margin, degrees (None: the gain never crosses 1).
    pub phase_margin_deg: Option<f64>,
    /// Its frequency (the gain crossover), Hz.
    pub phase_margin_hz: Option<f64>,
    /// Peak of |1 / (1 + L)|.
    pub sensitivity_peak: f64,
    /// Its frequency, Hz.
    pub sensitivity_peak_hz: f64,
}

/// The linearized sampled loop.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LoopReport {
    /// Control period, s.
    pub period_s: f64,
    /// K~ of the scenario, N/m.
    pub k_tilde_n_per_m: f64,
    /// Largest modulus of the closed-loop eigenvalues (< 1: stable).
    pub spectral_radius: f64,
    /// Whether the loop is asymptotically stable.
    pub stable: bool,
    /// The closed-loop eigenvalues of largest modulus (re, im), at most 24.
    pub dominant_eigenvalues: Vec<(f64, f64)>,
    /// Per axis (x, y).
    pub axes: Vec<AxisMargins>,
}

/// Most nodes of a rod whose sampled loop is analysed: the closed loop's eigenvalues cost
/// grows as the cube of its states (the measurements are in decision 54 of docs/decisions.md).
pub const MAX_LOOP_NODES: usize = 48;
/// Most sampling periods of measurement delay in an analysed loop (four states each, whose
/// zero eigenvalues the QR iteration resolves slowly).
pub const MAX_LOOP_DELAY: usize = 32;

/// The plant and controller of a controlled scenario, linearized, ready for any K~.
pub struct SampledLoop {
    scenario: Scenario,
    plant: SampledPlant,
}

impl SampledLoop {
    /// Linearize a scenario with `[piezo]` and `[control]` about rest.
    pub fn new(scenario: &Scenario) -> Result<Self, AnalysisError> {
        let settings = scenario.control.as_ref().ok_or(AnalysisError::Setting {
            field: "control",
            value: "none".into(),
            reason: "margins need a [control] table",
        })?;
        let sizes = [
            ("discretization.cells", scenario.nodes(), MAX_LOOP_NODES, "nodes: an element of order 4 holds two; the loop's eigenvalues cost grows as the cube of its states"),
            ("control.delay_samples", settings.delay_samples, MAX_LOOP_DELAY, "periods of delay: four states each"),
        ];
        for (field, value, max, why) in sizes {
            if value > max {
                return Err(AnalysisError::TooLarge {
                    field,
                    value,
                    analysis: "the sampled loop's analysis (margins, the design check)",
                    max,
                    why,
                });
            }
        }
        let lin = linearize(scenario, false)?;
        if lin.b.ncols() != 2 || lin.c.nrows() != 4 {
            return Err(AnalysisError::Setting {
                field: "piezo",
                value: "none".into(),
                reason: "margins need a [piezo] table",
            });
        }
        let plant = SampledPlant::new(&lin, 1.0 / settings.rate_hz)?;
        Ok(SampledLoop {
            scenario: scenario.clone(),
            plant,
        })
    }

    /// The scenario's K~, N/m.
    pub fn k_tilde(&self) -> f64 {
        match self.scenario.control.as_ref().map(|c| c.controller) {
            Some(ControllerKind::IdaPbc { k_tilde, .. })
            | Some(ControllerKind::Integral { k_tilde, .. })
            | Some(ControllerKind::Pd { k_tilde, .. }) => k_tilde,
            _ => 0.0,
        }
    }

    /// The closed-loop eigenvalues with K~ = `k_tilde`, by decreasing modulus.
    pub fn eigenvalues(&self, k_tilde: f64) -> Result<Vec<c64>, AnalysisError> {
        let c = LinearController::new(&self.scenario, k_tilde)?;
        let p = &self.plant;
        let n = p.ad.nrows();
        let nc = c.ac.nrows();
        // B_d D_c C_m and B_d C_c, B_c C_m
        let bdc = &p.bd * (&c.dc * &p.cm);
        let bcc = &p.bd * &c.cc;
        let bcm = &c.bc * &p.cm;
        let acl = Mat::from_fn(n + nc, n + nc, |i, j| match (i < n, j < n) {
            (true, true) => p.ad[(i, j)] + bdc[(i, j)],
            (true, false) => bcc[(i, j - n)],
            (false, true) => bcm[(i - n, j)],
            (false, false) => c.ac[(i - n, j - n)],
        });
        let mut vals = crate::math::eigen::eigenvalues(acl.as_ref()).map_err(|_| {
            AnalysisError::Failed("closed-loop eigenvalues did not converge".into())
        })?;
        vals.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        Ok(vals)
    }

    /// The loop gain L_a(e^{iwT}) of axis `a`.
    fn loop_gain(&self, c: &LinearController, w: f64, a: usize) -> c64 {
        let k = c.response(w, self.plant.period);
        let mut acc = c64::new(0.0, 0.0);
        for o in 0..MEASUREMENTS {
            acc += k[(a, o)] * self.plant.response(w, o, a);
        }
        -acc
    }

    /// Margins of axis `a` with K~ = `k_tilde`, from 0.1 Hz to the Nyquist frequency.
    fn axis_margins(&self, c: &LinearController, a: usize) -> AxisMargins {
        let nyquist = 0.5 / self.plant.period;
        let points = 3000;
        let f: Vec<f64> = (0..points)
            .map(|i| 0.1 * (nyquist * 0.999 / 0.1).powf(i as f64 / (points - 1) as f64))
            .collect();
        let l: Vec<c64> = f
            .iter()
            .map(|fk| self.loop_gain(c, 2.0 * std::f64::consts::PI * fk, a))
            .collect();
        let g = |fk: f64| self.loop_gain(c, 2.0 * std::f64::consts::PI * fk, a);
        // refine a sign change of `h` between f0 and f1 by bisection in log frequency
        let refine = |f0: f64, f1: f64, h: &dyn Fn(c64) -> f64| -> f64 {
            let (mut lo, mut hi) = (f0, f1);
            let s0 = h(g(lo)).signum();
            for _ in 0..50 {
                let mid = (lo * hi).sqrt();
                if h(g(mid)).signum() == s0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (lo * hi).sqrt()
        };
        let mut pm: Option<(f64, f64)> = None;
        let mut gm: Option<(f64, f64)> = None;
        let mag = |z: c64| z.norm() - 1.0;
        let imag = |z: c64| z.im;
        for i in 1..points {
            if mag(l[i - 1]).signum() != mag(l[i]).signum() {
                let fc = refine(f[i - 1], f[i], &mag);
                let z = g(fc);
                let margin = 180.0 + z.im.atan2(z.re).to_degrees();
                let margin = if margin > 180.0 {
                    margin - 360.0
                } else {
                    margin
                };
                if pm.is_none_or(|(m, _)| margin.abs() < m.abs()) {
                    pm = Some((margin, fc));
                }
            }
            if imag(l[i - 1]).signum() != imag(l[i]).signum() {
                let fc = refine(f[i - 1], f[i], &imag);
                let z = g(fc);
                if z.re < 0.0 {
                    let margin = -20.0 * z.norm().log10();
                    if gm.is_none_or(|(m, _)| margin < m) {
                        gm = Some((margin, fc));
                    }
                }
            }
        }
        // the phase also "crosses" -180 degrees at 0 Hz when L(1) is real and negative (a
        // loop that cancels the tube's spring: L(1) = -(1 - K~/K))
        let dc = g(0.0);
        if dc.re < 0.0 && dc.im.abs() <= 1e-9 * dc.norm() {
            let margin = -20.0 * dc.norm().log10();
            if gm.is_none_or(|(m, _)| margin < m) {
                gm = Some((margin, 0.0));
            }
        }
        let (ms, ms_f) = l
            .iter()
            .zip(&f)
            .map(|(z, fk)| ((c64::new(1.0, 0.0) + *z).norm().recip(), *fk))
            .fold((0.0, 0.0), |acc, x| if x.0 > acc.0 { x } else { acc });
        AxisMargins {
            gain_margin_db: gm.map(|g| g.0),
            gain_margin_hz: gm.map(|g| g.1),
            phase_margin_deg: pm.map(|p| p.0),
            phase_margin_hz: pm.map(|p| p.1),
            sensitivity_peak: ms,
            sensitivity_peak_hz: ms_f,
        }
    }

    /// Eigenvalues and margins with K~ = `k_tilde` (N/m).
    pub fn report(&self, k_tilde: f64) -> Result<LoopReport, AnalysisError> {
        let vals = self.eigenvalues(k_tilde)?;
        let radius = vals.first().map_or(0.0, |v| v.norm());
        let c = LinearController::new(&self.scenario, k_tilde)?;
        Ok(LoopReport {
            period_s: self.plant.period,
            k_tilde_n_per_m: k_tilde,
            spectral_radius: radius,
            stable: radius < 1.0,
            dominant_eigenvalues: vals.iter().take(24).map(|v| (v.re, v.im)).collect(),
            axes: (0..2).map(|a| self.axis_margins(&c, a)).collect(),
        })
    }

    /// The spectral radius against K~ over `k_values` (N/m).
    pub fn locus(&self, k_values: &[f64]) -> Result<Vec<(f64, Vec<c64>)>, AnalysisError> {
        k_values
            .iter()
            .map(|&k| Ok((k, self.eigenvalues(k)?)))
            .collect()
    }

    /// The K~ (N/m) in [lo, hi] where the spectral radius crosses 1, if it does once there
    /// (bisection to 1e-4 relative).
    pub fn stability_limit(&self, lo: f64, hi: f64) -> Result<Option<f64>, AnalysisError> {
        let radius = |k: f64| -> Result<f64, AnalysisError> {
            Ok(self.eigenvalues(k)?.first().map_or(0.0, |v| v.norm()))
        };
        let (mut a, mut b) = (lo, hi);
        let (ra, rb) = (radius(a)?, radius(b)?);
        if (ra < 1.0) == (rb < 1.0) {
            return Ok(None);
        }
        let stable_low = ra < 1.0;
        while b / a > 1.0 + 1e-4 {
            let m = (a * b).sqrt();
            if (radius(m)? < 1.0) == stable_low {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(Some((a * b).sqrt()))
    }
}

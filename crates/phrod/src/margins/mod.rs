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

mod controller;

use crate::analysis::AnalysisError;
use crate::control::ControllerKind;
use crate::linear::{linearize, Linearization};
use crate::scenario::Scenario;
use controller::{ControllerResponse, LinearController};
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};
use rayon::prelude::*;

/// A phase crossover within this fraction of the frequency of a pole of the controller on the
/// unit circle (an internal-model oscillator) is the pole's: the phase crosses -180 degrees
/// there through an infinite gain, which is not a gain margin.
const AT_POLE: f64 = 1e-4;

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

/// $e^z$.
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
        self.closed_loop_eigenvalues(&LinearController::new(&self.scenario, k_tilde)?)
    }

    /// The closed-loop eigenvalues with the controller `c`, by decreasing modulus.
    fn closed_loop_eigenvalues(&self, c: &LinearController) -> Result<Vec<c64>, AnalysisError> {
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

    /// The loop gain L_a(e^{iwT}) of axis `a` from the controller's response `k` there.
    fn loop_gain_from(&self, k: Option<&Mat<c64>>, w: f64, a: usize) -> c64 {
        let Some(k) = k else {
            return c64::new(f64::NAN, f64::NAN);
        };
        let mut acc = c64::new(0.0, 0.0);
        for o in 0..MEASUREMENTS {
            acc += k[(a, o)] * self.plant.response(w, o, a);
        }
        -acc
    }

    /// The loop gain L_a(e^{iwT}) of axis `a` (NaN where the frequency is a pole of the
    /// controller).
    fn loop_gain(&self, c: &ControllerResponse, w: f64, a: usize) -> c64 {
        self.loop_gain_from(c.at(w, self.plant.period).as_ref(), w, a)
    }

    /// The margins of both axes with the controller `c`: its response on the frequency grid
    /// (from 0.1 Hz to the Nyquist frequency), computed once for both and in parallel.
    fn margins(&self, c: &ControllerResponse) -> Vec<AxisMargins> {
        let nyquist = 0.5 / self.plant.period;
        let points = 3000;
        let f: Vec<f64> = (0..points)
            .map(|i| 0.1 * (nyquist * 0.999 / 0.1).powf(i as f64 / (points - 1) as f64))
            .collect();
        let k: Vec<Option<Mat<c64>>> = f
            .par_iter()
            .map(|fk| c.at(2.0 * std::f64::consts::PI * fk, self.plant.period))
            .collect();
        (0..2)
            .map(|a| {
                let l: Vec<c64> = f
                    .iter()
                    .zip(&k)
                    .map(|(fk, k)| {
                        self.loop_gain_from(k.as_ref(), 2.0 * std::f64::consts::PI * fk, a)
                    })
                    .collect();
                self.axis_margins(c, a, &f, &l)
            })
            .collect()
    }

    /// Margins of axis `a` from its loop gain `l` on the grid `f` (Hz), crossings refined.
    fn axis_margins(&self, c: &ControllerResponse, a: usize, f: &[f64], l: &[c64]) -> AxisMargins {
        let points = f.len();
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
                let at_pole = c.poles_hz(a).iter().any(|p| (fc - p).abs() <= AT_POLE * p);
                if z.re < 0.0 && !at_pole {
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
        // (not with an integrator, whose pole is at 0 Hz)
        let integrator = c.poles_hz(a).contains(&0.0);
        if dc.re < 0.0 && dc.im.abs() <= 1e-9 * dc.norm() && !integrator {
            let margin = -20.0 * dc.norm().log10();
            if gm.is_none_or(|(m, _)| margin < m) {
                gm = Some((margin, 0.0));
            }
        }
        let (ms, ms_f) = l
            .iter()
            .zip(f)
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
        let controller = LinearController::new(&self.scenario, k_tilde)?;
        let vals = self.closed_loop_eigenvalues(&controller)?;
        let radius = vals.first().map_or(0.0, |v| v.norm());
        let response = controller.frequency_form();
        Ok(LoopReport {
            period_s: self.plant.period,
            k_tilde_n_per_m: k_tilde,
            spectral_radius: radius,
            stable: radius < 1.0,
            dominant_eigenvalues: vals.iter().take(24).map(|v| (v.re, v.im)).collect(),
            axes: self.margins(&response),
        })
    }

    /// The spectral radius against K~ over `k_values` (N/m).
    pub fn locus(&self, k_values: &[f64]) -> Result<Vec<(f64, Vec<c64>)>, AnalysisError> {
        k_values
            .par_iter()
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

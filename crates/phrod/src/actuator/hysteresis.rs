//! Rate-dependent Maxwell-slip hysteresis of the tube (docs/model.md, Hysteresis and creep).
//!
//! Each element i is a spring of stiffness $k_i$ in series with a slider of threshold $f_i$,
//! attached between the tube tip and the frame. Its state is the spring's elongation $h_i$
//! (energy $\tfrac12 k_i h_i^2$), its force $\sigma_i = k_i h_i$; the slider slips at the
//! viscoplastic (Bingham) rate
//! $$\dot z_i = \operatorname{sign}(\sigma_i)\,\max(0, |\sigma_i| - f_i)/\eta_i,\qquad
//! \eta_i = k_i\,\tau_s,$$
//! the Lipschitz regularization of the rate-independent slider: piecewise linear, so the
//! Newton matrix is exact on each piece (stuck, slipping either way) and the solver refactors
//! it when a slider changes piece ([`crate::ph::PortHamiltonian::jacobian_regime`]); and
//! $\dot h_i = \dot p - \dot z_i$. The element dissipates
//! $\sigma_i \dot z_i = |\sigma_i|\max(0, |\sigma_i| - f_i)/\eta_i \ge 0$ for any state: the passivity
//! conditions are $k_i > 0$, $f_i \ge 0$, $\tau_s > 0$. In the slow limit
//! ($\tau_s \dot p \ll f_i/k_i$) the element's force is $k_i$ times the stop operator of
//! width $r_i = f_i/k_i$ of the tube position, the elasto-plastic parallelogram; the set is a
//! Prandtl-Ishlinskii operator.

use crate::math::Real;

/// The most elements a hysteresis or creep set may have (each adds two states to the tube, and
/// the tube's states form one dense block of the Newton matrix).
pub const MAX_ELEMENTS: usize = 32;

/// The slip elements of one axis (both axes carry a copy).
#[derive(Debug, Clone, PartialEq, serde::Serialize, Default)]
pub struct Hysteresis {
    /// Spring stiffness k_i of each element, N/m.
    pub stiffness: Vec<f64>,
    /// Slip threshold f_i of each element, N.
    pub threshold: Vec<f64>,
    /// Slip relaxation time tau_s = eta_i / k_i, s.
    pub slip_time: f64,
}

/// A hysteresis or creep parameter outside the passivity conditions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("piezo field `{field}` = {value} {condition}")]
pub struct ElementError {
    /// The field (with the element index).
    pub field: String,
    /// The value.
    pub value: String,
    /// The violated condition.
    pub condition: &'static str,
}

impl Hysteresis {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.stiffness.len()
    }
    /// No elements.
    pub fn is_empty(&self) -> bool {
        self.stiffness.is_empty()
    }

    /// Check the passivity conditions k_i > 0, f_i >= 0, tau_s > 0 (and matching lengths).
    pub fn validate(&self) -> Result<(), ElementError> {
        if self.is_empty() {
            return Ok(());
        }
        if self.len() > MAX_ELEMENTS {
            return Err(ElementError {
                field: "hysteresis.stiffness_n_per_m".into(),
                value: format!("{} values", self.len()),
                condition: "must list at most 32 elements",
            });
        }
        if self.threshold.len() != self.stiffness.len() {
            return Err(ElementError {
                field: "hysteresis.threshold_n".into(),
                value: format!("{} values", self.threshold.len()),
                condition: "must give one threshold per element of hysteresis.stiffness_n_per_m",
            });
        }
        for (i, (&k, &f)) in self.stiffness.iter().zip(&self.threshold).enumerate() {
            if !(k.is_finite() && k > 0.0) {
                return Err(ElementError {
                    field: format!("hysteresis.stiffness_n_per_m[{i}]"),
                    value: k.to_string(),
                    condition:
                        "violates passivity: an element's spring must store energy (finite k > 0)",
                });
            }
            if !(f.is_finite() && f >= 0.0) {
                return Err(ElementError {
                    field: format!("hysteresis.threshold_n[{i}]"),
                    value: f.to_string(),
                    condition:
                        "violates passivity: a slider must oppose its slip (finite threshold >= 0)",
                });
            }
        }
        if !(self.slip_time.is_finite() && self.slip_time > 0.0) {
            return Err(ElementError {
                field: "hysteresis.slip_time_s".into(),
                value: self.slip_time.to_string(),
                condition: "violates passivity: the slip viscosity k tau_s must be finite and > 0",
            });
        }
        Ok(())
    }

    /// Slip rate $\dot z$ of element `i` at force `sigma` (N), m/s.
    pub fn slip_rate<T: Real>(&self, i: usize, sigma: T) -> T {
        let f = self.threshold[i];
        let eta = self.stiffness[i] * self.slip_time;
        let s = sigma.re();
        let over = s.abs() - f;
        if over <= 0.0 {
            return T::cst(0.0);
        }
        // sign(sigma) (|sigma| - f) / eta, with the derivative of sigma
        if s >= 0.0 {
            (sigma - T::cst(f)).scale(1.0 / eta)
        } else {
            (sigma + T::cst(f)).scale(1.0 / eta)
        }
    }

    /// The piece of the slip law element `i` is on at force `sigma`: 0 stuck, 1 slipping
    /// forward, 2 backward.
    pub fn piece(&self, i: usize, sigma: f64) -> u64 {
        if sigma.abs() <= self.threshold[i] {
            0
        } else if sigma > 0.0 {
            1
        } else {
            2
        }
    }

    /// The rate-independent (slow-limit) element forces at tube position `p` from the stop
    /// operators' memory `e` (each element's elongation, updated): $e_i \leftarrow
    /// \min(r_i, \max(-r_i, e_i + \Delta p))$ with $r_i = f_i/k_i$. Returns $\sum_i k_i e_i$, N.
    pub fn stop_force(&self, p_old: f64, p: f64, e: &mut [f64]) -> f64 {
        let mut force = 0.0;
        for (i, ei) in e.iter_mut().enumerate() {
            let r = self.threshold[i] / self.stiffness[i];
            *ei = (*ei + p - p_old).clamp(-r, r);
            force += self.stiffness[i] * *ei;
        }
        force
    }

    /// A set of `count` elements with thresholds $f_i = F\,i/N$ (i = 1..N) and equal stiffness
    /// $k_{total}/N$: the uniform Prandtl-Ishlinskii density whose loop opens fully once the
    /// element force reaches `max_threshold` (N) F.
    pub fn uniform(count: usize, total_stiffness: f64, max_threshold: f64, slip_time: f64) -> Self {
        let n = count.max(1) as f64;
        Self {
            stiffness: vec![total_stiffness / n; count],
            threshold: (1..=count).map(|i| max_threshold * i as f64 / n).collect(),
            slip_time,
        }
    }

    /// Total element stiffness, N/m.
    pub fn total_stiffness(&self) -> f64 {
        self.stiffness.iter().sum()
    }
    /// Largest threshold, N.
    pub fn max_threshold(&self) -> f64 {
        self.threshold.iter().copied().fold(0.0, f64::max)
    }
    /// Scale every stiffness so that they sum to `total` (the thresholds scale with them, so
    /// each element's width $r_i = f_i/k_i$ is kept).
    pub fn set_total_stiffness(&mut self, total: f64) {
        let s = total / self.total_stiffness();
        self.stiffness.iter_mut().for_each(|k| *k *= s);
        self.threshold.iter_mut().for_each(|f| *f *= s);
    }
    /// Scale every threshold so that the largest is `max` (the stiffnesses kept).
    pub fn set_max_threshold(&mut self, max: f64) {
        let top = self.max_threshold();
        if top > 0.0 {
            self.threshold.iter_mut().for_each(|f| *f *= max / top);
        } else {
            // no shape to keep: every threshold at `max`
            self.threshold.iter_mut().for_each(|f| *f = max);
        }
    }
}

/// A chain of Kelvin-Voigt elements in series with the tube's stiffness: element j is a spring
/// $k_j$ parallel to a damper $c_j = k_j \tau_j$, of elongation $d_j$ (energy $\tfrac12 k_j
/// d_j^2$), carrying the chain force $\sigma = K e$: $\dot d_j = (\sigma - k_j d_j)/c_j$,
/// dissipating $c_j \dot d_j^2 \ge 0$. The tube position is $p = e + \sum_j d_j$; under a held
/// force F the position creeps as $F\,(1/K + \sum_j (1 - e^{-t/\tau_j})/k_j)$ (quasi-static).
#[derive(Debug, Clone, PartialEq, serde::Serialize, Default)]
pub struct Creep {
    /// Spring stiffness k_j of each element, N/m.
    pub stiffness: Vec<f64>,
    /// Retardation time tau_j of each element, s.
    pub time_constant: Vec<f64>,
}

impl Creep {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.stiffness.len()
    }
    /// No elements.
    pub fn is_empty(&self) -> bool {
        self.stiffness.is_empty()
    }
    /// Check the passivity conditions k_j > 0, tau_j > 0 (and matching lengths).
    pub fn validate(&self) -> Result<(), ElementError> {
        if self.len() > MAX_ELEMENTS {
            return Err(ElementError {
                field: "creep.stiffness_n_per_m".into(),
                value: format!("{} values", self.len()),
                condition: "must list at most 32 elements",
            });
        }
        if self.time_constant.len() != self.stiffness.len() {
            return Err(ElementError {
                field: "creep.time_constant_s".into(),
                value: format!("{} values", self.time_constant.len()),
                condition: "must give one time constant per element of creep.stiffness_n_per_m",
            });
        }
        for (j, (&k, &tau)) in self.stiffness.iter().zip(&self.time_constant).enumerate() {
            if !(k.is_finite() && k > 0.0) {
                return Err(ElementError {
                    field: format!("creep.stiffness_n_per_m[{j}]"),
                    value: k.to_string(),
                    condition:
                        "violates passivity: an element's spring must store energy (finite k > 0)",
                });
            }
            if !(tau.is_finite() && tau > 0.0) {
                return Err(ElementError {
                    field: format!("creep.time_constant_s[{j}]"),
                    value: tau.to_string(),
                    condition:
                        "violates passivity: an element's damper c = k tau must be finite and > 0",
                });
            }
        }
        Ok(())
    }
    /// Total creep compliance $\sum_j 1/k_j$, m/N.
    pub fn compliance(&self) -> f64 {
        self.stiffness.iter().map(|k| 1.0 / k).sum()
    }
    /// Scale every compliance so that they sum to `total` (m/N).
    pub fn set_compliance(&mut self, total: f64) {
        let s = self.compliance() / total;
        self.stiffness.iter_mut().for_each(|k| *k *= s);
    }
    /// Shortest time constant, s.
    pub fn shortest_time(&self) -> f64 {
        self.time_constant
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }
    /// Scale every time constant so that the shortest is `tau` (s).
    pub fn set_shortest_time(&mut self, tau: f64) {
        let s = tau / self.shortest_time();
        self.time_constant.iter_mut().for_each(|t| *t *= s);
    }
    /// `count` elements with time constants $\tau_0 10^j$ (one per decade) and equal
    /// compliance `compliance / count`: a held force creeps by about the same amount per
    /// decade of time between $\tau_0$ and $\tau_0 10^{count-1}$ (the logarithmic creep of
    /// piezo ceramics).
    pub fn per_decade(count: usize, compliance: f64, shortest_time: f64) -> Self {
        let n = count.max(1) as f64;
        Self {
            stiffness: vec![n / compliance; count],
            time_constant: (0..count)
                .map(|j| shortest_time * 10f64.powi(j as i32))
                .collect(),
        }
    }
    /// The quasi-static creep position under a force `force` (N) held from t = 0, relative to
    /// the instantaneous compliance: $F \sum_j (1 - e^{-t/\tau_j})/k_j$, m.
    pub fn step_creep(&self, force: f64, t: f64) -> f64 {
        self.stiffness
            .iter()
            .zip(&self.time_constant)
            .map(|(k, tau)| force * (1.0 - (-t / tau).exp()) / k)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Dual;

    #[test]
    fn slip_rate_is_odd_continuous_and_dissipative() {
        let h = Hysteresis::uniform(1, 1000.0, 2.0, 1e-3);
        let eta = 1000.0 * 1e-3;
        for s in [-3.0, -2.05, -2.0, -1.0, 0.0, 1.0, 2.0, 2.5, 3.0] {
            let r: f64 = h.slip_rate(0, s);
            let rm: f64 = h.slip_rate(0, -s);
            assert_eq!(r, -rm);
            assert!(r * s >= 0.0);
            // the Bingham law and its dual-number derivative
            let expected = s.signum() * (s.abs() - 2.0).max(0.0) / eta;
            assert!((r - expected).abs() < 1e-15);
            let d = h.slip_rate(0, Dual::new(s, 1.0));
            let slope = if s.abs() > 2.0 { 1.0 / eta } else { 0.0 };
            assert_eq!(d.eps, slope);
            assert_eq!(
                h.piece(0, s),
                if s > 2.0 {
                    1
                } else if s < -2.0 {
                    2
                } else {
                    0
                }
            );
        }
        // continuous at the threshold
        assert!(h.slip_rate::<f64>(0, 2.0 + 1e-12).abs() < 1e-11);
    }

    #[test]
    fn passivity_conditions_are_named() {
        let mut h = Hysteresis::uniform(3, 1000.0, 2.0, 1e-3);
        h.stiffness[1] = -1.0;
        let e = h.validate().unwrap_err().to_string();
        assert!(
            e.contains("stiffness_n_per_m[1]") && e.contains("passivity"),
            "{e}"
        );
        let mut c = Creep::per_decade(3, 1e-6, 0.1);
        c.time_constant[2] = 0.0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("time_constant_s[2]"), "{e}");
    }
}

//! Inverse-model feedforward of the tube's hysteresis and creep (docs/model.md, Hysteresis and
//! creep: compensation).
//!
//! The compensator makes the tube answer a voltage command $V_c$ as the linear tube would: it
//! aims at the linear tube's quasi-static position $p_d = k_f V_c / K$ (per principal axis) and
//! applies the force the model of the nonlinear tube needs there,
//! $$k_f V = \sigma + \sum_i k_i\,E_{r_i}(p_d),$$
//! with $E_r$ the stop operator of width $r_i = f_i/k_i$ (the slow limit of a slip element:
//! the inverse of a Prandtl-Ishlinskii set is again one) and $\sigma$ the chain force that
//! holds the creep chain at $p_d$: $\sigma = K (p_d - \sum_j \hat d_j)$ with the model's creep
//! elongations $\hat d_j$ integrated alongside, $\dot{\hat d}_j = (\sigma - k_j \hat d_j)/c_j$
//! (implicit Euler, unconditionally stable). Without creep $\sigma = k_f V_c$. Exact for the
//! model in the quasi-static limit; the tube's own dynamics (840 Hz for Table III) are left as
//! they are.

use super::{Creep, Hysteresis, PiezoTube};

/// The compensator's model and memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Compensator {
    tube: PiezoTube,
    /// Per principal axis: the stop operators' elongations.
    stops: [Vec<f64>; 2],
    /// Per principal axis: the creep elongations.
    creep: [Vec<f64>; 2],
    /// Per principal axis: the last aimed position, m.
    last: [f64; 2],
}

impl Compensator {
    /// A compensator for `tube` (its linear part: K, k_f, the axes' rotation) with the
    /// `hysteresis` and `creep` models it inverts, starting from the virgin state.
    pub fn new(tube: &PiezoTube, hysteresis: Hysteresis, creep: Creep) -> Self {
        let tube = PiezoTube {
            hysteresis,
            creep,
            ..tube.clone()
        };
        let stops = [0, 1].map(|_| vec![0.0; tube.hysteresis.len()]);
        let creep = [0, 1].map(|_| vec![0.0; tube.creep.len()]);
        Self {
            tube,
            stops,
            creep,
            last: [0.0; 2],
        }
    }

    /// The model it inverts.
    pub fn model(&self) -> &PiezoTube {
        &self.tube
    }

    /// Settle the memory at a held command `volts` (the creep chain fully crept: the limit of
    /// an infinite step) and return the voltages that hold the tube there.
    pub fn settle(&mut self, volts: [f64; 2]) -> [f64; 2] {
        self.voltage(volts, f64::INFINITY)
    }

    /// The voltages (electrode frame, V) to apply for the commanded `volts` over a step of
    /// `dt` (s); advances the memory.
    pub fn voltage(&mut self, volts: [f64; 2], dt: f64) -> [f64; 2] {
        let tube = &self.tube;
        let kf = [tube.axis1.force_factor, tube.axis2.force_factor];
        let stiffness = [tube.axis1.stiffness, tube.axis2.stiffness];
        let (f1, f2) = tube.to_principal(kf[0] * volts[0], kf[1] * volts[1]);
        let mut force = [f1, f2];
        for (a, f) in force.iter_mut().enumerate() {
            let k = stiffness[a];
            let aim = *f / k;
            let sigma = if tube.creep.is_empty() {
                *f
            } else {
                // implicit Euler of the chain held at `aim`: d' = a_j d + b_j sigma',
                // sigma' = K (aim - sum d')
                let (mut sum_ad, mut sum_b) = (0.0, 0.0);
                for (j, d) in self.creep[a].iter().enumerate() {
                    let (kj, tau) = (tube.creep.stiffness[j], tube.creep.time_constant[j]);
                    let (decay, gain) = implicit_euler(dt, kj, tau);
                    sum_ad += decay * d;
                    sum_b += gain;
                }
                let sigma = k * (aim - sum_ad) / (1.0 + k * sum_b);
                for (j, d) in self.creep[a].iter_mut().enumerate() {
                    let (kj, tau) = (tube.creep.stiffness[j], tube.creep.time_constant[j]);
                    let (decay, gain) = implicit_euler(dt, kj, tau);
                    *d = decay * *d + gain * sigma;
                }
                sigma
            };
            let hysteretic = if tube.hysteresis.is_empty() {
                0.0
            } else {
                tube.hysteresis
                    .stop_force(self.last[a], aim, &mut self.stops[a])
            };
            self.last[a] = aim;
            *f = sigma + hysteretic;
        }
        let (fx, fy) = tube.to_electrode(force[0], force[1]);
        [fx / kf[0], fy / kf[1]]
    }
}

/// One implicit-Euler step of $\dot d = (\sigma - k d)/(k \tau)$: $d' = a\,d + b\,\sigma'$
/// with $a = 1/(1 + \Delta t/\tau)$, $b = a\,\Delta t/(k\tau)$ (an infinite step: $a = 0$,
/// $b = 1/k$, the crept equilibrium).
fn implicit_euler(dt: f64, k: f64, tau: f64) -> (f64, f64) {
    if dt.is_infinite() {
        return (0.0, 1.0 / k);
    }
    let decay = 1.0 / (1.0 + dt / tau);
    (decay, decay * dt / (k * tau))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without creep, a slow ramp up from the virgin state adds the elements' stop forces:
    /// k_i times min(p, r_i).
    #[test]
    fn virgin_ramp_adds_the_stop_forces() {
        let tube = PiezoTube::paper();
        let h = Hysteresis::uniform(4, 0.2 * tube.axis1.stiffness, 0.05, 1e-4);
        let mut c = Compensator::new(&tube, h.clone(), Creep::default());
        let kf = tube.axis1.force_factor;
        let k = tube.axis1.stiffness;
        for step in 1..=100 {
            let vc = 2.0 * step as f64;
            let v = c.voltage([vc, 0.0], 1e-4);
            let p = kf * vc / k;
            let expected: f64 = (0..4)
                .map(|i| h.stiffness[i] * p.min(h.threshold[i] / h.stiffness[i]))
                .sum();
            assert!((kf * (v[0] - vc) - expected).abs() < 1e-12 * (1.0 + expected));
            assert!(v[1].abs() < 1e-12);
        }
    }

    /// With creep only, the chain force of a held command decays so that the quasi-static
    /// position stays at the aim: sigma (1/K + sum (1 - e^{-t/tau})/k_j) -> aim.
    #[test]
    fn held_command_relaxes_the_force() {
        let tube = PiezoTube::paper();
        let k = tube.axis1.stiffness;
        let creep = Creep::per_decade(3, 0.1 / k, 0.01);
        let mut c = Compensator::new(&tube, Hysteresis::default(), creep.clone());
        let dt = 1e-4;
        let mut v = [0.0; 2];
        for _ in 0..20_000 {
            v = c.voltage([100.0, 0.0], dt);
        }
        // after 2 s (20 tau of the second element), the force approaches aim / (1/K + C)
        let aim = tube.axis1.force_factor * 100.0 / k;
        let sigma = v[0] * tube.axis1.force_factor;
        let long = aim / (1.0 / k + creep.compliance());
        assert!(sigma < tube.axis1.force_factor * 100.0);
        assert!(sigma > long, "{sigma} {long}");
    }
}

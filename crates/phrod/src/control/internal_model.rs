//! The internal model of the output regulator (docs/model.md, Output regulation): one
//! undamped oscillator per reference frequency and axis, a copy of the exosystem that
//! generates the reference, driven by the tracking error $e = p^* - p$.
//!
//! Per frequency $\omega$, with states $(w, v)$ in metres and stiffness $k$:
//! $\dot w = \omega v$, $\dot v = -\omega (w + e)$, force $F = k (w + e)$, energy
//! $H = \tfrac{k}{2}\left((w + e)^2 + v^2\right)$. As a transfer, $F = k\,\frac{s^2}{s^2 +
//! \omega^2} E$: infinite gain at $\omega$ (the internal-model principle), $k$ at high
//! frequency, none at DC. In the coordinates $\xi = (w + e, v)$ it is the port-Hamiltonian
//! oscillator $\dot\xi = \omega J \xi + (1, 0)^T \dot e$, $F = \partial H / \partial \xi_1$
//! with $J = \begin{pmatrix} 0 & 1 \\ -1 & 0 \end{pmatrix}$: it stores $H$ and takes the power
//! $F \dot e$, which is minus the power $F \dot p$ it gives the plant (a power-preserving
//! interconnection, exact when $p$ is collocated with the force: the tube).
//!
//! Phase-aligned form: $F = k(\cos\phi\,(w + e) + \sin\phi\, v)$, i.e.
//! $F = k\,\frac{s^2\cos\phi - \omega s \sin\phi}{s^2 + \omega^2} E$, still infinite at
//! $\omega$. To first order the pair at $i\omega$ moves by
//! $\delta = -i\,\tfrac{k\omega}{2} e^{i\phi} G(i\omega)$ ($G$: the regulated position per
//! force with the rest of the loop closed); $\phi = -\pi/2 - \arg G$ points it straight left
//! whatever the plant's phase (above the fiber's resonance, where the passive form
//! destabilizes). It is not passive for $\phi \ne 0$: $H$ is then the oscillators' energy, not
//! a Lyapunov function, and stability is the linearized loop's (`phrod margins`).
//!
//! Sampled at the period $T$ with the error held ($e_k$ over the period), the update is exact:
//! $(w_{k+1} + e_k, v_{k+1}) = R(\omega T)(w_k + e_k, v_k)$, a rotation, so the discrete model
//! has its poles at $e^{\pm i \omega T}$ exactly and keeps the internal-model principle for the
//! sampled loop.

/// The regulator's internal model: frequencies per axis and the stiffness of every oscillator.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InternalModel {
    /// Frequencies per axis (x, y), Hz, each > 0.
    pub frequencies_hz: [Vec<f64>; 2],
    /// Stiffness k of each oscillator, N/m.
    pub stiffness_n_per_m: f64,
    /// How the output phases are chosen.
    pub phase: RegulatorPhase,
    /// Output phase phi of each oscillator, rad (0: the passive form; see the module doc).
    pub phases_rad: [Vec<f64>; 2],
}

/// How the internal model's output phases are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RegulatorPhase {
    /// phi = 0: the passive, power-preserving form.
    Passive,
    /// phi = -pi/2 - arg G(i w) from the linearized loop (not passive; works above the fiber's
    /// resonance).
    Aligned,
}

/// The running oscillators of one axis: (frequency rad/s, w, v) each.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct InternalModelState {
    stiffness: f64,
    rotation: [Vec<(f64, f64)>; 2],
    /// (cos phi, sin phi) of each oscillator's output.
    output: [Vec<(f64, f64)>; 2],
    states: [Vec<[f64; 2]>; 2],
}

impl InternalModelState {
    /// Oscillators of `model` sampled every `period` s, at rest.
    pub(crate) fn new(model: &InternalModel, period: f64) -> Self {
        let rotation = [0, 1].map(|a| {
            model.frequencies_hz[a]
                .iter()
                .map(|f| {
                    let angle = 2.0 * std::f64::consts::PI * f * period;
                    (angle.cos(), angle.sin())
                })
                .collect()
        });
        let states = [0, 1].map(|a| vec![[0.0; 2]; model.frequencies_hz[a].len()]);
        let output = [0, 1].map(|a| {
            (0..model.frequencies_hz[a].len())
                .map(|i| {
                    let phi = model.phases_rad[a].get(i).copied().unwrap_or(0.0);
                    (phi.cos(), phi.sin())
                })
                .collect()
        });
        Self {
            stiffness: model.stiffness_n_per_m,
            rotation,
            output,
            states,
        }
    }

    /// All oscillators at rest.
    pub(crate) fn reset(&mut self) {
        for axis in &mut self.states {
            axis.fill([0.0; 2]);
        }
    }

    /// The force on axis `a` for the error `e` (m), then the states advanced over one period
    /// with `e` held. N.
    pub(crate) fn update(&mut self, a: usize, e: f64) -> f64 {
        let mut force = 0.0;
        for ((s, (c, sn)), (co, so)) in self.states[a]
            .iter_mut()
            .zip(&self.rotation[a])
            .zip(&self.output[a])
        {
            let (u, v) = (s[0] + e, s[1]);
            force += self.stiffness * (co * u + so * v);
            s[0] = c * u + sn * v - e;
            s[1] = -sn * u + c * v;
        }
        force
    }

    /// $\sum \tfrac{k}{2}((w + e)^2 + v^2)$ over both axes for the errors `e` (m), J.
    pub(crate) fn energy(&self, e: [f64; 2]) -> f64 {
        (0..2)
            .map(|a| {
                self.states[a]
                    .iter()
                    .map(|s| 0.5 * self.stiffness * ((s[0] + e[a]).powi(2) + s[1] * s[1]))
                    .sum::<f64>()
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Driven by a sampled sine at its own frequency, the oscillator's force grows linearly
    /// (resonance: the internal model's infinite gain); at rest with a constant error it gives
    /// a bounded force (no DC gain): F_k = k e cos(k w T).
    #[test]
    fn the_oscillator_resonates_at_its_frequency_only() {
        let model = InternalModel {
            frequencies_hz: [vec![50.0], vec![]],
            stiffness_n_per_m: 2.0,
            phase: RegulatorPhase::Passive,
            phases_rad: [vec![0.0], vec![]],
        };
        let period = 1e-4;
        let mut im = InternalModelState::new(&model, period);
        let w = 2.0 * std::f64::consts::PI * 50.0;
        let peak = |im: &mut InternalModelState, from: usize, to: usize| {
            (from..to)
                .map(|k| im.update(0, 1e-6 * (w * k as f64 * period).sin()).abs())
                .fold(0.0, f64::max)
        };
        let first = peak(&mut im, 0, 2000);
        let second = peak(&mut im, 2000, 4000);
        // the envelope of a resonance driven from rest grows linearly: about twice as large
        // over the second 0.2 s as over the first
        assert!(
            second > 1.8 * first && second < 2.2 * first,
            "{first} {second}"
        );
        im.reset();
        for k in 0..1000 {
            let f = im.update(0, 1e-6);
            let expected = 2.0 * 1e-6 * (w * k as f64 * period).cos();
            assert!((f - expected).abs() < 1e-15, "{k}: {f} vs {expected}");
        }
        // the y axis has no oscillator
        assert_eq!(im.update(1, 1.0), 0.0);
    }

    /// With the error held, the update is a rotation of (w + e, v): the energy is unchanged.
    #[test]
    fn the_sampled_update_keeps_the_energy_at_a_held_error() {
        let model = InternalModel {
            frequencies_hz: [vec![3.0, 7.5], vec![2.0]],
            stiffness_n_per_m: 5.0,
            phase: RegulatorPhase::Aligned,
            phases_rad: [vec![0.0, 0.3], vec![-1.0]],
        };
        let mut im = InternalModelState::new(&model, 1e-3);
        for k in 0..500 {
            im.update(0, 1e-6 * (k as f64).sin());
            im.update(1, 2e-6 * (0.3 * k as f64).cos());
        }
        let e = [0.7e-6, -0.2e-6];
        let before = im.energy(e);
        im.update(0, e[0]);
        im.update(1, e[1]);
        let after = im.energy(e);
        assert!((after - before).abs() <= 1e-14 * before, "{before} {after}");
    }
}

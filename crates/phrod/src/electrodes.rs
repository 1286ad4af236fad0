//! Virtual electrodes: the drive that gives the tip a chosen motion at one frequency, for a
//! scanner whose axes do not answer alike (an elliptical fiber, unequal or misaligned tube
//! axes: whirl). With $G(i\omega)$ the 2 x 2 response of the tip (x, y) to the commanded
//! voltages (x, y), linearized at rest, the voltage phasors are $V = G^{-1} z$ for the wanted
//! tip phasors z: the drive along the scanner's own eigen-directions, with each one's gain and
//! phase undone (docs/imaging.md, Whirl).
//!
//! Phasors follow the signals' sine convention: $a \sin(\omega t + \phi)$ is $a e^{i\phi}$. The
//! response is taken at the frequency the implicit midpoint rule maps the drive to, so that
//! the run at `dt` answers as designed: the midpoint rule's response to a sine of frequency
//! $f$ is the continuous response at $\tan(\pi f \Delta t)/(\pi \Delta t)$ (the bilinear map);
//! under `gauss4` at the frequency its stability function maps to $f$
//! ([`crate::integrate::Method::continuous_omega`]).

use crate::analysis::AnalysisError;
use crate::ph::frequency_response;
use crate::scenario::Scenario;
use faer::c64;
use serde::Serialize;

/// A drive for a wanted tip motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VirtualDrive {
    /// Drive frequency, Hz.
    pub frequency_hz: f64,
    /// Frequency at which the linearized response was taken (the midpoint rule's image of
    /// the drive frequency at the scenario's step), Hz.
    pub response_frequency_hz: f64,
    /// Commanded voltage amplitude per electrode (x, y), V.
    pub amplitude_v: [f64; 2],
    /// Phase per electrode (x, y), rad, in the sine convention.
    pub phase_rad: [f64; 2],
    /// The response G (tip m per commanded V): `[output][input]` as [re, im].
    pub response: [[[f64; 2]; 2]; 2],
}

/// The voltages that make the tip move as `a_k sin(2 pi f t + phi_k)` along x and y
/// (`tip_amplitude_m`, `tip_phase_rad`) at `frequency_hz`, from the scanner linearized at rest.
pub fn drive_for_tip(
    scenario: &Scenario,
    frequency_hz: f64,
    tip_amplitude_m: [f64; 2],
    tip_phase_rad: [f64; 2],
) -> Result<VirtualDrive, AnalysisError> {
    let dt = scenario.dt;
    if !(frequency_hz.is_finite() && frequency_hz > 0.0 && frequency_hz < 0.5 / dt) {
        return Err(AnalysisError::Setting {
            field: "frequency",
            value: frequency_hz.to_string(),
            reason: "must be a frequency > 0 below the step's Nyquist frequency 1/(2 dt), Hz",
        });
    }
    if tip_amplitude_m
        .iter()
        .chain(&tip_phase_rad)
        .any(|v| !v.is_finite())
    {
        return Err(AnalysisError::Setting {
            field: "tip",
            value: format!("{tip_amplitude_m:?}, {tip_phase_rad:?}"),
            reason: "the tip amplitudes and phases must be finite",
        });
    }
    scenario
        .check()
        .map_err(|e| AnalysisError::Failed(e.to_string()))?;
    let plant = scenario.plant();
    let x0 = plant.rest_state();
    let u0 = plant.zero_input();
    let [tx, ty, _, _] = plant.position_rows(&x0).ok_or(AnalysisError::Setting {
        field: "piezo",
        value: "none".into(),
        reason: "a drive needs the piezo tube: add a [piezo] table",
    })?;
    let two_pi = 2.0 * std::f64::consts::PI;
    let warped = scenario
        .solver
        .method
        .continuous_omega(two_pi * frequency_hz, dt)
        / two_pi;
    let gain = scenario.drive.as_ref().map_or(1.0, |d| d.amplifier_gain);
    let mut g = [[c64::new(0.0, 0.0); 2]; 2];
    #[allow(clippy::needless_range_loop)] // g is indexed [output][input]
    for input in 0..2 {
        let r = frequency_response(
            &plant,
            &x0,
            &u0,
            input,
            &[tx.clone(), ty.clone()],
            &[warped],
        )
        .map_err(|e| AnalysisError::Failed(format!("frequency response: {e}")))?;
        for output in 0..2 {
            let p = r[output][0];
            let phase = p.phase_deg.to_radians();
            g[output][input] = c64::new(
                gain * p.magnitude * phase.cos(),
                gain * p.magnitude * phase.sin(),
            );
        }
    }
    let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
    let size = g.iter().flatten().map(|v| v.norm()).fold(0.0, f64::max);
    if det.norm().is_nan() || det.norm() <= 1e-12 * size * size {
        return Err(AnalysisError::Failed(format!(
            "the tip cannot be steered at {frequency_hz} Hz: the 2 x 2 response is singular"
        )));
    }
    let z = [0, 1].map(|k| {
        c64::new(
            tip_amplitude_m[k] * tip_phase_rad[k].cos(),
            tip_amplitude_m[k] * tip_phase_rad[k].sin(),
        )
    });
    let v = [
        (g[1][1] * z[0] - g[0][1] * z[1]) / det,
        (g[0][0] * z[1] - g[1][0] * z[0]) / det,
    ];
    // the amplifier clips at its saturation: a drive beyond it would not give the motion
    let saturation = scenario
        .drive
        .as_ref()
        .map_or(f64::INFINITY, |d| d.saturation_v);
    let applied = v.map(|c| gain * c.norm());
    let worst = applied[0].max(applied[1]);
    if worst > saturation {
        let axis = if applied[0] >= applied[1] { "x" } else { "y" };
        return Err(AnalysisError::Failed(format!(
            "the tip motion needs {worst:.4} V applied on {axis}, beyond piezo.saturation_v = {saturation} V: ask for at most {:.4} of it (the response is linear)",
            saturation / worst
        )));
    }
    Ok(VirtualDrive {
        frequency_hz,
        response_frequency_hz: warped,
        amplitude_v: v.map(|c| c.norm()),
        phase_rad: v.map(|c| c.im.atan2(c.re)),
        response: g.map(|row| row.map(|c| [c.re, c.im])),
    })
}

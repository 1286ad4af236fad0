//! Validation of `[control]`'s law (`law`, its gains and `integral_time_s`) into a
//! [`ControllerKind`], and of `[control.uncertainty]` into the box a design is checked on.

use super::field::{count, field_err, positive};
use super::schema::{self, LawChoice};
use super::ScenarioError;
use crate::control::{ControllerKind, Law};

/// The law of `[control]` with the shaped stiffness `k_tilde` (N/m) and damping `b_tilde`.
pub(super) fn controller(
    c: &schema::RawControl,
    k_tilde: f64,
    b_tilde: f64,
) -> Result<ControllerKind, ScenarioError> {
    let controller = match c.law.unwrap_or(LawChoice::Idapbc) {
        LawChoice::Idapbc | LawChoice::OutputRegulation => ControllerKind::IdaPbc {
            k_tilde,
            b_tilde,
            law: Law::Tip,
        },
        LawChoice::IdapbcMatched | LawChoice::OutputRegulationMatched => ControllerKind::IdaPbc {
            k_tilde,
            b_tilde,
            law: Law::Piezo,
        },
        LawChoice::Integral
        | LawChoice::IntegralMatched
        | LawChoice::OutputRegulationIntegral
        | LawChoice::OutputRegulationIntegralMatched => ControllerKind::Integral {
            k_tilde,
            b_tilde,
            integral_time_s: integral_time(c, k_tilde, b_tilde)?,
            law: if matches!(
                c.law,
                Some(LawChoice::Integral | LawChoice::OutputRegulationIntegral)
            ) {
                Law::Tip
            } else {
                Law::Piezo
            },
        },
        LawChoice::Pd => ControllerKind::Pd { k_tilde, b_tilde },
        LawChoice::Feedforward => ControllerKind::Feedforward,
    };
    if c.integral_time_s.is_some() && !matches!(controller, ControllerKind::Integral { .. }) {
        return Err(field_err(
            "control.integral_time_s",
            c.integral_time_s.unwrap_or(0.0),
            "needs an integral law (\"integral\", \"output_regulation_integral\" or their \"_matched\" forms)",
        ));
    }
    Ok(controller)
}

/// `control.integral_time_s`: given (> 0), or the paper law's time constant b~ / K~.
fn integral_time(c: &schema::RawControl, k_tilde: f64, b_tilde: f64) -> Result<f64, ScenarioError> {
    match c.integral_time_s {
        Some(t) => positive("control.integral_time_s", t),
        None if k_tilde > 0.0 && b_tilde > 0.0 => Ok(b_tilde / k_tilde),
        None => Err(field_err(
            "control.integral_time_s",
            "none",
            "must be given when k_tilde or b_tilde_n_s_per_m is 0 (its default is b~ / K~)",
        )),
    }
}

/// Validate `[control]`, `[reference]` and `[[disturbance]]`.
/// Most points of `[control.uncertainty]` besides the vertices.
const MAX_RANDOM_POINTS: usize = 4096;

/// `[control.uncertainty]`: every bound ordered and keeping the parameter positive.
pub(super) fn uncertainty(
    u: &schema::RawUncertainty,
) -> Result<crate::control::UncertaintyBox, ScenarioError> {
    use crate::control::{Bound, Range, Uncertain, UncertaintyBox};
    use schema::RawBound;
    let raw = [
        u.stiffness,
        u.force_factor,
        u.mass,
        u.damping,
        u.amplifier_gain,
        u.youngs_modulus,
        u.density,
        u.damping_ratio,
    ];
    let mut bounds = Vec::new();
    for (parameter, given) in Uncertain::ALL.into_iter().zip(raw) {
        let Some(given) = given else { continue };
        let field = format!("control.uncertainty.{}", parameter.key());
        let range = match given {
            RawBound::Symmetric(r) if r.is_finite() && (0.0..1.0).contains(&r) => {
                Range::Relative { low: -r, high: r }
            }
            RawBound::Symmetric(r) => {
                return Err(field_err(&field, r, "must be a relative bound in [0, 1)"))
            }
            RawBound::Relative([low, high])
                if low.is_finite() && high.is_finite() && -1.0 < low && low <= high =>
            {
                Range::Relative { low, high }
            }
            RawBound::Relative([low, high]) => {
                return Err(field_err(
                    &field,
                    format!("[{low}, {high}]"),
                    "must be [low, high] relative deviations with -1 < low <= high",
                ))
            }
            RawBound::Absolute { min, max }
                if min.is_finite() && max.is_finite() && 0.0 < min && min <= max =>
            {
                Range::Absolute { min, max }
            }
            RawBound::Absolute { min, max } => {
                return Err(field_err(
                    &field,
                    format!("{{ min = {min}, max = {max} }}"),
                    "must have 0 < min <= max (SI units)",
                ))
            }
        };
        bounds.push(Bound { parameter, range });
    }
    let delay_samples = count(
        "control.uncertainty.delay_samples",
        u.delay_samples,
        0,
        0..=super::MAX_DELAY_SAMPLES,
    )?;
    let random_points = count(
        "control.uncertainty.random_points",
        u.random_points,
        64,
        0..=MAX_RANDOM_POINTS,
    )?;
    if bounds.is_empty() && delay_samples == 0 {
        return Err(field_err(
            "control.uncertainty",
            "no bound",
            "needs at least one bound (stiffness, force_factor, mass, damping, amplifier_gain, youngs_modulus, density, damping_ratio) or delay_samples",
        ));
    }
    Ok(UncertaintyBox {
        bounds,
        delay_samples,
        random_points,
        seed: u.seed.unwrap_or(1),
    })
}

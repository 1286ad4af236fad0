//! The checks of a scenario's fields: each error names the dotted field, its value and what
//! is expected ([`ScenarioError::Field`]).

use super::ScenarioError;

/// The error of `field` holding `value`, which `reason` says is wrong.
pub(super) fn field_err(
    field: &str,
    value: impl std::fmt::Display,
    reason: impl Into<std::borrow::Cow<'static, str>>,
) -> ScenarioError {
    ScenarioError::Field {
        field: field.to_string(),
        value: crate::message::compact_numbers(&value.to_string()),
        reason: reason.into(),
    }
}

/// `v`, if finite and > 0.
pub(super) fn positive(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(field_err(field, v, "must be a finite number > 0"))
    }
}

/// `v`, if every component is finite.
pub(super) fn finite3(field: &str, v: [f64; 3]) -> Result<[f64; 3], ScenarioError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(v)
    } else {
        Err(field_err(field, format!("{v:?}"), "must be finite"))
    }
}

/// A count given as `v` (`default` if absent), within `range` (every count a user gives has an
/// upper bound: a run's work and its files grow with it).
pub(super) fn count(
    field: &str,
    v: Option<i64>,
    default: usize,
    range: std::ops::RangeInclusive<usize>,
) -> Result<usize, ScenarioError> {
    match v {
        None => Ok(default),
        Some(c) if usize::try_from(c).is_ok_and(|c| range.contains(&c)) => Ok(c as usize),
        Some(c) => Err(field_err(
            field,
            c,
            format!(
                "must be a whole number from {} to {}",
                range.start(),
                range.end()
            ),
        )),
    }
}

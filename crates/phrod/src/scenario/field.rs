//! The checks of a scenario's fields: each error names the dotted field, its value and what
//! is expected ([`ScenarioError::Field`]).

use super::ScenarioError;

/// The error of `field` holding `value`, which `reason` says is wrong.
pub(super) fn field_err(
    field: &str,
    value: impl std::fmt::Display,
    reason: &'static str,
) -> ScenarioError {
    ScenarioError::Field {
        field: field.to_string(),
        value: crate::message::compact_numbers(&value.to_string()),
        reason,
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

/// A count given as `v` (`default` if absent), at least `min` (0 or 1).
pub(super) fn count(
    field: &str,
    v: Option<i64>,
    default: usize,
    min: i64,
) -> Result<usize, ScenarioError> {
    match v {
        None => Ok(default),
        Some(c) if c >= min => Ok(c as usize),
        Some(c) => Err(field_err(
            field,
            c,
            if min == 0 {
                "must be >= 0"
            } else {
                "must be >= 1"
            },
        )),
    }
}

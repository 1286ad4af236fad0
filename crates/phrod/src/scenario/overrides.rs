//! Overrides of scenario keys by their dotted path (`rod.length_m=0.04`), applied to the file's
//! text before it is validated, so that an overridden value is parsed and checked exactly as if
//! it stood in the file.

use super::ScenarioError;

/// One `path=value` override. The value is read as a TOML value (`0.04`, `[1e-5, 0.0]`,
/// `"idapbc"`); a bare word that is not one (`idapbc`) is taken as a string.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted path of the key, e.g. `control.k_tilde`.
    pub path: Vec<String>,
    /// The value.
    pub value: toml::Value,
}

impl Override {
    /// The override of the dotted `path` (`control.k_tilde`) by `value`.
    pub fn new(path: &str, value: impl Into<toml::Value>) -> Self {
        Override {
            path: path.split('.').map(str::to_string).collect(),
            value: value.into(),
        }
    }
}

impl std::str::FromStr for Override {
    type Err = ScenarioError;

    fn from_str(text: &str) -> Result<Self, ScenarioError> {
        let bad = |reason: &'static str| ScenarioError::Field {
            field: "--set".into(),
            value: super::quoted(text),
            reason: reason.into(),
        };
        let (path, value) = text
            .split_once('=')
            .ok_or_else(|| bad("must read key.path=value"))?;
        let path: Vec<String> = path
            .trim()
            .split('.')
            .map(|k| k.trim().to_string())
            .collect();
        if path.iter().any(|k| {
            k.is_empty()
                || !k
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        }) {
            return Err(bad("needs a dotted path of plain keys before `=`"));
        }
        let value = value.trim();
        let parsed = toml::from_str::<toml::Table>(&format!("v = {value}")).ok();
        // a value that reads as more than one (`0.1\nrod.x = 2`) is refused, not cut
        if parsed.as_ref().is_some_and(|t| t.len() > 1) || value.contains('\n') && parsed.is_none()
        {
            return Err(bad("must be one TOML value (it holds several lines)"));
        }
        let value = match parsed.and_then(|mut t| t.remove("v")) {
            Some(v) => v,
            None if !value.is_empty() => toml::Value::String(value.to_string()),
            None => return Err(bad("needs a value after `=`")),
        };
        Ok(Override { path, value })
    }
}

/// The scenario text with `overrides` applied in order (tables created as needed).
pub fn apply(text: &str, overrides: &[Override]) -> Result<String, ScenarioError> {
    if overrides.is_empty() {
        return Ok(text.to_string());
    }
    let mut table: toml::Table = toml::from_str(text)
        .map_err(|e| ScenarioError::Toml(Box::new(super::toml_error(text, &e))))?;
    apply_to_table(&mut table, overrides)?;
    toml::to_string(&table).map_err(|e| ScenarioError::Parse(e.to_string()))
}

/// The scenario text with each `(key, value)` set as `--set key=value` sets it (the value
/// read as TOML, a bare word as a string).
pub fn edit(text: &str, set: &[(&str, &str)]) -> Result<String, ScenarioError> {
    let changes = set
        .iter()
        .map(|(k, v)| format!("{k}={v}").parse())
        .collect::<Result<Vec<Override>, _>>()?;
    apply(text, &changes)
}

/// The scenario text without the dotted `keys` (values or whole tables; one that is not there
/// is left alone).
pub fn without(text: &str, keys: &[&str]) -> Result<String, ScenarioError> {
    let mut table: toml::Table = toml::from_str(text)
        .map_err(|e| ScenarioError::Toml(Box::new(super::toml_error(text, &e))))?;
    for key in keys {
        remove(&mut table, key);
    }
    toml::to_string(&table).map_err(|e| ScenarioError::Parse(e.to_string()))
}

/// Apply `overrides` in order to a parsed scenario (tables created as needed).
pub fn apply_to_table(
    table: &mut toml::Table,
    overrides: &[Override],
) -> Result<(), ScenarioError> {
    for o in overrides {
        let (last, parents) = o.path.split_last().expect("a path has a key");
        let mut at = &mut *table;
        for (i, key) in parents.iter().enumerate() {
            let entry = at
                .entry(key.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            at = match entry {
                toml::Value::Table(t) => t,
                _ => {
                    return Err(ScenarioError::NotATable {
                        field: o.path[..=i].join("."),
                    })
                }
            };
        }
        at.insert(last.clone(), o.value.clone());
    }
    Ok(())
}

/// The value at a dotted `path` of a parsed scenario, if it is there.
pub fn get<'a>(table: &'a toml::Table, path: &[String]) -> Option<&'a toml::Value> {
    let (last, parents) = path.split_last()?;
    let mut at = table;
    for key in parents {
        at = at.get(key)?.as_table()?;
    }
    at.get(last)
}

/// Take the dotted `key` out of a parsed scenario, if it is there.
pub fn remove(table: &mut toml::Table, key: &str) {
    let path: Vec<&str> = key.split('.').collect();
    let Some((last, parents)) = path.split_last() else {
        return;
    };
    let mut at = table;
    for k in parents {
        match at.get_mut(*k) {
            Some(toml::Value::Table(t)) => at = t,
            _ => return,
        }
    }
    at.remove(*last);
}

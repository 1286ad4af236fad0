//! Metric paths into a point's summary: keys joined by dots, array entries by `[i]`
//! (`control.axes[0].settling_time_s`, `frequencies_hz[0]`, `energy.balance_max_rel_error`).

use super::SweepError;
use serde_json::Value;

/// One step of a path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// An object's key.
    Key(String),
    /// An array's entry.
    Index(usize),
}

/// A parsed metric path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MetricPath {
    /// The path as written (the column's name).
    pub text: String,
    /// Its steps.
    pub steps: Vec<Step>,
}

impl std::str::FromStr for MetricPath {
    type Err = SweepError;

    fn from_str(text: &str) -> Result<Self, SweepError> {
        let bad = || {
            SweepError::Field {
            field: "sweep.metrics".into(),
            value: format!("\"{text}\""),
            reason: "must be a path such as \"energy.balance_max_rel_error\" or \"frequencies_hz[0]\" (keys by dots, array entries by [i])".into(),
        }
        };
        let mut steps = Vec::new();
        for part in text.split('.') {
            let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(bad());
            }
            steps.push(Step::Key(name.to_string()));
            while !rest.is_empty() {
                let close = rest.find(']').ok_or_else(bad)?;
                if !rest.starts_with('[') {
                    return Err(bad());
                }
                let i: usize = rest[1..close].parse().map_err(|_| bad())?;
                steps.push(Step::Index(i));
                rest = &rest[close + 1..];
            }
        }
        Ok(MetricPath {
            text: text.to_string(),
            steps,
        })
    }
}

/// A metric path that leaves the summary: where, in words (a misspelt key, an index past the
/// end, what is there instead).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason}")]
pub struct MetricError {
    /// What is wrong.
    pub reason: String,
}

impl MetricPath {
    /// The value at this path in `summary`: `Ok(Null)` where the summary holds null on the way
    /// (a settling time that never came, a run without control), an error naming what is there
    /// where the path leaves the summary (a misspelt key, an index past the end).
    pub fn lookup(&self, summary: &Value) -> Result<Value, MetricError> {
        self.find(summary).map_err(|reason| MetricError { reason })
    }

    fn find(&self, summary: &Value) -> Result<Value, String> {
        let mut at = summary;
        for (i, step) in self.steps.iter().enumerate() {
            let here = || {
                if i == 0 {
                    "the summary".to_string()
                } else {
                    format!("`{}`", render(&self.steps[..i]))
                }
            };
            at = match (step, at) {
                (_, Value::Null) => return Ok(Value::Null),
                (Step::Key(k), Value::Object(m)) => m.get(k).ok_or_else(|| {
                    let keys: Vec<&str> = m.keys().map(String::as_str).collect();
                    format!("{} has no key `{k}` (it has {})", here(), keys.join(", "))
                })?,
                (Step::Index(n), Value::Array(a)) => a
                    .get(*n)
                    .ok_or_else(|| format!("{} has {} entries, no [{n}]", here(), a.len()))?,
                (Step::Key(k), _) => {
                    return Err(format!("{} is not a table, it has no key `{k}`", here()))
                }
                (Step::Index(n), _) => {
                    return Err(format!("{} is not an array, it has no [{n}]", here()))
                }
            };
        }
        Ok(at.clone())
    }
}

fn render(steps: &[Step]) -> String {
    let mut s = String::new();
    for step in steps {
        match step {
            Step::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_and_look_up() {
        let v = serde_json::json!({"a": {"b": [1.0, {"c": 2.5}], "n": null}});
        let p: MetricPath = "a.b[1].c".parse().unwrap();
        assert_eq!(p.lookup(&v).unwrap(), serde_json::json!(2.5));
        let p: MetricPath = "a.n.x".parse().unwrap();
        assert_eq!(p.lookup(&v).unwrap(), Value::Null);
        let e = "a.z"
            .parse::<MetricPath>()
            .unwrap()
            .lookup(&v)
            .unwrap_err()
            .reason;
        assert!(e.contains("no key `z`") && e.contains("b, n"), "{e}");
        let e = "a.b[5]"
            .parse::<MetricPath>()
            .unwrap()
            .lookup(&v)
            .unwrap_err()
            .reason;
        assert!(e.contains("2 entries"), "{e}");
        for bad in ["", "a..b", "a[x]", "a[1", "a]1[", "[0]", "a b"] {
            assert!(bad.parse::<MetricPath>().is_err(), "{bad}");
        }
    }
}

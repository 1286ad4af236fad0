//! Input signals of time, composable: constants, steps, hold-then-release (the paper's Fig. 5
//! protocol), sines, sums, and piecewise-linear tables read from CSV.

use serde::Deserialize;
use std::path::Path;

/// A signal that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SignalError {
    /// A parameter is not finite or out of range.
    #[error("signal field `{field}` {reason}, got {value}")]
    Field {
        /// Field.
        field: String,
        /// The value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The CSV file cannot be used.
    #[error("signal table {path}, line {line}: {reason}")]
    Table {
        /// File.
        path: String,
        /// 1-based line (0: the whole file).
        line: usize,
        /// What is wrong.
        reason: String,
    },
}

/// A signal description as written in a scenario file (`kind = "..."`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SignalSpec {
    /// `value` for all t.
    Constant {
        /// Value.
        value: f64,
    },
    /// `before` until `at_s`, then `after`.
    Step {
        /// Switching time, s.
        at_s: f64,
        /// Value before (default 0).
        #[serde(default)]
        before: f64,
        /// Value after.
        after: f64,
    },
    /// `value` until `release_s`, then 0 (the paper's push-and-release protocol).
    HoldRelease {
        /// Held value.
        value: f64,
        /// Release time, s.
        release_s: f64,
    },
    /// `offset + amplitude sin(2 pi frequency t + phase)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Phase, rad (default 0).
        #[serde(default)]
        phase_rad: f64,
        /// Offset (default 0).
        #[serde(default)]
        offset: f64,
        /// Start time, s (0 before it; default 0).
        #[serde(default)]
        start_s: f64,
    },
    /// `from` until `start_s`, linear to `to` at `end_s`, then `to` (a ramp).
    Ramp {
        /// Start of the ramp, s.
        start_s: f64,
        /// End of the ramp, s.
        end_s: f64,
        /// Value before (default 0).
        #[serde(default)]
        from: f64,
        /// Value after.
        to: f64,
    },
    /// The sum of several signals.
    Sum {
        /// The terms.
        terms: Vec<SignalSpec>,
    },
    /// Piecewise-linear interpolation of a CSV table with columns `time_s` and one value column
    /// (held constant outside the table).
    Table {
        /// CSV file, relative to the scenario file.
        file: String,
        /// Name of the value column (default: the second column).
        #[serde(default)]
        column: Option<String>,
    },
}

/// A validated signal.
#[derive(Debug, Clone, PartialEq)]
pub enum Signal {
    /// Constant.
    Constant(f64),
    /// A step from `before` to `after` at `at_s`.
    Step {
        /// Time of the step, s.
        at_s: f64,
        /// Value before.
        before: f64,
        /// Value from `at_s` on.
        after: f64,
    },
    /// `value` until `release_s`, then 0.
    HoldRelease {
        /// Value held.
        value: f64,
        /// Release time, s.
        release_s: f64,
    },
    /// `offset + amplitude sin(2 pi frequency_hz t + phase_rad)` from `start_s` (0 before).
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        phase_rad: f64,
        /// Offset.
        offset: f64,
        /// Start, s.
        start_s: f64,
    },
    /// Linear from `from` at `start_s` to `to` at `end_s`, constant outside.
    Ramp {
        /// Start, s.
        start_s: f64,
        /// End, s.
        end_s: f64,
        /// Value at the start.
        from: f64,
        /// Value at the end.
        to: f64,
    },
    /// Sum.
    Sum(Vec<Signal>),
    /// Piecewise linear through (times, values), times strictly increasing.
    Table {
        /// Times, s.
        times: Vec<f64>,
        /// Values.
        values: Vec<f64>,
    },
}

fn finite(field: &str, v: f64) -> Result<f64, SignalError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SignalError::Field {
            field: field.into(),
            value: v,
            reason: "must be finite",
        })
    }
}

impl Signal {
    /// Zero.
    pub const ZERO: Signal = Signal::Constant(0.0);

    /// Validate a spec; table files are read relative to `base_dir`.
    pub fn from_spec(spec: &SignalSpec, field: &str, base_dir: &Path) -> Result<Self, SignalError> {
        Ok(match spec {
            SignalSpec::Constant { value } => {
                Signal::Constant(finite(&format!("{field}.value"), *value)?)
            }
            SignalSpec::Step {
                at_s,
                before,
                after,
            } => Signal::Step {
                at_s: finite(&format!("{field}.at_s"), *at_s)?,
                before: finite(&format!("{field}.before"), *before)?,
                after: finite(&format!("{field}.after"), *after)?,
            },
            SignalSpec::HoldRelease { value, release_s } => Signal::HoldRelease {
                value: finite(&format!("{field}.value"), *value)?,
                release_s: finite(&format!("{field}.release_s"), *release_s)?,
            },
            SignalSpec::Sine {
                amplitude,
                frequency_hz,
                phase_rad,
                offset,
                start_s,
            } => {
                let f = finite(&format!("{field}.frequency_hz"), *frequency_hz)?;
                if f < 0.0 {
                    return Err(SignalError::Field {
                        field: format!("{field}.frequency_hz"),
                        value: f,
                        reason: "must be >= 0",
                    });
                }
                Signal::Sine {
                    amplitude: finite(&format!("{field}.amplitude"), *amplitude)?,
                    frequency_hz: f,
                    phase_rad: finite(&format!("{field}.phase_rad"), *phase_rad)?,
                    offset: finite(&format!("{field}.offset"), *offset)?,
                    start_s: finite(&format!("{field}.start_s"), *start_s)?,
                }
            }
            SignalSpec::Ramp {
                start_s,
                end_s,
                from,
                to,
            } => {
                let t0 = finite(&format!("{field}.start_s"), *start_s)?;
                let t1 = finite(&format!("{field}.end_s"), *end_s)?;
                if t1 <= t0 {
                    return Err(SignalError::Field {
                        field: format!("{field}.end_s"),
                        value: t1,
                        reason: "must exceed start_s",
                    });
                }
                Signal::Ramp {
                    start_s: t0,
                    end_s: t1,
                    from: finite(&format!("{field}.from"), *from)?,
                    to: finite(&format!("{field}.to"), *to)?,
                }
            }
            SignalSpec::Sum { terms } => Signal::Sum(
                terms
                    .iter()
                    .enumerate()
                    .map(|(i, t)| Signal::from_spec(t, &format!("{field}.terms[{i}]"), base_dir))
                    .collect::<Result<_, _>>()?,
            ),
            SignalSpec::Table { file, column } => {
                let path = base_dir.join(file);
                let text = std::fs::read_to_string(&path).map_err(|e| SignalError::Table {
                    path: path.display().to_string(),
                    line: 0,
                    reason: e.to_string(),
                })?;
                let (t, v) = read_table(&text, column.as_deref(), &path.display().to_string())?;
                Signal::Table {
                    times: t,
                    values: v,
                }
            }
        })
    }

    /// The frequencies (Hz) of the sines in this signal, for the time-step check.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        match self {
            Signal::Sine { frequency_hz, .. } => vec![frequency_hz.abs()],
            Signal::Sum(terms) => terms.iter().flat_map(|s| s.frequencies_hz()).collect(),
            _ => Vec::new(),
        }
    }

    /// The value at time t.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Signal::Constant(v) => *v,
            Signal::Step {
                at_s,
                before,
                after,
            } => {
                if t < *at_s {
                    *before
                } else {
                    *after
                }
            }
            Signal::HoldRelease { value, release_s } => {
                if t < *release_s {
                    *value
                } else {
                    0.0
                }
            }
            Signal::Sine {
                amplitude,
                frequency_hz,
                phase_rad,
                offset,
                start_s,
            } => {
                if t < *start_s {
                    0.0
                } else {
                    offset
                        + amplitude
                            * (2.0 * std::f64::consts::PI * frequency_hz * t + phase_rad).sin()
                }
            }
            Signal::Ramp {
                start_s,
                end_s,
                from,
                to,
            } => {
                if t <= *start_s {
                    *from
                } else if t >= *end_s {
                    *to
                } else {
                    from + (to - from) * (t - start_s) / (end_s - start_s)
                }
            }
            Signal::Sum(terms) => terms.iter().map(|s| s.value(t)).sum(),
            Signal::Table {
                times: ts,
                values: vs,
            } => {
                if t <= ts[0] {
                    return vs[0];
                }
                let last = ts.len() - 1;
                if t >= ts[last] {
                    return vs[last];
                }
                let i = ts.partition_point(|&x| x <= t) - 1;
                let w = (t - ts[i]) / (ts[i + 1] - ts[i]);
                vs[i] + w * (vs[i + 1] - vs[i])
            }
        }
    }
}

/// Read a two-column (time, value) table: header `time_s,<name>`, time strictly increasing,
/// every value finite. Errors name the file and the line.
pub fn read_table(
    text: &str,
    column: Option<&str>,
    path: &str,
) -> Result<(Vec<f64>, Vec<f64>), SignalError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let err = |line: usize, reason: String| SignalError::Table {
        path: path.to_string(),
        line,
        reason,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = reader.headers().map_err(|e| err(1, e.to_string()))?.clone();
    let ti = headers.iter().position(|h| h == "time_s").ok_or_else(|| {
        err(
            1,
            format!(
                "missing column `time_s` (columns: {})",
                headers.iter().collect::<Vec<_>>().join(", ")
            ),
        )
    })?;
    let vi = match column {
        Some(c) => headers.iter().position(|h| h == c).ok_or_else(|| {
            err(
                1,
                format!(
                    "missing column `{c}` (columns: {})",
                    headers.iter().collect::<Vec<_>>().join(", ")
                ),
            )
        })?,
        None => (0..headers.len())
            .find(|&i| i != ti)
            .ok_or_else(|| err(1, "needs a value column besides `time_s`".into()))?,
    };
    let (mut ts, mut vs) = (Vec::new(), Vec::new());
    for rec in reader.records() {
        let line = record_line(text, &rec);
        let rec = rec.map_err(|e| err(line, csv_message(&e)))?;
        let parse = |i: usize, name: &str| -> Result<f64, SignalError> {
            let s = rec
                .get(i)
                .ok_or_else(|| err(line, format!("missing `{name}`")))?;
            let v: f64 = s
                .parse()
                .map_err(|_| err(line, format!("`{name}` = \"{s}\" is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(line, format!("`{name}` = {s} is not finite")))
            }
        };
        let t = parse(ti, "time_s")?;
        let v = parse(vi, &headers[vi])?;
        if let Some(&prev) = ts.last() {
            if t <= prev {
                return Err(err(
                    line,
                    format!("time_s = {t} does not increase (previous {prev})"),
                ));
            }
        }
        ts.push(t);
        vs.push(v);
    }
    if ts.is_empty() {
        return Err(err(0, "no data rows".into()));
    }
    Ok((ts, vs))
}

/// A CSV reader's error without its own position (the caller names the line).
pub(crate) fn csv_message(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            format!("{len} fields where the header has {expected_len}")
        }
        csv::ErrorKind::Utf8 { .. } => "not valid UTF-8 text".into(),
        _ => e
            .to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" "),
    }
}

/// The physical line (1-based, blank lines counted) of a record the CSV reader returned, or of
/// the record its error is about; 0 when the reader gives no position.
pub(crate) fn record_line(text: &str, rec: &Result<csv::StringRecord, csv::Error>) -> usize {
    let byte = match rec {
        Ok(r) => r.position().map(|p| p.byte()),
        Err(e) => e.position().map(|p| p.byte()),
    };
    byte.map_or(0, |b| physical_line(text, b as usize))
}

/// The 1-based line of the record that starts at or after `byte`, past the blank lines the
/// CSV reader skips.
fn physical_line(text: &str, byte: usize) -> usize {
    let bytes = text.as_bytes();
    let mut at = byte.min(bytes.len());
    while at < bytes.len() && (bytes[at] == b'\n' || bytes[at] == b'\r') {
        at += 1;
    }
    bytes[..at].iter().filter(|c| **c == b'\n').count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signals_compose() {
        let s = Signal::Sum(vec![
            Signal::Constant(1.0),
            Signal::Step {
                at_s: 0.5,
                before: 0.0,
                after: 2.0,
            },
            Signal::HoldRelease {
                value: 3.0,
                release_s: 1.0,
            },
        ]);
        assert_eq!(s.value(0.0), 4.0);
        assert_eq!(s.value(0.7), 6.0);
        assert_eq!(s.value(1.5), 3.0);
        let sine = Signal::Sine {
            amplitude: 2.0,
            frequency_hz: 1.0,
            phase_rad: 0.0,
            offset: 1.0,
            start_s: 0.0,
        };
        assert!((sine.value(0.25) - 3.0).abs() < 1e-12);
        let table = Signal::Table {
            times: vec![0.0, 1.0, 3.0],
            values: vec![0.0, 10.0, 30.0],
        };
        assert_eq!(table.value(0.5), 5.0);
        assert_eq!(table.value(2.0), 20.0);
        assert_eq!(table.value(9.0), 30.0);
    }

    #[test]
    fn bad_tables_name_the_line() {
        let cases = [
            ("time_s,volts\n0,1\n0,2\n", "line 3", "does not increase"),
            ("time_s,volts\n0,1\n1,NaN\n", "line 3", "not finite"),
            ("time_s,volts\n0,1\n1,abc\n", "line 3", "not a number"),
            ("t,volts\n0,1\n", "line 1", "missing column `time_s`"),
            ("time_s,volts\n0,1\n1\n", "line 3", ""),
        ];
        for (text, line, reason) in cases {
            let e = read_table(text, None, "v.csv").unwrap_err().to_string();
            assert!(
                e.contains("v.csv") && e.contains(line) && e.contains(reason),
                "{e}"
            );
        }
        let e = read_table("time_s,volts\n0,1\n", Some("amps"), "v.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing column `amps`"), "{e}");
    }
}

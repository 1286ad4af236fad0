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
    /// A resonant scanner's amplitude-modulated drive: `amplitude env(t) sin(2 pi frequency t +
    /// phase)` from `start_s`, the envelope repeating every frame of `ramp_s + hold_s + brake_s +
    /// rest_s`: a linear ramp from 0 to 1 over `ramp_s` (a spiral's radius), 1 over `hold_s`,
    /// `-brake_gain` over `brake_s` (an anti-phase burst that stops the resonance), 0 over
    /// `rest_s` (retrace).
    AmSine {
        /// Amplitude.
        amplitude: f64,
        /// Carrier frequency, Hz.
        frequency_hz: f64,
        /// Phase, rad (default 0).
        #[serde(default)]
        phase_rad: f64,
        /// Start time, s (0 before it; default 0).
        #[serde(default)]
        start_s: f64,
        /// Ramp-up time, s.
        ramp_s: f64,
        /// Hold time, s (default 0).
        #[serde(default)]
        hold_s: f64,
        /// Brake time, s (default 0).
        #[serde(default)]
        brake_s: f64,
        /// Brake amplitude relative to the amplitude (default 1).
        #[serde(default = "one")]
        brake_gain: f64,
        /// Rest time, s (default 0).
        #[serde(default)]
        rest_s: f64,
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

fn one() -> f64 {
    1.0
}

/// The frame of an amplitude-modulated drive: ramp, hold, brake (at `-brake_gain`), rest, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope {
    /// Ramp-up time, s (> 0).
    pub ramp_s: f64,
    /// Hold time, s.
    pub hold_s: f64,
    /// Brake time, s.
    pub brake_s: f64,
    /// Brake amplitude relative to the amplitude.
    pub brake_gain: f64,
    /// Rest time, s.
    pub rest_s: f64,
}

impl Envelope {
    /// The frame's length, s.
    pub fn frame_s(&self) -> f64 {
        self.ramp_s + self.hold_s + self.brake_s + self.rest_s
    }
    /// The envelope `tau` s into the run (repeating every frame; 0 before 0).
    pub fn at(&self, tau: f64) -> f64 {
        if tau < 0.0 {
            return 0.0;
        }
        let t = tau % self.frame_s();
        if t < self.ramp_s {
            t / self.ramp_s
        } else if t < self.ramp_s + self.hold_s {
            1.0
        } else if t < self.ramp_s + self.hold_s + self.brake_s {
            -self.brake_gain
        } else {
            0.0
        }
    }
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
    /// `amplitude envelope(t - start_s) sin(2 pi frequency_hz t + phase_rad)`.
    AmSine {
        /// Amplitude.
        amplitude: f64,
        /// Carrier frequency, Hz.
        frequency_hz: f64,
        /// Phase, rad.
        phase_rad: f64,
        /// Start, s.
        start_s: f64,
        /// The envelope's frame.
        envelope: Envelope,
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

fn nonnegative(field: &str, v: f64) -> Result<f64, SignalError> {
    let v = finite(field, v)?;
    if v < 0.0 {
        return Err(SignalError::Field {
            field: field.into(),
            value: v,
            reason: "must be >= 0",
        });
    }
    Ok(v)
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
                let f = nonnegative(&format!("{field}.frequency_hz"), *frequency_hz)?;
                Signal::Sine {
                    amplitude: finite(&format!("{field}.amplitude"), *amplitude)?,
                    frequency_hz: f,
                    phase_rad: finite(&format!("{field}.phase_rad"), *phase_rad)?,
                    offset: finite(&format!("{field}.offset"), *offset)?,
                    start_s: finite(&format!("{field}.start_s"), *start_s)?,
                }
            }
            SignalSpec::AmSine {
                amplitude,
                frequency_hz,
                phase_rad,
                start_s,
                ramp_s,
                hold_s,
                brake_s,
                brake_gain,
                rest_s,
            } => {
                let nonneg = |name: &str, v: f64| nonnegative(&format!("{field}.{name}"), v);
                let ramp = nonneg("ramp_s", *ramp_s)?;
                if ramp == 0.0 {
                    return Err(SignalError::Field {
                        field: format!("{field}.ramp_s"),
                        value: ramp,
                        reason: "must be > 0",
                    });
                }
                Signal::AmSine {
                    amplitude: finite(&format!("{field}.amplitude"), *amplitude)?,
                    frequency_hz: nonneg("frequency_hz", *frequency_hz)?,
                    phase_rad: finite(&format!("{field}.phase_rad"), *phase_rad)?,
                    start_s: finite(&format!("{field}.start_s"), *start_s)?,
                    envelope: Envelope {
                        ramp_s: ramp,
                        hold_s: nonneg("hold_s", *hold_s)?,
                        brake_s: nonneg("brake_s", *brake_s)?,
                        brake_gain: nonneg("brake_gain", *brake_gain)?,
                        rest_s: nonneg("rest_s", *rest_s)?,
                    },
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

    /// The frequencies (Hz) of the sines and carriers in this signal, for the time-step check.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        match self {
            Signal::Sine { frequency_hz, .. } | Signal::AmSine { frequency_hz, .. } => {
                vec![frequency_hz.abs()]
            }
            Signal::Sum(terms) => terms.iter().flat_map(|s| s.frequencies_hz()).collect(),
            _ => Vec::new(),
        }
    }

    /// The frequencies (Hz) of a periodic sum of sines, for the periodic metrics and the
    /// output regulator: those of its sines, and none if it holds an amplitude-modulated drive
    /// (whose spectrum is not its carrier).
    pub fn periodic_frequencies_hz(&self) -> Vec<f64> {
        if self.modulated() {
            Vec::new()
        } else {
            self.frequencies_hz()
        }
    }

    fn modulated(&self) -> bool {
        match self {
            Signal::AmSine { .. } => true,
            Signal::Sum(terms) => terms.iter().any(Signal::modulated),
            _ => false,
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
            Signal::AmSine {
                amplitude,
                frequency_hz,
                phase_rad,
                start_s,
                envelope,
            } => {
                if t < *start_s {
                    0.0
                } else {
                    amplitude
                        * envelope.at(t - start_s)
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
    let text = table_text(text);
    let err = |line: usize, reason: String| SignalError::Table {
        path: path.to_string(),
        line,
        reason,
    };
    let mut reader = table_reader(text);
    let header_line = header_line(text);
    let err_at_header = |reason: String| err(header_line, reason);
    let headers = reader
        .headers()
        .map_err(|e| err_at_header(csv_message(&e)))?
        .clone();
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
            err_at_header(format!(
                "missing column `{c}` (columns: {})",
                headers.iter().collect::<Vec<_>>().join(", ")
            ))
        })?,
        None => (0..headers.len())
            .find(|&i| i != ti)
            .ok_or_else(|| err_at_header("needs a value column besides `time_s`".into()))?,
    };
    if let Some(h) = repeated_column(&headers) {
        return Err(err_at_header(format!("column `{h}` appears twice")));
    }
    let (mut ts, mut vs) = (Vec::new(), Vec::new());
    for rec in reader.records() {
        // (the line is counted only for a message: reading stays linear)
        let byte = record_byte(&rec);
        let line = || byte.map_or(0, |b| physical_line(text, b));
        let rec = rec.map_err(|e| err(line(), csv_message(&e)))?;
        let parse = |i: usize, name: &str| -> Result<f64, SignalError> {
            let s = rec
                .get(i)
                .ok_or_else(|| err(line(), format!("missing `{name}`")))?;
            let v: f64 = s
                .parse()
                .map_err(|_| err(line(), format!("`{name}` = \"{s}\" is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(line(), format!("`{name}` = {s} is not finite")))
            }
        };
        let t = parse(ti, "time_s")?;
        let v = parse(vi, &headers[vi])?;
        if let Some(&prev) = ts.last() {
            if t <= prev {
                return Err(err(
                    line(),
                    format!("time_s = {t} does not increase (previous {prev})"),
                ));
            }
        }
        ts.push(t);
        vs.push(v);
    }
    if ts.is_empty() {
        return Err(err_at_header("no data rows after the header".into()));
    }
    Ok((ts, vs))
}

/// A measured table's text without a leading byte-order mark (spreadsheet exports).
pub(crate) fn table_text(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// The 1-based line of a table's header: the first that is neither blank nor a `#` comment.
pub(crate) fn header_line(text: &str) -> usize {
    text.lines()
        .position(|l| {
            let l = l.trim();
            !l.is_empty() && !l.starts_with('#')
        })
        .map_or(1, |i| i + 1)
}

/// A reader of a measured table (after [`table_text`]): fields trimmed, lines that start with
/// `#` skipped as comments, and the delimiter taken from the header line: a semicolon or a
/// tab when the header has one and no comma (spreadsheets in locales with a decimal comma,
/// instrument exports), a comma otherwise.
pub(crate) fn table_reader(text: &str) -> csv::Reader<&[u8]> {
    let header = text.lines().nth(header_line(text) - 1).unwrap_or("");
    let delimiter = if header.contains(',') {
        b','
    } else if header.contains(';') {
        b';'
    } else if header.contains('\t') {
        b'\t'
    } else {
        b','
    };
    csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .delimiter(delimiter)
        .from_reader(text.as_bytes())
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

/// The byte at which a record the CSV reader returned (or its error) starts.
pub(crate) fn record_byte(rec: &Result<csv::StringRecord, csv::Error>) -> Option<usize> {
    match rec {
        Ok(r) => r.position().map(|p| p.byte() as usize),
        Err(e) => e.position().map(|p| p.byte() as usize),
    }
}

/// The first column name a header repeats, if any (a repeated column would count twice).
pub(crate) fn repeated_column(headers: &csv::StringRecord) -> Option<&str> {
    let mut seen = std::collections::HashSet::new();
    headers.iter().find(|h| !seen.insert(*h))
}

/// The 1-based line of the record that starts at or after `byte`, past the blank lines the
/// CSV reader skips.
pub(crate) fn physical_line(text: &str, byte: usize) -> usize {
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

    /// The amplitude-modulated drive's envelope, frame by frame: the ramp's slope, the hold,
    /// the anti-phase brake, the rest, and the next frame; the carrier under it.
    #[test]
    fn the_modulated_drive_follows_its_envelope() {
        let spec: SignalSpec = toml::from_str(
            "kind = \"am_sine\"\namplitude = 2.0\nfrequency_hz = 100.0\nphase_rad = 0.5\nstart_s = 0.1\nramp_s = 0.2\nhold_s = 0.1\nbrake_s = 0.05\nbrake_gain = 0.5\nrest_s = 0.05",
        )
        .unwrap();
        let s = Signal::from_spec(&spec, "x", Path::new(".")).unwrap();
        let Signal::AmSine { envelope, .. } = &s else {
            panic!("{s:?}")
        };
        assert!((envelope.frame_s() - 0.4).abs() < 1e-15);
        for (tau, env) in [
            (0.0, 0.0),
            (0.05, 0.25),
            (0.15, 0.75),
            (0.25, 1.0),
            (0.32, -0.5),
            (0.37, 0.0),
            (0.45, 0.25),
        ] {
            assert!(
                (envelope.at(tau) - env).abs() < 1e-12,
                "{tau}: {}",
                envelope.at(tau)
            );
            let t = 0.1 + tau;
            let carrier = (2.0 * std::f64::consts::PI * 100.0 * t + 0.5).sin();
            assert!((s.value(t) - 2.0 * env * carrier).abs() < 1e-12, "{tau}");
        }
        assert_eq!(s.value(0.05), 0.0);
        assert_eq!(s.frequencies_hz(), vec![100.0]);
        assert!(s.periodic_frequencies_hz().is_empty());
        let bad: SignalSpec =
            toml::from_str("kind = \"am_sine\"\namplitude = 1.0\nfrequency_hz = 1.0\nramp_s = 0.0")
                .unwrap();
        let e = Signal::from_spec(&bad, "voltage.x", Path::new(".")).unwrap_err();
        assert!(e.to_string().contains("voltage.x.ramp_s"), "{e}");
    }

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
            (
                "# drive\ntime_s;volts\n0;1\n1;x\n",
                "line 4",
                "not a number",
            ),
            ("# drive\ntime_s,volts\n", "line 2", "no data rows"),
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
        // comments, and a tab between the fields
        let (t, v) = read_table(
            "# from the scope\ntime_s\tvolts\n0\t1\n# held\n2\t5\n",
            None,
            "v.csv",
        )
        .unwrap();
        assert_eq!((t, v), (vec![0.0, 2.0], vec![1.0, 5.0]));
    }
}

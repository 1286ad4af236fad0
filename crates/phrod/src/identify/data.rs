//! Measured data: a CSV with `time_s` and one or more signals named `tip_x`, `tip_y`,
//! `piezo_x`, `piezo_y` with a length unit suffix (`_m`, `_mm`, `_um`), e.g. `tip_x_um`;
//! lines starting with `#` are comments, the delimiter is a comma, a semicolon or a tab (taken
//! from the header line).

use crate::signal::{
    csv_message, header_line, physical_line, record_byte, repeated_column, table_reader, table_text,
};

/// A measured quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Tip displacement x from rest.
    TipX,
    /// Tip displacement y from rest.
    TipY,
    /// Tube position x.
    PiezoX,
    /// Tube position y.
    PiezoY,
}

impl Quantity {
    /// The name used in CSV headers.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::TipX => "tip_x",
            Quantity::TipY => "tip_y",
            Quantity::PiezoX => "piezo_x",
            Quantity::PiezoY => "piezo_y",
        }
    }
}

/// One measured signal, in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// What was measured.
    pub quantity: Quantity,
    /// Values, m.
    pub values: Vec<f64>,
}

/// A measured data set.
#[derive(Debug, Clone, PartialEq)]
pub struct DataSet {
    /// Sample times, s (strictly increasing).
    pub time: Vec<f64>,
    /// The signals.
    pub signals: Vec<Measured>,
}

/// A data file that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("measured data {path}, line {line}: {reason}")]
pub struct DataError {
    /// File.
    pub path: String,
    /// 1-based line (0: the whole file).
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

/// Named columns that are no measured data: what is wrong, in words.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason}")]
pub struct ColumnError {
    /// What is wrong.
    pub reason: String,
}

/// The quantity and the factor to metres of a data column named `tip_x_um` and the like.
pub fn column_quantity(name: &str) -> Result<(Quantity, f64), ColumnError> {
    quantity_of(name).map_err(|reason| ColumnError { reason })
}

fn quantity_of(name: &str) -> Result<(Quantity, f64), String> {
    let (base, unit) = name
        .rsplit_once('_')
        .ok_or_else(|| format!("column `{name}` has no unit suffix (_m, _mm, _um)"))?;
    let scale = match unit {
        "m" => 1.0,
        "mm" => 1e-3,
        "um" => 1e-6,
        other => {
            return Err(format!(
                "column `{name}`: unknown unit `{other}` (use m, mm or um)"
            ))
        }
    };
    let quantity = match base {
        "tip_x" => Quantity::TipX,
        "tip_y" => Quantity::TipY,
        "piezo_x" => Quantity::PiezoX,
        "piezo_y" => Quantity::PiezoY,
        other => {
            return Err(format!(
                "unknown column `{other}` (tip_x, tip_y, piezo_x, piezo_y)"
            ))
        }
    };
    Ok((quantity, scale))
}

impl DataSet {
    /// A data set from named columns: `time_s` (strictly increasing) and one or more signals
    /// named as in a data CSV (`tip_x_um`, ...), all finite and of one length.
    pub fn from_columns(columns: &[(String, Vec<f64>)]) -> Result<DataSet, ColumnError> {
        Self::of_columns(columns).map_err(|reason| ColumnError { reason })
    }

    fn of_columns(columns: &[(String, Vec<f64>)]) -> Result<DataSet, String> {
        let time = columns
            .iter()
            .find(|(n, _)| n == "time_s")
            .map(|(_, v)| v.clone())
            .ok_or("missing column `time_s`")?;
        let mut signals: Vec<Measured> = Vec::new();
        for (name, values) in columns.iter().filter(|(n, _)| n != "time_s") {
            let (quantity, scale) = quantity_of(name)?;
            if signals.iter().any(|m| m.quantity == quantity) {
                return Err(format!("two columns measure `{}`", quantity.name()));
            }
            if values.len() != time.len() {
                return Err(format!(
                    "column `{name}` has {} values, `time_s` has {}",
                    values.len(),
                    time.len()
                ));
            }
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(format!("`{name}`[{i}] = {} is not finite", values[i]));
            }
            signals.push(Measured {
                quantity,
                values: values.iter().map(|v| v * scale).collect(),
            });
        }
        if signals.is_empty() {
            return Err("no measured signal besides `time_s`".into());
        }
        if time.len() < 2 {
            return Err("fewer than two samples".into());
        }
        for (i, w) in time.windows(2).enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
                return Err(format!(
                    "`time_s`[{}] = {} does not increase (strictly, finite)",
                    i + 1,
                    w[1]
                ));
            }
        }
        Ok(DataSet { time, signals })
    }
}

/// Parse a measured CSV.
pub fn read_data(text: &str, path: &str) -> Result<DataSet, DataError> {
    // (a byte-order mark is not part of the first column's name; comments and the
    // delimiter as in every measured table)
    let text = table_text(text);
    let err = |line: usize, reason: String| DataError {
        path: path.to_string(),
        line,
        reason,
    };
    let mut reader = table_reader(text);
    let header = header_line(text);
    let headers = reader
        .headers()
        .map_err(|e| err(header, csv_message(&e)))?
        .clone();
    if let Some(h) = repeated_column(&headers) {
        return Err(err(header, format!("column `{h}` appears twice")));
    }
    let ti = headers.iter().position(|h| h == "time_s").ok_or_else(|| {
        err(
            header,
            format!(
                "missing column `time_s` (columns: {})",
                headers.iter().collect::<Vec<_>>().join(", ")
            ),
        )
    })?;
    let mut columns = Vec::new();
    for (i, h) in headers.iter().enumerate() {
        if i == ti {
            continue;
        }
        let (quantity, scale) = quantity_of(h).map_err(|reason| err(header, reason))?;
        if columns.iter().any(|(_, q, _)| *q == quantity) {
            return Err(err(
                header,
                format!("two columns measure `{}`", quantity.name()),
            ));
        }
        columns.push((i, quantity, scale));
    }
    if columns.is_empty() {
        return Err(err(header, "no measured signal besides `time_s`".into()));
    }
    let mut time = Vec::new();
    let mut signals: Vec<Measured> = columns
        .iter()
        .map(|(_, q, _)| Measured {
            quantity: *q,
            values: Vec::new(),
        })
        .collect();
    for rec in reader.records() {
        // (the line is counted only for a message: reading stays linear)
        let byte = record_byte(&rec);
        let line = || byte.map_or(0, |b| physical_line(text, b));
        let rec = rec.map_err(|e| err(line(), csv_message(&e)))?;
        let parse = |i: usize| -> Result<f64, DataError> {
            let s = rec
                .get(i)
                .ok_or_else(|| err(line(), format!("missing `{}`", &headers[i])))?;
            let v: f64 = s.parse().map_err(|_| {
                err(
                    line(),
                    format!("`{}` = \"{s}\" is not a number", &headers[i]),
                )
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(
                    line(),
                    format!("`{}` = {s} is not finite", &headers[i]),
                ))
            }
        };
        let t = parse(ti)?;
        if time.last().is_some_and(|&p| t <= p) {
            return Err(err(line(), format!("time_s = {t} does not increase")));
        }
        time.push(t);
        for (j, (i, _, scale)) in columns.iter().enumerate() {
            signals[j].values.push(parse(*i)? * scale);
        }
    }
    if time.len() < 2 {
        return Err(err(
            header,
            "fewer than two data rows after the header".into(),
        ));
    }
    Ok(DataSet { time, signals })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_are_converted_and_bad_data_named() {
        let d = read_data("time_s,tip_x_um,piezo_x_mm\n0,1,2\n1,3,4\n", "d.csv").unwrap();
        assert_eq!(d.signals[0].values, vec![1e-6, 3e-6]);
        assert_eq!(d.signals[1].values, vec![2e-3, 4e-3]);
        // a byte-order mark and Windows line ends, as spreadsheets export them
        let bom = read_data("\u{feff}time_s,tip_x_um\r\n0,1\r\n1,3\r\n", "d.csv").unwrap();
        assert_eq!(bom.time, vec![0.0, 1.0]);
        // comment lines (before the header and between rows), semicolons or tabs between
        // the fields (spreadsheets in locales with a decimal comma, instrument exports)
        for text in [
            "# bench 3, 2026-12-21\n# tip from the PSD\ntime_s,tip_x_um\n0,1\n# gap\n1,3\n",
            "time_s;tip_x_um\n0;1\n1;3\n",
            "time_s\ttip_x_um\n0\t1\n1\t3\n",
        ] {
            let d = read_data(text, "d.csv").unwrap();
            assert_eq!(
                (d.time.clone(), d.signals[0].values.clone()),
                (vec![0.0, 1.0], vec![1e-6, 3e-6]),
                "{text}"
            );
        }
        let cases = [
            ("time_s,tip_x_um\n0,1\n1,nan\n", "line 3"),
            ("time_s,tip_x_um\n0,1\n0,2\n", "does not increase"),
            ("t,tip_x_um\n0,1\n", "missing column `time_s`"),
            ("time_s,tip_z_um\n0,1\n1,2\n", "unknown column `tip_z`"),
            ("time_s,tip_x_in\n0,1\n1,2\n", "unknown unit `in`"),
            ("time_s,tip_x_um\n0,1\n1\n", "line 3"),
            // blank lines are counted: the physical line of the bad row
            ("time_s,tip_x_um\n0,1\n\n\n1,nan\n", "line 5"),
            (
                "time_s,tip_x_um\n\n0,1\n1,2,3\n",
                "line 4: 3 fields where the header has 2",
            ),
            // lines counted past the comments, the header's own line named
            ("# a\n# b\ntime_s,tip_x_um\n0,1\n1,nan\n", "line 5"),
            (
                "# a\nt,tip_x_um\n0,1\n",
                "line 2: missing column `time_s` (columns: t, tip_x_um)",
            ),
            (
                "# a\ntime_s,tip_x_um\n0,1\n",
                "line 2: fewer than two data rows",
            ),
        ];
        for (text, needle) in cases {
            let e = read_data(text, "d.csv").unwrap_err().to_string();
            assert!(e.contains("d.csv") && e.contains(needle), "{e}");
        }
    }
}

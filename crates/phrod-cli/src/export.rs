//! Matrices for other tools: NumPy `.npz` (an uncompressed zip of `.npy` files, format 1.0)
//! and MATLAB `.mat` (level 5: doubles and character matrices), both little-endian.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::Path;

/// One named array: a real matrix (row-major, `rows` x `cols`) or a list of strings.
pub enum Array<'a> {
    /// Doubles, row-major.
    Real {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// rows x cols values, row by row.
        data: &'a [f64],
    },
    /// Strings (a column of names).
    Text(Vec<String>),
}

/// The `.npy` bytes of `array`.
fn npy(array: &Array) -> Vec<u8> {
    let (descr, shape, mut body) = match array {
        Array::Real { rows, cols, data } => (
            "<f8".to_string(),
            format!("({rows}, {cols})"),
            data.iter()
                .flat_map(|v| v.to_le_bytes())
                .collect::<Vec<u8>>(),
        ),
        Array::Text(items) => {
            let width = items
                .iter()
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(1)
                .max(1);
            let mut body = Vec::with_capacity(4 * width * items.len());
            for s in items {
                let mut n = 0;
                for c in s.chars() {
                    body.extend((c as u32).to_le_bytes());
                    n += 1;
                }
                body.extend(std::iter::repeat_n(0u8, 4 * (width - n)));
            }
            (format!("<U{width}"), format!("({},)", items.len()), body)
        }
    };
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // magic (6) + version (2) + length (2) + header + newline: a multiple of 64 bytes
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((header.len() as u16).to_le_bytes());
    out.extend(header.as_bytes());
    out.append(&mut body);
    out
}

/// Write `arrays` as `path` (.npz).
pub fn write_npz(path: &Path, arrays: &[(&str, Array)]) -> Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .large_file(true);
    for (name, array) in arrays {
        zip.start_file(format!("{name}.npy"), options)?;
        zip.write_all(&npy(array))?;
    }
    zip.finish()?;
    Ok(())
}

/// A level-5 data element: tag (type, size) and data padded to 8 bytes.
fn element(out: &mut Vec<u8>, kind: u32, data: &[u8]) {
    out.extend(kind.to_le_bytes());
    out.extend((data.len() as u32).to_le_bytes());
    out.extend(data);
    out.extend(std::iter::repeat_n(0u8, (8 - data.len() % 8) % 8));
}

const MI_INT8: u32 = 1;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MX_CHAR_CLASS: u32 = 4;
const MX_DOUBLE_CLASS: u32 = 6;

/// The miMATRIX element of one array (doubles column-major, strings as a space-padded char
/// matrix, one name per row).
fn mat_matrix(name: &str, array: &Array) -> Vec<u8> {
    let mut body = Vec::new();
    let (class, rows, cols) = match array {
        Array::Real { rows, cols, .. } => (MX_DOUBLE_CLASS, *rows, *cols),
        Array::Text(items) => (
            MX_CHAR_CLASS,
            items.len(),
            items
                .iter()
                .map(|s| s.encode_utf16().count())
                .max()
                .unwrap_or(0),
        ),
    };
    let flags: Vec<u8> = [class, 0].iter().flat_map(|v| v.to_le_bytes()).collect();
    element(&mut body, MI_UINT32, &flags);
    let dims: Vec<u8> = [rows as i32, cols as i32]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    element(&mut body, MI_INT32, &dims);
    element(&mut body, MI_INT8, name.as_bytes());
    match array {
        Array::Real { rows, cols, data } => {
            let mut bytes = Vec::with_capacity(8 * rows * cols);
            for j in 0..*cols {
                for i in 0..*rows {
                    bytes.extend(data[i * cols + j].to_le_bytes());
                }
            }
            element(&mut body, MI_DOUBLE, &bytes);
        }
        Array::Text(items) => {
            let units: Vec<Vec<u16>> = items.iter().map(|s| s.encode_utf16().collect()).collect();
            let mut bytes = Vec::with_capacity(2 * rows * cols);
            for j in 0..cols {
                for u in &units {
                    bytes.extend(u.get(j).copied().unwrap_or(b' ' as u16).to_le_bytes());
                }
            }
            element(&mut body, MI_UINT16, &bytes);
        }
    }
    let mut out = Vec::with_capacity(body.len() + 8);
    out.extend(MI_MATRIX.to_le_bytes());
    out.extend((body.len() as u32).to_le_bytes());
    out.extend(body);
    out
}

/// Write `arrays` as `path` (MATLAB level-5 .mat, uncompressed).
pub fn write_mat(path: &Path, arrays: &[(&str, Array)]) -> Result<()> {
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    let mut text = format!(
        "MATLAB 5.0 MAT-file, Platform: {}, Created by: phrod {}",
        std::env::consts::OS,
        env!("CARGO_PKG_VERSION")
    )
    .into_bytes();
    text.resize(116, b' ');
    f.write_all(&text)?;
    f.write_all(&[0u8; 8])?; // no subsystem data
    f.write_all(&0x0100u16.to_le_bytes())?;
    f.write_all(b"IM")?;
    for (name, array) in arrays {
        f.write_all(&mat_matrix(name, array))?;
    }
    f.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

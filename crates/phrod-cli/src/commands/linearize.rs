//! `phrod linearize`: the plant's pH matrices and input-output form for other tools.

use crate::export::{write_mat, write_npz, Array};
use crate::output::write_json;
use anyhow::{Context, Result};
use faer::Mat;
use phrod::linear::{linearize, Linearization};
use phrod::scenario::Scenario;
use std::path::Path;

fn flat(m: &Mat<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

fn nested(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// Write linearization.npz, linearization.mat and linearization.json into `out`.
pub fn run(scenario: &Scenario, out: &Path, preloaded: bool) -> Result<()> {
    let lin = linearize(scenario, preloaded)?;
    let check = lin.check()?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write(&lin, &check, out)?;
    let (n, m, i, o) = lin.dims();
    crate::ui::status(&format!(
        "{}: linearized about {} with {n} states, {m} pH inputs, {i} inputs and {o} outputs; |J + J^T| / |J| = {:.1e}, min/max eigenvalue of R = {:.1e}, min Q = {:.3e}; written to {}",
        scenario.name(),
        lin.about,
        check.skew_error,
        check.r_min_over_max_eigenvalue,
        check.q_min,
        out.display()
    ));
    if check.r_min_over_max_eigenvalue < -1e-9 {
        crate::ui::warn(&format!(
            "R has a negative eigenvalue ({:.2e} of the largest): the linearization about this preload is not passive",
            check.r_min_over_max_eigenvalue
        ));
    }
    Ok(())
}

fn write(lin: &Linearization, check: &phrod::linear::StructureCheck, out: &Path) -> Result<()> {
    let (n, m, ni, no) = lin.dims();
    let names = |s: &[phrod::linear::Signal]| s.iter().map(|x| x.name.clone()).collect::<Vec<_>>();
    let units = |s: &[phrod::linear::Signal]| s.iter().map(|x| x.unit.clone()).collect::<Vec<_>>();
    let (j, r, g, a, b, c, d) = (
        flat(&lin.j),
        flat(&lin.r),
        flat(&lin.g),
        flat(&lin.a),
        flat(&lin.b),
        flat(&lin.c),
        flat(&lin.d),
    );
    let real = |rows, cols, data| Array::Real { rows, cols, data };
    let arrays = vec![
        ("J", real(n, n, &j[..])),
        ("R", real(n, n, &r[..])),
        ("Q", real(n, 1, &lin.q[..])),
        ("G", real(n, m, &g[..])),
        ("A", real(n, n, &a[..])),
        ("B", real(n, ni, &b[..])),
        ("C", real(no, n, &c[..])),
        ("D", real(no, ni, &d[..])),
        ("state_names", Array::Text(names(&lin.states))),
        ("state_units", Array::Text(units(&lin.states))),
        ("ph_input_names", Array::Text(names(&lin.ph_inputs))),
        ("ph_input_units", Array::Text(units(&lin.ph_inputs))),
        ("input_names", Array::Text(names(&lin.inputs))),
        ("input_units", Array::Text(units(&lin.inputs))),
        ("output_names", Array::Text(names(&lin.outputs))),
        ("output_units", Array::Text(units(&lin.outputs))),
    ];
    write_npz(&out.join("linearization.npz"), &arrays)?;
    write_mat(&out.join("linearization.mat"), &arrays)?;
    let json = serde_json::json!({
        "about": lin.about,
        "form": "dx/dt = (J - R) Q x + G u, y = G^T Q x;  dx/dt = A x + B v, z = C x + D v",
        "structure": check,
        "states": lin.states,
        "ph_inputs": lin.ph_inputs,
        "inputs": lin.inputs,
        "outputs": lin.outputs,
        "Q": lin.q,
        "J": nested(&lin.j),
        "R": nested(&lin.r),
        "G": nested(&lin.g),
        "A": nested(&lin.a),
        "B": nested(&lin.b),
        "C": nested(&lin.c),
        "D": nested(&lin.d),
    });
    write_json(&out.join("linearization.json"), &json)
}

//! The analyses: modes, statics, Bode, linearization and sampled-loop margins.

use crate::convert::{array, matrix, points, scenario_with};
use crate::{bad, guarded};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Modes of the linearized rod (fixed clamp): dict with frequencies_hz, damping_ratios,
/// kinds, energy_shares (modes x 6), s_m and shapes (modes x points x 3), and with a tube
/// on_the_tube_hz (the fiber and the tube coupled).
#[pyfunction]
#[pyo3(signature = (scenario, count=10, preloaded=false, set=None))]
pub(crate) fn modes<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    count: i64,
    preloaded: bool,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let count = usize::try_from(count).map_err(|_| {
        bad(format!(
            "modes: count must be a whole number >= 0, got {count}"
        ))
    })?;
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let modes = py
            .detach(|| phrod::analysis::modes(&s, preloaded))
            .map_err(bad)?;
        let modes: Vec<_> = modes.into_iter().take(count).collect();
        let d = PyDict::new(py);
        let f: Vec<f64> = modes.iter().map(|m| m.frequency_hz).collect();
        let z: Vec<f64> = modes.iter().map(|m| m.damping_ratio).collect();
        let kinds: Vec<String> = modes
            .iter()
            .map(|m| {
                serde_json::to_value(m.kind)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default()
            })
            .collect();
        d.set_item("frequencies_hz", array(py, &f))?;
        d.set_item("damping_ratios", array(py, &z))?;
        d.set_item("kinds", kinds)?;
        d.set_item(
            "energy_shares",
            matrix(
                py,
                modes.len(),
                modes.iter().flat_map(|m| m.energy_shares).collect(),
            )?,
        )?;
        let s_m = modes.first().map(|m| m.s.clone()).unwrap_or_default();
        let n = s_m.len();
        d.set_item("s_m", array(py, &s_m))?;
        let flat: Vec<f64> = modes
            .iter()
            .flat_map(|m| m.displacement.iter().flatten().copied())
            .collect();
        d.set_item(
            "shapes",
            PyArray1::from_vec(py, flat).reshape([modes.len(), n, 3])?,
        )?;
        d.set_item(
            "euler_bernoulli_first_hz",
            s.rod().first_bending_frequency_hz(),
        )?;
        // with a tube, the coupled frequencies, as `phrod modes --json` gives them
        if let Some(tube) = py.detach(|| phrod::analysis::on_the_tube_hz(&s, count)) {
            d.set_item("on_the_tube_hz", array(py, &tube))?;
        }
        Ok(d)
    })
}

/// Static equilibrium under the scenario's [initial] loads (fixed clamp, large deflection).
#[pyfunction]
#[pyo3(signature = (scenario, set=None))]
pub(crate) fn statics<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let st = py.detach(|| phrod::analysis::statics(&s)).map_err(bad)?;
        let p = st.shape.tip_position();
        let r = st.shape.tip_frame();
        let d = PyDict::new(py);
        d.set_item("tip_position_m", array(py, &[p.x, p.y, p.z]))?;
        d.set_item(
            "tip_displacement_m",
            array(py, &[p.x, p.y, p.z - s.rod().length]),
        )?;
        let rot: Vec<f64> = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| r[(i, j)])
            .collect();
        d.set_item("tip_rotation", matrix(py, 3, rot)?)?;
        d.set_item("s_m", array(py, &st.shape.s))?;
        let c: Vec<[f64; 3]> = st.shape.positions.iter().map(|v| [v.x, v.y, v.z]).collect();
        d.set_item("centerline_m", points(py, &c)?)?;
        d.set_item("tip_force_n", array(py, &st.loads.tip_force))?;
        d.set_item("tip_moment_nm", array(py, &st.loads.tip_moment))?;
        d.set_item("gravity_m_s2", array(py, &st.loads.gravity))?;
        Ok(d)
    })
}

/// Frequency response of tip and tube per commanded volt, linearized at rest.
#[pyfunction]
#[pyo3(signature = (scenario, f_from=1.0, f_to=5000.0, points=400, set=None))]
pub(crate) fn bode<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    f_from: f64,
    f_to: f64,
    points: usize,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let b = py
            .detach(|| phrod::analysis::bode(&s, f_from, f_to, points))
            .map_err(bad)?;
        let d = PyDict::new(py);
        d.set_item("frequency_hz", array(py, &b.frequencies_hz))?;
        for (axis, name) in [(0usize, "x"), (1, "y")] {
            for (what, r) in [("tip", &b.tip[axis]), ("piezo", &b.piezo[axis])] {
                let mag: Vec<f64> = r.iter().map(|p| p.magnitude).collect();
                let ph: Vec<f64> = r.iter().map(|p| p.phase_deg).collect();
                d.set_item(format!("{what}_{name}_magnitude_m_per_v"), array(py, &mag))?;
                d.set_item(format!("{what}_{name}_phase_deg"), array(py, &ph))?;
            }
        }
        // the brief of `bode.json`, the same modes and peaks as the command line's
        let summary = phrod::analysis::BodeSummary::new(&s, &b)
            .ok_or_else(|| bad("bode: the scenario has no [piezo] table"))?;
        d.set_item("coupled_modes_hz", array(py, &summary.coupled_modes_hz))?;
        d.set_item(
            "coupled_damping_ratios",
            array(py, &summary.coupled_damping_ratios),
        )?;
        d.set_item(
            "summary_json",
            serde_json::to_string(&summary).map_err(bad)?,
        )?;
        Ok(d)
    })
}

/// The plant linearized about rest (or the preload): dict of numpy arrays J, R, Q, G, A, B,
/// C, D, the names and units of states, pH inputs, inputs and outputs, and the structure
/// check.
#[pyfunction]
#[pyo3(signature = (scenario, preloaded=false, set=None))]
pub(crate) fn linearize<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    preloaded: bool,
    set: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let s = scenario_with(scenario, set)?;
        let lin = py
            .detach(|| phrod::linear::linearize(&s, preloaded))
            .map_err(bad)?;
        let check = lin.check().map_err(bad)?;
        let d = PyDict::new(py);
        for (name, m) in [
            ("J", &lin.j),
            ("R", &lin.r),
            ("G", &lin.g),
            ("A", &lin.a),
            ("B", &lin.b),
            ("C", &lin.c),
            ("D", &lin.d),
        ] {
            let flat: Vec<f64> = (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
                .collect();
            let cols = m.ncols();
            d.set_item(
                name,
                PyArray1::from_vec(py, flat).reshape([m.nrows(), cols])?,
            )?;
        }
        d.set_item("Q", array(py, &lin.q))?;
        d.set_item("about", lin.about)?;
        for (key, signals) in [
            ("states", &lin.states),
            ("ph_inputs", &lin.ph_inputs),
            ("inputs", &lin.inputs),
            ("outputs", &lin.outputs),
        ] {
            let names: Vec<&str> = signals.iter().map(|x| x.name.as_str()).collect();
            let units: Vec<&str> = signals.iter().map(|x| x.unit.as_str()).collect();
            d.set_item(format!("{}_names", key.trim_end_matches('s')), names)?;
            d.set_item(format!("{}_units", key.trim_end_matches('s')), units)?;
        }
        let c = PyDict::new(py);
        c.set_item("skew_error", check.skew_error)?;
        c.set_item("r_min_over_max_eigenvalue", check.r_min_over_max_eigenvalue)?;
        c.set_item("q_min", check.q_min)?;
        d.set_item("structure", c)?;
        Ok(d)
    })
}

/// The sampled loop linearized at K~ = `k_tilde` N/m (default: the scenario's): the report
/// of `phrod margins` (eigenvalues, margins per axis) as a dict, and with `limit_range`
/// (lo, hi) in N/m the K~ where the loop changes stability in it; with `uncertainty` the
/// design check over `[control.uncertainty]` (and with `region_points` > 0 its stable
/// region on that many points per side).
#[pyfunction]
#[pyo3(signature = (scenario, k_tilde=None, limit_range=None, set=None, uncertainty=false, region_points=0))]
pub(crate) fn margins<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    k_tilde: Option<f64>,
    limit_range: Option<(f64, f64)>,
    set: Option<&Bound<'py, PyDict>>,
    uncertainty: bool,
    region_points: usize,
) -> PyResult<String> {
    guarded(|| {
        let (s, text, dir) = crate::convert::scenario_text_with(scenario, set)?;
        if region_points > 200 {
            return Err(bad(format!(
                "region_points = {region_points}: expected at most 200 (each point is a linearized loop)"
            )));
        }
        py.detach(|| -> Result<String, String> {
            let check = uncertainty
                .then(|| phrod::robustness::DesignCheck::new(&text, &dir, &s))
                .transpose()
                .map_err(|e| e.to_string())?;
            let lin = phrod::margins::SampledLoop::new(&s).map_err(|e| e.to_string())?;
            let k = k_tilde.unwrap_or_else(|| lin.k_tilde());
            let report = lin.report(k).map_err(|e| e.to_string())?;
            let limit = match limit_range {
                Some((lo, hi)) => {
                    if !(lo.is_finite() && lo > 0.0 && hi.is_finite() && hi > lo) {
                        return Err(format!(
                            "limit_range = ({lo}, {hi}): expected 0 < lo < hi, in N/m"
                        ));
                    }
                    lin.stability_limit(lo, hi).map_err(|e| e.to_string())?
                }
                None => None,
            };
            let mut out = serde_json::json!({
                "loop": report,
                "stability_limit_k_tilde_n_per_m": limit,
            });
            if let Some(check) = check {
                let report = check.run(&|| {}).map_err(|e| e.to_string())?;
                let region = (region_points > 0)
                    .then(|| check.stable_region(region_points, &|| {}))
                    .transpose()
                    .map_err(|e| e.to_string())?;
                out["uncertainty"] = serde_json::json!({
                    "box": s.control().as_ref().and_then(|c| c.uncertainty.as_ref()),
                    "report": report,
                    "stable_region": region,
                });
            }
            serde_json::to_string(&out).map_err(|e| e.to_string())
        })
        .map_err(bad)
    })
}

//! The rod alone: the steel rod release of Fig. 3 against beam theory, and the damped
//! fiber release with its energy ledger.

use super::{picture, run_named, tip_x, Claim, Figure, Root};
use crate::plot::{self, Plot, Series};
use anyhow::Result;
use phrod::rod::reference::{cantilever_release_tip, fit_percent};
use phrod::scenario::overrides::Override;

const FIG03: &str = include_str!("../../../../../examples/paper/fig03_steel_release.toml");
const FIBER: &str = include_str!("../../../../../examples/fiber_release.toml");
pub(super) fn fig03(root: &Root) -> Result<Figure> {
    let dir = root.join("fig03");
    let main = run_named(
        root,
        FIG03,
        "fig03_steel_release",
        &dir.join("ph_model"),
        |_| vec![],
    )?;
    // independent reference 1: the same model converged, a sixteenth of the grid's error (4x
    // the cells at order 2, 2x at order 4) and a quarter of the step
    let reference = run_named(
        root,
        FIG03,
        "fig03_reference_4x_cells",
        &dir.join("reference"),
        |s| {
            vec![
                Override::new("discretization.cells", (refinement(s) * s.cells()) as i64),
                Override::new("time.dt_s", s.dt() / 4.0),
                Override::new("output.record_every", 4 * s.record_every() as i64),
                Override::new("output.shape_snapshots", 0),
            ]
        },
    )?;
    let ours = tip_x(&main);
    let conv = tip_x(&reference);
    let times: Vec<f64> = ours.iter().map(|p| p.0).collect();
    let scenario = root.scenario(FIG03, "fig03")?;
    let refine = refinement(&scenario);
    // independent reference 2: linear Euler-Bernoulli modal superposition (8 modes)
    let eb = cantilever_release_tip(
        scenario.rod(),
        main.summary.preload_tip_force_n[0],
        8,
        &times,
    );
    let y: Vec<f64> = ours.iter().map(|p| p.1).collect();
    let yc: Vec<f64> = conv.iter().map(|p| p.1).collect();
    let fit_conv = fit_percent(&y, &yc);
    let fit_eb = fit_percent(&y, &eb);
    let series = vec![
        Series::line(
            format!(
                "pH model, {} cells, dt = {} s",
                scenario.cells(),
                scenario.dt()
            ),
            ours.iter().map(|p| (p.0, 1e3 * p.1)).collect(),
        ),
        Series::line(
            format!(
                "converged: {} cells, dt = {} s",
                refine * scenario.cells(),
                scenario.dt() / 4.0
            ),
            conv.iter().map(|p| (p.0, 1e3 * p.1)).collect(),
        ),
        Series::line(
            "Euler-Bernoulli modal solution (linear)",
            times.iter().zip(&eb).map(|(t, w)| (*t, 1e3 * w)).collect(),
        ),
    ];
    plot::write(
        &Plot {
            title: "Fig. 3: steel rod released from a 0.5 N tip preload".into(),
            x_label: "time (s)".into(),
            y_label: "tip displacement x (mm)".into(),
            series,
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig03_tip_comparison"),
    )?;
    write_difference(&dir, &times, [&y, &eb, &yc], scenario.cells())?;
    let f1 = scenario.rod().first_bending_frequency_hz();
    Ok(Figure {
        id: "fig03".into(),
        title: "Fig. 3: pH Cosserat rod against reference solutions".into(),
        plots: vec![picture("fig03/fig03_tip_comparison.png", "Tip displacement of the steel rod after release from the 0.5 N tip preload: the pH model, the same model converged in cells and step, and the Euler-Bernoulli modal solution."), picture("fig03/fig03_tip_difference.png", "The same on a scale of micrometres: the pH model and the Euler-Bernoulli solution minus the converged run. The pH model's difference is its discretization error; Euler-Bernoulli's grows as the geometric nonlinearity shifts the phase."), picture("fig03/ph_model/energy.png", "Energy of the pH model's release: stored, dissipated and supplied over the run (the balance residual is given below the table).")],
        claims: vec![
            Claim {
                claim: "tip response agrees with a reference Cosserat code".into(),
                paper: "86 % fit".into(),
                ours: format!("{fit_conv:.1} % fit against the converged run"),
                agree: fit_conv >= 86.0,
                partly: false,
 synthetic: false,
                note: format!("the paper's reference is another code with its own numerical damping; ours is the same model at {refine}x the cells and dt/4, so the fit measures discretization error only"),
            },
            Claim {
                claim: "agreement with linear beam theory".into(),
                paper: "(not reported)".into(),
                ours: format!("{fit_eb:.1} % fit against Euler-Bernoulli (8 modes, f1 = {f1:.3} Hz)"),
                agree: fit_eb > 80.0,
                partly: false,
 synthetic: false,
                note: "the 0.5 N preload deflects the tip by 8 % of L, so geometric nonlinearity shifts the phase slowly over the 10 periods".into(),
            },
            Claim {
                claim: "no damping: energy conserved".into(),
                paper: "(structure preserving)".into(),
                ours: format!("max relative energy balance error {:.1e}", main.summary.energy.balance_max_rel_error),
                agree: main.summary.energy.balance_max_rel_error < 1e-9,
                partly: false,
 synthetic: false,
                note: String::new(),
            },
        ],
        energy_balance_rel_error: vec![
            ("ph_model".into(), main.summary.energy.balance_max_rel_error),
            ("reference".into(), reference.summary.energy.balance_max_rel_error),
        ],
    })
}

/// Fig. 3's curves lie on top of each other at the scale of the swing: their differences
/// from the converged run `curves[2]`, in um, show what the fits measure.
fn write_difference(
    dir: &std::path::Path,
    times: &[f64],
    [y, eb, yc]: [&[f64]; 3],
    cells: usize,
) -> Result<()> {
    let off = |model: &[f64]| -> Vec<(f64, f64)> {
        times
            .iter()
            .zip(model.iter().zip(yc))
            .map(|(t, (m, c))| (*t, 1e6 * (m - c)))
            .collect()
    };
    plot::write(
        &Plot {
            title: "Fig. 3: difference from the converged run".into(),
            x_label: "time (s)".into(),
            y_label: "tip displacement x minus the converged run's (um)".into(),
            series: vec![
                Series::line(format!("pH model, {cells} cells"), off(y)),
                Series::line("Euler-Bernoulli modal solution (linear)", off(eb)),
            ],
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("fig03_tip_difference"),
    )
}

/// How many times the cells of the converged run: a sixteenth of the grid's error.
fn refinement(s: &phrod::scenario::Scenario) -> usize {
    if s.scheme().order() == 4 {
        2
    } else {
        4
    }
}

pub(super) fn fiber(root: &Root) -> Result<Figure> {
    let dir = root.join("fiber_release");
    let out = run_named(root, FIBER, "fiber_release", &dir, |_| vec![])?;
    let s = &out.summary;
    Ok(Figure {
        id: "fiber_release".into(),
        title: "Table II fiber released from a 10 um tip deflection (damping preset zeta1 = 0.005)".into(),
        plots: vec![picture("fiber_release/tip_displacement.png", "Tip displacement of the Table II fiber released from 10 um, damped by zeta1 = 0.005."), picture("fiber_release/energy.png", "Energy of the fiber's release: the stored energy decays into the dissipated.")],
        claims: vec![Claim {
            claim: "energy balance of the damped fiber".into(),
            paper: "(dissipation identified from data)".into(),
            ours: format!(
                "dissipated {:.3e} J of {:.3e} J; balance error {:.1e} relative",
                s.energy.dissipated, s.energy.initial, s.energy.balance_max_rel_error
            ),
            agree: s.energy.balance_max_rel_error < 1e-9,
            partly: false,
 synthetic: false,
            note: "the paper's eq. 27-28 damping overdamps this fiber (docs/model.md, Continuum rod); the preset sets Kelvin-Voigt damping from zeta1".into(),
        }],
        energy_balance_rel_error: vec![("fiber_release".into(), s.energy.balance_max_rel_error)],
    })
}

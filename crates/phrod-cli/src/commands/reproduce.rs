//! `phrod reproduce`: run every paper scenario implemented so far, compare with independent
//! references, and write one folder per figure plus a self-contained `report.html`.

use super::run::{simulate, RunOutput};
use crate::output::write_json;
use crate::plot::{self, Plot, Series};
use anyhow::{Context, Result};
use base64::Engine;
use phrod::rod::reference::{cantilever_release_tip, fit_percent};
use phrod::scenario::{RunStatus, Scenario};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

const FIG03: &str = include_str!("../../../../examples/paper/fig03_steel_release.toml");
const FIBER: &str = include_str!("../../../../examples/fiber_release.toml");

/// One row of a figure's table: the paper's claim beside ours.
#[derive(serde::Serialize)]
struct Claim {
    claim: String,
    paper: String,
    ours: String,
    agree: bool,
    note: String,
}

#[derive(serde::Serialize)]
struct Figure {
    id: String,
    title: String,
    plots: Vec<String>,
    claims: Vec<Claim>,
    energy_balance_rel_error: Vec<(String, f64)>,
}

fn say(msg: &str) {
    eprintln!("[reproduce] {msg}");
}

fn run_named(
    text: &str,
    name: &str,
    dir: &Path,
    edit: impl FnOnce(&mut Scenario),
) -> Result<RunOutput> {
    let mut scenario = Scenario::from_toml(text, name)?;
    edit(&mut scenario);
    std::fs::create_dir_all(dir)?;
    let t = Instant::now();
    let out = simulate(&scenario, dir, true)?;
    if let RunStatus::Failed(e) = &out.summary.status {
        anyhow::bail!("{name} failed: {e}");
    }
    say(&format!(
        "{name}: {} steps in {:.1} s",
        out.summary.steps,
        t.elapsed().as_secs_f64()
    ));
    Ok(out)
}

fn tip_x(out: &RunOutput) -> Vec<(f64, f64)> {
    out.samples.iter().map(|s| (s.time, s.tip[0])).collect()
}

fn fig03(root: &Path) -> Result<Figure> {
    let dir = root.join("fig03");
    let main = run_named(FIG03, "fig03_steel_release", &dir.join("ph_model"), |_| {})?;
    // independent reference 1: the same model converged, 4x the cells and a quarter of the step
    let reference = run_named(
        FIG03,
        "fig03_reference_4x_cells",
        &dir.join("reference"),
        |s| {
            s.cells *= 4;
            s.dt /= 4.0;
            s.record_every *= 4;
            s.shape_snapshots = 0;
        },
    )?;
    let ours = tip_x(&main);
    let conv = tip_x(&reference);
    let times: Vec<f64> = ours.iter().map(|p| p.0).collect();
    let scenario = Scenario::from_toml(FIG03, "fig03")?;
    // independent reference 2: linear Euler-Bernoulli modal superposition (8 modes)
    let eb = cantilever_release_tip(
        &scenario.rod,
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
            format!("pH model, {} cells, dt = {} s", scenario.cells, scenario.dt),
            ours.iter().map(|p| (p.0, 1e3 * p.1)).collect(),
        ),
        Series::line(
            format!(
                "converged: {} cells, dt = {} s",
                4 * scenario.cells,
                scenario.dt / 4.0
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
    let f1 = scenario.rod.first_bending_frequency_hz();
    Ok(Figure {
        id: "fig03".into(),
        title: "Fig. 3: pH Cosserat rod against reference solutions".into(),
        plots: vec!["fig03/fig03_tip_comparison.png".into(), "fig03/ph_model/energy.png".into()],
        claims: vec![
            Claim {
                claim: "tip response agrees with a reference Cosserat code".into(),
                paper: "86 % fit".into(),
                ours: format!("{fit_conv:.1} % fit against the converged run"),
                agree: fit_conv >= 86.0,
                note: "the paper's reference is another code with its own numerical damping; ours is the same model at 4x the cells and dt/4, so the fit measures discretization error only".into(),
            },
            Claim {
                claim: "agreement with linear beam theory".into(),
                paper: "(not reported)".into(),
                ours: format!("{fit_eb:.1} % fit against Euler-Bernoulli (8 modes, f1 = {f1:.3} Hz)"),
                agree: fit_eb > 80.0,
                note: "the 0.5 N preload deflects the tip by 8 % of L, so geometric nonlinearity shifts the phase slowly over the 10 periods".into(),
            },
            Claim {
                claim: "no damping: energy conserved".into(),
                paper: "(structure preserving)".into(),
                ours: format!("max relative energy balance error {:.1e}", main.summary.energy.balance_max_rel_error),
                agree: main.summary.energy.balance_max_rel_error < 1e-9,
                note: String::new(),
            },
        ],
        energy_balance_rel_error: vec![
            ("ph_model".into(), main.summary.energy.balance_max_rel_error),
            ("reference".into(), reference.summary.energy.balance_max_rel_error),
        ],
    })
}

fn fiber(root: &Path) -> Result<Figure> {
    let dir = root.join("fiber_release");
    let out = run_named(FIBER, "fiber_release", &dir, |_| {})?;
    let s = &out.summary;
    Ok(Figure {
        id: "fiber_release".into(),
        title: "Table II fiber released from a 10 um tip deflection (damping preset zeta1 = 0.005)".into(),
        plots: vec!["fiber_release/tip_displacement.png".into(), "fiber_release/energy.png".into()],
        claims: vec![Claim {
            claim: "energy balance of the damped fiber".into(),
            paper: "(dissipation identified from data)".into(),
            ours: format!(
                "dissipated {:.3e} J of {:.3e} J; balance error {:.1e} relative",
                s.energy.dissipated, s.energy.initial, s.energy.balance_max_rel_error
            ),
            agree: s.energy.balance_max_rel_error < 1e-9,
            note: "the paper's eq. 27-28 damping overdamps this fiber (DESIGN.md section 2); the preset sets Kelvin-Voigt damping from zeta1".into(),
        }],
        energy_balance_rel_error: vec![("fiber_release".into(), s.energy.balance_max_rel_error)],
    })
}

fn embed_png(root: &Path, rel: &str) -> Result<String> {
    let bytes = std::fs::read(root.join(rel)).with_context(|| format!("reading {rel}"))?;
    Ok(base64::engine::general_purpose::STANDARD.encode(bytes))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn report(root: &Path, figures: &[Figure], seconds: f64) -> Result<()> {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>phrod: reproduction of the paper</title><style>body{font-family:sans-serif;max-width:1000px;margin:auto;padding:1em}table{border-collapse:collapse;width:100%}td,th{border:1px solid #999;padding:4px;text-align:left;vertical-align:top}img{max-width:100%}.yes{color:#060}.no{color:#a00}</style></head><body>");
    h.push_str("<h1>phrod: reproduction of \"Energy-based modeling and control of a piezo tube actuated optical fiber\"</h1>");
    let _ = write!(h, "<p>Generated by <code>phrod reproduce</code> in {seconds:.1} s. Every number below is computed by this run; the folders beside this file hold the CSV, JSON, PNG and SVG of each figure.</p>");
    for f in figures {
        let _ = write!(h, "<h2>{}</h2>", escape(&f.title));
        for p in &f.plots {
            let _ = write!(
                h,
                "<p><img alt=\"{p}\" src=\"data:image/png;base64,{}\"></p>",
                embed_png(root, p)?
            );
        }
        h.push_str("<table><tr><th>claim</th><th>paper</th><th>phrod</th><th>agree</th><th>why they differ</th></tr>");
        for c in &f.claims {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td></tr>",
                escape(&c.claim),
                escape(&c.paper),
                escape(&c.ours),
                if c.agree { "yes" } else { "no" },
                if c.agree { "yes" } else { "no" },
                escape(&c.note)
            );
        }
        h.push_str("</table><p>Energy-balance residual (max |H(t) - H(0) + D(t) - S(t)| relative to the run's energy scale): ");
        let parts: Vec<String> = f
            .energy_balance_rel_error
            .iter()
            .map(|(n, e)| format!("{n}: {e:.1e}"))
            .collect();
        h.push_str(&escape(&parts.join(", ")));
        h.push_str("</p>");
    }
    h.push_str("</body></html>\n");
    std::fs::write(root.join("report.html"), h)?;
    write_json(&root.join("report.json"), &figures)?;
    Ok(())
}

/// Run everything into `out`.
pub fn run(out: &Path) -> Result<()> {
    let start = Instant::now();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let figures = vec![fig03(out)?, fiber(out)?];
    report(out, &figures, start.elapsed().as_secs_f64())?;
    say(&format!("report: {}", out.join("report.html").display()));
    Ok(())
}

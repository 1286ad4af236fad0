//! `phrod reproduce`: run every paper scenario implemented so far, compare with independent
//! references, and write one folder per figure plus a self-contained `report.html`. One module
//! per group of figures: `rod` (Fig. 3, the fiber release), `scanner` (Figs. 5, 8, 9, the
//! Lissajous scan), `control` (Figs. 12-17), `identification`, `regulation` (output regulation,
//! beyond the paper), `robustness` (control under model errors, beyond the paper), `imaging` (the image of a resonant scan, beyond the paper); each reads its parameters from
//! the shipped scenario files it embeds.

use super::run::{simulate, RunOutput};
use crate::output::write_json;
use anyhow::{Context, Result};
use base64::Engine;
use phrod::run::RunStatus;
use phrod::scenario::overrides::Override;
use phrod::scenario::Scenario;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

mod control;
mod identification;
mod imaging;
mod regulation;
mod robustness;
mod rod;
mod scanner;

#[derive(serde::Serialize)]
struct Claim {
    claim: String,
    paper: String,
    ours: String,
    agree: bool,
    /// Agrees only in part (the verdict reads "partly"): what the paper's number stands for
    /// holds, a part of what the claim says does not.
    partly: bool,
    /// Holds on measurements phrod made itself (the identification's synthetic data), not on
    /// the paper's: the verdict says so.
    synthetic: bool,
    note: String,
}

/// A picture of the report: its file (relative to the report) and what it shows.
#[derive(serde::Serialize)]
struct Picture {
    file: String,
    caption: String,
}

/// A picture of `file` with `caption`.
fn picture(file: impl Into<String>, caption: impl Into<String>) -> Picture {
    Picture {
        file: file.into(),
        caption: caption.into(),
    }
}

#[derive(serde::Serialize)]
struct Figure {
    id: String,
    title: String,
    plots: Vec<Picture>,
    claims: Vec<Claim>,
    energy_balance_rel_error: Vec<(String, f64)>,
}

fn say(msg: &str) {
    crate::ui::progress_line(&format!("[reproduce] {msg}"));
}

/// The report's output folder (a [`Path`] by deref) and the changes (`--set`) every embedded
/// scenario takes before it is validated.
pub(super) struct Root {
    path: std::path::PathBuf,
    changes: Vec<Override>,
}

impl std::ops::Deref for Root {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.path
    }
}

impl Root {
    /// `text` with the session's changes applied.
    fn text(&self, text: &str) -> Result<String> {
        Ok(phrod::scenario::overrides::apply(text, &self.changes)?)
    }
    /// The scenario `text` with the session's changes, validated.
    fn scenario(&self, text: &str, name: &str) -> Result<Scenario> {
        Ok(Scenario::from_toml_with(
            text,
            &self.changes,
            "--set",
            name,
            Path::new("."),
        )?)
    }
}

/// Run an embedded scenario into `dir`, with the keys `edit` changes in it (validated as
/// `--set` would); an error if it fails or is interrupted.
fn run_named(
    root: &Root,
    text: &str,
    name: &str,
    dir: &Path,
    edit: impl FnOnce(&Scenario) -> Vec<Override>,
) -> Result<RunOutput> {
    let out = run_to_its_end(root, text, name, dir, edit)?;
    if let RunStatus::Failed(e) = &out.summary.status {
        anyhow::bail!("{name} failed: {e}");
    }
    Ok(out)
}

/// [`run_named`] for a run whose failure is a result (an unstable loop's): its output also
/// when a step failed; an error only if it was interrupted.
fn run_to_its_end(
    root: &Root,
    text: &str,
    name: &str,
    dir: &Path,
    edit: impl FnOnce(&Scenario) -> Vec<Override>,
) -> Result<RunOutput> {
    let base = root.scenario(text, name)?;
    let changes = edit(&base);
    let scenario = if changes.is_empty() {
        base
    } else {
        base.with(&changes, name)?
    };
    std::fs::create_dir_all(dir)?;
    let t = Instant::now();
    // (each run is one line of its own below, not a tenth-by-tenth progress)
    let out = simulate(&scenario, dir, true, crate::output::View::Inner)?;
    if out.summary.status == RunStatus::Interrupted {
        anyhow::bail!(
            "interrupted during {name} at t = {} s (its files are complete in {}; the report was not written)",
            out.summary.simulated_seconds,
            dir.display()
        );
    }
    let ended = match out.summary.status {
        RunStatus::Failed(_) => " (its step failed)",
        _ => "",
    };
    say(&format!(
        "{name}: {} steps in {:.1} s{ended}",
        out.summary.steps,
        t.elapsed().as_secs_f64()
    ));
    Ok(out)
}

fn tip_x(out: &RunOutput) -> Vec<(f64, f64)> {
    out.samples.iter().map(|s| (s.time, s.tip[0])).collect()
}

fn embed_png(root: &Path, rel: &str) -> Result<String> {
    let bytes = std::fs::read(root.join(rel)).with_context(|| format!("reading {rel}"))?;
    Ok(base64::engine::general_purpose::STANDARD.encode(bytes))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The report's style: readable on screen, and printed one section per page with no figure
/// or table row split across pages.
const STYLE: &str = "body{font-family:sans-serif;max-width:1000px;margin:auto;padding:1em;line-height:1.4}\
table{border-collapse:collapse;width:100%;margin:0.5em 0}td,th{border:1px solid #999;padding:4px;text-align:left;vertical-align:top}\
img{max-width:100%}figure{margin:1em 0}figcaption{font-size:0.9em;color:#333}\
.yes{color:#060;font-weight:bold}.partly{color:#a60;font-weight:bold}.no{color:#a00;font-weight:bold}nav li{margin:0.1em 0}\
@media print{body{max-width:none}h2{break-before:page}figure,tr{break-inside:avoid}a{color:inherit;text-decoration:none}}";

/// The paper, cited once.
const PAPER: &str = "Perez Ayala, Wu, Rabenorosoa, Le Gorrec, \"Energy-based modeling and control of a piezo tube actuated optical fiber\", IEEE/ASME Transactions on Mechatronics 28(1):385-395, 2023, doi:10.1109/TMECH.2022.3199566";

/// The verdict's kind (and CSS class): yes, partly or no.
fn verdict(c: &Claim) -> &'static str {
    match (c.agree, c.partly) {
        (true, false) => "yes",
        (true, true) => "partly",
        (false, _) => "no",
    }
}

/// The verdict as the tables print it: on synthetic data, it says so.
fn verdict_text(c: &Claim) -> String {
    if c.synthetic {
        format!("{} (synthetic data)", verdict(c))
    } else {
        verdict(c).to_string()
    }
}

/// The top of the report: title, citation, score, contents and the table of every claim
/// with its verdict and a link to its figure.
fn report_head(h: &mut String, figures: &[Figure], seconds: f64) {
    let claims: Vec<(&Figure, &Claim)> = figures
        .iter()
        .flat_map(|f| f.claims.iter().map(move |c| (f, c)))
        .collect();
    let agree = claims.iter().filter(|(_, c)| c.agree && !c.partly).count();
    let partly = claims.iter().filter(|(_, c)| c.partly).count();
    let synthetic = claims.iter().filter(|(_, c)| c.synthetic).count();
    let _ = write!(
        h,
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>phrod: reproduction of the paper</title><style>{STYLE}</style></head><body>\
<h1>phrod: reproduction of the paper</h1><p>{}.</p>\
<p><b>{agree} of {} claims agree{}.</b> Generated by <code>phrod reproduce</code> in {seconds:.1} s: every number below is computed by this run, and the folders beside this file hold the CSV, JSON, PNG and SVG of each figure. Where phrod and the paper disagree, the last column says why.</p>",
        escape(PAPER),
        claims.len(),
        match (partly, synthetic) {
            (0, 0) => String::new(),
            (0, s) => format!(" ({s} of them on synthetic data)"),
            (p, 0) => format!(", {p} in part"),
            (p, s) => format!(", {p} in part; {s} on synthetic data"),
        }
    );
    h.push_str("<nav><h2 style=\"break-before:auto\">Contents</h2><ol>");
    for f in figures {
        let _ = write!(h, "<li><a href=\"#{}\">{}</a></li>", f.id, escape(&f.title));
    }
    h.push_str("</ol></nav><h2 style=\"break-before:auto\">Every claim</h2><table><tr><th>figure</th><th>claim</th><th>agree</th></tr>");
    for (f, c) in &claims {
        let (v, text) = (verdict(c), verdict_text(c));
        let _ = write!(
            h,
            "<tr><td><a href=\"#{}\">{}</a></td><td>{}</td><td class=\"{v}\">{text}</td></tr>",
            f.id,
            escape(&f.id),
            escape(&c.claim)
        );
    }
    h.push_str("</table>");
}

/// One figure's section: its pictures with their captions, its claims, its runs' energy
/// balance (when it has runs).
fn report_figure(h: &mut String, root: &Path, f: &Figure) -> Result<()> {
    let _ = write!(h, "<h2 id=\"{}\">{}</h2>", f.id, escape(&f.title));
    for (i, p) in f.plots.iter().enumerate() {
        let _ = write!(
            h,
            "<figure><img alt=\"{}\" src=\"data:image/png;base64,{}\"><figcaption><b>{} {}.</b> {} (<code>{}</code>)</figcaption></figure>",
            escape(&p.caption),
            embed_png(root, &p.file)?,
            escape(&f.id),
            i + 1,
            escape(&p.caption),
            escape(&p.file)
        );
    }
    h.push_str("<table><tr><th>claim</th><th>paper</th><th>phrod</th><th>agree</th><th>why they differ</th></tr>");
    for c in &f.claims {
        let (v, text) = (verdict(c), verdict_text(c));
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"{v}\">{text}</td><td>{}</td></tr>",
            escape(&c.claim),
            escape(&c.paper),
            escape(&c.ours),
            escape(&c.note)
        );
    }
    h.push_str("</table>");
    if !f.energy_balance_rel_error.is_empty() {
        let parts: Vec<String> = f
            .energy_balance_rel_error
            .iter()
            .map(|(n, e)| format!("{n}: {e:.1e}"))
            .collect();
        let _ = write!(
            h,
            "<p>Energy-balance residual of the runs (max |H(t) - H(0) + D(t) - S(t)| relative to the run's energy scale): {}</p>",
            escape(&parts.join(", "))
        );
    }
    Ok(())
}

/// The table of every claim in Markdown, as docs/results.md carries it (a CLI test keeps the
/// two equal, wall times aside).
fn results_table(figures: &[Figure]) -> String {
    let cell = |s: &str| s.replace('|', "\\|").replace('\n', " ");
    let mut t = String::from("| figure | claim | paper | phrod | agree |\n|---|---|---|---|---|\n");
    for f in figures {
        for c in &f.claims {
            let _ = writeln!(
                t,
                "| {} | {} | {} | {} | {} |",
                cell(&f.id),
                cell(&c.claim),
                cell(&c.paper),
                cell(&c.ours),
                verdict_text(c)
            );
        }
    }
    t
}

fn report(root: &Path, figures: &[Figure], seconds: f64) -> Result<()> {
    std::fs::write(root.join("results.md"), results_table(figures))?;
    let mut h = String::new();
    report_head(&mut h, figures, seconds);
    for f in figures {
        report_figure(&mut h, root, f)?;
    }
    h.push_str("</body></html>\n");
    std::fs::write(root.join("report.html"), h)?;
    write_json(&root.join("report.json"), &figures)?;
    Ok(())
}

/// Run everything into `out`.
/// The report's groups of figures, in the report's order. They share nothing but the output
/// folder (each writes its own subfolders), so they run in parallel.
type Group = fn(&Root) -> Result<Vec<Figure>>;
const GROUPS: &[Group] = &[
    |out| Ok(vec![rod::fig03(out)?, rod::fiber(out)?]),
    |out| Ok(vec![scanner::fig05(out)?, scanner::fig08(out)?]),
    |out| Ok(vec![scanner::fig09(out)?]),
    |out| Ok(vec![scanner::fig10(out)?]),
    control::control_figures,
    |out| Ok(vec![identification::identification(out)?]),
    |out| Ok(vec![scanner::lissajous(out)?]),
    |out| Ok(vec![regulation::regulation(out)?]),
    |out| Ok(vec![robustness::robustness(out)?]),
    |out| Ok(vec![imaging::imaging(out)?]),
];

pub fn run(out: &Path, changes: &[Override]) -> Result<()> {
    use rayon::prelude::*;
    let start = Instant::now();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let root = Root {
        path: out.to_path_buf(),
        changes: changes.to_vec(),
    };
    let groups: Vec<Result<Vec<Figure>>> = GROUPS.par_iter().map(|group| group(&root)).collect();
    let mut figures = Vec::new();
    for g in groups {
        figures.extend(g?);
    }
    report(out, &figures, start.elapsed().as_secs_f64())?;
    say(&format!("report: {}", out.join("report.html").display()));
    Ok(())
}

//! Beyond the paper: control under model errors. The paper's IDA-PBC against the integral
//! law on a Monte Carlo of plant errors (the Fig. 12 set point, six parameters within
//! +-5 %, the controller on the nominal model), the design check's verdicts against the
//! nonlinear runs, and the stable region of each law over the stiffness and force-factor
//! errors.

use super::{picture, Claim, Figure, Picture, Root};
use crate::plot::{self, Plot, Series};
use anyhow::Result;
use phrod::robustness::{DesignCheck, Point};
use phrod::run::{Recorder, RunOptions, RunStatus};
use phrod::scenario::{overrides::Override, Scenario};
use rayon::prelude::*;
use std::path::Path;

const NOMINAL: &str = include_str!("../../../../../examples/sweep/robust_nominal.toml");

/// Draws of the Monte Carlo (Latin hypercube), cells of the runs, points per side of the
/// stable region: sized for a report that runs in a minute, not for the 1000-draw studies of
/// `examples/sweep/robust_*.toml`.
const DRAWS: usize = 32;
const CELLS: usize = 10;
const REGION: usize = 11;

/// The set point (10, -10) um: within 1 % means an error below 1e-7 m.
const TOLERANCE_M: f64 = 1e-7;

/// One draw: the linear verdict and what the nonlinear run did.
struct Draw {
    radius: f64,
    /// Completed without divergence or limit cycle.
    stable: bool,
    settling_s: Option<f64>,
    final_error_m: f64,
}

fn draw(check: &DesignCheck, point: &Point) -> Result<Draw> {
    let s = check.perturbed(point)?;
    let radius = phrod::robustness::spectral_radius(&s)?;
    let mut keep = Recorder::default();
    let summary = phrod::run::run(&s, &mut keep, &RunOptions::UNCHECKED)?;
    let control = summary.control.as_ref();
    let stable = summary.status == RunStatus::Completed
        && control.is_some_and(|c| c.diverging.is_none() && c.limit_cycle.is_none());
    let axis = control.map(|c| c.axes[0].clone());
    Ok(Draw {
        radius,
        stable,
        settling_s: axis.as_ref().and_then(|a| a.settling_time_s),
        final_error_m: axis.map_or(f64::INFINITY, |a| a.steady_state_error_m.abs()),
    })
}

/// The law's check on the report's grid and box (`control.uncertainty.random_points` = DRAWS).
fn check_of(root: &Root, law: &str) -> Result<(Scenario, DesignCheck)> {
    let set: Vec<Override> = [
        format!("control.law={law}"),
        format!("discretization.cells={CELLS}"),
        format!("control.uncertainty.random_points={DRAWS}"),
    ]
    .iter()
    .map(|s| s.parse())
    .collect::<Result<_, _>>()?;
    let text = root.text(&phrod::scenario::overrides::apply(NOMINAL, &set)?)?;
    let nominal = Scenario::from_toml(&text, &format!("robust_{law}"))?;
    let check = DesignCheck::new(&text, Path::new("."), &nominal)?;
    Ok((nominal, check))
}

/// The stable region of one law as a picture (unstable cells gray).
fn region_plot(dir: &Path, law: &str, check: &DesignCheck) -> Result<Picture> {
    let region = check.stable_region(REGION, &|| {})?;
    let name = format!("stable_region_{law}");
    crate::commands::margins::write_region(law, &region, &dir.join(&name))?;
    Ok(picture(
        format!("robustness/{name}.png"),
        format!("Closed-loop spectral radius of the {law} law over the tube-stiffness and force-factor errors (the sampled loop is stable below 1)"),
    ))
}

/// One law on the Monte Carlo: its claim, its sorted settling times, its stable region.
struct Study {
    claim: Claim,
    curve: Series,
    region: Picture,
    nominal_settling_s: Option<f64>,
    /// Draws whose linear verdict matched the nonlinear run, of those compared.
    agree: usize,
    compared: usize,
}

fn study(root: &Root, dir: &Path, law: &str, label: &str) -> Result<Study> {
    let (_, check) = check_of(root, law)?;
    // the nominal point and the random draws (the vertices are the design check's)
    let points: Vec<Point> = check
        .points()
        .into_iter()
        .filter(|p| p.kind != "vertex")
        .collect();
    let draws: Vec<Draw> = points
        .par_iter()
        .map(|p| draw(&check, p))
        .collect::<Result<_>>()?;
    let settling0 = draws[0].settling_s;
    let random = &draws[1..];
    let stable = random.iter().filter(|d| d.stable).count();
    let within = random
        .iter()
        .filter(|d| {
            d.stable
                && d.final_error_m < TOLERANCE_M
                && d.settling_s
                    .zip(settling0)
                    .is_some_and(|(t, t0)| t <= 2.0 * t0)
        })
        .count();
    // a radius just above 1 grows too slowly to show in a 6 s run
    let compared: Vec<&Draw> = draws
        .iter()
        .filter(|d| !(1.0..1.0 + 1e-3).contains(&d.radius))
        .collect();
    let agree = compared
        .iter()
        .filter(|d| (d.radius < 1.0) == d.stable)
        .count();
    let mut times: Vec<f64> = random.iter().filter_map(|d| d.settling_s).collect();
    times.sort_by(f64::total_cmp);
    let spread = match (times.first(), times.get(times.len() / 2), times.last()) {
        (Some(a), Some(m), Some(b)) => {
            format!("settling {a:.2} / {m:.2} / {b:.2} s (min / median / max of those that settle)")
        }
        _ => "none settles".into(),
    };
    let worst_error = random
        .iter()
        .filter(|d| d.stable)
        .map(|d| d.final_error_m)
        .fold(0.0, f64::max);
    let n = random.len();
    let robust = law == "integral";
    let claim = Claim {
        claim: if robust {
            format!("{label} under +-5 % plant errors: at least 99.5 % of the draws stable, within 1 % of the set point and settled within twice the nominal time")
        } else {
            format!("{label} under +-5 % plant errors: fewer than half of the draws within spec (it cancels the tube's spring through its model)")
        },
        paper: "(the paper's design and its follow-up hold for the nominal model only)".into(),
        ours: format!(
            "{stable} of {n} stable, {within} of {n} within spec; {spread}; largest final error of the stable ones {worst_error:.2e} m"
        ),
        agree: if robust {
            within as f64 >= 0.995 * n as f64
        } else {
            (within as f64) < 0.5 * n as f64
        },
        partly: false,
 synthetic: false,
        note: format!(
            "{n} Latin-hypercube draws of K, k_f, M, b, E and zeta1 within +-5 %, the controller on the nominal tube, {CELLS} cells (examples/sweep/robust_set_point.toml runs 1000 at 20 cells); docs/model.md, Control under model errors"
        ),
    };
    let curve = Series {
        markers: true,
        ..Series::line(
            format!("{label} ({} of {n} settle)", times.len()),
            times
                .iter()
                .enumerate()
                .map(|(i, t)| ((i + 1) as f64 / n as f64, *t))
                .collect(),
        )
    };
    Ok(Study {
        claim,
        curve,
        region: region_plot(dir, law, &check)?,
        nominal_settling_s: settling0,
        agree,
        compared: compared.len(),
    })
}

pub(super) fn robustness(root: &Root) -> Result<Figure> {
    let dir = root.join("robustness");
    std::fs::create_dir_all(&dir)?;
    let paper = study(root, &dir, "idapbc", "paper's IDA-PBC")?;
    let integral = study(root, &dir, "integral", "integral law")?;
    let (agree, compared) = (
        paper.agree + integral.agree,
        paper.compared + integral.compared,
    );
    let mut claims = Vec::new();
    if let (Some(tp), Some(ti)) = (paper.nominal_settling_s, integral.nominal_settling_s) {
        claims.push(Claim {
            claim: "the integral law's nominal settling time within 1.2 times the paper law's"
                .into(),
            paper: "(the paper's law: Fig. 12)".into(),
            ours: format!("{ti:.2} s against {tp:.2} s"),
            agree: ti <= 1.2 * tp,
            partly: false,
            synthetic: false,
            note: "the default integral time b~ / K~ gives the paper law's time constant".into(),
        });
    }
    claims.insert(0, integral.claim);
    claims.insert(0, paper.claim);
    claims.push(Claim {
        claim: "the design check's linear verdict matches the nonlinear run for at least 98 % of the draws".into(),
        paper: "(no design check in the paper)".into(),
        ours: format!("{agree} of {compared} (both laws; radii from 1 to 1.001 left out)"),
        agree: agree as f64 >= 0.98 * compared as f64,
        partly: false,
 synthetic: false,
        note: "phrod margins --uncertainty: the sampled loop linearized about rest at each perturbed plant".into(),
    });
    plot::write(
        &Plot {
            title: "Set point under +-5 % plant errors: settling times, sorted".into(),
            x_label: "fraction of the draws (1)".into(),
            y_label: "settling time 2 % (s)".into(),
            series: vec![paper.curve, integral.curve],
            equal_axes: false,
            log: (false, false),
        },
        &dir.join("settling_times"),
    )?;
    Ok(Figure {
        id: "robustness".into(),
        title: "Beyond the paper: control under model errors".into(),
        plots: vec![
            picture("robustness/settling_times.png", "Settling times of the set point over the draws of the +-5 % model-error box, per law."),
            paper.region,
            integral.region,
        ],
        claims,
        energy_balance_rel_error: Vec::new(),
    })
}

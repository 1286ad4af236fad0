//! `phrod modes`: natural frequencies, damping ratios and mode shapes.

use anyhow::{Context, Result};
use phrod::scenario::Scenario;
use std::io::Write;
use std::path::Path;

/// Print the modes of the scenario's rod.
pub fn run(
    scenario: &Scenario,
    json: bool,
    count: usize,
    preloaded: bool,
    shapes: Option<&Path>,
    dt: Option<f64>,
) -> Result<()> {
    if let Some(dt) = dt {
        if !(dt.is_finite() && dt > 0.0) {
            anyhow::bail!("--dt {dt}: expected a time step in seconds, a finite number > 0");
        }
    }
    if count == 0 {
        anyhow::bail!("--count 0: expected the number of modes to report, at least 1");
    }
    let modes = phrod::analysis::modes(scenario, preloaded)?;
    let modes: Vec<_> = modes.into_iter().take(count).collect();
    if json {
        let mut v =
            phrod::analysis::ModesSummary::new(scenario, &modes, count).with_tube(scenario, count);
        if let Some(dt) = dt {
            v = v.at_step(dt);
        }
        crate::ui::outln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print_table(scenario, &modes, count, preloaded, dt);
    }
    if !json && scenario.drive().is_some() {
        print_coupled(scenario, count, dt);
    }
    if let Some(p) = shapes {
        write_shapes(p, &modes)?;
    }
    Ok(())
}

/// The modes' table on stdout, with each method's discrete frequencies at `dt` if given.
fn print_table(
    scenario: &Scenario,
    modes: &[phrod::rod::RodMode],
    count: usize,
    preloaded: bool,
    dt: Option<f64>,
) {
    crate::ui::outln!(
        "{}: {} cells, linearized about the {} state",
        scenario.name(),
        scenario.cells(),
        if preloaded { "preloaded" } else { "rest" }
    );
    let discrete =
        dt.map(|dt| phrod::analysis::ModesSummary::new(scenario, modes, count).at_step(dt));
    match &discrete {
        Some(d) => crate::ui::outln!(
            "{:>4} {:>14} {:>12} {:>14} {:>10} {:>14} {:>10}  kind   (at dt = {:e} s)",
            "mode",
            "frequency_hz",
            "damping",
            "midpoint_hz",
            "bias_%",
            "gauss4_hz",
            "bias_%",
            d.dt_s.unwrap_or(0.0)
        ),
        None => crate::ui::outln!(
            "{:>4} {:>14} {:>12}  kind",
            "mode",
            "frequency_hz",
            "damping"
        ),
    }
    for (i, m) in modes.iter().enumerate() {
        match discrete
            .as_ref()
            .and_then(|d| d.midpoint_hz.as_ref().zip(d.gauss4_hz.as_ref()))
        {
            Some((md, gd)) => crate::ui::outln!(
                "{:>4} {:>14.6} {:>12.3e} {:>14.6} {:>+10.4} {:>14.6} {:>+10.2e}  {:?}",
                i + 1,
                m.frequency_hz,
                m.damping_ratio,
                md[i],
                100.0 * (md[i] / m.frequency_hz - 1.0),
                gd[i],
                100.0 * (gd[i] / m.frequency_hz - 1.0),
                m.kind
            ),
            None => crate::ui::outln!(
                "{:>4} {:>14.6} {:>12.3e}  {:?}",
                i + 1,
                m.frequency_hz,
                m.damping_ratio,
                m.kind
            ),
        }
    }
}

/// The resonances a drive meets: the fiber and the tube coupled, and where the run's step
/// puts them.
fn print_coupled(scenario: &Scenario, count: usize, dt: Option<f64>) {
    let coupled = phrod::analysis::on_the_tube_hz(scenario, count.min(4)).unwrap_or_default();
    let list = |v: &[f64]| {
        v.iter()
            .map(|f| format!("{f:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    crate::ui::outln!(
        "on the tube (fiber and tube coupled): {} Hz",
        list(&coupled)
    );
    if let Some(dt) = dt {
        let method = scenario.solver().method;
        let at: Vec<f64> = coupled
            .iter()
            .map(|f| phrod::integrate::discrete_hz(method, *f, dt))
            .collect();
        crate::ui::outln!(
            "  as the scenario's {} method gives them at dt = {dt:e} s: {} Hz (drive a resonant scan there)",
            method.name(),
            list(&at)
        );
    }
}

/// The mode shapes as CSV (mode, frequency, point, arc length, displacement).
fn write_shapes(p: &Path, modes: &[phrod::rod::RodMode]) -> Result<()> {
    let mut f = std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?;
    writeln!(f, "mode,frequency_hz,point,s_m,dx,dy,dz")?;
    for (i, m) in modes.iter().enumerate() {
        for (j, (s, d)) in m.s.iter().zip(&m.displacement).enumerate() {
            writeln!(
                f,
                "{},{:.9e},{},{:.9e},{:.9e},{:.9e},{:.9e}",
                i + 1,
                m.frequency_hz,
                j,
                s,
                d[0],
                d[1],
                d[2]
            )?;
        }
    }
    Ok(())
}

//! `phrod bode`: frequency responses of the piezo-driven fiber, linearized at rest.

use crate::output::write_json;
use crate::plot::{self, Plot, Series};
use anyhow::{bail, Context, Result};
use phrod::scenario::Scenario;
use std::io::Write;
use std::path::Path;

/// Write bode.csv, bode.json and the magnitude and phase plots for both axes.
pub fn run(scenario: &Scenario, out: &Path, from: f64, to: f64, points: usize) -> Result<()> {
    let bode = phrod::analysis::bode(scenario, from, to, points)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    crate::output::clean(
        out,
        &["bode.csv", "bode.json"],
        &["bode_magnitude", "bode_phase"],
    )?;
    let mut csv = std::fs::File::create(out.join("bode.csv"))?;
    writeln!(csv, "frequency_hz,axis,tip_magnitude_m_per_v,tip_phase_deg,piezo_magnitude_m_per_v,piezo_phase_deg")?;
    let mut plots_mag = Vec::new();
    let mut plots_phase = Vec::new();
    for (axis, name) in [(0usize, "x"), (1, "y")] {
        let g = [&bode.tip[axis], &bode.piezo[axis]];
        for (t, p) in g[0].iter().zip(g[1]) {
            writeln!(
                csv,
                "{:.9e},{name},{:.9e},{:.6},{:.9e},{:.6}",
                t.frequency_hz, t.magnitude, t.phase_deg, p.magnitude, p.phase_deg
            )?;
        }
        let unwrap = |r: &[phrod::ph::Response]| -> Vec<(f64, f64)> {
            let mut last = 0.0;
            let mut offset = 0.0;
            r.iter()
                .map(|p| {
                    let mut ph = p.phase_deg + offset;
                    while ph - last > 180.0 {
                        offset -= 360.0;
                        ph -= 360.0;
                    }
                    while ph - last < -180.0 {
                        offset += 360.0;
                        ph += 360.0;
                    }
                    last = ph;
                    (p.frequency_hz, ph)
                })
                .collect()
        };
        let mag = |r: &[phrod::ph::Response]| -> Vec<(f64, f64)> {
            r.iter()
                .map(|p| (p.frequency_hz, 1e6 * p.magnitude))
                .collect()
        };
        // the first axis wide and under the second: equal axes give equal curves, and both
        // must show
        let line: fn(String, Vec<(f64, f64)>) -> Series = if name == "x" {
            Series::wide
        } else {
            Series::line
        };
        plots_mag.push(line(format!("tip / V_{name}"), mag(g[0])));
        plots_mag.push(line(format!("piezo / V_{name}"), mag(g[1])));
        plots_phase.push(line(format!("tip / V_{name}"), unwrap(g[0])));
        plots_phase.push(line(format!("piezo / V_{name}"), unwrap(g[1])));
    }
    plot::write(
        &Plot {
            title: format!("{}: frequency response, magnitude", scenario.name()),
            x_label: "frequency (Hz)".into(),
            y_label: "displacement per volt (um/V)".into(),
            series: plots_mag,
            equal_axes: false,
            log: (true, true),
        },
        &out.join("bode_magnitude"),
    )?;
    plot::write(
        &Plot {
            title: format!("{}: frequency response, phase", scenario.name()),
            x_label: "frequency (Hz)".into(),
            y_label: "phase (deg)".into(),
            series: plots_phase,
            equal_axes: false,
            log: (true, false),
        },
        &out.join("bode_phase"),
    )?;
    let Some(summary) = phrod::analysis::BodeSummary::new(scenario, &bode) else {
        bail!("the scenario has no [piezo] table");
    };
    write_json(&out.join("bode.json"), &summary)?;
    crate::ui::status(&format!(
        "{}: frequency response from {from} Hz to {to} Hz written to {}",
        scenario.name(),
        out.display()
    ));
    Ok(())
}

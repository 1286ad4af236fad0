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
) -> Result<()> {
    if count == 0 {
        anyhow::bail!("--count 0: expected the number of modes to report, at least 1");
    }
    let modes = phrod::analysis::modes(scenario, preloaded)?;
    let modes: Vec<_> = modes.into_iter().take(count).collect();
    if json {
        let v = phrod::analysis::ModesSummary::new(scenario, &modes, count);
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: {} cells, linearized about the {} state",
            scenario.name,
            scenario.cells,
            if preloaded { "preloaded" } else { "rest" }
        );
        println!(
            "{:>4} {:>14} {:>12}  kind",
            "mode", "frequency_hz", "damping"
        );
        for (i, m) in modes.iter().enumerate() {
            println!(
                "{:>4} {:>14.6} {:>12.3e}  {:?}",
                i + 1,
                m.frequency_hz,
                m.damping_ratio,
                m.kind
            );
        }
    }
    if let Some(p) = shapes {
        let mut f =
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?;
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
    }
    Ok(())
}

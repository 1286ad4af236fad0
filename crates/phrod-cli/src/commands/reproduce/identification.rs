//! The identification examples: the tube from the Fig. 8 step, the fiber damping from the
//! Fig. 5 releases, on synthetic data.

use super::{picture, say, Claim, Figure, Root};
use anyhow::Result;
use std::time::Instant;

macro_rules! embed_identify {
    ($($f:literal),*) => {
        [$(($f, include_str!(concat!("../../../../../examples/identify/", $f)))),*]
    };
}

const IDENTIFY_INPUTS: [(&str, &str); 10] = embed_identify!(
    "piezo_step.toml",
    "model_piezo_step.toml",
    "piezo_step_synthetic.csv",
    "fiber_damping.toml",
    "model_release_100V.toml",
    "model_release_60V.toml",
    "release_100V_synthetic.csv",
    "release_60V_synthetic.csv",
    "truth_piezo_step.toml",
    "truth_release_100V.toml"
);

pub(super) fn identification(root: &Root) -> Result<Figure> {
    let dir = root.join("identify");
    // the example inputs are embedded, so the report needs no checkout beside the binary
    let base = dir.join("inputs");
    std::fs::create_dir_all(&base)?;
    for (file, text) in IDENTIFY_INPUTS {
        // the scenarios (models and truths) take the session's changes; the configs do not
        let text = if file.starts_with("model_") || file.starts_with("truth_") {
            root.text(text)?
        } else {
            text.to_string()
        };
        std::fs::write(base.join(file), text)?;
    }
    let mut claims = Vec::new();
    let mut plots = Vec::new();
    for (name, truth) in [
        ("piezo_step", vec![2.5e4, 0.35, 3.5e-3]),
        ("fiber_damping", vec![]),
    ] {
        let out = dir.join(name);
        let t = Instant::now();
        let report =
            crate::commands::identify::run(&base.join(format!("{name}.toml")), &out, false)?;
        let seconds = t.elapsed().as_secs_f64();
        say(&format!("identify {name}: {seconds:.1} s"));
        let first_fit =
            |e: &phrod::identify::ExperimentFit| e.fit_percent.first().map_or(f64::NAN, |f| f.1);
        let fits: Vec<String> = report
            .experiments
            .iter()
            .map(|e| format!("{} ({}): {:.1} %", e.name, e.role, first_fit(e)))
            .collect();
        let values: Vec<String> = report
            .parameters
            .iter()
            .map(|p| {
                format!(
                    "{} = {:.4e}{}",
                    p.name,
                    p.value,
                    if p.identifiable {
                        ""
                    } else if p.at_bound {
                        " (on a bound, not identifiable)"
                    } else {
                        " (not identifiable)"
                    }
                )
            })
            .collect();
        let recovered = truth.is_empty()
            || report
                .parameters
                .iter()
                .zip(&truth)
                .all(|(p, t)| (p.value - t).abs() < 0.05 * t);
        let min_fit = report
            .experiments
            .iter()
            .map(first_fit)
            .fold(f64::INFINITY, f64::min);
        let identifiable = report.parameters.iter().filter(|p| p.identifiable).count();
        claims.push(Claim {
            claim: if name == "piezo_step" { "piezo K, b and force factor identified from the 200 V step (Fig. 8)".into() } else { "fiber damping identified on 100 V, validated on 60 V (Fig. 5)".into() },
            paper: if name == "piezo_step" { "Table III (lsqcurvefit)".into() } else { "fit over 90 % / 88 %".into() },
            ours: format!("{}; fit {}; {identifiable} of {} parameters identifiable; {} simulations in {seconds:.1} s", values.join(", "), fits.join(", "), report.parameters.len(), report.simulations),
            agree: recovered && min_fit > 90.0,
            // the fit holds; parameters the data do not determine are not identified
            partly: identifiable < report.parameters.len(),
            synthetic: true,
            note: "SYNTHETIC data made by phrod synthesize (1 % noise) from parameters different from the paper's; lateral tip data determine only the bending damping of the plane of motion".into(),
        });
        if let Some(e) = report.experiments.first().map(|e| e.name.as_str()) {
            let signal = if name == "piezo_step" {
                "piezo_x"
            } else {
                "tip_x"
            };
            plots.push(picture(
                format!("identify/{name}/{e}_{signal}.png"),
                format!("Identification {name}: the synthetic measurement of {signal} in experiment {e} and the identified model's response"),
            ));
        }
    }
    Ok(Figure {
        id: "identify".into(),
        title: "Identification from (synthetic) measurements".into(),
        plots,
        claims,
        energy_balance_rel_error: vec![],
    })
}

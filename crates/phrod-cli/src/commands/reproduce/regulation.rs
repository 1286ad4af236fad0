//! Beyond the paper: output regulation of periodic references (the internal-model regulator of
//! the group's follow-up work), each example run with the regulator and with plain IDA-PBC.

use super::{picture, run_named, Claim, Figure, Root};
use crate::commands::run::RunOutput;
use crate::plot::{self, Plot, Series};
use anyhow::Result;
use phrod::scenario::overrides::Override;

const EXAMPLES: [(&str, &str, &str); 4] = [
    (
        "regulation_lissajous",
        "Lissajous 10 um, 3 Hz x 4 Hz",
        include_str!("../../../../../examples/regulation/lissajous.toml"),
    ),
    (
        "regulation_circle_50hz",
        "circle 20 um at 50 Hz",
        include_str!("../../../../../examples/regulation/circle_50hz.toml"),
    ),
    (
        "regulation_spiral",
        "spiral 5 um, 3 turns, harmonics 2.5 and 3.5 Hz",
        include_str!("../../../../../examples/regulation/spiral.toml"),
    ),
    (
        "regulation_circle_50hz_model_error",
        "circle at 50 Hz, K and k_f 5 % high in the controller's model",
        include_str!("../../../../../examples/regulation/circle_50hz_model_error.toml"),
    ),
];

/// Worst amplitude (%) and phase (degrees) error over both axes and every frequency.
fn worst(out: &RunOutput) -> (f64, f64) {
    out.summary
        .control
        .as_ref()
        .map_or((0.0, 0.0), |c| c.worst_periodic_errors())
}

/// The tip path (um) over the window of the periodic fit.
fn last_path(out: &RunOutput, label: &str) -> Series {
    let from = out
        .summary
        .control
        .as_ref()
        .and_then(|c| c.periodic.iter().flatten().next().map(|p| p.window_s[0]))
        .unwrap_or(0.0);
    Series::line(
        label,
        out.samples
            .iter()
            .filter(|s| s.time >= from)
            .map(|s| (1e6 * s.tip[0], 1e6 * s.tip[1]))
            .collect(),
    )
}

pub(super) fn regulation(root: &Root) -> Result<Figure> {
    let dir = root.join("regulation");
    let mut plots = Vec::new();
    let mut claims = Vec::new();
    let mut energy = Vec::new();
    for (name, title, text) in EXAMPLES {
        let reg = run_named(root, text, name, &dir.join(name), |_| vec![])?;
        let (amplitude, phase) = worst(&reg);
        energy.push((name.to_string(), reg.summary.energy.balance_max_rel_error));
        let robustness = name.ends_with("model_error");
        let mut series = vec![Series::wide(
            "reference",
            reg.samples
                .iter()
                .filter_map(|s| s.reference.map(|r| (1e6 * r[0], 1e6 * r[1])))
                .collect(),
        )];
        let ida_text = if robustness {
            String::new()
        } else {
            // the same scenario under plain IDA-PBC: the law changed, the regulator's keys out
            let ida = run_named(
                root,
                &phrod::scenario::overrides::without(text, &phrod::scenario::REGULATOR_KEYS)?,
                &format!("{name}_idapbc"),
                &dir.join(format!("{name}_idapbc")),
                |_| vec![Override::new("control.law", "idapbc")],
            )?;
            let (ia, ip) = worst(&ida);
            energy.push((
                format!("{name}_idapbc"),
                ida.summary.energy.balance_max_rel_error,
            ));
            series.push(last_path(&ida, "IDA-PBC"));
            format!("; IDA-PBC with the same gains: {ia:.1} %, {ip:.1} deg")
        };
        series.push(last_path(&reg, "output regulator"));
        let stem = dir.join(format!("{name}_paths"));
        plot::write(
            &Plot {
                title: format!("Output regulation: {title} (last periods)"),
                x_label: "tip x (um)".into(),
                y_label: "tip y (um)".into(),
                series,
                equal_axes: true,
                log: (false, false),
            },
            &stem,
        )?;
        plots.push(picture(
            format!("regulation/{name}_paths.png"),
            format!("Output regulation, {title}: the tip path over the last periods against the reference (equal axes, um)"),
        ));
        let limit = if robustness { 3.0 } else { 1.0 };
        claims.push(Claim {
            claim: format!("{title}: steady-state amplitude error below {limit} % and phase error below {limit} degree"),
            paper: "(follow-up work: Vargas et al., IFAC-PapersOnLine 59(8), 2025, reduced model only)".into(),
            ours: format!("regulator {amplitude:.3} %, {phase:.3} deg over the last periods{ida_text}"),
            agree: amplitude < limit && phase < limit,
            partly: false,
 synthetic: false,
            note: "internal model of one oscillator per reference frequency and axis, k = 3 N/m, on IDA-PBC with K~ = 2 N/m, b~ = 1 N s/m, at 10 kHz (docs/model.md, Output regulation)".into(),
        });
    }
    Ok(Figure {
        id: "regulation".into(),
        title: "Beyond the paper: output regulation of periodic references".into(),
        plots,
        claims,
        energy_balance_rel_error: energy,
    })
}

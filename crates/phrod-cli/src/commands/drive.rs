//! `phrod drive`: the voltages that give the tip a circle of a chosen radius at one frequency
//! (virtual electrodes, `phrod::electrodes`), printed as the `[voltage]` lines to use.

use anyhow::Result;
use phrod::scenario::Scenario;

/// Print the drive for a circle of `radius` (m) at `frequency` (Hz): x leads y by 90 degrees,
/// as in the spiral examples.
/// With `lissajous` = (fill, pixels): also the shortest closed Lissajous pair around the
/// frequency that reaches that fill factor.
pub fn run(
    scenario: &Scenario,
    frequency: f64,
    radius: f64,
    lissajous: Option<(f64, usize)>,
    json: bool,
) -> Result<()> {
    if !(radius.is_finite() && radius > 0.0) {
        anyhow::bail!("--radius must be a finite tip radius > 0 (m), got {radius}");
    }
    let pair = match lissajous {
        None => None,
        Some((fill, pixels)) => {
            if !(fill > 0.0 && fill <= 1.0 && (16..=2048).contains(&pixels)) {
                anyhow::bail!(
                    "--lissajous-fill must lie in (0, 1] and --pixels in 16..=2048, got {fill} and {pixels}"
                );
            }
            Some(
                phrod::imaging::lissajous_for_fill(frequency, pixels, fill).ok_or_else(|| {
                    anyhow::anyhow!("no Lissajous pair of at most 8 x {pixels} cycles per frame fills {fill} of {pixels} x {pixels} pixels")
                })?,
            )
        }
    };
    let d = phrod::electrodes::drive_for_tip(
        scenario,
        frequency,
        [radius; 2],
        [std::f64::consts::FRAC_PI_2, 0.0],
    )?;
    if json {
        let v = serde_json::json!({ "circle": d, "lissajous": pair });
        crate::ui::outln!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    crate::ui::outln!(
        "{}: a {:.3} um tip circle at {} Hz (linearized at rest; response taken at {:.4} Hz, the midpoint rule's image of the drive at dt = {} s)",
        scenario.name(),
        1e6 * radius,
        frequency,
        d.response_frequency_hz,
        scenario.dt()
    );
    for (axis, name) in ["x", "y"].iter().enumerate() {
        crate::ui::outln!(
            "{name} = {{ kind = \"sine\", amplitude = {:.6}, frequency_hz = {frequency}, phase_rad = {:.6} }}",
            d.amplitude_v[axis], d.phase_rad[axis]
        );
    }
    crate::ui::outln!(
        "(the same amplitudes and phases serve an am_sine spiral drive at the same frequency)"
    );
    if let Some(p) = pair {
        crate::ui::outln!(
            "Lissajous: x at {:.4} Hz and y at {:.4} Hz ({} and {} cycles) close after one frame of {:.6} s; the ideal figure visits {:.3} of the grid",
            p.x_hz, p.y_hz, p.cycles[0], p.cycles[1], p.frame_s, p.fill_factor
        );
    }
    Ok(())
}

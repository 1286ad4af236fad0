//! Beyond the paper: the image a resonant scan makes (docs/imaging.md), for the
//! endoscope-class scanner with a symmetric and with a 1 % elliptical fiber.

use super::{picture, run_named, Claim, Figure, Root};
use anyhow::Result;
use phrod::imaging::Gray;

const EXAMPLES: [(&str, &str, &str); 2] = [
    (
        "endoscope_spiral",
        "symmetric fiber",
        include_str!("../../../../../examples/scanning/endoscope_spiral.toml"),
    ),
    (
        "endoscope_whirl",
        "1 % elliptical fiber (whirl)",
        include_str!("../../../../../examples/scanning/endoscope_whirl.toml"),
    ),
];

/// The run's images side by side, each magnified `zoom` times, 8 white pixels apart.
fn montage(images: &[&Gray], zoom: usize) -> Gray {
    let gap = 8;
    let h = images.iter().map(|g| g.height).max().unwrap_or(0) * zoom;
    let w = images.iter().map(|g| g.width * zoom + gap).sum::<usize>() - gap;
    let mut m = Gray::new(w, h);
    m.pixels.iter_mut().for_each(|p| *p = 1.0);
    let mut x0 = 0;
    for g in images {
        for y in 0..g.height * zoom {
            for x in 0..g.width * zoom {
                m.pixels[y * w + x0 + x] = g.at(x / zoom, y / zoom);
            }
        }
        x0 += g.width * zoom + gap;
    }
    m
}

pub(super) fn imaging(root: &Root) -> Result<Figure> {
    let dir = root.join("imaging");
    let mut plots = Vec::new();
    let mut claims = Vec::new();
    let mut energy = Vec::new();
    for (name, title, text) in EXAMPLES {
        let run_dir = dir.join(name);
        let out = run_named(root, text, name, &run_dir, |_| vec![])?;
        energy.push((name.to_string(), out.summary.energy.balance_max_rel_error));
        let (Some(i), Some(img)) = (out.summary.imaging.as_ref(), out.images.as_ref()) else {
            anyhow::bail!("{name}: the run made no image");
        };
        let images = [&img.target, &img.ideal, &img.calibrated, &img.ideal_error];
        montage(&images, 2).write_png(&dir.join(format!("{name}_images.png")))?;
        plots.push(picture(
            format!("imaging/{name}_images.png"),
            format!("{title}, left to right: the target, the frame rebuilt on the commanded path, the frame rebuilt on the calibrated path, and the error of the first. The stripes at the centre of the calibrated frame are pixels the tip never visits after the first frame (the brake leaves a residual swing that each ramp starts from), filled from their nearest visited neighbours (docs/imaging.md)."),
        ));
        claims.push(Claim {
            claim: format!(
                "{title}: the frame rebuilt on the calibrated path is closer to the target than the one on the commanded path"
            ),
            paper: "(beyond the paper)".into(),
            ours: format!(
                "commanded path: {:.2} px RMS position error, PSNR {:.2} dB, SSIM {:.3}; calibrated: {:.3} px, {:.2} dB, {:.3}; fill factor {:.3} of a field covering {:.0} % of the grid",
                i.ideal.rms_position_error_px,
                i.ideal.psnr_db,
                i.ideal.ssim,
                i.calibrated.rms_position_error_px,
                i.calibrated.psnr_db,
                i.calibrated.ssim,
                i.fill_factor,
                100.0 * i.field_share
            ),
            agree: i.calibrated.psnr_db > i.ideal.psnr_db && i.calibrated.ssim > i.ideal.ssim,
            partly: false,
 synthetic: false,
            note: format!(
                "images left to right: target, rebuilt on the commanded path, rebuilt on the calibrated path, error of the first ({} x {} pixels, shown 2x); 250-turn spiral at the coupled first mode, {:.1} ms frames, three frames simulated (calibrated on the second, imaged on the third) in {:.2} s of wall time",
                i.pixels,
                i.pixels,
                1e3 * i.frame_s,
                out.summary.wall_seconds
            ),
        });
    }
    Ok(Figure {
        id: "imaging".into(),
        title: "Beyond the paper: the image of a resonant spiral scan".into(),
        plots,
        claims,
        energy_balance_rel_error: energy,
    })
}

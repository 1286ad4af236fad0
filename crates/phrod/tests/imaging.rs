//! The image a resonant scan makes (docs/imaging.md) on the endoscope-class examples: a
//! symmetric fiber's spiral fills a disk; a 1 % elliptical fiber's resonance splits by what its
//! modes say, its spiral whirls into an ellipse, and the calibrated reconstruction beats the one
//! on the commanded path.

use crate::common;

use phrod::integrate::midpoint_hz;
use phrod::plant::frequencies::frequencies_hz;
use phrod::run::{run, Recorder, RunOptions, RunStatus};

const SPIRAL: &str = include_str!("../../../examples/scanning/endoscope_spiral.toml");
const WHIRL: &str = include_str!("../../../examples/scanning/endoscope_whirl.toml");

fn imaged(text: &str) -> phrod::imaging::ImagingSummary {
    let s = common::with_overrides(text, &[("imaging.pixels", "96")]).unwrap();
    let mut rec = Recorder::default();
    let summary = run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
    assert_eq!(summary.status, RunStatus::Completed);
    assert!(summary.energy.balance_max_rel_error < 1e-11);
    summary.imaging.unwrap()
}

/// On the symmetric fiber the scanned field is the disk the spiral fills: its share of the
/// grid is pi r^2 / (2.1 r)^2 = 0.712 (the default field is 2.1 times the largest excursion),
/// within 3 %; on the elliptical one the whirl squeezes it well below. In both, the tip repeats
/// its path from frame to frame to a small fraction of a pixel, so the calibrated
/// reconstruction is close to the target, while the one on the commanded path is off by many
/// pixels (the resonance's build-up lags the envelope; the whirl adds an ellipse): calibrated
/// PSNR at least 5 dB higher and SSIM at least 0.2 higher.
#[test]
fn calibration_fixes_the_resonant_lag_and_the_whirl() {
    for (name, text) in [("symmetric", SPIRAL), ("elliptical", WHIRL)] {
        let i = imaged(text);
        println!(
            "{name}: field share {:.3}, fill {:.3}; ideal {:.2} px, {:.2} dB, SSIM {:.3}; calibrated {:.3} px, {:.2} dB, SSIM {:.3}",
            i.field_share,
            i.fill_factor,
            i.ideal.rms_position_error_px,
            i.ideal.psnr_db,
            i.ideal.ssim,
            i.calibrated.rms_position_error_px,
            i.calibrated.psnr_db,
            i.calibrated.ssim
        );
        let disk = std::f64::consts::PI / (2.1 * 2.1);
        if name == "symmetric" {
            assert!(
                (i.field_share / disk - 1.0).abs() < 0.03,
                "{}",
                i.field_share
            );
        } else {
            assert!(i.field_share < 0.75 * disk, "{}", i.field_share);
        }
        assert!(i.fill_factor > 0.8, "{}", i.fill_factor);
        assert!(i.calibrated.rms_position_error_px < 0.1);
        assert!(i.ideal.rms_position_error_px > 5.0);
        assert!(i.calibrated.psnr_db > i.ideal.psnr_db + 5.0);
        assert!(i.calibrated.ssim > i.ideal.ssim + 0.2);
    }
}

/// Frequency of a sampled signal from its upward zero crossings (linear interpolation).
fn crossing_hz(t: &[f64], y: &[f64]) -> f64 {
    let mut times = Vec::new();
    for k in 1..y.len() {
        if y[k - 1] < 0.0 && y[k] >= 0.0 {
            times.push(t[k - 1] + (t[k] - t[k - 1]) * (-y[k - 1]) / (y[k] - y[k - 1]));
        }
    }
    (times.len() - 1) as f64 / (times[times.len() - 1] - times[0])
}

/// Released from a tip force at 45 degrees, with no rod damping, the elliptical fiber's tip
/// rings at two frequencies, one per principal axis (x and y: the section's axes are the
/// electrodes'). Counted by zero crossings over 80 periods, each is the coupled mode's
/// frequency as the midpoint rule gives it at this step within 2e-4, and their split (41.5 Hz)
/// the modal split within 1 %.
#[test]
fn the_elliptical_fiber_splits_its_resonance_by_the_modal_split() {
    let free = common::without(WHIRL, &["voltage", "imaging", "output"]);
    let text = common::edit(
        &free,
        &[
            ("rod.damping.first_mode_damping_ratio", "0.0"),
            ("initial.tip_force_n", "[1e-5, 1e-5, 0.0]"),
            ("output.record_every", "1"),
            ("output.shape_snapshots", "0"),
        ],
    );
    let s = common::with_overrides(
        &text,
        &[("time.duration_s", "0.019"), ("time.dt_s", "4e-6")],
    )
    .unwrap();
    let mut rec = Recorder::default();
    run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
    let t: Vec<f64> = rec.samples.iter().map(|p| p.time).collect();
    let end = rec.samples.last().unwrap().tip;
    let rest = rec
        .samples
        .iter()
        .map(|p| p.tip)
        .fold([0.0; 3], |a, b| [a[0] + b[0], a[1] + b[1], 0.0]);
    let n = rec.samples.len() as f64;
    let mean = [rest[0] / n, rest[1] / n];
    let fx = crossing_hz(
        &t,
        &rec.samples
            .iter()
            .map(|p| p.tip[0] - mean[0])
            .collect::<Vec<_>>(),
    );
    let fy = crossing_hz(
        &t,
        &rec.samples
            .iter()
            .map(|p| p.tip[1] - mean[1])
            .collect::<Vec<_>>(),
    );
    let modes = frequencies_hz(&s.plant());
    let (lo, hi) = (midpoint_hz(modes[0], s.dt()), midpoint_hz(modes[1], s.dt()));
    let (soft, stiff) = (fx.min(fy), fx.max(fy));
    println!(
        "measured {fx:.3} (x) and {fy:.3} Hz (y), split {:.3} Hz; modes at this step {lo:.3} and {hi:.3} Hz, split {:.3} Hz (end {end:?})",
        stiff - soft,
        hi - lo
    );
    assert!((soft / lo - 1.0).abs() < 2e-4 && (stiff / hi - 1.0).abs() < 2e-4);
    assert!(((stiff - soft) / (hi - lo) - 1.0).abs() < 0.01);
}

/// The elliptical fiber driven by two equal sines 90 degrees apart at the mean resonance
/// whirls into an ellipse; driven with the voltages of `electrodes::drive_for_tip` for a
/// 20 um circle (each axis' gain and phase undone at the step's warped frequency) it draws the
/// circle: after 7 time constants, over the last two periods, the radius departs from 20 um by
/// less than 1 % (geometric nonlinearity and the remaining transient), against more than 10 %
/// uncorrected.
#[test]
fn virtual_electrodes_undo_the_whirl() {
    let fiber = WHIRL.split("[voltage]").next().unwrap();
    let base = common::with_overrides(fiber, &[]).unwrap();
    let f = 4204.254;
    let radius = 20e-6;
    let drive =
        phrod::electrodes::drive_for_tip(&base, f, [radius; 2], [std::f64::consts::FRAC_PI_2, 0.0])
            .unwrap();
    println!("{drive:?}");
    let ripple = |amplitude: [f64; 2], phase: [f64; 2]| {
        let text = format!(
            "{fiber}\n[voltage]\nx = {{ kind = \"sine\", amplitude = {}, frequency_hz = {f}, phase_rad = {} }}\ny = {{ kind = \"sine\", amplitude = {}, frequency_hz = {f}, phase_rad = {} }}\n[output]\nrecord_every = 1\nshape_snapshots = 0\n",
            amplitude[0], phase[0], amplitude[1], phase[1]
        );
        let s = common::with_overrides(&text, &[("time.duration_s", "0.07")]).unwrap();
        let mut rec = Recorder::default();
        run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
        let rest = rec.samples[0].tip;
        let r: Vec<f64> = rec
            .samples
            .iter()
            .filter(|p| p.time > 0.07 - 2.0 / f)
            .map(|p| (p.tip[0] - rest[0]).hypot(p.tip[1] - rest[1]))
            .collect();
        let (lo, hi) = r
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(a, b), v| (a.min(*v), b.max(*v)));
        (lo, hi)
    };
    let (lo, hi) = ripple(drive.amplitude_v, drive.phase_rad);
    let mean_v = 0.5 * (drive.amplitude_v[0] + drive.amplitude_v[1]);
    let (ulo, uhi) = ripple([mean_v; 2], [std::f64::consts::FRAC_PI_2, 0.0]);
    println!(
        "corrected: radius {:.3}..{:.3} um; uncorrected: {:.3}..{:.3} um",
        1e6 * lo,
        1e6 * hi,
        1e6 * ulo,
        1e6 * uhi
    );
    assert!(hi < 1.01 * radius && lo > 0.99 * radius, "{lo} {hi}");
    assert!(uhi - ulo > 0.1 * radius, "{ulo} {uhi}");
}

/// docs/imaging.md's measured scores of both examples (128 pixels, as they are written) are
/// what the examples give: the doc's text holds each number as the run prints it.
#[test]
fn the_documented_scores_are_the_examples() {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/imaging.md"
    ))
    .unwrap();
    let doc = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    for text in [SPIRAL, WHIRL] {
        let s = phrod::scenario::Scenario::from_toml_in(text, "example", std::path::Path::new("."))
            .unwrap();
        let mut rec = Recorder::default();
        let summary = run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
        if text == SPIRAL {
            // the centre the calibrated image cannot see: the tip's smallest distance from the
            // axis after the first frame
            let after_first = s.duration() / 3.0;
            let inner = rec
                .samples
                .iter()
                .filter(|p| p.time >= after_first)
                .map(|p| p.tip[0].hypot(p.tip[1]))
                .fold(f64::INFINITY, f64::min);
            let swing = format!("residual swing of {:.1} um", 1e6 * inner);
            assert!(doc.contains(&swing), "docs/imaging.md lacks: {swing}");
            let outer = rec
                .samples
                .iter()
                .map(|p| p.tip[0].hypot(p.tip[1]))
                .fold(0.0, f64::max);
            let excursion = format!("largest tip excursion {:.1} um", 1e6 * outer);
            assert!(
                doc.contains(&excursion),
                "docs/imaging.md lacks: {excursion}"
            );
        }
        let i = summary.imaging.unwrap();
        let (a, b) = (i.ideal, i.calibrated);
        let (a, b) = (
            (a.rms_position_error_px, a.psnr_db, a.ssim),
            (b.rms_position_error_px, b.psnr_db, b.ssim),
        );
        let scores = format!(
            "RMS position error {:.1} px, PSNR {:.1} dB, SSIM {:.2}; calibrated {:.3} px, {:.1} dB, {:.3}",
            a.0, a.1, a.2, b.0, b.1, b.2
        );
        assert!(doc.contains(&scores), "docs/imaging.md lacks: {scores}");
    }
}

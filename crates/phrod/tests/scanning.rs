//! Resonant scanning drives (docs/scenarios.md, `am_sine`): the spiral scan of a symmetric
//! fiber is circular, its radius follows the envelope, and the brake stops it.

use crate::common;

use phrod::run::{run, Recorder, RunOptions, RunStatus};

const SPIRAL: &str = include_str!("../../../examples/scanning/spiral_drive.toml");

/// On the symmetric fiber the two drives 90 degrees apart give a circle at every radius: over
/// each carrier period of the ramp the radius departs from its trend by less than 0.5 % (an
/// ellipse ripples at twice the carrier); the radius grows with the envelope, and the
/// anti-phase burst takes the radius down faster than the fiber's damping alone (brake gain 0).
#[test]
fn the_spiral_drive_scans_a_growing_circle_and_brakes() {
    let run = |brake: &str| {
        let s = common::with_overrides(
            SPIRAL,
            &[
                ("discretization.cells", "10"),
                ("time.duration_s", "0.72"),
                ("output.record_every", "1"),
                ("voltage.x.brake_gain", brake),
                ("voltage.y.brake_gain", brake),
            ],
        )
        .unwrap();
        let mut rec = Recorder::default();
        let summary = run(&s, &mut rec, &RunOptions::UNCHECKED).unwrap();
        assert_eq!(summary.status, RunStatus::Completed);
        assert!(summary.energy.balance_max_rel_error < 1e-11);
        rec
    };
    let free = run("0.0");
    let rec = run("1.0");
    let rest = rec.samples[0].tip;
    let period = 1.0 / 84.65;
    // the radius over one carrier period from `from`: its mean, and the largest departure from
    // its straight-line trend (an ellipse would ripple at twice the carrier, by half the
    // difference of its axes)
    let radius_of = |rec: &Recorder, from: f64| {
        let pts: Vec<(f64, f64)> = rec
            .samples
            .iter()
            .filter(|p| p.time >= from && p.time < from + period)
            .map(|p| (p.time, (p.tip[0] - rest[0]).hypot(p.tip[1] - rest[1])))
            .collect();
        let n = pts.len() as f64;
        let (mt, mr) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let slope = pts.iter().map(|p| (p.0 - mt) * (p.1 - mr)).sum::<f64>()
            / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
        let ripple = pts
            .iter()
            .map(|p| (p.1 - mr - slope * (p.0 - mt)).abs())
            .fold(0.0, f64::max);
        (mr, ripple)
    };
    let radius = |from: f64| radius_of(&rec, from);
    let mut radii = Vec::new();
    for k in 2..6 {
        let t = 0.1 * k as f64;
        let (r, ripple) = radius(t);
        println!(
            "t = {t:.1} s: radius {:.3} um, ripple {:.2e} of it",
            1e6 * r,
            ripple / r
        );
        assert!(ripple < 5e-3 * r, "t = {t}: ripple {ripple} of {r}");
        radii.push(r);
    }
    assert!(radii.windows(2).all(|w| w[1] > w[0]), "{radii:?}");
    // the anti-phase burst takes out the resonance much faster than its own damping
    let (braked, _) = radius(0.7 - period);
    let (coasting, _) = radius_of(&free, 0.7 - period);
    println!(
        "0.1 s after the ramp: {:.3} um braked, {:.3} um coasting",
        1e6 * braked,
        1e6 * coasting
    );
    assert!(braked < 0.6 * coasting);
}

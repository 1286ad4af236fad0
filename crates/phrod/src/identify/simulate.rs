//! The model's side of an identification: a scenario simulated at the measurement times, the
//! spread each residual is divided by, synthetic measurements, and the fit percentage.

use super::data::{DataSet, Measured, Quantity};
use super::experiment::IdentifyError;
use crate::run::{run, Recorder, RunOptions, RunStatus};
use crate::scenario::Scenario;
use crate::simulation::Sample;

/// Simulate `scenario` and return each measured quantity of `data` at the data's times.
pub fn simulate_outputs(
    scenario: &Scenario,
    data: &DataSet,
    name: &str,
) -> Result<Vec<Vec<f64>>, IdentifyError> {
    let mut s = scenario.clone();
    s.record_every = 1;
    s.shape_snapshots = 0;
    // the fit differences simulations: every step converges to rtol, so that the outputs
    // are smooth in the parameters (an error test relative to the step's truncation error
    // would let them jump by Newton's error where the iteration count changes)
    s.solver.newton_fraction = 0.0;
    let mut keep = Recorder::default();
    let summary =
        run(&s, &mut keep, &RunOptions::UNCHECKED).map_err(|e| IdentifyError::Simulation {
            experiment: name.into(),
            reason: e.to_string(),
        })?;
    if let RunStatus::Failed(reason) = summary.status {
        return Err(IdentifyError::Simulation {
            experiment: name.into(),
            reason: reason.to_string(),
        });
    }
    let samples = keep.samples;
    let rest = summary.rest_tip_position_m;
    let value = |smp: &Sample, q: Quantity| -> f64 {
        match q {
            Quantity::TipX => smp.tip[0] - rest[0],
            Quantity::TipY => smp.tip[1] - rest[1],
            Quantity::PiezoX => smp.piezo.map_or(0.0, |p| p[0]),
            Quantity::PiezoY => smp.piezo.map_or(0.0, |p| p[1]),
        }
    };
    let times: Vec<f64> = samples.iter().map(|s| s.time).collect();
    Ok(data
        .signals
        .iter()
        .map(|sig| {
            data.time
                .iter()
                .map(|&t| {
                    let i = times.partition_point(|&x| x <= t).clamp(1, times.len() - 1);
                    let (t0, t1) = (times[i - 1], times[i]);
                    let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                    (1.0 - w) * value(&samples[i - 1], sig.quantity)
                        + w * value(&samples[i], sig.quantity)
                })
                .collect()
        })
        .collect())
}

/// The standard deviation of `values` about their mean (the scale of a signal's residuals).
pub fn spread(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let n = values.len() as f64;
    // (mean of v / n, then deviations divided by the largest: no overflow for |v| up to
    // f64::MAX, whose squares are not finite)
    let mean = values.iter().map(|v| v / n).sum::<f64>();
    let largest = values.iter().fold(0.0f64, |m, v| m.max((v - mean).abs()));
    if largest == 0.0 || !largest.is_finite() {
        return largest;
    }
    largest
        * (values
            .iter()
            .map(|v| ((v - mean) / largest).powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
}

/// Synthetic measurements: simulate `scenario`, sample `quantities` at every time step and add
/// Gaussian noise of `noise` times each signal's spread (seeded).
pub fn synthesize(
    scenario: &Scenario,
    quantities: &[Quantity],
    noise: f64,
    seed: u64,
) -> Result<DataSet, IdentifyError> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(IdentifyError::Setting {
            field: "noise",
            reason: format!(
                "must be a finite number >= 0 (relative to each signal's spread), got {noise}"
            ),
        });
    }
    if let Some(q) = quantities
        .iter()
        .find(|q| matches!(q, Quantity::PiezoX | Quantity::PiezoY) && scenario.drive.is_none())
    {
        return Err(IdentifyError::Data {
            experiment: scenario.name.clone(),
            reason: format!("`{}` needs a [piezo] table in the scenario", q.name()),
        });
    }
    if quantities.is_empty() {
        return Err(IdentifyError::Setting {
            field: "signals",
            reason: "must name at least one of tip_x, tip_y, piezo_x, piezo_y".into(),
        });
    }
    let time: Vec<f64> = (0..=scenario.steps())
        .map(|i| i as f64 * scenario.dt)
        .collect();
    let template = DataSet {
        time: time.clone(),
        signals: quantities
            .iter()
            .map(|q| Measured {
                quantity: *q,
                values: vec![],
            })
            .collect(),
    };
    let clean = simulate_outputs(scenario, &template, &scenario.name)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let signals = quantities
        .iter()
        .zip(clean)
        .map(|(q, v)| {
            let std = (noise * spread(&v)).max(0.0);
            let values = match Normal::new(0.0, std) {
                Ok(n) if std > 0.0 => v.iter().map(|x| x + n.sample(&mut rng)).collect(),
                _ => v,
            };
            Measured {
                quantity: *q,
                values,
            }
        })
        .collect();
    Ok(DataSet { time, signals })
}

/// Fit percentage of `model` to `measured`.
pub fn fit_percent(measured: &[f64], model: &[f64]) -> f64 {
    crate::rod::reference::fit_percent(model, measured)
}

//! Running a scenario: the preload, the time loop with its energy ledger, and the samples
//! handed to an [`Observer`] (which writes them out as they come, so a failed step loses
//! nothing already computed).

use super::{Preload, Scenario};
use crate::control::{step_metrics, tracking_metrics, AxisMetrics};
use crate::rod::reconstruct::tip_position;
use crate::rod::{solve_statics, BasePose, RodGrid, Shape, StaticError, StaticLoads};
use crate::simulation::{Simulation, SimulationError};
use serde::Serialize;
use std::ops::ControlFlow;
use std::time::Instant;

/// One trajectory sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub time: f64,
    /// Tip position, m.
    pub tip: [f64; 3],
    /// Stored energy H, J.
    pub stored: f64,
    /// Dissipated energy so far, J.
    pub dissipated: f64,
    /// Energy supplied so far (all ports), J.
    pub supplied: f64,
    /// H(t) - H(0) + D(t) - S(t), J.
    pub balance_error: f64,
    /// Newton iterations of the last step.
    pub newton_iterations: usize,
    /// Piezo position and velocity (x, y, vx, vy), m and m/s, when the clamp is driven.
    pub piezo: Option<[f64; 4]>,
    /// Applied voltages over the last step (x, y), V, when the clamp is driven.
    pub voltage: Option<[f64; 2]>,
    /// Tip reference at the sample's time (x, y), m, in a controlled run.
    pub reference: Option<[f64; 2]>,
    /// Closed-loop energy H_cl of paper eq. 42, J, in a controlled run.
    pub closed_loop_energy: Option<f64>,
}

impl Sample {
    /// The columns of `trajectory.csv` (units in the names) for a run with or without the
    /// piezo drive and the controller: the names of [`Sample::row`]'s values.
    pub fn columns(driven: bool, controlled: bool) -> Vec<&'static str> {
        let mut c = vec![
            "time_s",
            "tip_x_m",
            "tip_y_m",
            "tip_z_m",
            "tip_dx_m",
            "tip_dy_m",
            "tip_dz_m",
            "energy_stored_j",
            "energy_dissipated_j",
            "energy_supplied_j",
            "energy_balance_error_j",
            "newton_iterations",
        ];
        if driven {
            c.extend([
                "piezo_x_m",
                "piezo_y_m",
                "piezo_vx_m_s",
                "piezo_vy_m_s",
                "voltage_x_v",
                "voltage_y_v",
            ]);
        }
        if controlled {
            c.extend(["reference_x_m", "reference_y_m", "closed_loop_energy_j"]);
        }
        c
    }

    /// The values of this sample in the order of [`Sample::columns`]; tip displacements are
    /// measured from `rest_tip`.
    pub fn row(&self, rest_tip: [f64; 3]) -> Vec<f64> {
        let mut row = vec![self.time];
        row.extend(self.tip);
        row.extend((0..3).map(|c| self.tip[c] - rest_tip[c]));
        row.extend([
            self.stored,
            self.dissipated,
            self.supplied,
            self.balance_error,
            self.newton_iterations as f64,
        ]);
        if let (Some(p), Some(v)) = (self.piezo, self.voltage) {
            row.extend(p);
            row.extend(v);
        }
        if let (Some(r), Some(h)) = (self.reference, self.closed_loop_energy) {
            row.extend(r);
            row.push(h);
        }
        row
    }
}

/// Receives the results of a run as they are computed.
pub trait Observer {
    /// A trajectory sample. Return `Break` to stop the run.
    fn on_sample(&mut self, sample: &Sample) -> ControlFlow<()>;
    /// A centerline snapshot.
    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()>;
    /// Progress: steps done of total, at simulated time `time` (s).
    fn on_progress(&mut self, _done: usize, _total: usize, _time: f64) {}
    /// Asked before every step: `false` ends the run with status `interrupted` (a user's stop
    /// request, such as Ctrl-C).
    fn keep_going(&self) -> bool {
        true
    }
    /// The pictures of the imaged frame (`[imaging]`), at the end of the run.
    fn on_images(&mut self, _images: &crate::imaging::FrameImages) {}
}

/// An observer that keeps every sample in memory (snapshots are dropped).
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// The samples, in time order.
    pub samples: Vec<Sample>,
}

impl Observer for Recorder {
    fn on_sample(&mut self, sample: &Sample) -> ControlFlow<()> {
        self.samples.push(sample.clone());
        ControlFlow::Continue(())
    }
    fn on_shape(&mut self, _time: f64, _shape: &Shape) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// How a run ended. In JSON: `"completed"`, `"stopped"`, `"interrupted"` or
/// `{"failed": "why"}`.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// All steps done.
    Completed,
    /// The observer stopped the run.
    Stopped,
    /// A stop was requested (Ctrl-C, SIGTERM) and the run ended at a step boundary.
    Interrupted,
    /// A step failed; the error says where and why (the samples before it were handed on).
    Failed(SimulationError),
}

impl Serialize for RunStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            RunStatus::Completed => s.serialize_str("completed"),
            RunStatus::Stopped => s.serialize_str("stopped"),
            RunStatus::Interrupted => s.serialize_str("interrupted"),
            RunStatus::Failed(e) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("failed", &e.to_string())?;
                m.end()
            }
        }
    }
}

/// Energy totals of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergySummary {
    /// H(0), J.
    pub initial: f64,
    /// H at the end, J.
    pub r#final: f64,
    /// Total dissipated, J.
    pub dissipated: f64,
    /// Total supplied through all ports, J.
    pub supplied: f64,
    /// Supplied per port, J.
    pub supplied_by_port: Vec<(String, f64)>,
    /// Largest |H(t) - H(0) + D(t) - S(t)|, J.
    pub balance_max_abs_error: f64,
    /// The same relative to `balance_reference_j`.
    pub balance_max_rel_error: f64,
    /// The energy the relative error is measured against: the largest of |H|, D and the
    /// summed |S| over the run, J.
    pub balance_reference_j: f64,
    /// Largest |step balance residual|, J.
    pub step_residual_max_abs: f64,
}

/// Tip results of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TipSummary {
    /// Tip position at the start, m.
    pub initial_position_m: [f64; 3],
    /// Tip position at the end, m.
    pub final_position_m: [f64; 3],
    /// Largest distance of the tip from its undeformed position over the samples, m.
    pub max_displacement_m: f64,
}

/// The machine-readable summary of a run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub name: String,
    /// How the run ended.
    pub status: RunStatus,
    /// The model simulated (`full`, or `reduced` with its modes per plane).
    pub model: crate::scenario::ModelKind,
    /// Cells.
    pub cells: usize,
    /// Time step, s.
    pub dt_s: f64,
    /// How the step was chosen when `time.dt_s = "auto"`: the limiting mode or drive and
    /// its predicted frequency bias.
    pub dt_auto: Option<crate::analysis::AutoStep>,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub simulated_seconds: f64,
    /// Wall-clock time of the time loop, s.
    pub wall_seconds: f64,
    /// Wall-clock time of the preload (statics), s.
    pub preload_wall_seconds: f64,
    /// Total Newton iterations (linear solves).
    pub newton_iterations: u64,
    /// Residual evaluations (the predictor's, one per iteration, one per energy scaling).
    pub residual_evaluations: u64,
    /// Newton iterations (linear solves) per step.
    pub solves_per_step: f64,
    /// Residual evaluations per step.
    pub residual_evaluations_per_step: f64,
    /// Jacobian evaluations and factorizations.
    pub factorizations: u64,
    /// Of these, the factorizations by the pivoted banded LU (the block-tridiagonal LU
    /// declined).
    pub banded_factorizations: u64,
    /// Steps accepted by the estimated Newton error (`[solver] newton_fraction`) rather than
    /// the residual tolerance.
    pub newton_estimate_accepts: u64,
    /// Steps scaled onto the energy balance (the new state, or the midpoint).
    pub energy_corrections: u64,
    /// Microseconds of wall time per step.
    pub microseconds_per_step: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Tip force of the preload, global frame, N.
    pub preload_tip_force_n: [f64; 3],
    /// Energy ledger.
    pub energy: EnergySummary,
    /// Tip.
    pub tip: TipSummary,
    /// Tip position of the undeformed rod, m.
    pub rest_tip_position_m: [f64; 3],
    /// Controller metrics, in a controlled run.
    pub control: Option<ControlSummary>,
    /// For each voltage axis driven by a sine (open loop): the loop of tube position against
    /// applied voltage over the last full period of its lowest frequency.
    pub piezo_loops: Vec<crate::actuator::hysteresis_loop::PiezoLoop>,
    /// The time-step check ([`crate::analysis::step_accuracy`]), when the caller made it.
    pub step_accuracy: Option<crate::analysis::StepAccuracy>,
    /// The image of the scan (`[imaging]`), once its frames were run.
    pub imaging: Option<crate::imaging::ImagingSummary>,
    /// What makes the result unreliable, one sentence each.
    pub warnings: Vec<String>,
}

/// The initial state of a scenario and the global tip force that holds it.
pub fn preload_state(
    scenario: &Scenario,
    grid: &RodGrid,
) -> Result<(Vec<f64>, StaticLoads), StaticError> {
    let base = BasePose::default();
    match &scenario.initial {
        Preload::Rest => Ok((grid.rest_state(), StaticLoads::default())),
        Preload::Loads(loads) => Ok((
            solve_statics(grid, loads, &base, &scenario.statics)?.state,
            *loads,
        )),
        Preload::TipDisplacement(target) => {
            // fixed point on the linear cantilever stiffness per axis (3 EI / L^3 when
            // uniform): a displacement along x bends about y
            let rod = &scenario.rod;
            let k = [1.0 / rod.tip_compliance(1), 1.0 / rod.tip_compliance(0)];
            let rest = tip_position(grid, &grid.rest_state(), &base);
            let mut loads = StaticLoads {
                tip_force: [k[0] * target[0], k[1] * target[1], 0.0],
                ..Default::default()
            };
            let scale = (target[0].powi(2) + target[1].powi(2)).sqrt();
            let mut last = 0.0;
            for _ in 0..30 {
                let eq = solve_statics(grid, &loads, &base, &scenario.statics)?;
                let tip = tip_position(grid, &eq.state, &base);
                let err = [target[0] - (tip.x - rest.x), target[1] - (tip.y - rest.y)];
                last = (err[0].powi(2) + err[1].powi(2)).sqrt();
                if last <= 1e-10 * scale || scale == 0.0 {
                    return Ok((eq.state, loads));
                }
                loads.tip_force[0] += k[0] * err[0];
                loads.tip_force[1] += k[1] * err[1];
            }
            Err(StaticError::NoConvergence {
                fraction: 1.0,
                iterations: 30,
                residual: last / scale,
            })
        }
    }
}

/// Simulate `scenario`, handing samples and snapshots to `observer`. A scenario that cannot
/// start (invalid, preload failed, control rate not a multiple of the step) is an error; a
/// run that starts always returns a summary, whose `status` says whether it completed, and the
/// samples up to a failed step have been handed to the observer.
pub fn run_scenario(
    scenario: &Scenario,
    observer: &mut dyn Observer,
) -> Result<RunSummary, SimulationError> {
    let mut sim = Simulation::new(scenario)?;
    let rest_tip = sim.rest_tip_position();
    let steps = scenario.steps();
    let mut snapshots = Snapshots::new(scenario.shape_snapshots, steps);
    let mut history: Vec<ControlSample> = Vec::new();
    let mut tip_track = TipTrack::new(rest_tip);
    let mut offer = |sim: &Simulation, observer: &mut dyn Observer, record: bool| {
        let mut flow = ControlFlow::Continue(());
        if record {
            let s = sim.sample();
            tip_track.add(s.tip);
            if let Some(r) = s.reference {
                let v = s.voltage.unwrap_or([0.0; 2]);
                history.push((s.time, [s.tip[0], s.tip[1]], r, v));
            }
            flow = observer.on_sample(&s);
        }
        let step = sim.steps() as usize;
        if flow.is_continue() && snapshots.take(step) {
            flow = observer.on_shape(sim.time(), &sim.shape());
        }
        flow
    };
    // open-loop sine drives: the tube's loop over the last period, at every step
    let mut loops: Vec<crate::actuator::hysteresis_loop::LoopRecorder> = match &scenario.drive {
        Some(d) if scenario.control.is_none() => (0..2)
            .filter_map(|a| {
                let f = d.voltage[a]
                    .periodic_frequencies_hz()
                    .into_iter()
                    .fold(f64::INFINITY, f64::min);
                (f.is_finite() && f > 0.0)
                    .then(|| crate::actuator::hysteresis_loop::LoopRecorder::new(a, f))
            })
            .collect(),
        _ => Vec::new(),
    };
    // [imaging]: the calibration and imaged frames, at every step
    let mut acquisition = scenario.imaging.as_ref().and_then(|i| {
        i.windows(scenario.duration, scenario.dt)
            .ok()
            .map(|w| crate::imaging::Acquisition::new(w, scenario.dt))
    });
    let mut acquire = |sim: &Simulation| {
        if let Some(acq) = acquisition.as_mut().filter(|a| a.wants(sim.time())) {
            let t = sim.time();
            let command = match (&scenario.control, &scenario.drive) {
                (Some(c), _) => c.reference.at(t),
                (None, Some(d)) => d.applied(t),
                (None, None) => [0.0; 2],
            };
            let tip = sim.tip_displacement();
            acq.add(t, [tip[0], tip[1]], command);
        }
    };
    acquire(&sim);
    let loop_start = Instant::now();
    let mut commands = CommandHistory::default();
    let mut status = RunStatus::Completed;
    if offer(&sim, observer, true).is_break() {
        status = RunStatus::Stopped;
    }
    while status == RunStatus::Completed && (sim.steps() as usize) < steps {
        if !observer.keep_going() {
            status = RunStatus::Interrupted;
            break;
        }
        if let Err(e) = sim.step() {
            status = RunStatus::Failed(match commands.instability() {
                Some(diagnosis) => SimulationError::Unstable {
                    diagnosis,
                    cause: Box::new(e),
                },
                None => e,
            });
            break;
        }
        if let Some(r) = sim.control_record() {
            commands.add(sim.time(), r.commanded);
        }
        // (loops are recorded only for open-loop sine drives: no work in other runs)
        if let (Some(d), false) = (&scenario.drive, loops.is_empty()) {
            if let Some(p) = sim.piezo() {
                let t = sim.time();
                let volts = d.applied(t);
                for l in &mut loops {
                    l.add(t, volts, [p[0], p[1]]);
                }
            }
        }
        acquire(&sim);
        let done = sim.steps() as usize;
        let record = done.is_multiple_of(scenario.record_every) || done == steps;
        let flow = offer(&sim, observer, record);
        if done.is_multiple_of(256) || done == steps {
            observer.on_progress(done, steps, sim.time());
        }
        if flow.is_break() {
            status = RunStatus::Stopped;
        }
    }
    let wall = loop_start.elapsed().as_secs_f64();
    let control = scenario.control.as_ref().map(|c| {
        let saturation = scenario
            .drive
            .as_ref()
            .map_or(f64::INFINITY, |d| d.saturation_v);
        let series = [0, 1].map(|a| AxisSeries::new(&history, a));
        ControlSummary {
            law: c.controller,
            internal_model: c.internal_model.clone(),
            estimator: c.estimator,
            rate_hz: c.rate_hz,
            axes: [0, 1].map(|a| axis_metrics(&series[a], &history, a, saturation)),
            periodic: [0, 1].map(|a| {
                let freqs = match &c.reference {
                    crate::control::Reference::Axes(axes) => axes[a].periodic_frequencies_hz(),
                    _ => Vec::new(),
                };
                if freqs.is_empty() {
                    return None;
                }
                let AxisSeries { t, y, r } = &series[a];
                crate::control::periodic_tracking(t, y, r, &freqs)
            }),
            diverging: commands.instability(),
        }
    });
    let mut warnings = Vec::new();
    let imaging = match (&scenario.imaging, &acquisition) {
        (Some(settings), Some(acq)) if acq.complete() && status == RunStatus::Completed => {
            let (summary, images) = settings.image(acq);
            observer.on_images(&images);
            Some(summary)
        }
        (Some(_), _) => {
            warnings.push("the run ended before its imaged frame: no image was made".to_string());
            None
        }
        _ => None,
    };
    let stats = sim.solver_stats();
    let done = sim.steps();
    let simulated = sim.time();
    let ledger = sim.ledger();
    Ok(RunSummary {
        name: scenario.name.clone(),
        status,
        model: scenario.model,
        cells: scenario.cells,
        dt_s: scenario.dt,
        dt_auto: scenario.dt_auto.clone(),
        steps: stats.steps,
        simulated_seconds: simulated,
        wall_seconds: wall,
        preload_wall_seconds: sim.preload_wall_seconds(),
        newton_iterations: stats.newton_iterations,
        residual_evaluations: stats.residual_evaluations,
        solves_per_step: stats.newton_iterations as f64 / stats.steps.max(1) as f64,
        residual_evaluations_per_step: stats.residual_evaluations as f64
            / stats.steps.max(1) as f64,
        factorizations: stats.factorizations,
        banded_factorizations: stats.banded_factorizations,
        newton_estimate_accepts: stats.estimate_accepts,
        energy_corrections: stats.energy_corrections,
        microseconds_per_step: if done > 0 {
            1e6 * wall / done as f64
        } else {
            0.0
        },
        real_time_factor: if wall > 0.0 { simulated / wall } else { 0.0 },
        preload_tip_force_n: sim.preload_tip_force(),
        energy: EnergySummary {
            initial: ledger.initial,
            r#final: ledger.stored,
            dissipated: ledger.dissipated,
            supplied: ledger.total_supplied(),
            supplied_by_port: ledger
                .ports
                .iter()
                .cloned()
                .zip(ledger.supplied.iter().copied())
                .collect(),
            balance_max_abs_error: ledger.max_balance_error,
            balance_max_rel_error: ledger.max_relative_balance_error(),
            balance_reference_j: ledger.scale,
            step_residual_max_abs: ledger.max_step_residual,
        },
        tip: TipSummary {
            initial_position_m: tip_track.first.unwrap_or(rest_tip),
            final_position_m: tip_track.last.unwrap_or(rest_tip),
            max_displacement_m: tip_track.max_displacement,
        },
        rest_tip_position_m: rest_tip,
        control,
        piezo_loops: loops.iter().filter_map(|l| l.measure()).collect(),
        step_accuracy: None,
        imaging,
        warnings,
    })
}

/// The controller's recent commands, to tell a diverging loop from another failure.
#[derive(Default)]
struct CommandHistory {
    /// (time, commanded voltage x, y) at each new control sample, the last `KEEP`.
    samples: std::collections::VecDeque<(f64, [f64; 2])>,
}

impl CommandHistory {
    const KEEP: usize = 4000;

    fn add(&mut self, t: f64, v: [f64; 2]) {
        if self.samples.back().is_some_and(|(_, last)| *last == v) {
            return; // the same sample, held
        }
        if self.samples.len() == Self::KEEP {
            self.samples.pop_front();
        }
        self.samples.push_back((t, v));
    }

    /// A sentence on the loop's divergence, if the commanded voltage grew exponentially over
    /// the last samples: four windows whose peaks grow, by 10x in all.
    fn instability(&self) -> Option<String> {
        let n = self.samples.len();
        if n < 16 {
            return None;
        }
        let axis = (0..2)
            .max_by(|&a, &b| {
                let peak = |k: usize| {
                    self.samples
                        .iter()
                        .map(|s| s.1[k].abs())
                        .fold(0.0, f64::max)
                };
                peak(a).total_cmp(&peak(b))
            })
            .unwrap_or(0);
        let tail: Vec<(f64, f64)> = self
            .samples
            .iter()
            .skip(n / 2)
            .map(|(t, v)| (*t, v[axis]))
            .collect();
        let w = tail.len() / 4;
        let peaks: Vec<f64> = tail
            .chunks(w)
            .take(4)
            .map(|c| c.iter().map(|s| s.1.abs()).fold(0.0, f64::max))
            .collect();
        let growing = peaks.windows(2).all(|p| p[1] > p[0]);
        let ratio = peaks[peaks.len() - 1] / peaks[0].max(f64::MIN_POSITIVE);
        if !growing || ratio < 10.0 {
            return None;
        }
        let span = tail[tail.len() - 1].0 - tail[0].0;
        let rate = ratio.ln() / (span * (peaks.len() - 1) as f64 / peaks.len() as f64);
        let mean = tail.iter().map(|s| s.1).sum::<f64>() / tail.len() as f64;
        let crossings = tail
            .windows(2)
            .filter(|p| (p[0].1 - mean).signum() != (p[1].1 - mean).signum())
            .count();
        let frequency = crossings as f64 / (2.0 * span);
        let peak = peaks[peaks.len() - 1];
        Some(format!(
            "the closed loop went unstable: the commanded voltage {} grew {ratio:.0}x in the last {span:.3e} s (growth rate {rate:.3e} 1/s, oscillating at about {frequency:.0} Hz) to a peak of {peak:.3e} V; lower control.k_tilde, check control.k_tilde_unit or use the matched law",
            ["x", "y"][axis]
        ))
    }
}

/// The steps at which the `count` centerline snapshots of a run of `steps` steps fall (evenly
/// spread, first and last included), found in O(1) per step.
struct Snapshots {
    count: usize,
    steps: usize,
    next: usize,
}

impl Snapshots {
    fn new(count: usize, steps: usize) -> Self {
        Self {
            count,
            steps,
            next: 0,
        }
    }
    /// The step of snapshot k.
    fn at(&self, k: usize) -> usize {
        match self.count {
            1 => 0,
            s => (k * self.steps + (s - 1) / 2) / (s - 1),
        }
    }
    /// Whether `step` gets a snapshot (steps are asked in increasing order).
    fn take(&mut self, step: usize) -> bool {
        let mut hit = false;
        while self.next < self.count && self.at(self.next) <= step {
            hit |= self.at(self.next) == step;
            self.next += 1;
        }
        hit
    }
}

/// The tip's first and last recorded position and its largest displacement from rest.
struct TipTrack {
    rest: [f64; 3],
    first: Option<[f64; 3]>,
    last: Option<[f64; 3]>,
    max_displacement: f64,
}

impl TipTrack {
    fn new(rest: [f64; 3]) -> Self {
        Self {
            rest,
            first: None,
            last: None,
            max_displacement: 0.0,
        }
    }
    fn add(&mut self, tip: [f64; 3]) {
        self.first.get_or_insert(tip);
        self.last = Some(tip);
        let d = (0..3)
            .map(|c| (tip[c] - self.rest[c]).powi(2))
            .sum::<f64>()
            .sqrt();
        self.max_displacement = self.max_displacement.max(d);
    }
}

/// A recorded control sample: time, tip (x, y), reference (x, y), applied volts (x, y).
type ControlSample = (f64, [f64; 2], [f64; 2], [f64; 2]);

/// One axis of the recorded control samples: times, tip positions and references.
struct AxisSeries {
    t: Vec<f64>,
    y: Vec<f64>,
    r: Vec<f64>,
}

impl AxisSeries {
    fn new(history: &[ControlSample], a: usize) -> Self {
        AxisSeries {
            t: history.iter().map(|h| h.0).collect(),
            y: history.iter().map(|h| h.1[a]).collect(),
            r: history.iter().map(|h| h.2[a]).collect(),
        }
    }
}

/// Step and tracking metrics of one axis.
fn axis_metrics(
    series: &AxisSeries,
    history: &[ControlSample],
    a: usize,
    saturation: f64,
) -> AxisMetrics {
    let AxisSeries { t, y, r } = series;
    let (rms, max) = tracking_metrics(y, r);
    // the last jump of the reference, if it is piecewise constant there
    let last_change = (1..r.len()).rev().find(|&i| r[i] != r[i - 1]);
    let constant_after = last_change.is_some_and(|i| r[i..].iter().all(|v| *v == r[i]));
    let (rise, settling, overshoot) = match last_change {
        Some(i) if constant_after => step_metrics(t, y, t[i - 1], y[i - 1], r[i]),
        None if !r.is_empty() && r[0] != 0.0 => step_metrics(t, y, 0.0, y[0], r[0]),
        _ => (None, None, 0.0),
    };
    let tail = (y.len() / 20).max(1);
    let sse = if y.is_empty() {
        0.0
    } else {
        (0..tail)
            .map(|k| r[r.len() - 1 - k] - y[y.len() - 1 - k])
            .sum::<f64>()
            / tail as f64
    };
    let peak = history.iter().map(|h| h.3[a].abs()).fold(0.0, f64::max);
    AxisMetrics {
        rise_time_s: rise,
        settling_time_s: settling,
        overshoot_percent: overshoot,
        steady_state_error_m: sse,
        rms_error_m: rms,
        max_error_m: max,
        peak_voltage_v: peak,
        saturated: peak >= saturation * (1.0 - 1e-12),
    }
}

/// The controller's results (`summary.json` field `control`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlSummary {
    /// Law and gains (SI).
    pub law: crate::control::ControllerKind,
    /// The output regulator's internal model (frequencies per axis, stiffness), if the law
    /// has one (`output_regulation`).
    pub internal_model: Option<crate::control::InternalModel>,
    /// Velocity estimator.
    pub estimator: crate::control::EstimatorKind,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Metrics per axis (x, y).
    pub axes: [AxisMetrics; 2],
    /// For a periodic reference (sines on x or y): per axis, the steady-state tracking over
    /// the last whole periods of its lowest frequency.
    pub periodic: [Option<crate::control::PeriodicTracking>; 2],
    /// If the commanded voltage grew exponentially over the run's last samples: the
    /// diagnosis (growth rate, frequency). The loop is then unstable even if the run
    /// completed, and the metrics above describe a transient, not a settled response.
    pub diverging: Option<String>,
}

impl ControlSummary {
    /// The largest |amplitude error| (%) and |phase error| (degrees) of the periodic tracking
    /// over both axes and every reference frequency (zeros without a periodic reference).
    pub fn worst_periodic_errors(&self) -> (f64, f64) {
        self.periodic
            .iter()
            .flatten()
            .flat_map(|p| &p.frequencies)
            .fold((0.0f64, 0.0f64), |(a, p), f| {
                (
                    a.max(f.amplitude_error_percent.abs()),
                    p.max(f.phase_error_deg.abs()),
                )
            })
    }
}

//! The time loop over a [`Simulation`]: samples and snapshots handed to an [`Observer`] as they
//! come (so a failed step loses nothing already computed), the tube's loops, the imaged frame,
//! and the summary of what was computed.

use super::control::{CommandHistory, ControlHistory, ControlSample};
use super::{EnergySummary, Observer, RunStatus, RunSummary, TipSummary};
use crate::actuator::hysteresis_loop::LoopRecorder;
use crate::imaging::Acquisition;
use crate::scenario::Scenario;
use crate::simulation::{Simulation, SimulationError};
use std::ops::ControlFlow;
use std::time::Instant;

/// Simulate `scenario`, handing samples and snapshots to `observer`. A scenario that cannot
/// start (invalid, preload failed, control rate not a multiple of the step) is an error; a
/// run that starts always returns a summary, whose `status` says whether it completed, and the
/// samples up to a failed step have been handed to the observer. The summary holds the run's
/// own warnings only: [`super::run`] adds the rest.
pub(super) fn time_loop(
    scenario: &Scenario,
    observer: &mut dyn Observer,
) -> Result<RunSummary, SimulationError> {
    let mut sim = Simulation::new(scenario)?;
    let steps = scenario.steps();
    let mut records = Records::new(scenario, sim.rest_tip_position());
    records.acquire(scenario, &sim);
    records.control_sample(scenario, &sim);
    let loop_start = Instant::now();
    let mut status = RunStatus::Completed;
    if records.offer(&sim, observer, true).is_break() {
        status = RunStatus::Stopped;
    }
    while status == RunStatus::Completed && (sim.steps() as usize) < steps {
        if !observer.keep_going() {
            status = RunStatus::Interrupted;
            break;
        }
        if let Err(e) = sim.step() {
            status = RunStatus::Failed(match records.commands.instability() {
                Some(diagnosis) => SimulationError::Unstable {
                    diagnosis,
                    cause: Box::new(e),
                },
                None => e,
            });
            break;
        }
        records.after_step(scenario, &sim);
        let done = sim.steps() as usize;
        let record = done.is_multiple_of(scenario.record_every) || done == steps;
        let flow = records.offer(&sim, observer, record);
        if done.is_multiple_of(256) || done == steps {
            observer.on_progress(done, steps, sim.time());
        }
        if flow.is_break() {
            status = RunStatus::Stopped;
        }
    }
    let wall = loop_start.elapsed().as_secs_f64();
    Ok(records.summary(scenario, &sim, status, wall, observer))
}

/// What a run records beside the observer's samples: the tip's track, the control samples and
/// commands, the tube's loops under an open-loop sine drive, the imaged frame, and which steps
/// get a centerline snapshot.
struct Records {
    rest_tip: [f64; 3],
    /// Steps per control period (with `[control]`): a control sample is kept at each.
    control_every: Option<usize>,
    tip: TipTrack,
    control: ControlHistory,
    commands: CommandHistory,
    loops: Vec<LoopRecorder>,
    acquisition: Option<Acquisition>,
    snapshots: Snapshots,
}

impl Records {
    fn new(scenario: &Scenario, rest_tip: [f64; 3]) -> Self {
        // open-loop sine drives: the tube's loop over the last period, at every step
        let loops = match &scenario.drive {
            Some(d) if scenario.control.is_none() => (0..2)
                .filter_map(|a| {
                    let f = d.voltage[a]
                        .periodic_frequencies_hz()
                        .into_iter()
                        .fold(f64::INFINITY, f64::min);
                    (f.is_finite() && f > 0.0).then(|| LoopRecorder::new(a, f))
                })
                .collect(),
            _ => Vec::new(),
        };
        // [imaging]: the calibration and imaged frames, at every step
        let acquisition = scenario.imaging.as_ref().and_then(|i| {
            i.windows(scenario.duration, scenario.dt)
                .ok()
                .map(|w| Acquisition::new(w, scenario.dt))
        });
        let control_every = scenario
            .control
            .as_ref()
            .map(|c| ((1.0 / (c.rate_hz * scenario.dt)).round() as usize).max(1));
        Records {
            rest_tip,
            control_every,
            tip: TipTrack::new(rest_tip),
            control: ControlHistory::default(),
            commands: CommandHistory::default(),
            loops,
            acquisition,
            snapshots: Snapshots::new(scenario.shape_snapshots, scenario.steps()),
        }
    }

    /// Hand the current sample (if `record`) and snapshot (if one falls on this step) to the
    /// observer.
    fn offer(
        &mut self,
        sim: &Simulation,
        observer: &mut dyn Observer,
        record: bool,
    ) -> ControlFlow<()> {
        let mut flow = ControlFlow::Continue(());
        if record {
            let s = sim.sample();
            self.tip.add(s.tip);
            flow = observer.on_sample(&s);
        }
        let step = sim.steps() as usize;
        if flow.is_continue() && self.snapshots.take(step) {
            flow = observer.on_shape(sim.time(), &sim.shape());
        }
        flow
    }

    /// The imaged frame's sample at the simulation's time, if the frame wants it.
    fn acquire(&mut self, scenario: &Scenario, sim: &Simulation) {
        if let Some(acq) = self.acquisition.as_mut().filter(|a| a.wants(sim.time())) {
            let t = sim.time();
            // (at the sample's own time, as the tip: the step's held voltages are their
            // midpoint values, half a step away; docs/decisions.md 56)
            let command = match (&scenario.control, &scenario.drive) {
                (Some(c), _) => c.reference.at(t),
                (None, Some(d)) => d.applied(t),
                (None, None) => [0.0; 2],
            };
            let tip = sim.tip_displacement();
            acq.add(t, [tip[0], tip[1]], command);
        }
    }

    /// A control sample at every control period (the step and tracking metrics are computed
    /// from all of them, whatever `output.record_every` is).
    fn control_sample(&mut self, scenario: &Scenario, sim: &Simulation) {
        let (Some(every), Some(c)) = (self.control_every, &scenario.control) else {
            return;
        };
        if !(sim.steps() as usize).is_multiple_of(every) {
            return;
        }
        let tip = sim.tip_position();
        self.control.add(ControlSample {
            time: sim.time(),
            tip: [tip[0], tip[1]],
            reference: c.reference.at(sim.time()),
            voltage: sim.tube_voltage(),
        });
    }

    /// What every step records: the controller's command and samples, the tube's loops, the
    /// frame.
    fn after_step(&mut self, scenario: &Scenario, sim: &Simulation) {
        if let Some(r) = sim.control_record() {
            self.commands.add(sim.time(), r.commanded);
        }
        self.control_sample(scenario, sim);
        // (loops are recorded only for open-loop sine drives: no work in other runs)
        if let (Some(d), false) = (&scenario.drive, self.loops.is_empty()) {
            if let Some(p) = sim.piezo() {
                // (the schedule's applied voltage at the sample's time, paired with the tube's
                // position at that time; docs/decisions.md 56)
                let t = sim.time();
                let volts = d.applied(t);
                for l in &mut self.loops {
                    l.add(t, volts, [p[0], p[1]]);
                }
            }
        }
        self.acquire(scenario, sim);
    }

    /// The summary of the run that ended with `status` after `wall` seconds of its loop; the
    /// imaged frame's pictures go to the observer.
    fn summary(
        &self,
        scenario: &Scenario,
        sim: &Simulation,
        status: RunStatus,
        wall: f64,
        observer: &mut dyn Observer,
    ) -> RunSummary {
        let control = scenario.control.as_ref().map(|c| {
            let saturation = scenario
                .drive
                .as_ref()
                .map_or(f64::INFINITY, |d| d.saturation_v);
            self.control.summary(
                c,
                saturation,
                (scenario.rod.length, [self.rest_tip[0], self.rest_tip[1]]),
                self.commands.instability(),
            )
        });
        let mut warnings = Vec::new();
        let imaging = match (&scenario.imaging, &self.acquisition) {
            (Some(settings), Some(acq)) if acq.complete() && status == RunStatus::Completed => {
                let (summary, images) = settings.image(acq);
                observer.on_images(&images);
                warnings.extend(summary.warning());
                Some(summary)
            }
            (Some(_), _) => {
                warnings
                    .push("the run ended before its imaged frame: no image was made".to_string());
                None
            }
            _ => None,
        };
        let stats = sim.solver_stats();
        let done = sim.steps();
        let simulated = sim.time();
        let per_step = |n: u64| n as f64 / stats.steps.max(1) as f64;
        RunSummary {
            name: scenario.name.clone(),
            status,
            model: scenario.model,
            cells: scenario.cells,
            scheme: scenario.scheme,
            dt_s: scenario.dt,
            dt_auto: scenario.dt_auto.clone(),
            steps: stats.steps,
            simulated_seconds: simulated,
            wall_seconds: wall,
            preload_wall_seconds: sim.preload_wall_seconds(),
            newton_iterations: stats.newton_iterations,
            residual_evaluations: stats.residual_evaluations,
            solves_per_step: per_step(stats.newton_iterations),
            residual_evaluations_per_step: per_step(stats.residual_evaluations),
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
            energy: EnergySummary::of(sim.ledger()),
            tip: TipSummary {
                initial_position_m: self.tip.first.unwrap_or(self.rest_tip),
                final_position_m: self.tip.last.unwrap_or(self.rest_tip),
                max_displacement_m: self.tip.max_displacement,
            },
            rest_tip_position_m: self.rest_tip,
            control,
            piezo_loops: self.loops.iter().filter_map(|l| l.measure()).collect(),
            step_accuracy: None,
            imaging,
            warnings,
        }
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

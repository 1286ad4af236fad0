//! Running a scenario: the preload, the time loop with its energy ledger, and the samples
//! handed to an [`Observer`] (which writes them out as they come, so a failed step loses
//! nothing already computed).

use super::{Plant, Preload, Scenario};
use crate::control::{step_metrics, tracking_metrics, AxisMetrics, ClosedLoop};
use crate::integrate::ImplicitMidpoint;
use crate::ph::equilibrium;
use crate::ph::{EnergyLedger, PortHamiltonian};
use crate::rod::reconstruct::tip_position;
use crate::rod::statics::dead_load_input;
use crate::rod::{reconstruct, solve_statics, BasePose, RodGrid, Shape, StaticError, StaticLoads};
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
    /// Tip reference of the last control sample (x, y), m, in a controlled run.
    pub reference: Option<[f64; 2]>,
    /// Closed-loop energy H_cl of paper eq. 42, J, in a controlled run.
    pub closed_loop_energy: Option<f64>,
}

/// Receives the results of a run as they are computed.
pub trait Observer {
    /// A trajectory sample. Return `Break` to stop the run.
    fn on_sample(&mut self, sample: &Sample) -> ControlFlow<()>;
    /// A centerline snapshot.
    fn on_shape(&mut self, time: f64, shape: &Shape) -> ControlFlow<()>;
    /// Progress: steps done of total.
    fn on_progress(&mut self, _done: usize, _total: usize) {}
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

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// All steps done.
    Completed,
    /// The observer stopped the run.
    Stopped,
    /// A step or the preload failed; the message says where and why.
    Failed(String),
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
    /// The same relative to the largest energy of the run.
    pub balance_max_rel_error: f64,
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
    /// Cells.
    pub cells: usize,
    /// Time step, s.
    pub dt_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub simulated_seconds: f64,
    /// Wall-clock time of the time loop, s.
    pub wall_seconds: f64,
    /// Wall-clock time of the preload (statics), s.
    pub preload_wall_seconds: f64,
    /// Total Newton iterations.
    pub newton_iterations: u64,
    /// Jacobian evaluations and factorizations.
    pub factorizations: u64,
    /// Of these, the factorizations by the pivoted banded LU (the block-tridiagonal LU
    /// declined).
    pub banded_factorizations: u64,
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
            // fixed point on the linear cantilever stiffness 3 EI / L^3 per axis
            let rod = &scenario.rod;
            let l3 = rod.length.powi(3);
            let k = [
                3.0 * rod.youngs_modulus * rod.second_moments[1] / l3,
                3.0 * rod.youngs_modulus * rod.second_moments[0] / l3,
            ];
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

/// The initial state of the plant: the rod's static preload, or the equilibrium of the
/// scanner under the settle voltages; and the global tip force of the preload.
fn initial_state(scenario: &Scenario, plant: &Plant) -> Result<(Vec<f64>, StaticLoads), String> {
    match plant {
        Plant::Rod(grid) => {
            preload_state(scenario, grid).map_err(|e| format!("preload failed: {e}"))
        }
        Plant::Scanner(_) => {
            let rest = vec![0.0; plant.state_dim()];
            match scenario.drive.as_ref().and_then(|d| d.settle_voltage) {
                None => Ok((rest, StaticLoads::default())),
                Some(v) => {
                    let mut u = plant.zero_input();
                    u[0] = v[0];
                    u[1] = v[1];
                    let x = equilibrium(plant, &rest, &u)
                        .map_err(|e| format!("settling under {v:?} V failed: {e}"))?;
                    Ok((x, StaticLoads::default()))
                }
            }
        }
    }
}

/// Simulate `scenario`, handing samples and snapshots to `observer`. Always returns a summary;
/// its `status` says whether the run completed.
pub fn run_scenario(scenario: &Scenario, observer: &mut dyn Observer) -> RunSummary {
    let plant = scenario.plant();
    let grid = plant.rod();
    let rest_tip = tip_position(grid, &grid.rest_state(), &BasePose::default());
    let start = Instant::now();
    let preload = initial_state(scenario, &plant);
    let preload_wall = start.elapsed().as_secs_f64();
    let mut status = RunStatus::Completed;
    let (mut x, preload_loads) = match preload {
        Ok(v) => v,
        Err(e) => {
            status = RunStatus::Failed(e);
            (vec![0.0; plant.state_dim()], StaticLoads::default())
        }
    };
    let ports: Vec<String> = plant.ports().into_iter().map(|p| p.name).collect();
    let mut ledger = EnergyLedger::new(ports, plant.energy(&x));
    let mut solver = ImplicitMidpoint::new(scenario.solver);
    let mut u = plant.zero_input();
    let mut rod_u = grid.zero_input();
    let offset = plant.rod_ports_offset();
    let dead = scenario.loads != StaticLoads::default();
    let steps = scenario.steps();
    let dt = scenario.dt;
    let snapshots = scenario.shape_snapshots;
    let snapshot_step = |i: usize| -> bool {
        match snapshots {
            0 => false,
            1 => i == 0,
            s => (0..s).any(|k| (k * steps + (s - 1) / 2) / (s - 1) == i),
        }
    };
    let shape_of =
        |x: &[f64]| reconstruct(grid, plant.rod_state(x), [0.0; 3], [0.0; 3], &plant.base(x));
    let tip_of = |x: &[f64]| tip_position(grid, plant.rod_state(x), &plant.base(x));
    let tip0 = tip_of(&x);
    let mut tip_last = tip0;
    let mut max_disp = (tip0 - rest_tip).norm();
    let mut applied = scenario
        .drive
        .as_ref()
        .and_then(|d| d.settle_voltage)
        .unwrap_or([0.0; 2]);
    // the sampled-data controller, if any
    let mut closed_loop = match (&scenario.control, &plant) {
        (Some(settings), Plant::Scanner(s)) => {
            match ClosedLoop::new(settings.clone(), s.piezo(), dt) {
                Ok(mut l) => {
                    let tip = tip_of(&x);
                    let p = plant.piezo_motion(&x).unwrap_or([0.0; 4]);
                    l.reset([p[0], p[1]], [tip.x, tip.y]);
                    Some(l)
                }
                Err(e) => {
                    status = RunStatus::Failed(e);
                    None
                }
            }
        }
        _ => None,
    };
    let k_tilde = closed_loop.as_ref().map_or(0.0, |l| l.k_tilde());
    let feedback_on_piezo = matches!(
        scenario.control.as_ref().map(|c| c.controller),
        Some(crate::control::ControllerKind::IdaPbc {
            law: crate::control::Law::Piezo,
            ..
        })
    );
    let q = plant.hessian_diagonal().to_vec();
    let closed_loop_energy = |x: &[f64], reference: [f64; 2], tip: [f64; 2]| -> f64 {
        // H_cl = H_rod + kinetic energy of the tube + K~/2 |p - p*|^2 (paper eq. 42)
        let piezo_energy: f64 = (0..4).map(|i| 0.5 * q[i] * x[i] * x[i]).sum();
        let kinetic = 0.5 * (q[1] * x[1] * x[1] + q[3] * x[3] * x[3]);
        let p = if feedback_on_piezo {
            plant.piezo_motion(x).map_or([0.0; 2], |m| [m[0], m[1]])
        } else {
            tip
        };
        plant.energy(x) - piezo_energy
            + kinetic
            + 0.5 * k_tilde * ((p[0] - reference[0]).powi(2) + (p[1] - reference[1]).powi(2))
    };
    let mut history: Vec<ControlSample> = Vec::new();
    let mut sample = |t: f64,
                      x: &[f64],
                      volts: [f64; 2],
                      record: Option<crate::control::ClosedLoopRecord>,
                      ledger: &EnergyLedger,
                      iterations: usize,
                      observer: &mut dyn Observer| {
        let tip = tip_of(x);
        tip_last = tip;
        max_disp = max_disp.max((tip - rest_tip).norm());
        if let Some(r) = record {
            history.push((t, [tip.x, tip.y], r.reference, volts));
        }
        observer.on_sample(&Sample {
            time: t,
            tip: [tip.x, tip.y, tip.z],
            stored: ledger.stored,
            dissipated: ledger.dissipated,
            supplied: ledger.total_supplied(),
            balance_error: ledger.balance_error(),
            newton_iterations: iterations,
            piezo: plant.piezo_motion(x),
            voltage: scenario.drive.as_ref().map(|_| volts),
            reference: record.map(|r| r.reference),
            closed_loop_energy: record.map(|r| closed_loop_energy(x, r.reference, [tip.x, tip.y])),
        })
    };
    let loop_start = Instant::now();
    let mut done = 0usize;
    if status == RunStatus::Completed {
        let record0 = closed_loop
            .as_ref()
            .map(|l| crate::control::ClosedLoopRecord {
                reference: l.settings.reference.at(0.0),
                commanded: [0.0; 2],
            });
        let mut flow = sample(0.0, &x, applied, record0, &ledger, 0, observer);
        let mut tip_velocity = [0.0; 2];
        if flow.is_continue() && snapshot_step(0) {
            flow = observer.on_shape(0.0, &shape_of(&x));
        }
        if flow.is_break() {
            status = RunStatus::Stopped;
        }
        while status == RunStatus::Completed && done < steps {
            let t = done as f64 * dt;
            if dead {
                dead_load_input(grid, plant.rod_state(&x), &scenario.loads, &mut rod_u);
                u[offset..].copy_from_slice(&rod_u[crate::rod::grid::input::TIP_FORCE..]);
            }
            if let (Some(drive), Some(l)) = (&scenario.drive, closed_loop.as_mut()) {
                let m = plant.piezo_motion(&x).unwrap_or([0.0; 4]);
                applied = l.before_step(
                    done,
                    t,
                    [m[0], m[1]],
                    || {
                        let tip = tip_of(&x);
                        [tip.x, tip.y]
                    },
                    ([m[2], m[3]], tip_velocity),
                    |v| {
                        v.map(|c| {
                            (drive.amplifier_gain * c)
                                .clamp(-drive.saturation_v, drive.saturation_v)
                        })
                    },
                );
                let (on_piezo, at_tip) = l.disturbances(t + 0.5 * dt);
                let kf = [drive.tube.axis1.force_factor, drive.tube.axis2.force_factor];
                u[0] = applied[0] + on_piezo[0] / kf[0];
                u[1] = applied[1] + on_piezo[1] / kf[1];
                if at_tip != [0.0; 2] || dead {
                    let mut loads = scenario.loads;
                    loads.tip_force[0] += at_tip[0];
                    loads.tip_force[1] += at_tip[1];
                    dead_load_input(grid, plant.rod_state(&x), &loads, &mut rod_u);
                    u[offset..].copy_from_slice(&rod_u[crate::rod::grid::input::TIP_FORCE..]);
                }
            } else if let Some(drive) = &scenario.drive {
                // inputs held over the step at their midpoint value
                applied = drive.applied(t + 0.5 * dt);
                u[0] = applied[0];
                u[1] = applied[1];
            }
            match solver.step(&plant, t, &mut x, &u, dt) {
                Ok(report) => {
                    ledger.record(&report.energy);
                    // the tip port's conjugate output is the tip velocity (tip frame)
                    tip_velocity = [report.outputs_mid[offset], report.outputs_mid[offset + 1]];
                    done += 1;
                    let t1 = done as f64 * dt;
                    let mut flow = ControlFlow::Continue(());
                    if done.is_multiple_of(scenario.record_every) || done == steps {
                        let record = closed_loop.as_ref().map(|l| l.record);
                        flow = sample(
                            t1,
                            &x,
                            applied,
                            record,
                            &ledger,
                            report.iterations,
                            observer,
                        );
                    }
                    if flow.is_continue() && snapshot_step(done) {
                        flow = observer.on_shape(t1, &shape_of(&x));
                    }
                    if done.is_multiple_of(256) || done == steps {
                        observer.on_progress(done, steps);
                    }
                    if flow.is_break() {
                        status = RunStatus::Stopped;
                    }
                }
                Err(e) => status = RunStatus::Failed(e.to_string()),
            }
        }
    }
    let wall = loop_start.elapsed().as_secs_f64();
    let control = scenario.control.as_ref().map(|c| {
        let saturation = scenario
            .drive
            .as_ref()
            .map_or(f64::INFINITY, |d| d.saturation_v);
        ControlSummary {
            law: format!("{:?}", c.controller),
            estimator: format!("{:?}", c.estimator),
            rate_hz: c.rate_hz,
            axes: [0, 1].map(|a| axis_metrics(&history, a, saturation)),
        }
    });
    let stats = solver.stats();
    let simulated = done as f64 * dt;
    RunSummary {
        name: scenario.name.clone(),
        status,
        cells: scenario.cells,
        dt_s: dt,
        steps: stats.steps,
        simulated_seconds: simulated,
        wall_seconds: wall,
        preload_wall_seconds: preload_wall,
        newton_iterations: stats.newton_iterations,
        factorizations: stats.factorizations,
        banded_factorizations: stats.banded_factorizations,
        microseconds_per_step: if done > 0 {
            1e6 * wall / done as f64
        } else {
            0.0
        },
        real_time_factor: if wall > 0.0 { simulated / wall } else { 0.0 },
        preload_tip_force_n: preload_loads.tip_force,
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
            step_residual_max_abs: ledger.max_step_residual,
        },
        tip: TipSummary {
            initial_position_m: [tip0.x, tip0.y, tip0.z],
            final_position_m: [tip_last.x, tip_last.y, tip_last.z],
            max_displacement_m: max_disp,
        },
        rest_tip_position_m: [rest_tip.x, rest_tip.y, rest_tip.z],
        control,
    }
}

/// A recorded control sample: time, tip (x, y), reference (x, y), applied volts (x, y).
type ControlSample = (f64, [f64; 2], [f64; 2], [f64; 2]);

/// Metrics of one axis from the recorded control samples.
fn axis_metrics(history: &[ControlSample], a: usize, saturation: f64) -> AxisMetrics {
    let t: Vec<f64> = history.iter().map(|h| h.0).collect();
    let y: Vec<f64> = history.iter().map(|h| h.1[a]).collect();
    let r: Vec<f64> = history.iter().map(|h| h.2[a]).collect();
    let (rms, max) = tracking_metrics(&y, &r);
    // the last jump of the reference, if it is piecewise constant there
    let last_change = (1..r.len()).rev().find(|&i| r[i] != r[i - 1]);
    let constant_after = last_change.is_some_and(|i| r[i..].iter().all(|v| *v == r[i]));
    let (rise, settling, overshoot) = match last_change {
        Some(i) if constant_after => step_metrics(&t, &y, t[i - 1], y[i - 1], r[i]),
        None if !r.is_empty() && r[0] != 0.0 => step_metrics(&t, &y, 0.0, y[0], r[0]),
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
    pub law: String,
    /// Velocity estimator.
    pub estimator: String,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// Metrics per axis (x, y).
    pub axes: [AxisMetrics; 2],
}

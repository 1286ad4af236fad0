//! The machine-readable summary of a run (`summary.json`): how it ended, its cost, its energy
//! ledger, its tip, the controller's metrics and the warnings.

use crate::control::AxisMetrics;
use crate::simulation::SimulationError;
use serde::Serialize;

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

impl RunStatus {
    /// The name of every status, as the summaries and the Python front give them.
    pub const NAMES: [&'static str; 4] = ["completed", "stopped", "interrupted", "failed"];

    /// This status's name, one of [`Self::NAMES`].
    pub fn name(&self) -> &'static str {
        Self::NAMES[match self {
            RunStatus::Completed => 0,
            RunStatus::Stopped => 1,
            RunStatus::Interrupted => 2,
            RunStatus::Failed(_) => 3,
        }]
    }
}

impl Serialize for RunStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        match self {
            RunStatus::Failed(e) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry(self.name(), &e.to_string())?;
                m.end()
            }
            other => s.serialize_str(other.name()),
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

impl EnergySummary {
    /// The totals of a simulation's energy ledger.
    pub fn of(ledger: &crate::ph::EnergyLedger) -> Self {
        EnergySummary {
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
        }
    }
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
    /// The discretization in space: "staggered" (order 2) or "mixed_p2" (order 4).
    pub scheme: crate::rod::Scheme,
    /// Time step, s.
    pub dt_s: f64,
    /// How the step was chosen when `time.dt_s = "auto"`: the limiting mode or drive and
    /// its predicted frequency bias.
    pub dt_auto: Option<crate::plant::AutoStep>,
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

impl RunSummary {
    /// The keys of `summary.json` that time the run (wall clock and what is derived from
    /// it): the ones two runs of one scenario may differ in.
    pub const TIMING_KEYS: [&'static str; 4] = [
        "wall_seconds",
        "preload_wall_seconds",
        "microseconds_per_step",
        "real_time_factor",
    ];
}

/// The controller's results (`summary.json` field `control`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlSummary {
    /// The law that ran, as `[control] law` names it.
    pub law_name: &'static str,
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
    /// If the loop completed without settling: the tip left the scanner's envelope (a tenth
    /// of the fiber's length), the voltage sat at its saturation for most of the last quarter,
    /// the error swings as much at the end as before (a limit cycle), or it grew past the
    /// set point's distance over the last quarter (a slow runaway). The metrics then
    /// describe no settled response.
    pub limit_cycle: Option<String>,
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

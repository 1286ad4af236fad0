//! The analyses of a scenario besides time stepping: the static equilibrium of its preload, the
//! modes of the linearized rod, and the frequency response of the piezo-driven fiber. The
//! command line and the Python package both call these; each checks its sizes before it
//! allocates and its results for non-finite numbers before it returns them.

use crate::integrate::{discrete_hz, min_steps_per_period, omega_dt_at_bias, MIN_STEPS_PER_PERIOD};
use crate::message::significant;
use crate::ph::{frequency_response, log_frequencies, modal_analysis, Response};
use crate::plant::frequencies::{
    euler_bernoulli_hz, modal_frequencies_hz, modal_resonances, output_rows,
};
pub use crate::plant::{AnalysisError, MAX_MODAL_CELLS};
use crate::rod::statics::dead_load_input;
use crate::rod::{reconstruct, rod_modes, BasePose, RodMode, Shape, StaticLoads};
use crate::scenario::Scenario;

/// Most frequencies of a frequency response.
pub const MAX_FREQUENCIES: usize = 100_000;

/// The static equilibrium of a scenario's preload on a fixed clamp.
#[derive(Debug, Clone)]
pub struct Statics {
    /// The centerline and frames.
    pub shape: Shape,
    /// The loads that hold it (global frame).
    pub loads: StaticLoads,
}

/// The static equilibrium under the scenario's `[initial]` loads (large deflection).
pub fn statics(scenario: &Scenario) -> Result<Statics, AnalysisError> {
    scenario
        .check()
        .map_err(|e| AnalysisError::Failed(e.to_string()))?;
    let grid = scenario.grid();
    let (x, loads) = scenario
        .initial_state(&grid)
        .map_err(|e| AnalysisError::Failed(e.to_string()))?;
    let shape = reconstruct(&grid, &x, [0.0; 3], [0.0; 3], &BasePose::default());
    if let Some(i) = shape
        .positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(AnalysisError::NotFinite {
            what: "equilibrium centerline",
            where_: format!("point {i}"),
        });
    }
    Ok(Statics { shape, loads })
}

/// The modes of the scenario's rod on a fixed clamp, linearized at rest or (`preloaded`) at the
/// static equilibrium of its `[initial]` loads, sorted by frequency.
pub fn modes(scenario: &Scenario, preloaded: bool) -> Result<Vec<RodMode>, AnalysisError> {
    scenario
        .check()
        .map_err(|e| AnalysisError::Failed(e.to_string()))?;
    modal_size(scenario)?;
    let grid = scenario.grid();
    let (x, u) = if preloaded {
        let (x, loads) = scenario
            .initial_state(&grid)
            .map_err(|e| AnalysisError::Failed(e.to_string()))?;
        let mut u = grid.zero_input();
        dead_load_input(&grid, &x, &loads, &mut u);
        (x, u)
    } else {
        (grid.rest_state(), grid.zero_input())
    };
    let modes = rod_modes(&grid, &x, &u).map_err(|e| AnalysisError::Failed(e.to_string()))?;
    if let Some(i) = modes
        .iter()
        .position(|m| !(m.frequency_hz.is_finite() && m.damping_ratio.is_finite()))
    {
        return Err(AnalysisError::NotFinite {
            what: "modal frequency or damping",
            where_: format!("mode {}", i + 1),
        });
    }
    Ok(modes)
}

fn modal_size(scenario: &Scenario) -> Result<(), AnalysisError> {
    if scenario.nodes() > MAX_MODAL_CELLS {
        return Err(AnalysisError::Setting {
            field: "discretization.cells",
            value: scenario.cells.to_string(),
            reason: "a modal analysis takes at most 150 nodes, a dense eigenproblem (150 cells on the staggered grid, 75 at order 4); use fewer cells",
        });
    }
    Ok(())
}

/// The frequency response of the piezo-driven fiber, linearized at rest.
#[derive(Debug, Clone)]
pub struct Bode {
    /// The frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Per voltage axis (x, y): the tip displacement per commanded volt (amplifier gain
    /// included), along that axis.
    pub tip: [Vec<Response>; 2],
    /// Per voltage axis: the tube displacement per commanded volt.
    pub piezo: [Vec<Response>; 2],
    /// The coupled system's first modes (fiber and tube).
    pub coupled_modes: Vec<crate::ph::Mode>,
    /// The amplifier gain applied to the magnitudes.
    pub amplifier_gain: f64,
}

/// The frequency response from `from` to `to` Hz at `points` log-spaced frequencies.
pub fn bode(scenario: &Scenario, from: f64, to: f64, points: usize) -> Result<Bode, AnalysisError> {
    if !(from.is_finite() && from > 0.0) {
        return Err(AnalysisError::Setting {
            field: "from",
            value: from.to_string(),
            reason: "the lowest frequency must be a finite number > 0 (Hz)",
        });
    }
    if !(to.is_finite() && to > from) {
        return Err(AnalysisError::Setting {
            field: "to",
            value: to.to_string(),
            reason: "the highest frequency must be finite and above the lowest (Hz)",
        });
    }
    if !(2..=MAX_FREQUENCIES).contains(&points) {
        return Err(AnalysisError::Setting {
            field: "points",
            value: points.to_string(),
            reason: "the number of frequencies must lie in 2..=100000",
        });
    }
    scenario
        .check()
        .map_err(|e| AnalysisError::Failed(e.to_string()))?;
    modal_size(scenario)?;
    let plant = scenario.plant();
    let x0 = plant.rest_state();
    let u0 = plant.zero_input();
    let rows = output_rows(&plant, &x0)?;
    let freqs = log_frequencies(from, to, points);
    let gain = scenario.drive.as_ref().map_or(1.0, |d| d.amplifier_gain);
    let mut tip: [Vec<Response>; 2] = Default::default();
    let mut piezo: [Vec<Response>; 2] = Default::default();
    for axis in 0..2 {
        let mut g = frequency_response(&plant, &x0, &u0, axis, &rows[axis], &freqs)
            .map_err(|e| AnalysisError::Failed(format!("frequency response: {e}")))?;
        for r in g.iter_mut().flatten() {
            r.magnitude *= gain;
            if !(r.magnitude.is_finite() && r.phase_deg.is_finite()) {
                return Err(AnalysisError::NotFinite {
                    what: "frequency response",
                    where_: format!("{} Hz, voltage axis {}", r.frequency_hz, ["x", "y"][axis]),
                });
            }
        }
        piezo[axis] = g.pop().unwrap_or_default();
        tip[axis] = g.pop().unwrap_or_default();
    }
    let coupled_modes = modal_analysis(&plant, &x0, &u0, false)
        .map_err(|e| AnalysisError::Failed(e.to_string()))?;
    Ok(Bode {
        frequencies_hz: freqs,
        tip,
        piezo,
        coupled_modes,
        amplifier_gain: gain,
    })
}

/// What the time step does to one mode: the run's method turns a frequency omega into its
/// discrete frequency (the implicit midpoint rule $\omega_d = (2/\Delta t)\,\arctan(\omega
/// \Delta t / 2)$, gauss4 [`crate::integrate::gauss4_omega`]; undamped, exact for the
/// linearized system).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModeWarp {
    /// The mode's frequency, Hz.
    pub hz: f64,
    /// The frequency the run's method gives it at this step, Hz.
    pub discrete_hz: f64,
    /// (discrete - true) / true, percent (negative: the discrete mode is slow).
    pub bias_percent: f64,
    /// Time steps per period of the mode.
    pub steps_per_period: f64,
}

/// A periodic input and how finely the step resolves it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DriveRate {
    /// Which input (`voltage.x`, `reference.y`, `control.rate_hz`).
    pub input: String,
    /// Its frequency, Hz.
    pub hz: f64,
    /// Time steps per period.
    pub steps_per_period: f64,
}

/// The time-step check of a scenario: the first modes at rest and the drives, with the
/// warnings they call for.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepAccuracy {
    /// The time step, s.
    pub dt_s: f64,
    /// The first modes of the system at rest (the coupled fiber and tube on the piezo).
    pub modes: Vec<ModeWarp>,
    /// The periodic inputs.
    pub drives: Vec<DriveRate>,
    /// The grid's own errors on the same modes (where they come from a modal analysis and the
    /// rod has at least 4 cells).
    pub grid: Option<GridAccuracy>,
    /// What makes the result unreliable, one sentence each (empty: nothing).
    pub warnings: Vec<String>,
}

/// The grid's error on one mode, estimated from the same system at about half the cells: the
/// staggered grid is second order, $f(h) = f_0 + C h^2$, so $f(h) - f_0 = (f(h_c) - f(h)) /
/// ((h_c/h)^2 - 1)$ (Richardson).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GridError {
    /// The mode's frequency at the run's cells, Hz.
    pub hz: f64,
    /// The same mode at the coarse grid's cells, Hz.
    pub coarse_hz: f64,
    /// The mode's damping ratio at the run's cells, 1.
    pub damping_ratio: f64,
    /// The estimated error of `hz` against the converged rod's, percent (positive: the grid
    /// is stiff).
    pub error_percent: f64,
}

/// The grid check: the first modes' spatial errors, estimated from a grid of about half the
/// cells.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GridAccuracy {
    /// The run's cells.
    pub cells: usize,
    /// The run's cell spacing h, m.
    pub spacing_m: f64,
    /// The coarse grid's cells (half, rounded down).
    pub coarse_cells: usize,
    /// Its spacing, m.
    pub coarse_spacing_m: f64,
    /// The scheme's order in space p: the frequency error scales as $h^p$.
    pub order: usize,
    /// The modes of [`StepAccuracy::modes`], in the same order.
    pub modes: Vec<GridError>,
}

/// Largest frequency bias (percent) of a checked mode before a warning.
pub const MAX_BIAS_PERCENT: f64 = 0.5;

/// Check the time step against the first modes at rest (from a modal analysis; beyond
/// [`MAX_MODAL_CELLS`], the Euler-Bernoulli cantilever frequencies) and the inputs' sines.
/// The lowest two modes are checked always, higher ones when a drive reaches them.
pub fn step_accuracy(scenario: &Scenario) -> StepAccuracy {
    let dt = scenario.dt;
    let modal = modal_resonances(&scenario.plant());
    let grid = modal.as_deref().and_then(|m| grid_accuracy(scenario, m));
    let hz = match modal {
        Some(m) => m.iter().map(|&(hz, _)| hz).collect(),
        None => euler_bernoulli_hz(&scenario.rod),
    };
    let modes: Vec<ModeWarp> = hz
        .iter()
        .map(|&f| {
            let fd = discrete_hz(scenario.solver.method, f, dt);
            ModeWarp {
                hz: f,
                discrete_hz: fd,
                bias_percent: 100.0 * (fd - f) / f,
                steps_per_period: 1.0 / (f * dt),
            }
        })
        .collect();
    let drives: Vec<DriveRate> = scenario
        .drive_frequencies()
        .into_iter()
        .map(|(input, hz)| DriveRate {
            input,
            hz,
            steps_per_period: 1.0 / (hz * dt),
        })
        .collect();
    let mut warnings = Vec::new();
    let method = scenario.solver.method;
    let mode_steps = min_steps_per_period(method);
    let bias_step = omega_dt_at_bias(method, MAX_BIAS_PERCENT / 100.0);
    // gauss4 takes an open-loop voltage drive at its stage times (order 4 in the input); a
    // reference, a compensated drive and the midpoint rule's inputs are held over the step
    let staged =
        method == crate::integrate::Method::Gauss4 && scenario.drive_within_step().is_some();
    for d in &drives {
        let fewest = if staged && d.input.starts_with("voltage.") {
            mode_steps
        } else {
            MIN_STEPS_PER_PERIOD
        };
        if d.steps_per_period < fewest {
            warnings.push(format!(
                "{} at {:.4} Hz has {:.1} time steps per period (fewer than {}): lower time.dt_s to at most {} s",
                d.input,
                d.hz,
                d.steps_per_period,
                compact_steps(fewest),
                significant(1.0 / (fewest * d.hz), 4)
            ));
        }
    }
    let top_drive = drives.iter().map(|d| d.hz).fold(0.0, f64::max);
    for (i, m) in modes.iter().enumerate() {
        let checked = i < 2 || m.hz <= 1.5 * top_drive;
        // the second of a pair (the two lateral axes) says nothing new
        let repeated = i > 0 && (modes[i - 1].hz - m.hz).abs() <= 1e-9 * m.hz;
        // the grid's error matters where a drive reaches the mode, or for the ringing of a
        // rod left to itself (released, loaded, no piezo): the lowest two
        let grid_checked = if drives.is_empty() {
            scenario.drive.is_none() && i < 2
        } else {
            m.hz <= 1.5 * top_drive
        };
        if let Some((g, e)) = grid.as_ref().and_then(|g| g.modes.get(i).map(|e| (g, e))) {
            if grid_checked && !repeated {
                warnings.extend(grid_warning(i, e, g, &drives, scenario.rod.length));
            }
        }
        if checked
            && !repeated
            && (m.steps_per_period < mode_steps || m.bias_percent.abs() > MAX_BIAS_PERCENT)
        {
            warnings.push(format!(
                "mode {} at {:.4} Hz runs at {:.4} Hz with time.dt_s = {} s ({:+.2} %, {:.1} steps per period): lower time.dt_s to at most {} s for {} steps per period and a bias within {MAX_BIAS_PERCENT} %",
                i + 1,
                m.hz,
                m.discrete_hz,
                significant(dt, 5),
                m.bias_percent,
                m.steps_per_period,
                significant(
                    (1.0 / (mode_steps * m.hz)).min(bias_step / (2.0 * std::f64::consts::PI * m.hz)),
                    4
                ),
                compact_steps(mode_steps)
            ));
        }
    }
    if let Some(tube) = scenario.drive.as_ref().map(|d| &d.tube) {
        let tau = tube.hysteresis.slip_time;
        if !tube.hysteresis.is_empty() && tau < dt {
            warnings.push(format!(
                "piezo.hysteresis.slip_time_s = {tau:e} s is shorter than time.dt_s = {} s: {}; lower time.dt_s to at most {} s or lengthen the slip time",
                significant(dt, 5),
                match method {
                    crate::integrate::Method::Midpoint => "the implicit midpoint rule rings on the slip relaxation, its amplification tending to -1 for a decay much faster than the step",
                    crate::integrate::Method::Gauss4 => "gauss4 barely damps the slip relaxation, its amplification tending to +1 for a decay much faster than the step",
                },
                significant(tau, 4)
            ));
        }
    }
    StepAccuracy {
        dt_s: dt,
        modes,
        drives,
        grid,
        warnings,
    }
}

/// The grid check's warning on mode `i` (0-based), if its estimated error exceeds what the
/// run can bear: [`MAX_GRID_ERROR_PERCENT`], or where a drive excites the mode within its
/// half-power band, $|f_{drive} - f| \le \zeta f$, that half-width $100\,\zeta$ percent (off
/// by more, a drive set at the grid's resonance sits beside the converged rod's). The cells
/// suggested bring the estimate to half the limit: the error scales as $h^2$, and $L/h$
/// (`length` the rod's) as $1/h$.
fn grid_warning(
    i: usize,
    e: &GridError,
    grid: &GridAccuracy,
    drives: &[DriveRate],
    length: f64,
) -> Option<String> {
    let band = e.damping_ratio * e.hz;
    let resonant = drives
        .iter()
        .find(|d| band > 0.0 && (d.hz - e.hz).abs() <= band);
    let limit = match resonant {
        Some(_) => MAX_GRID_ERROR_PERCENT.min(100.0 * e.damping_ratio),
        None => MAX_GRID_ERROR_PERCENT,
    };
    if e.error_percent.abs() <= limit {
        return None;
    }
    // L / h = n + the free end's cell over h (1/2, or 0 with a tip body)
    let per_spacing = length / grid.spacing_m;
    let end_cell = per_spacing - grid.cells as f64;
    let p = grid.order as f64;
    let wanted =
        (per_spacing * (e.error_percent.abs() / (0.5 * limit)).powf(1.0 / p) - end_cell).ceil();
    let advice = if wanted <= crate::scenario::MAX_CELLS as f64 {
        format!(
            "raise discretization.cells to at least {wanted} for about {} %",
            significant(0.5 * limit, 3)
        )
    } else {
        format!(
            "even the largest grid, {} cells, leaves about {} %",
            crate::scenario::MAX_CELLS,
            significant(
                e.error_percent.abs()
                    * (per_spacing / (crate::scenario::MAX_CELLS as f64 + end_cell)).powf(p),
                3
            )
        )
    };
    let at_resonance = resonant.map_or(String::new(), |d| {
        format!(
            ", which {} at {:.4} Hz drives within its half-power band (damping ratio {}: +-{} %),",
            d.input,
            d.hz,
            significant(e.damping_ratio, 3),
            significant(100.0 * e.damping_ratio, 3)
        )
    });
    Some(format!(
        "mode {} at {:.4} Hz{at_resonance} lies about {:+.2} % from the converged rod's with discretization.cells = {} (estimated from {} cells, the scheme being of order {}): {advice}",
        i + 1,
        e.hz,
        e.error_percent,
        grid.cells,
        grid.coarse_cells,
        grid.order,
    ))
}

/// A number of steps per period for a message, to 0.1 (whole numbers without the decimal).
fn compact_steps(steps: f64) -> String {
    let tenths = (10.0 * steps).round() / 10.0;
    if tenths.fract() == 0.0 {
        format!("{tenths:.0}")
    } else {
        format!("{tenths:.1}")
    }
}

/// Largest estimated grid error (percent) of a checked mode before a warning.
pub const MAX_GRID_ERROR_PERCENT: f64 = 0.5;

/// The grid check of [`step_accuracy`]: the modes `hz` (from a modal analysis at the
/// scenario's cells) against the same system at half the cells, each matched to the nearest
/// coarse one in ratio. None below 4 cells.
fn grid_accuracy(scenario: &Scenario, modes: &[(f64, f64)]) -> Option<GridAccuracy> {
    let cells = scenario.cells;
    if !(4..=MAX_MODAL_CELLS).contains(&scenario.nodes()) {
        return None;
    }
    let coarse = Scenario {
        cells: cells / 2,
        ..scenario.clone()
    };
    // a mixed grid needs an element per segment
    let coarse_grid =
        crate::rod::RodGrid::with_scheme(coarse.rod.clone(), coarse.cells, coarse.scheme).ok()?;
    let coarse_hz = modal_frequencies_hz(&coarse.plant())?;
    // (h_c / h)^p: the grids' spacings, L / (n + 1/2), or L / n with a tip body (staggered),
    // L / n (mixed)
    let order = scenario.scheme.order();
    let (spacing, coarse_spacing) = (scenario.grid().spacing(), coarse_grid.spacing());
    let ratio = (coarse_spacing / spacing).powi(order as i32);
    let modes = modes
        .iter()
        .map(|&(f, zeta)| {
            let c = coarse_hz
                .iter()
                .copied()
                .min_by(|a, b| (a / f).ln().abs().total_cmp(&(b / f).ln().abs()))
                .unwrap_or(f);
            GridError {
                hz: f,
                coarse_hz: c,
                damping_ratio: zeta,
                error_percent: 100.0 * (c - f) / ((ratio - 1.0) * f),
            }
        })
        .collect();
    Some(GridAccuracy {
        cells,
        spacing_m: spacing,
        coarse_cells: coarse.cells,
        coarse_spacing_m: coarse_spacing,
        order,
        modes,
    })
}

/// The modes in brief: what `phrod modes --json` prints and a sweep's `modes` task collects
/// its metrics from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModesSummary {
    /// Natural frequencies, Hz, ascending.
    pub frequencies_hz: Vec<f64>,
    /// Damping ratios, 1.
    pub damping_ratios: Vec<f64>,
    /// Dominant deformation of each mode.
    pub kinds: Vec<crate::rod::ModeKind>,
    /// The Euler-Bernoulli first bending frequency of the uniform rod, Hz (a reference).
    pub euler_bernoulli_first_hz: f64,
    /// With a piezo tube: the frequencies of the fiber and the tube coupled, Hz, ascending
    /// (where a drive meets its resonances; `frequencies_hz` are the clamped fiber's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub on_the_tube_hz: Option<Vec<f64>>,
    /// With a time step: the step, s, and the frequency each mode has under the implicit
    /// midpoint rule at it, $(2/\Delta t)\arctan(\omega\Delta t/2)$, Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_s: Option<f64>,
    /// See `dt_s`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub midpoint_hz: Option<Vec<f64>>,
    /// With a time step: the frequency each mode has under the 2-stage Gauss method,
    /// $(2/\Delta t)\operatorname{atan2}(\omega\Delta t/2, 1 - (\omega\Delta t)^2/12)$, Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gauss4_hz: Option<Vec<f64>>,
}

impl ModesSummary {
    /// The first `count` of `modes`.
    pub fn new(scenario: &Scenario, modes: &[RodMode], count: usize) -> Self {
        let modes = &modes[..count.min(modes.len())];
        ModesSummary {
            frequencies_hz: modes.iter().map(|m| m.frequency_hz).collect(),
            damping_ratios: modes.iter().map(|m| m.damping_ratio).collect(),
            kinds: modes.iter().map(|m| m.kind).collect(),
            euler_bernoulli_first_hz: scenario.rod.first_bending_frequency_hz(),
            on_the_tube_hz: None,
            dt_s: None,
            midpoint_hz: None,
            gauss4_hz: None,
        }
    }

    /// With the first `count` frequencies of the fiber on its tube ([`on_the_tube_hz`]).
    pub fn with_tube(mut self, scenario: &Scenario, count: usize) -> Self {
        self.on_the_tube_hz = on_the_tube_hz(scenario, count);
        self
    }

    /// With the discrete frequencies at time step `dt`.
    pub fn at_step(mut self, dt: f64) -> Self {
        let at = |method| {
            self.frequencies_hz
                .iter()
                .map(|f| discrete_hz(method, *f, dt))
                .collect()
        };
        self.midpoint_hz = Some(at(crate::integrate::Method::Midpoint));
        self.gauss4_hz = Some(at(crate::integrate::Method::Gauss4));
        self.dt_s = Some(dt);
        self
    }
}

/// The first `count` frequencies of the fiber and the tube coupled, Hz (None without a
/// `[piezo]` tube): where a drive meets the resonances.
pub fn on_the_tube_hz(scenario: &Scenario, count: usize) -> Option<Vec<f64>> {
    scenario.drive.as_ref()?;
    Some(
        crate::plant::frequencies::frequencies_hz(&scenario.plant())
            .into_iter()
            .take(count)
            .collect(),
    )
}

/// The static equilibrium in brief (`phrod statics --json`, a sweep's `statics` task).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StaticsSummary {
    /// Tip position, global frame, m.
    pub tip_position_m: [f64; 3],
    /// Tip position less that of the straight rod, m.
    pub tip_displacement_m: [f64; 3],
    /// Tip frame (rows of the rotation matrix).
    pub tip_rotation: [[f64; 3]; 3],
    /// Angle of the tip rotation, rad.
    pub tip_rotation_angle_rad: f64,
    /// Tip force, N.
    pub tip_force_n: [f64; 3],
    /// Tip moment, N m.
    pub tip_moment_nm: [f64; 3],
    /// Gravity, m/s^2.
    pub gravity_m_s2: [f64; 3],
}

impl StaticsSummary {
    /// The brief of `statics` for `scenario`'s rod.
    pub fn new(scenario: &Scenario, statics: &Statics) -> Self {
        let p = statics.shape.tip_position();
        let r = statics.shape.tip_frame();
        StaticsSummary {
            tip_position_m: [p.x, p.y, p.z],
            tip_displacement_m: [p.x, p.y, p.z - scenario.rod.length],
            tip_rotation: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]),
            tip_rotation_angle_rad: ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos(),
            tip_force_n: statics.loads.tip_force,
            tip_moment_nm: statics.loads.tip_moment,
            gravity_m_s2: statics.loads.gravity,
        }
    }
}

/// The frequency response in brief (`bode.json`, a sweep's `bode` task). Per voltage axis
/// (x, y) where arrays have two entries.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BodeSummary {
    /// The first coupled modes of fiber and tube, Hz.
    pub coupled_modes_hz: Vec<f64>,
    /// Their damping ratios.
    pub coupled_damping_ratios: Vec<f64>,
    /// Static tube displacement per commanded volt, m/V.
    pub piezo_static_gain_m_per_v: f64,
    /// The tube's own natural frequency, Hz.
    pub piezo_natural_frequency_hz: f64,
    /// The tube's damping ratio.
    pub piezo_damping_ratio: f64,
    /// Frequency of the largest tip response in the band, Hz.
    pub tip_peak_hz: [f64; 2],
    /// The largest tip displacement per volt in the band, m/V.
    pub tip_peak_m_per_v: [f64; 2],
    /// Tip over tube displacement at that frequency: the fiber's mechanical gain, 1.
    pub tip_gain_at_peak: [f64; 2],
    /// Tip displacement per volt at the band's lowest frequency, m/V.
    pub tip_low_frequency_m_per_v: [f64; 2],
}

impl BodeSummary {
    /// The brief of `bode`; `None` if the scenario has no piezo drive.
    pub fn new(scenario: &Scenario, bode: &Bode) -> Option<Self> {
        let plant = scenario.plant();
        let tube = plant.tube()?;
        let modes = &bode.coupled_modes[..bode.coupled_modes.len().min(8)];
        let peak = |a: usize| {
            bode.tip[a]
                .iter()
                .enumerate()
                .max_by(|x, y| x.1.magnitude.total_cmp(&y.1.magnitude))
                .map_or((0.0, 0.0, 0.0), |(i, r)| {
                    let p = bode.piezo[a][i].magnitude;
                    let ratio = if p > 0.0 { r.magnitude / p } else { 0.0 };
                    (r.frequency_hz, r.magnitude, ratio)
                })
        };
        let (px, py) = (peak(0), peak(1));
        Some(BodeSummary {
            coupled_modes_hz: modes.iter().map(|m| m.frequency_hz).collect(),
            coupled_damping_ratios: modes.iter().map(|m| m.damping_ratio).collect(),
            piezo_static_gain_m_per_v: bode.amplifier_gain * tube.static_gain(),
            piezo_natural_frequency_hz: tube.natural_frequency_hz(),
            piezo_damping_ratio: tube.damping_ratio(),
            tip_peak_hz: [px.0, py.0],
            tip_peak_m_per_v: [px.1, py.1],
            tip_gain_at_peak: [px.2, py.2],
            tip_low_frequency_m_per_v: [0, 1]
                .map(|a| bode.tip[a].first().map_or(0.0, |r| r.magnitude)),
        })
    }
}

//! A parsed scenario file validated into a [`Scenario`], section by section: the rod and its
//! cells, the time settings, the start and the loads, the piezo drive and its feedforward, the
//! controller, the solver, the model; then what needs the assembled plant (the regulator's
//! aligned phases, the automatic time step) and the invariants of [`Scenario::check`].

use super::field::{count, field_err, finite3, positive};
use super::schema::{self, RawScenario};
use super::text::quoted;
use super::{section, Drive, ModelKind, Preload, Scenario, ScenarioError, MAX_CELLS};
use crate::integrate::MidpointSettings;
use crate::rod::{Rod, RodGrid, StaticLoads, StaticSettings};
use std::path::Path;

/// `[time]` validated: the run's length and step, and how an automatic step is chosen.
struct TimeSettings {
    /// Simulated time, s.
    duration: f64,
    /// The step, s (provisional with `auto`: the chosen one once the plant is known).
    dt: f64,
    /// `dt_s = "auto"`.
    auto: bool,
    /// The frequency bias an automatic step allows, relative.
    max_bias: f64,
    /// The lowest modes an automatic step resolves.
    auto_modes: usize,
}

impl Scenario {
    /// Validate a parsed scenario.
    pub(crate) fn from_raw(
        raw: RawScenario,
        default_name: &str,
        base_dir: &Path,
    ) -> Result<Self, ScenarioError> {
        let rod = Rod::try_from(&raw.rod)?;
        let cells = count(
            "discretization.cells",
            raw.discretization.cells,
            20,
            1..=MAX_CELLS,
        )?;
        let order = count("discretization.order", raw.discretization.order, 2, 2..=4)?;
        let scheme = crate::rod::Scheme::from_order(order)?;
        RodGrid::with_scheme(rod.clone(), cells, scheme)?;
        let time = time_settings(&raw.time)?;
        let initial = preload(&raw.initial)?;
        let drive = drive(&raw, &initial, base_dir)?;
        let control = control(&raw, drive.as_ref(), base_dir)?;
        if raw.loads.tip_displacement_m.is_some() || raw.loads.settle_voltage_v.is_some() {
            return Err(field_err(
                "loads.tip_displacement_m",
                "a value",
                "is only allowed in [initial]",
            ));
        }
        let loads = loads("loads", &raw.loads)?;
        let (solver, statics) = solver(&raw.solver)?;
        let mut scenario = Scenario {
            name: raw.name.unwrap_or_else(|| default_name.to_string()),
            description: raw.description.unwrap_or_default(),
            rod,
            cells,
            scheme,
            duration: time.duration,
            dt: time.dt,
            dt_auto: None,
            initial,
            loads,
            solver,
            statics,
            record_every: count(
                "output.record_every",
                raw.output.record_every,
                1,
                // (beyond the steps only the first row is recorded: harmless)
                1..=i64::MAX as usize,
            )?,
            shape_snapshots: count(
                "output.shape_snapshots",
                raw.output.shape_snapshots,
                11,
                0..=super::MAX_STEPS as usize,
            )?,
            drive,
            control,
            model: ModelKind::Full,
            imaging: raw
                .imaging
                .as_ref()
                .map(|i| section::imaging(i, base_dir))
                .transpose()?,
            source: super::Source::default(),
        };
        scenario.model = model_kind(raw.model.as_ref(), scenario.nodes())?;
        scenario.align_regulator()?;
        if time.auto {
            scenario.choose_step(time.max_bias, time.auto_modes)?;
        }
        scenario.check()?;
        Ok(scenario)
    }

    /// The output regulator's aligned phases (`control.regulator_phase = "aligned"`), from
    /// the assembled plant.
    fn align_regulator(&mut self) -> Result<(), ScenarioError> {
        // (an internal model comes with [control], and [control] with [piezo])
        let (Some(c), Some(d)) = (&self.control, &self.drive) else {
            return Ok(());
        };
        let aligned = c
            .internal_model
            .as_ref()
            .is_some_and(|m| m.phase == crate::control::RegulatorPhase::Aligned);
        if !aligned {
            return Ok(());
        }
        let phases = crate::plant::frequencies::regulator_phases(&self.plant(), c, &d.tube)
            .map_err(|e| {
                ScenarioError::Parse(format!("control.regulator_phase = \"aligned\": {e}"))
            })?;
        if let Some(m) = self
            .control
            .as_mut()
            .and_then(|c| c.internal_model.as_mut())
        {
            m.phases_rad = phases;
        }
        Ok(())
    }

    /// `time.dt_s = "auto"`: the step that resolves the plant's `modes` lowest modes and the
    /// drives within `max_bias`.
    fn choose_step(&mut self, max_bias: f64, modes: usize) -> Result<(), ScenarioError> {
        let drives = self.drive_frequencies();
        let demand = crate::plant::StepDemand {
            plant: &self.plant(),
            drives: &drives,
            method: self.solver.method,
            duration_s: self.duration,
            span_s: self
                .control
                .as_ref()
                .map_or(self.duration, |c| 1.0 / c.rate_hz),
        };
        let chosen = crate::plant::frequencies::auto_step(&demand, max_bias, modes)
            .map_err(|e| ScenarioError::Parse(format!("time.dt_s = \"auto\": {e}")))?;
        self.dt = chosen.dt_s;
        self.dt_auto = Some(chosen);
        Ok(())
    }
}

/// `[time]`: the duration, the step (a number or `"auto"`) and the automatic step's settings.
fn time_settings(raw: &schema::RawTime) -> Result<TimeSettings, ScenarioError> {
    let duration = positive("time.duration_s", raw.duration_s.unwrap_or(0.1))?;
    // "auto": a provisional step here, the chosen one once the plant is known
    let auto = match &raw.dt_s {
        Some(schema::DtSpec::Word(w)) if w == "auto" => true,
        Some(schema::DtSpec::Word(w)) => {
            return Err(field_err(
                "time.dt_s",
                quoted(w),
                "must be a number > 0 (s) or \"auto\"",
            ))
        }
        _ => false,
    };
    let dt = match raw.dt_s {
        Some(schema::DtSpec::Seconds(v)) => positive("time.dt_s", v)?,
        _ => 1e-4f64.min(duration),
    };
    let max_bias = match raw.max_frequency_bias {
        Some(b) if !(b.is_finite() && b > 0.0 && b < 0.1) => {
            return Err(field_err(
                "time.max_frequency_bias",
                b,
                "must lie in (0, 0.1): the relative frequency error allowed, e.g. 1e-3",
            ))
        }
        Some(_) if !auto => {
            return Err(field_err(
                "time.max_frequency_bias",
                "a value",
                "applies only with time.dt_s = \"auto\"",
            ))
        }
        b => b.unwrap_or(1e-3),
    };
    let auto_modes = count(
        "time.auto_modes",
        raw.auto_modes,
        2,
        1..=super::MAX_AUTO_MODES,
    )?;
    if raw.auto_modes.is_some() && !auto {
        return Err(field_err(
            "time.auto_modes",
            auto_modes,
            "applies only with time.dt_s = \"auto\"",
        ));
    }
    if dt > duration {
        return Err(field_err(
            "time.dt_s",
            dt,
            "must not exceed time.duration_s",
        ));
    }
    Ok(TimeSettings {
        duration,
        dt,
        auto,
        max_bias,
        auto_modes,
    })
}

/// The loads of `[loads]` or `[initial]` (`prefix`), global frame.
fn loads(prefix: &str, l: &schema::RawLoads) -> Result<StaticLoads, ScenarioError> {
    Ok(StaticLoads {
        tip_force: finite3(
            &format!("{prefix}.tip_force_n"),
            l.tip_force_n.unwrap_or([0.0; 3]),
        )?,
        tip_moment: finite3(
            &format!("{prefix}.tip_moment_nm"),
            l.tip_moment_nm.unwrap_or([0.0; 3]),
        )?,
        gravity: finite3(
            &format!("{prefix}.gravity_m_s2"),
            l.gravity_m_s2.unwrap_or([0.0; 3]),
        )?,
    })
}

/// `[initial]`: at rest, under loads, or at a lateral tip displacement.
fn preload(raw: &schema::RawLoads) -> Result<Preload, ScenarioError> {
    let initial_loads = loads("initial", raw)?;
    Ok(match raw.tip_displacement_m {
        Some(d) => {
            let d = finite3("initial.tip_displacement_m", d)?;
            if raw.tip_force_n.is_some() || raw.tip_moment_nm.is_some() {
                return Err(field_err(
                    "initial.tip_displacement_m",
                    format!("{d:?}"),
                    "cannot be combined with initial.tip_force_n or initial.tip_moment_nm",
                ));
            }
            if d[2] != 0.0 {
                return Err(field_err(
                    "initial.tip_displacement_m",
                    format!("{d:?}"),
                    "must be lateral (z component 0)",
                ));
            }
            Preload::TipDisplacement(d)
        }
        None if initial_loads == StaticLoads::default() => Preload::Rest,
        None => Preload::Loads(initial_loads),
    })
}

/// `[piezo]`, `[voltage]`, `initial.settle_voltage_v` and `[compensation]`: the drive.
fn drive(
    raw: &RawScenario,
    initial: &Preload,
    base_dir: &Path,
) -> Result<Option<Drive>, ScenarioError> {
    let Some(p) = &raw.piezo else {
        if raw.voltage.is_some() || raw.initial.settle_voltage_v.is_some() {
            return Err(field_err("voltage", "a value", "needs a [piezo] table"));
        }
        if raw.compensation.is_some() {
            return Err(field_err(
                "compensation",
                "a value",
                "needs a [piezo] table",
            ));
        }
        return Ok(None);
    };
    let (tube, amplifier_gain, saturation_v) = section::piezo(p)?;
    let v = raw.voltage.clone().unwrap_or_default();
    let settle_voltage = match raw.initial.settle_voltage_v {
        Some([a, b]) => {
            let [a, b, _] = finite3("initial.settle_voltage_v", [a, b, 0.0])?;
            Some([a, b])
        }
        None => None,
    };
    if matches!(initial, Preload::TipDisplacement(_)) {
        return Err(field_err(
            "initial.tip_displacement_m",
            "a value",
            "needs a fixed clamp; on the piezo tube give initial.tip_force_n",
        ));
    }
    let mut drive = Drive {
        tube,
        amplifier_gain,
        saturation_v,
        voltage: [
            section::signal_or_zero(&v.x, "voltage.x", base_dir)?,
            section::signal_or_zero(&v.y, "voltage.y", base_dir)?,
        ],
        settle_voltage,
        compensation: None,
    };
    if let Some(c) = &raw.compensation {
        drive.compensation = Some(section::compensation(c, &drive.tube)?);
    }
    Ok(Some(drive))
}

/// `[control]` with `[reference]` and `[[disturbance]]`: the loop's settings.
fn control(
    raw: &RawScenario,
    drive: Option<&Drive>,
    base_dir: &Path,
) -> Result<Option<crate::control::ClosedLoopSettings>, ScenarioError> {
    let Some(c) = &raw.control else {
        if raw.reference.is_some() || !raw.disturbance.is_empty() {
            return Err(field_err(
                "reference",
                "a value",
                "(and [[disturbance]]) needs a [control] table",
            ));
        }
        return Ok(None);
    };
    let Some(d) = drive else {
        return Err(field_err("control", "a value", "needs a [piezo] table"));
    };
    if raw.voltage.is_some() {
        return Err(field_err(
            "voltage",
            "a value",
            "cannot be combined with [control]: the controller sets the voltages",
        ));
    }
    Ok(Some(section::control(
        c,
        &d.tube,
        raw.reference.as_ref(),
        &raw.disturbance,
        base_dir,
    )?))
}

/// `v` if finite, > 0 and at most `max`.
fn within(field: &str, v: f64, max: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(v)
    } else {
        Err(field_err(
            field,
            v,
            format!("must be a number > 0 and at most {max:e}"),
        ))
    }
}

/// `[solver]`: the time stepper's Newton settings and the static solver's increments.
fn solver(raw: &schema::RawSolver) -> Result<(MidpointSettings, StaticSettings), ScenarioError> {
    let mut solver = MidpointSettings::default();
    // a looser tolerance lets a step pass on its predictor, without a Newton iteration: the
    // energy balance stays exact while the motion is wrong (a tip 100 times too small at 1)
    if let Some(v) = raw.rtol {
        solver.rtol = within("solver.rtol", v, super::MAX_RTOL)?;
    }
    if let Some(v) = raw.energy_rtol {
        solver.energy_rtol = within("solver.energy_rtol", v, super::MAX_ENERGY_RTOL)?;
    }
    if let Some(v) = raw.newton_fraction {
        if !(0.0..=0.1).contains(&v) {
            return Err(field_err(
                "solver.newton_fraction",
                v,
                "must be between 0 (converge to rtol) and 0.1",
            ));
        }
        solver.newton_fraction = v;
    }
    if let Some(m) = raw.method {
        solver.method = m;
    }
    solver.max_iterations = count(
        "solver.max_iterations",
        raw.max_iterations,
        solver.max_iterations,
        1..=super::MAX_NEWTON_ITERATIONS,
    )?;
    let mut statics = StaticSettings::default();
    statics.increments = count(
        "solver.static_increments",
        raw.static_increments,
        statics.increments,
        1..=super::MAX_STATIC_INCREMENTS,
    )?;
    Ok((solver, statics))
}

/// `[model]`: the full model, or the reduced one with its modes per plane (at most
/// the grid's nodes / 2, the bending modes per plane the grid resolves: `discretization.cells
/// / 2` on the staggered grid); its piezo and cell count are checked by [`Scenario::check`].
fn model_kind(raw: Option<&schema::RawModel>, nodes: usize) -> Result<ModelKind, ScenarioError> {
    let Some(raw) = raw else {
        return Ok(ModelKind::Full);
    };
    match raw.kind.unwrap_or(schema::ModelChoice::Full) {
        schema::ModelChoice::Full => match raw.modes {
            Some(_) => Err(field_err(
                "model.modes",
                "a value",
                "needs model.kind = \"reduced\"",
            )),
            None => Ok(ModelKind::Full),
        },
        schema::ModelChoice::Reduced => {
            let modes = count("model.modes", raw.modes, 3, 1..=MAX_CELLS / 2)?;
            if modes > nodes / 2 {
                return Err(field_err(
                    "model.modes",
                    modes,
                    if nodes < 2 {
                        "needs at least 2 cells"
                    } else {
                        "must not exceed the grid's nodes / 2 (discretization.cells / 2 on the staggered grid, cells at order 4): the bending modes per plane the grid resolves"
                    },
                ));
            }
            Ok(ModelKind::Reduced {
                modes_per_plane: modes,
            })
        }
    }
}

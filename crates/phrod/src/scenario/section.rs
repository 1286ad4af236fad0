//! Validation of each section of a scenario file into its domain value: `[rod]` into a
//! [`Rod`], `[piezo]` into the tube and its amplifier, `[control]` with `[reference]` and
//! `[[disturbance]]` into the loop's settings. Every error is a [`ScenarioError`] that names the
//! dotted field, the value and what is expected.

use super::field::{count, field_err, finite3, positive};
use super::schema::{self, RawRod};
use super::{quoted, ScenarioError};
use crate::actuator::{PiezoError, PiezoTube};
use crate::rod::{Damping, Rod, RodBuilder, RodError, SegmentSpec};
use crate::signal::Signal;
use std::path::Path;

impl TryFrom<&RawRod> for Rod {
    type Error = ScenarioError;

    /// `[rod]` and `[rod.damping]`: the preset, then every key given over it.
    fn try_from(raw: &RawRod) -> Result<Self, ScenarioError> {
        let r = raw;
        let mut b = match r.preset {
            None => RodBuilder::new(),
            Some(schema::RodPreset::PaperFiber) => RodBuilder::paper_fiber(),
        };
        if let Some(v) = r.length_m {
            b = b.length(v);
        }
        if !r.segment.is_empty() {
            let specs = r
                .segment
                .iter()
                .enumerate()
                .map(|(i, s)| segment(s, i + 1))
                .collect::<Result<Vec<_>, _>>()?;
            b = b.segments(specs);
        }
        if let Some(t) = &r.tip_mass {
            let mass = t.mass_kg.ok_or(RodError::Missing {
                field: "tip_mass.mass_kg",
            })?;
            b = b.tip_body(mass, t.rotary_inertia_kg_m2.unwrap_or([0.0; 3]));
        }
        match (
            r.radius_m,
            r.area_m2,
            r.second_moments_m4,
            r.torsion_constant_m4,
        ) {
            _ if !r.segment.is_empty() => {
                for (field, given) in [
                    ("rod.radius_m", r.radius_m.is_some()),
                    ("rod.area_m2", r.area_m2.is_some()),
                    ("rod.second_moments_m4", r.second_moments_m4.is_some()),
                    ("rod.torsion_constant_m4", r.torsion_constant_m4.is_some()),
                ] {
                    if given {
                        return Err(field_err(
                            field,
                            "a value",
                            "cannot be given with [[rod.segment]]: each segment gives its own section",
                        ));
                    }
                }
                // a preset's section (and length) give way to the segments
                b = b.clear_section();
                if r.length_m.is_none() {
                    b = b.clear_length();
                }
            }
            (Some(rad), None, None, None) => b = b.radius(rad),
            (None, Some(a), Some(i), Some(j)) => b = b.section(a, i, j),
            (None, None, None, None) if r.preset.is_some() => {}
            (None, None, None, None) => return Err(RodError::Missing { field: "radius_m" }.into()),
            _ => return Err(field_err(
                "rod.radius_m",
                "a mix",
                "or all of area_m2, second_moments_m4, torsion_constant_m4 must be given, not both",
            )),
        }
        if let Some(v) = r.youngs_modulus_pa {
            b = b.youngs_modulus(v);
        }
        if let Some(v) = r.shear_modulus_pa {
            b = b.shear_modulus(v);
        }
        if let Some(v) = r.poisson_ratio {
            b = b.poisson_ratio(v);
        }
        if let Some(v) = r.density_kg_m3 {
            b = b.density(v);
        }
        if let Some(v) = r.shear_coefficient {
            b = b.shear_coefficient(v);
        }
        if let Some(v) = r.rest_shear {
            b = b.rest_shear(v);
        }
        if let Some(v) = r.rest_curvature_per_m {
            b = b.rest_curvature(v);
        }
        let d = &r.damping;
        let mut damping = match d.preset {
            None | Some(schema::DampingPreset::None) => Damping::NONE,
            Some(schema::DampingPreset::PaperLiteral) => Damping::PAPER_LITERAL,
        };
        if let Some(v) = d.kelvin_voigt_shear_extension_n_s {
            damping.shear_extension = v;
        }
        if let Some(v) = d.kelvin_voigt_bending_torsion_n_m2_s {
            damping.bending_torsion = v;
        }
        if let Some(v) = d.air_drag_n_s_per_m2 {
            damping.air_drag = v;
        }
        b = b.damping(damping);
        if let Some(z) = d.first_mode_damping_ratio {
            b = b.first_mode_damping_ratio(z);
        }
        Ok(b.build()?)
    }
}

/// One `[[rod.segment]]` (1-based `index`, for the messages).
fn segment(s: &schema::RawSegment, index: usize) -> Result<SegmentSpec, ScenarioError> {
    let section =
        match (s.area_m2, s.second_moments_m4, s.torsion_constant_m4) {
            (None, None, None) => None,
            (Some(a), Some(i), Some(j)) => Some((a, i, j)),
            _ => return Err(field_err(
                &format!("rod.segment[{index}].area_m2"),
                "a partial section",
                "must come with second_moments_m4 and torsion_constant_m4 (all three, or radius_m)",
            )),
        };
    Ok(SegmentSpec {
        length: s.length_m,
        radius: s.radius_m,
        radius_end: s.radius_end_m,
        section,
        youngs_modulus: s.youngs_modulus_pa,
        shear_modulus: s.shear_modulus_pa,
        density: s.density_kg_m3,
    })
}

/// A signal of the file, or zero where it gives none (files read relative to `base_dir`).
pub(super) fn signal_or_zero(
    spec: &Option<crate::signal::SignalSpec>,
    field: &str,
    base_dir: &Path,
) -> Result<Signal, ScenarioError> {
    Ok(match spec {
        Some(s) => Signal::from_spec(s, field, base_dir)?,
        None => Signal::ZERO,
    })
}

/// `[piezo]`: the tube (preset, then every key given), the amplifier gain and the saturation.
pub(super) fn piezo(p: &schema::RawPiezo) -> Result<(PiezoTube, f64, f64), ScenarioError> {
    let tube = tube(PiezoTube::paper(), p)?;
    let amplifier_gain = p.amplifier_gain.unwrap_or(1.0);
    if !amplifier_gain.is_finite() {
        return Err(field_err(
            "piezo.amplifier_gain",
            amplifier_gain,
            "must be finite",
        ));
    }
    let saturation_v = positive("piezo.saturation_v", p.saturation_v.unwrap_or(f64::MAX))?;
    Ok((tube, amplifier_gain, saturation_v))
}

/// `[control.model]`: the tube the controller believes in, from the plant's tube (or the
/// preset, if one is named) and every key given over it.
pub(super) fn control_model(
    plant: &PiezoTube,
    p: &schema::RawPiezo,
) -> Result<PiezoTube, ScenarioError> {
    for (key, given) in [
        ("amplifier_gain", p.amplifier_gain.is_some()),
        ("saturation_v", p.saturation_v.is_some()),
        ("hysteresis", p.hysteresis.is_some()),
        ("creep", p.creep.is_some()),
    ] {
        if given {
            return Err(field_err(
                &format!("control.model.{key}"),
                "a value",
                "belongs to [piezo] (the drive), not to the controller's linear model of the tube",
            ));
        }
    }
    let start = match p.preset {
        Some(schema::PiezoPreset::Paper) => PiezoTube::paper(),
        None => PiezoTube {
            hysteresis: Default::default(),
            creep: Default::default(),
            ..plant.clone()
        },
    };
    tube(start, p).map_err(|e| match e {
        ScenarioError::Piezo(e) => ScenarioError::Parse(format!("[control.model]: {e}")),
        other => other,
    })
}

/// `[compensation]`: the feedforward for `tube`, inverting the plant's hysteresis and creep
/// (`"plant"`, the default), none of it (`"none"`), or a model given in the table.
pub(super) fn compensation(
    c: &schema::RawCompensation,
    tube: &PiezoTube,
) -> Result<crate::actuator::Compensator, ScenarioError> {
    let hysteresis = compensated(
        &c.hysteresis,
        "compensation.hysteresis",
        &tube.hysteresis,
        hysteresis_of,
    )?;
    let creep = compensated(&c.creep, "compensation.creep", &tube.creep, creep_of)?;
    for (field, kf) in [
        ("piezo.force_factor_n_per_v[0]", tube.axis1.force_factor),
        ("piezo.force_factor_n_per_v[1]", tube.axis2.force_factor),
    ] {
        if kf == 0.0 {
            return Err(field_err(
                field,
                kf,
                "must not be 0 with [compensation]: the feedforward divides the force it needs by it",
            ));
        }
    }
    if hysteresis.is_empty() && creep.is_empty() {
        return Err(field_err(
            "compensation",
            "a table",
            "compensates nothing: the plant has no [piezo.hysteresis] or [piezo.creep] and no model is given",
        ));
    }
    Ok(crate::actuator::Compensator::new(tube, hysteresis, creep))
}

/// One effect's model under `[compensation]`: the plant's (absent or `"plant"`), none
/// (`"none"`), or the table's, read by `read`.
fn compensated<R, M: Clone + Default>(
    choice: &Option<schema::RawCompensated<R>>,
    field: &str,
    plant: &M,
    read: fn(&R, &str) -> Result<M, ScenarioError>,
) -> Result<M, ScenarioError> {
    use schema::RawCompensated as C;
    match choice {
        None => Ok(plant.clone()),
        Some(C::Named(n)) if n == "plant" => Ok(plant.clone()),
        Some(C::Named(n)) if n == "none" => Ok(M::default()),
        Some(C::Named(other)) => Err(field_err(
            field,
            quoted(other),
            "must be \"plant\", \"none\" or a table of the model's elements",
        )),
        Some(C::Model(m)) => read(m, field),
    }
}

/// A hysteresis model from its table, validated; errors name `prefix`.
fn hysteresis_of(
    h: &schema::RawHysteresis,
    prefix: &str,
) -> Result<crate::actuator::Hysteresis, ScenarioError> {
    let model = crate::actuator::Hysteresis {
        stiffness: h.stiffness_n_per_m.clone(),
        threshold: h.threshold_n.clone(),
        slip_time: h.slip_time_s,
    };
    if model.is_empty() {
        return Err(field_err(
            &format!("{prefix}.stiffness_n_per_m"),
            "[]",
            "must list at least one element (leave the table out for none)",
        ));
    }
    model.validate().map_err(|e| element_err(e, prefix))?;
    Ok(model)
}

/// A creep model from its table, validated; errors name `prefix`.
fn creep_of(c: &schema::RawCreep, prefix: &str) -> Result<crate::actuator::Creep, ScenarioError> {
    let model = crate::actuator::Creep {
        stiffness: c.stiffness_n_per_m.clone(),
        time_constant: c.time_constant_s.clone(),
    };
    if model.is_empty() {
        return Err(field_err(
            &format!("{prefix}.stiffness_n_per_m"),
            "[]",
            "must list at least one element (leave the table out for none)",
        ));
    }
    model.validate().map_err(|e| element_err(e, prefix))?;
    Ok(model)
}

/// An element error with its field under `prefix` (`piezo.hysteresis`, ...).
fn element_err(mut e: crate::actuator::ElementError, prefix: &str) -> ScenarioError {
    let head = prefix.rsplit_once('.').map_or("", |(h, _)| h);
    e.field = if head.is_empty() {
        e.field
    } else {
        format!("{head}.{}", e.field)
    };
    ScenarioError::Piezo(PiezoError::Element(e))
}

/// `start` with every tube key of `p` over it, validated.
fn tube(start: PiezoTube, p: &schema::RawPiezo) -> Result<PiezoTube, ScenarioError> {
    let mut tube = match p.preset {
        None => start,
        Some(schema::PiezoPreset::Paper) => PiezoTube::paper(),
    };
    if let Some(v) = p.mass_kg {
        tube.mass = v;
    }
    if let Some([a, b]) = p.stiffness_n_per_m {
        tube.axis1.stiffness = a;
        tube.axis2.stiffness = b;
    }
    if let Some([a, b]) = p.damping_n_s_per_m {
        tube.axis1.damping = a;
        tube.axis2.damping = b;
    }
    if let Some([a, b]) = p.force_factor_n_per_v {
        tube.axis1.force_factor = a;
        tube.axis2.force_factor = b;
    }
    if let Some(v) = p.misalignment_rad {
        tube.misalignment_rad = v;
    }
    if let Some(v) = p.damping_xy_n_s_per_m {
        tube.damping_xy = v;
    }
    if let Some(h) = &p.hysteresis {
        tube.hysteresis = hysteresis_of(h, "piezo.hysteresis")?;
    }
    if let Some(c) = &p.creep {
        tube.creep = creep_of(c, "piezo.creep")?;
    }
    tube.validate()?;
    Ok(tube)
}

/// The output regulator's internal model: `control.regulator_frequencies_hz` on both axes, or
/// each axis' reference frequencies; every frequency below the Nyquist frequency of the loop.
fn internal_model(
    c: &schema::RawControl,
    reference: &crate::control::Reference,
    rate_hz: f64,
    unit: f64,
    k_tilde: f64,
) -> Result<crate::control::InternalModel, ScenarioError> {
    // each frequency below the loop's Nyquist frequency; each axis' list sorted, no repeats
    let below_nyquist = |field: &str, value: String, f: f64| {
        if f < 0.5 * rate_hz {
            Ok(())
        } else {
            Err(field_err(
                field,
                value,
                "must be below the loop's Nyquist frequency control.rate_hz / 2",
            ))
        }
    };
    let sorted = |mut f: Vec<f64>| {
        f.sort_by(f64::total_cmp);
        f.dedup();
        f
    };
    let frequencies_hz = match &c.regulator_frequencies_hz {
        Some(list) => {
            if list.is_empty() {
                return Err(field_err(
                    "control.regulator_frequencies_hz",
                    "[]",
                    "must list at least one frequency",
                ));
            }
            for (i, f) in list.iter().enumerate() {
                let field = format!("control.regulator_frequencies_hz[{i}]");
                positive(&field, *f)?;
                below_nyquist(&field, f.to_string(), *f)?;
            }
            let list = sorted(list.clone());
            [list.clone(), list]
        }
        None => {
            let axes = match reference {
                crate::control::Reference::Axes(axes) => [0, 1].map(|a| {
                    sorted(
                        axes[a]
                            .periodic_frequencies_hz()
                            .into_iter()
                            .filter(|f| *f > 0.0)
                            .collect(),
                    )
                }),
                _ => [Vec::new(), Vec::new()],
            };
            if axes.iter().all(|f| f.is_empty()) {
                return Err(field_err(
                    "control.regulator_frequencies_hz",
                    "none",
                    "must be given when the reference has no sines (set points, spirals, ramps)",
                ));
            }
            for f in axes.iter().flatten() {
                below_nyquist("reference", format!("a sine of {f} Hz"), *f)?;
            }
            axes
        }
    };
    for list in &frequencies_hz {
        if list.len() > super::MAX_REGULATOR_FREQUENCIES {
            return Err(field_err(
                "control.regulator_frequencies_hz",
                format!("{} frequencies on an axis", list.len()),
                format!(
                    "must hold at most {} distinct frequencies per axis",
                    super::MAX_REGULATOR_FREQUENCIES
                ),
            ));
        }
    }
    // default: the shaped stiffness K~ (docs/model.md, Output regulation)
    let integral = matches!(
        c.law,
        Some(
            schema::LawChoice::OutputRegulationIntegral
                | schema::LawChoice::OutputRegulationIntegralMatched
        )
    );
    let stiffness_n_per_m = match c.regulator_stiffness {
        Some(k) => positive("control.regulator_stiffness", k)? * unit,
        // the kept spring makes the tube hundreds of times stiffer than IDA-PBC's K~: no
        // default converges in a useful time, and too much destabilizes the fiber's mode
        None if integral => {
            return Err(field_err(
                "control.regulator_stiffness",
                "none",
                "must be given with an integral output regulator: about K~ times the tube's stiffness over IDA-PBC's at the frequency (|K + i w b~| / |K~ + i w b~|), checked with phrod margins",
            ))
        }
        None => positive(
            "control.regulator_stiffness (default: control.k_tilde)",
            k_tilde,
        )?,
    };
    let phase = match c.regulator_phase {
        None | Some(schema::PhaseChoice::Passive) => crate::control::RegulatorPhase::Passive,
        Some(schema::PhaseChoice::Aligned) => crate::control::RegulatorPhase::Aligned,
    };
    // (aligned phases come from the plant's linearization, once the scenario is built)
    let phases_rad = [0, 1].map(|a| vec![0.0; frequencies_hz[a].len()]);
    Ok(crate::control::InternalModel {
        frequencies_hz,
        stiffness_n_per_m,
        phase,
        phases_rad,
    })
}

/// The most points a spiral reference may have.
const MAX_SPIRAL_POINTS: i64 = 1_000_000;

/// Validate `[control]`, `[reference]` and `[[disturbance]]`.
pub(super) fn control(
    c: &schema::RawControl,
    plant: &PiezoTube,
    reference: Option<&schema::RawReference>,
    disturbances: &[schema::RawDisturbance],
    base_dir: &Path,
) -> Result<crate::control::ClosedLoopSettings, ScenarioError> {
    use crate::control::{ClosedLoopSettings, EstimatorKind, SensorNoise};
    use schema::{EstimatorChoice, LawChoice, StiffnessUnit};
    let unit = match c.k_tilde_unit {
        None | Some(StiffnessUnit::NewtonPerMetre) => 1.0,
        Some(StiffnessUnit::MilliNewtonPerMetre) => 1e-3,
    };
    let nonneg = |field: &str, v: f64| -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(field_err(field, v, "must be a finite number >= 0"))
        }
    };
    let k_tilde = nonneg("control.k_tilde", c.k_tilde.unwrap_or(0.0))? * unit;
    let b_tilde = nonneg(
        "control.b_tilde_n_s_per_m",
        c.b_tilde_n_s_per_m.unwrap_or(1.0),
    )?;
    let controller = super::law::controller(c, k_tilde, b_tilde)?;
    let estimator = match c
        .velocity_estimator
        .unwrap_or(EstimatorChoice::FilteredDifference)
    {
        EstimatorChoice::FilteredDifference => EstimatorKind::FilteredDifference {
            cutoff_hz: positive(
                "control.estimator_cutoff_hz",
                c.estimator_cutoff_hz.unwrap_or(500.0),
            )?,
        },
        EstimatorChoice::Observer => EstimatorKind::Observer {
            bandwidth_hz: positive(
                "control.observer_bandwidth_hz",
                c.observer_bandwidth_hz.unwrap_or(500.0),
            )?,
        },
        EstimatorChoice::True => EstimatorKind::True,
    };
    let rate_hz = positive("control.rate_hz", c.rate_hz.unwrap_or(10_000.0))?;
    let noise = SensorNoise {
        piezo_std: nonneg("control.noise_piezo_m", c.noise_piezo_m.unwrap_or(0.0))?,
        tip_std: nonneg("control.noise_tip_m", c.noise_tip_m.unwrap_or(0.0))?,
        seed: c.seed.unwrap_or(1),
    };
    let delay_samples = count(
        "control.delay_samples",
        c.delay_samples,
        0,
        0..=super::MAX_DELAY_SAMPLES,
    )?;
    let reference = reference_of(reference, base_dir)?;
    let list = disturbances_of(disturbances)?;
    let regulated = matches!(
        c.law,
        Some(
            LawChoice::OutputRegulation
                | LawChoice::OutputRegulationMatched
                | LawChoice::OutputRegulationIntegral
                | LawChoice::OutputRegulationIntegralMatched
        )
    );
    let internal_model = if regulated {
        Some(internal_model(c, &reference, rate_hz, unit, k_tilde)?)
    } else {
        for (key, given) in [
            (
                "regulator_frequencies_hz",
                c.regulator_frequencies_hz.is_some(),
            ),
            ("regulator_stiffness", c.regulator_stiffness.is_some()),
            ("regulator_phase", c.regulator_phase.is_some()),
        ] {
            if given {
                return Err(field_err(
                    &format!("control.{key}"),
                    "a value",
                    "needs an output-regulation law (\"output_regulation\", \"output_regulation_integral\" or their \"_matched\" forms)",
                ));
            }
        }
        None
    };
    Ok(ClosedLoopSettings {
        internal_model,
        controller,
        estimator,
        rate_hz,
        noise,
        delay_samples,
        reference,
        disturbances: list,
        model: c
            .model
            .as_ref()
            .map(|m| control_model(plant, m))
            .transpose()?,
        uncertainty: c
            .uncertainty
            .as_ref()
            .map(super::law::uncertainty)
            .transpose()?,
    })
}

/// `[reference]`: x/y signals, set points or a spiral (one kind at most).
fn reference_of(
    reference: Option<&schema::RawReference>,
    base_dir: &Path,
) -> Result<crate::control::Reference, ScenarioError> {
    use crate::control::Reference;
    let r = reference.cloned().unwrap_or_default();
    let given = [
        r.x.is_some() || r.y.is_some(),
        r.set_points.is_some(),
        r.spiral.is_some(),
    ]
    .iter()
    .filter(|b| **b)
    .count();
    if given > 1 {
        return Err(field_err(
            "reference",
            "several kinds",
            "must be one of x/y signals, set_points or spiral",
        ));
    }
    Ok(if let Some(points) = &r.set_points {
        if points.is_empty() {
            return Err(field_err(
                "reference.set_points",
                "[]",
                "must have at least one row [start_s, x_m, y_m]",
            ));
        }
        let mut rows = Vec::new();
        for (i, [t, x, y]) in points.iter().copied().enumerate() {
            let [t, x, y] = finite3(&format!("reference.set_points[{i}]"), [t, x, y])?;
            if rows
                .last()
                .is_some_and(|(t0, _): &(f64, [f64; 2])| t <= *t0)
            {
                return Err(field_err(
                    &format!("reference.set_points[{i}]"),
                    t,
                    "start times must increase",
                ));
            }
            rows.push((t, [x, y]));
        }
        Reference::SetPoints(rows)
    } else if let Some(sp) = &r.spiral {
        if !(2..=MAX_SPIRAL_POINTS).contains(&sp.points) {
            return Err(field_err(
                "reference.spiral.points",
                sp.points,
                "must lie in 2..=1000000",
            ));
        }
        let [radius, angle, hold] = finite3(
            "reference.spiral",
            [sp.radius_m, sp.max_angle_rad, sp.hold_s],
        )?;
        positive("reference.spiral.hold_s", hold)?;
        Reference::spiral(sp.points as usize, radius, angle, hold, sp.start_s)
    } else {
        Reference::Axes([
            signal_or_zero(&r.x, "reference.x", base_dir)?,
            signal_or_zero(&r.y, "reference.y", base_dir)?,
        ])
    })
}

/// `[[disturbance]]`: forces on the tube or the tip over a window.
fn disturbances_of(
    disturbances: &[schema::RawDisturbance],
) -> Result<Vec<crate::control::Disturbance>, ScenarioError> {
    use crate::control::{Disturbance, DisturbanceTarget};
    use schema::TargetChoice;
    let mut list = Vec::new();
    for (i, d) in disturbances.iter().enumerate() {
        let target = match d.target {
            TargetChoice::Piezo => DisturbanceTarget::Piezo,
            TargetChoice::Tip => DisturbanceTarget::Tip,
        };
        let [fx, fy, start] = finite3(
            &format!("disturbance[{i}]"),
            [d.force_n[0], d.force_n[1], d.start_s],
        )?;
        let duration = match d.duration_s {
            Some(v) => Some(positive(&format!("disturbance[{i}].duration_s"), v)?),
            None => None,
        };
        list.push(Disturbance {
            target,
            force: [fx, fy],
            start,
            duration,
        });
    }
    Ok(list)
}

/// `[imaging]`: the target (read now, relative to `base_dir`), the grid and the optics; the
/// frames are checked against the run in [`super::Scenario::check`].
pub(super) fn imaging(
    raw: &schema::RawImaging,
    base_dir: &Path,
) -> Result<crate::imaging::ImagingSettings, ScenarioError> {
    use crate::imaging::{Gray, ImagingSettings, Target};
    let target = match raw.target.as_deref() {
        None | Some("chart") => Target::Chart,
        Some(file) => {
            let path = base_dir.join(file);
            let image = Gray::read_png(&path).map_err(|e| {
                ScenarioError::Parse(format!(
                    "scenario field `imaging.target` must be \"chart\" or a readable PNG file: {e}"
                ))
            })?;
            Target::Image {
                name: file.to_string(),
                image,
            }
        }
    };
    let pixels = count("imaging.pixels", raw.pixels, 128, 16..=2048)?;
    let optional_positive = |field: &str, v: Option<f64>| -> Result<Option<f64>, ScenarioError> {
        v.map(|v| positive(field, v)).transpose()
    };
    let frame_s = positive(
        "imaging.frame_s",
        raw.frame_s.ok_or_else(|| {
            field_err(
                "imaging.frame_s",
                "nothing",
                "is required (the frame time, s)",
            )
        })?,
    )?;
    Ok(ImagingSettings {
        target,
        pixels,
        field_of_view_m: optional_positive("imaging.field_of_view_m", raw.field_of_view_m)?,
        magnification: positive("imaging.magnification", raw.magnification.unwrap_or(1.0))?,
        pixel_clock_hz: optional_positive("imaging.pixel_clock_hz", raw.pixel_clock_hz)?,
        frame_s,
        frame_start_s: raw
            .frame_start_s
            .map(|v| non_negative_time("imaging.frame_start_s", v))
            .transpose()?,
        calibration_start_s: raw
            .calibration_start_s
            .map(|v| non_negative_time("imaging.calibration_start_s", v))
            .transpose()?,
    })
}

fn non_negative_time(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(field_err(field, v, "must be a finite time >= 0 (s)"))
    }
}

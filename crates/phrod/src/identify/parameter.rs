//! The parameters identification fits: which scenario value each one is, how it is read from
//! and written into a scenario, and its start, bounds and scaling.

use crate::scenario::overrides::Override;
use crate::scenario::Scenario;
use serde::Serialize;

/// A parameter that can be fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ParameterKind {
    /// Bse diagonal entry 0..3, N s.
    ShearExtension(usize),
    /// Bbt diagonal entry 0..3, N m^2 s.
    BendingTorsion(usize),
    /// Tube mass, kg.
    PiezoMass,
    /// Tube stiffness (both axes), N/m.
    PiezoStiffness,
    /// Tube damping (both axes), N s/m.
    PiezoDamping,
    /// Force factor (both axes), N/V.
    PiezoForceFactor,
    /// Young's modulus of the rod, Pa.
    YoungsModulus,
    /// Total stiffness of the tube's slip elements, N/m (each element's width f_i / k_i kept).
    HysteresisStiffness,
    /// Largest slip threshold, N (the others in proportion).
    HysteresisThreshold,
    /// Slip relaxation time, s.
    HysteresisSlipTime,
    /// Total creep compliance, m/N (the elements' shares kept).
    CreepCompliance,
    /// Shortest creep time constant, s (the others in proportion).
    CreepTime,
}

impl ParameterKind {
    /// Every parameter, in the order of the documentation.
    pub const ALL: [ParameterKind; 16] = [
        Self::ShearExtension(0),
        Self::ShearExtension(1),
        Self::ShearExtension(2),
        Self::BendingTorsion(0),
        Self::BendingTorsion(1),
        Self::BendingTorsion(2),
        Self::PiezoMass,
        Self::PiezoStiffness,
        Self::PiezoDamping,
        Self::PiezoForceFactor,
        Self::YoungsModulus,
        Self::HysteresisStiffness,
        Self::HysteresisThreshold,
        Self::HysteresisSlipTime,
        Self::CreepCompliance,
        Self::CreepTime,
    ];
    /// The parameter of a configuration name: its dotted key or its older name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.key() == name || k.alias() == name)
    }
    /// The parameter's name: the scenario key it sets, as `--set` and sweeps name it; an
    /// entry of an array key carries its index (`[0]`). The hysteresis and creep tables are
    /// scaled as a whole: the value is their sum, largest or shortest entry, or the chain's
    /// compliance (see each variant).
    pub fn key(self) -> &'static str {
        match self {
            Self::ShearExtension(0) => "rod.damping.kelvin_voigt_shear_extension_n_s[0]",
            Self::ShearExtension(1) => "rod.damping.kelvin_voigt_shear_extension_n_s[1]",
            Self::ShearExtension(_) => "rod.damping.kelvin_voigt_shear_extension_n_s[2]",
            Self::BendingTorsion(0) => "rod.damping.kelvin_voigt_bending_torsion_n_m2_s[0]",
            Self::BendingTorsion(1) => "rod.damping.kelvin_voigt_bending_torsion_n_m2_s[1]",
            Self::BendingTorsion(_) => "rod.damping.kelvin_voigt_bending_torsion_n_m2_s[2]",
            Self::PiezoMass => "piezo.mass_kg",
            Self::PiezoStiffness => "piezo.stiffness_n_per_m",
            Self::PiezoDamping => "piezo.damping_n_s_per_m",
            Self::PiezoForceFactor => "piezo.force_factor_n_per_v",
            Self::YoungsModulus => "rod.youngs_modulus_pa",
            Self::HysteresisStiffness => "piezo.hysteresis.stiffness_n_per_m",
            Self::HysteresisThreshold => "piezo.hysteresis.threshold_n",
            Self::HysteresisSlipTime => "piezo.hysteresis.slip_time_s",
            Self::CreepCompliance => "piezo.creep.stiffness_n_per_m",
            Self::CreepTime => "piezo.creep.time_constant_s",
        }
    }
    /// The older configuration name, still read (an alias of [`Self::key`]).
    pub fn alias(self) -> &'static str {
        match self {
            Self::ShearExtension(0) => "kelvin_voigt_shear_x",
            Self::ShearExtension(1) => "kelvin_voigt_shear_y",
            Self::ShearExtension(_) => "kelvin_voigt_extension",
            Self::BendingTorsion(0) => "kelvin_voigt_bending_x",
            Self::BendingTorsion(1) => "kelvin_voigt_bending_y",
            Self::BendingTorsion(_) => "kelvin_voigt_torsion",
            Self::PiezoMass => "piezo_mass_kg",
            Self::PiezoStiffness => "piezo_stiffness_n_per_m",
            Self::PiezoDamping => "piezo_damping_n_s_per_m",
            Self::PiezoForceFactor => "piezo_force_factor_n_per_v",
            Self::YoungsModulus => "youngs_modulus_pa",
            Self::HysteresisStiffness => "piezo_hysteresis_stiffness_n_per_m",
            Self::HysteresisThreshold => "piezo_hysteresis_threshold_n",
            Self::HysteresisSlipTime => "piezo_hysteresis_slip_time_s",
            Self::CreepCompliance => "piezo_creep_compliance_m_per_n",
            Self::CreepTime => "piezo_creep_time_constant_s",
        }
    }
    /// Whether it is a damping coefficient (fitted in log space by default).
    pub fn is_damping(self) -> bool {
        matches!(
            self,
            Self::ShearExtension(_)
                | Self::BendingTorsion(_)
                | Self::PiezoDamping
                | Self::HysteresisSlipTime
                | Self::CreepTime
        )
    }
    /// Set the parameter in a scenario.
    pub fn apply(self, s: &mut Scenario, v: f64) {
        let drive = s.drive.as_mut();
        match self {
            Self::ShearExtension(i) => s.rod.damping.shear_extension[i] = v,
            Self::BendingTorsion(i) => s.rod.damping.bending_torsion[i] = v,
            Self::YoungsModulus => {
                let ratio = s.rod.shear_modulus / s.rod.youngs_modulus;
                s.rod.youngs_modulus = v;
                s.rod.shear_modulus = ratio * v;
            }
            Self::PiezoMass => {
                if let Some(d) = drive {
                    d.tube.mass = v;
                }
            }
            Self::PiezoStiffness => {
                if let Some(d) = drive {
                    d.tube.axis1.stiffness = v;
                    d.tube.axis2.stiffness = v;
                }
            }
            Self::PiezoDamping => {
                if let Some(d) = drive {
                    d.tube.axis1.damping = v;
                    d.tube.axis2.damping = v;
                }
            }
            Self::PiezoForceFactor => {
                if let Some(d) = drive {
                    d.tube.axis1.force_factor = v;
                    d.tube.axis2.force_factor = v;
                }
            }
            Self::HysteresisStiffness
            | Self::HysteresisThreshold
            | Self::HysteresisSlipTime
            | Self::CreepCompliance
            | Self::CreepTime => {
                if let Some(d) = drive {
                    let t = &mut d.tube;
                    match self {
                        Self::HysteresisStiffness => t.hysteresis.set_total_stiffness(v),
                        Self::HysteresisThreshold => t.hysteresis.set_max_threshold(v),
                        Self::HysteresisSlipTime => t.hysteresis.slip_time = v,
                        Self::CreepCompliance => t.creep.set_compliance(v),
                        _ => t.creep.set_shortest_time(v),
                    }
                    // a compensator that inverts the plant's model keeps its own (identified
                    // or given) model: the parameter is the plant's
                }
            }
        }
    }
    /// Whether the scenario has this parameter (piezo parameters need `[piezo]`, hysteresis
    /// and creep parameters its elements).
    pub fn applies_to(self, s: &Scenario) -> bool {
        let tube = s.drive.as_ref().map(|d| &d.tube);
        match self {
            Self::PiezoMass
            | Self::PiezoStiffness
            | Self::PiezoDamping
            | Self::PiezoForceFactor => tube.is_some(),
            Self::HysteresisStiffness | Self::HysteresisThreshold | Self::HysteresisSlipTime => {
                tube.is_some_and(|t| !t.hysteresis.is_empty())
            }
            Self::CreepCompliance | Self::CreepTime => tube.is_some_and(|t| !t.creep.is_empty()),
            _ => true,
        }
    }
    /// What a scenario needs for this parameter, in words.
    pub fn needs(self) -> &'static str {
        match self {
            Self::HysteresisStiffness | Self::HysteresisThreshold | Self::HysteresisSlipTime => {
                "[piezo.hysteresis]"
            }
            Self::CreepCompliance | Self::CreepTime => "[piezo.creep]",
            _ => "[piezo]",
        }
    }
}

/// The scenario keys that carry the values of `kinds` in `fitted` (a scenario whose fields
/// [`ParameterKind::apply`] set), as overrides: what a candidate changes in its experiment's
/// file, validated as `--set` would, and what the identified fragment writes. Damping
/// coefficients are written whole (both arrays, the first-mode ratio and the preset set to
/// add nothing), so that an entry fitted is the coefficient the rod has; the tube's per-axis
/// arrays get the value on both axes; the hysteresis and creep tables their scaled entries.
pub fn written(kinds: &[ParameterKind], fitted: &Scenario) -> Vec<Override> {
    use ParameterKind as K;
    let set = |key: &str, value: toml::Value| Override::new(key, value);
    let list = |v: &[f64]| toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect());
    let has = |f: fn(&K) -> bool| kinds.iter().any(f);
    let mut out = Vec::new();
    if has(|k| matches!(k, K::YoungsModulus)) {
        out.push(set(
            K::YoungsModulus.key(),
            fitted.rod.youngs_modulus.into(),
        ));
    }
    if has(|k| matches!(k, K::ShearExtension(_) | K::BendingTorsion(_))) {
        let d = &fitted.rod.damping;
        out.push(set("rod.damping.preset", "none".into()));
        out.push(set("rod.damping.first_mode_damping_ratio", 0.0.into()));
        out.push(set(
            "rod.damping.kelvin_voigt_shear_extension_n_s",
            list(&d.shear_extension),
        ));
        out.push(set(
            "rod.damping.kelvin_voigt_bending_torsion_n_m2_s",
            list(&d.bending_torsion),
        ));
    }
    let Some(tube) = fitted.drive.as_ref().map(|d| &d.tube) else {
        return out;
    };
    let axes = |f: fn(&crate::actuator::PiezoAxis) -> f64| list(&[f(&tube.axis1), f(&tube.axis2)]);
    for kind in kinds {
        match kind {
            K::PiezoMass => out.push(set(kind.key(), tube.mass.into())),
            K::PiezoStiffness => out.push(set(kind.key(), axes(|a| a.stiffness))),
            K::PiezoDamping => out.push(set(kind.key(), axes(|a| a.damping))),
            K::PiezoForceFactor => out.push(set(kind.key(), axes(|a| a.force_factor))),
            _ => {}
        }
    }
    if has(|k| {
        matches!(
            k,
            K::HysteresisStiffness | K::HysteresisThreshold | K::HysteresisSlipTime
        )
    }) {
        let h = &tube.hysteresis;
        out.push(set(
            "piezo.hysteresis.stiffness_n_per_m",
            list(&h.stiffness),
        ));
        out.push(set("piezo.hysteresis.threshold_n", list(&h.threshold)));
        out.push(set("piezo.hysteresis.slip_time_s", h.slip_time.into()));
    }
    if has(|k| matches!(k, K::CreepCompliance | K::CreepTime)) {
        let c = &tube.creep;
        out.push(set("piezo.creep.stiffness_n_per_m", list(&c.stiffness)));
        out.push(set("piezo.creep.time_constant_s", list(&c.time_constant)));
    }
    out
}

/// A parameter to fit: initial value and bounds (SI), scaling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParameter {
    /// Which.
    pub kind: ParameterKind,
    /// Initial value.
    pub initial: f64,
    /// Lower bound (> 0).
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Fit in log space.
    pub log: bool,
}

impl FitParameter {
    pub(super) fn scaled(&self, v: f64) -> f64 {
        if self.log {
            v.ln()
        } else {
            v / self.initial
        }
    }
    pub(super) fn unscaled(&self, t: f64) -> f64 {
        let v = if self.log { t.exp() } else { t * self.initial };
        v.clamp(self.lower, self.upper)
    }
}

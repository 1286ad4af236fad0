//! The parameters identification fits: which scenario value each one is, how it is read from
//! and written into a scenario, and its start, bounds and scaling.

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
    /// Parse a name used in configuration files.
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
    /// The parameter of a configuration name.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "kelvin_voigt_shear_x" => Self::ShearExtension(0),
            "kelvin_voigt_shear_y" => Self::ShearExtension(1),
            "kelvin_voigt_extension" => Self::ShearExtension(2),
            "kelvin_voigt_bending_x" => Self::BendingTorsion(0),
            "kelvin_voigt_bending_y" => Self::BendingTorsion(1),
            "kelvin_voigt_torsion" => Self::BendingTorsion(2),
            "piezo_mass_kg" => Self::PiezoMass,
            "piezo_stiffness_n_per_m" => Self::PiezoStiffness,
            "piezo_damping_n_s_per_m" => Self::PiezoDamping,
            "piezo_force_factor_n_per_v" => Self::PiezoForceFactor,
            "youngs_modulus_pa" => Self::YoungsModulus,
            "piezo_hysteresis_stiffness_n_per_m" => Self::HysteresisStiffness,
            "piezo_hysteresis_threshold_n" => Self::HysteresisThreshold,
            "piezo_hysteresis_slip_time_s" => Self::HysteresisSlipTime,
            "piezo_creep_compliance_m_per_n" => Self::CreepCompliance,
            "piezo_creep_time_constant_s" => Self::CreepTime,
            _ => return None,
        })
    }
    /// The configuration name.
    pub fn name(self) -> &'static str {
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

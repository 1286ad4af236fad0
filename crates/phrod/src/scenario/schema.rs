//! The raw TOML schema of a scenario file. Every key is documented in `docs/scenarios.md`;
//! unknown keys are rejected by name (`deny_unknown_fields`). Validation into domain types
//! happens in [`super::Scenario::from_raw (in `validate`)`].

use serde::Deserialize;

/// Arrays of a fixed length read exactly: a longer one is refused like a shorter one, not cut
/// (serde's arrays stop reading after their length).
mod exact {
    use serde::de::{Deserializer, Error};
    use serde::Deserialize;

    fn fixed<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
        let len = v.len();
        v.try_into()
            .map_err(|_| E::custom(format!("expected an array of {N} numbers, got {len}")))
    }

    pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        fixed(Vec::<f64>::deserialize(d)?)
    }

    pub fn optional<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[f64; N]>, D::Error> {
        array(d).map(Some)
    }

    pub fn optional_rows<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<Vec<[f64; N]>>, D::Error> {
        Vec::<Vec<f64>>::deserialize(d)?
            .into_iter()
            .map(fixed)
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }
}

/// `rod.preset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum RodPreset {
    PaperFiber,
}

/// `rod.damping.preset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum DampingPreset {
    None,
    PaperLiteral,
}

/// `piezo.preset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum PiezoPreset {
    Paper,
}

/// `control.law`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum LawChoice {
    Idapbc,
    IdapbcMatched,
    OutputRegulation,
    OutputRegulationMatched,
    Integral,
    IntegralMatched,
    OutputRegulationIntegral,
    OutputRegulationIntegralMatched,
    Pd,
    Feedforward,
}

/// `control.regulator_phase`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum PhaseChoice {
    Passive,
    Aligned,
}

/// `control.k_tilde_unit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[allow(missing_docs)]
pub enum StiffnessUnit {
    #[serde(rename = "N/m")]
    NewtonPerMetre,
    #[serde(rename = "mN/m")]
    MilliNewtonPerMetre,
}

/// `control.velocity_estimator`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum EstimatorChoice {
    FilteredDifference,
    Observer,
    True,
}

/// `disturbance.target`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum TargetChoice {
    Piezo,
    Tip,
}

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    /// Name of the run (default: the file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// The rod.
    pub rod: RawRod,
    /// Spatial discretization.
    #[serde(default)]
    pub discretization: RawDiscretization,
    /// Time span and step.
    #[serde(default)]
    pub time: RawTime,
    /// Initial state: a static preload released at t = 0.
    #[serde(default)]
    pub initial: RawLoads,
    /// Loads acting during the run (global frame).
    #[serde(default)]
    pub loads: RawLoads,
    /// Newton solver settings.
    #[serde(default)]
    pub solver: RawSolver,
    /// What to record.
    #[serde(default)]
    pub output: RawOutput,
    /// The piezo tube driving the clamp (absent: the clamp is fixed).
    pub piezo: Option<RawPiezo>,
    /// Which model of the scanner to simulate (default: the full nonlinear one).
    pub model: Option<RawModel>,
    /// Commanded voltages per axis (needs `[piezo]`).
    pub voltage: Option<RawVoltage>,
    /// A sampled-data tip controller (needs `[piezo]`, excludes `[voltage]`).
    pub control: Option<RawControl>,
    /// The tip reference of the controller.
    pub reference: Option<RawReference>,
    /// Disturbances acting during a controlled run.
    #[serde(default)]
    pub disturbance: Vec<RawDisturbance>,
    /// The image the scan makes.
    pub imaging: Option<RawImaging>,
    /// Inverse-model feedforward of the tube's hysteresis and creep (needs `[piezo]`).
    pub compensation: Option<RawCompensation>,
}

/// `[compensation]`: which model the feedforward inverts, per effect.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawCompensation {
    pub hysteresis: Option<RawCompensated<RawHysteresis>>,
    pub creep: Option<RawCompensated<RawCreep>>,
}

/// `"plant"`, `"none"`, or a model of the effect.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
#[allow(missing_docs)]
pub enum RawCompensated<T> {
    Named(String),
    Model(T),
}

/// `[imaging]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawImaging {
    /// "chart" (built in) or the path of a PNG, relative to the scenario file.
    pub target: Option<String>,
    pub pixels: Option<i64>,
    pub field_of_view_m: Option<f64>,
    pub magnification: Option<f64>,
    pub pixel_clock_hz: Option<f64>,
    pub frame_s: Option<f64>,
    pub frame_start_s: Option<f64>,
    pub calibration_start_s: Option<f64>,
}

/// `model.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum ModelChoice {
    Full,
    Reduced,
}

/// `[model]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawModel {
    pub kind: Option<ModelChoice>,
    /// Modes per lateral plane of the reduced model.
    pub modes: Option<i64>,
}

/// `[control]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawControl {
    pub law: Option<LawChoice>,
    pub k_tilde: Option<f64>,
    pub k_tilde_unit: Option<StiffnessUnit>,
    pub b_tilde_n_s_per_m: Option<f64>,
    pub rate_hz: Option<f64>,
    pub velocity_estimator: Option<EstimatorChoice>,
    pub estimator_cutoff_hz: Option<f64>,
    pub observer_bandwidth_hz: Option<f64>,
    pub noise_piezo_m: Option<f64>,
    pub noise_tip_m: Option<f64>,
    pub seed: Option<u64>,
    pub delay_samples: Option<i64>,
    /// The integral law's time constant, s (default b~ / K~).
    pub integral_time_s: Option<f64>,
    /// The output regulator's frequencies, Hz (default: the reference's).
    pub regulator_frequencies_hz: Option<Vec<f64>>,
    /// The stiffness of each internal-model oscillator, in `k_tilde_unit`.
    pub regulator_stiffness: Option<f64>,
    /// How the internal model's output phases are chosen.
    pub regulator_phase: Option<PhaseChoice>,
    /// The tube the law and the estimator are designed on (default: the plant's).
    pub model: Option<RawPiezo>,
    /// The model errors the design is checked against.
    pub uncertainty: Option<RawUncertainty>,
}

/// `[control.uncertainty]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawUncertainty {
    pub stiffness: Option<RawBound>,
    pub force_factor: Option<RawBound>,
    pub mass: Option<RawBound>,
    pub damping: Option<RawBound>,
    pub amplifier_gain: Option<RawBound>,
    pub youngs_modulus: Option<RawBound>,
    pub density: Option<RawBound>,
    pub damping_ratio: Option<RawBound>,
    pub delay_samples: Option<i64>,
    pub random_points: Option<i64>,
    pub seed: Option<u64>,
}

/// One bound of `[control.uncertainty]`: `0.05` (+-5 %), `[-0.05, 0.1]` (relative) or
/// `{ min = .., max = .. }` (absolute, SI).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
#[allow(missing_docs)]
pub enum RawBound {
    Symmetric(f64),
    Relative([f64; 2]),
    Absolute { min: f64, max: f64 },
}

/// `[reference]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawReference {
    pub x: Option<crate::signal::SignalSpec>,
    pub y: Option<crate::signal::SignalSpec>,
    /// Rows [start_s, x_m, y_m].
    #[serde(default, deserialize_with = "exact::optional_rows")]
    pub set_points: Option<Vec<[f64; 3]>>,
    pub spiral: Option<RawSpiral>,
}

/// `[reference.spiral]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawSpiral {
    pub points: i64,
    pub radius_m: f64,
    pub max_angle_rad: f64,
    pub hold_s: f64,
    #[serde(default)]
    pub start_s: f64,
}

/// `[[disturbance]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawDisturbance {
    pub target: TargetChoice,
    #[serde(deserialize_with = "exact::array")]
    pub force_n: [f64; 2],
    pub start_s: f64,
    pub duration_s: Option<f64>,
}

/// `[piezo]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawPiezo {
    /// "paper" (default): Table III in g-mm-ms units.
    pub preset: Option<PiezoPreset>,
    pub mass_kg: Option<f64>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub stiffness_n_per_m: Option<[f64; 2]>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub damping_n_s_per_m: Option<[f64; 2]>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub force_factor_n_per_v: Option<[f64; 2]>,
    pub misalignment_rad: Option<f64>,
    pub damping_xy_n_s_per_m: Option<f64>,
    pub amplifier_gain: Option<f64>,
    pub saturation_v: Option<f64>,
    pub hysteresis: Option<RawHysteresis>,
    pub creep: Option<RawCreep>,
}

/// `[piezo.hysteresis]`: Maxwell-slip elements, the same on both axes.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawHysteresis {
    pub stiffness_n_per_m: Vec<f64>,
    pub threshold_n: Vec<f64>,
    pub slip_time_s: f64,
}

/// `[piezo.creep]`: Kelvin-Voigt elements in series with the stiffness, the same on both axes.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawCreep {
    pub stiffness_n_per_m: Vec<f64>,
    pub time_constant_s: Vec<f64>,
}

/// `[voltage]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawVoltage {
    pub x: Option<crate::signal::SignalSpec>,
    pub y: Option<crate::signal::SignalSpec>,
}

/// `[rod]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawRod {
    /// "paper_fiber": the Table II fiber's geometry and material, each overridable.
    pub preset: Option<RodPreset>,
    pub length_m: Option<f64>,
    pub radius_m: Option<f64>,
    pub area_m2: Option<f64>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub second_moments_m4: Option<[f64; 2]>,
    pub torsion_constant_m4: Option<f64>,
    pub youngs_modulus_pa: Option<f64>,
    pub shear_modulus_pa: Option<f64>,
    pub poisson_ratio: Option<f64>,
    pub density_kg_m3: Option<f64>,
    pub shear_coefficient: Option<f64>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub rest_shear: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub rest_curvature_per_m: Option<[f64; 3]>,
    #[serde(default)]
    pub damping: RawDamping,
    /// `[[rod.segment]]`: the rod as segments from the clamp to the free end.
    #[serde(default)]
    pub segment: Vec<RawSegment>,
    /// `[rod.tip_mass]`: a rigid body at the free end.
    pub tip_mass: Option<RawTipMass>,
}

/// `[[rod.segment]]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawSegment {
    pub length_m: Option<f64>,
    pub radius_m: Option<f64>,
    pub radius_end_m: Option<f64>,
    pub area_m2: Option<f64>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub second_moments_m4: Option<[f64; 2]>,
    pub torsion_constant_m4: Option<f64>,
    pub youngs_modulus_pa: Option<f64>,
    pub shear_modulus_pa: Option<f64>,
    pub density_kg_m3: Option<f64>,
}

/// `[rod.tip_mass]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawTipMass {
    pub mass_kg: Option<f64>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub rotary_inertia_kg_m2: Option<[f64; 3]>,
}

/// `[rod.damping]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawDamping {
    /// "none" (default) or "paper_literal".
    pub preset: Option<DampingPreset>,
    pub first_mode_damping_ratio: Option<f64>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub kelvin_voigt_shear_extension_n_s: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub kelvin_voigt_bending_torsion_n_m2_s: Option<[f64; 3]>,
    pub air_drag_n_s_per_m2: Option<f64>,
}

/// `[discretization]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawDiscretization {
    pub cells: Option<i64>,
    pub order: Option<i64>,
}

/// `[time]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawTime {
    pub duration_s: Option<f64>,
    pub dt_s: Option<DtSpec>,
    pub max_frequency_bias: Option<f64>,
    pub auto_modes: Option<i64>,
}

/// `time.dt_s`: seconds, or "auto".
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
#[allow(missing_docs)]
pub enum DtSpec {
    Seconds(f64),
    Word(String),
}

/// `[initial]` and `[loads]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawLoads {
    #[serde(default, deserialize_with = "exact::optional")]
    pub tip_force_n: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub tip_moment_nm: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact::optional")]
    pub gravity_m_s2: Option<[f64; 3]>,
    /// Only in `[initial]`: find the perpendicular tip force that gives this tip displacement.
    #[serde(default, deserialize_with = "exact::optional")]
    pub tip_displacement_m: Option<[f64; 3]>,
    /// Only in `[initial]`, with `[piezo]`: start in equilibrium under these applied voltages.
    #[serde(default, deserialize_with = "exact::optional")]
    pub settle_voltage_v: Option<[f64; 2]>,
}

/// `[solver]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawSolver {
    pub method: Option<crate::integrate::Method>,
    pub rtol: Option<f64>,
    pub energy_rtol: Option<f64>,
    pub newton_fraction: Option<f64>,
    pub max_iterations: Option<i64>,
    pub static_increments: Option<i64>,
}

/// `[output]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RawOutput {
    pub record_every: Option<i64>,
    pub shape_snapshots: Option<i64>,
}

//! Building a rod: its geometry (a uniform section, or segments), material, damping, rest
//! strains and tip body, each value validated where it is given (docs/model.md, Continuum rod).

use super::model::{Damping, Rod, RodError};
use super::profile::{Section, Segment, SegmentSection, TipBody};

/// Builder of a [`Rod`] (SI units). A circular section is given by [`RodBuilder::radius`];
/// any other by [`RodBuilder::section`].
#[derive(Debug, Clone, Default)]
#[must_use]
pub struct RodBuilder {
    length: Option<f64>,
    radius: Option<f64>,
    section: Option<(f64, [f64; 2], f64)>,
    youngs_modulus: Option<f64>,
    shear_modulus: Option<f64>,
    poisson_ratio: Option<f64>,
    density: Option<f64>,
    shear_coefficient: Option<f64>,
    damping: Option<Damping>,
    first_mode_damping_ratio: Option<f64>,
    rest_shear: Option<[f64; 3]>,
    rest_curvature: Option<[f64; 3]>,
    segments: Vec<SegmentSpec>,
    tip_body: Option<TipBody>,
}

/// One segment as given: each material value left out is the rod's.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SegmentSpec {
    /// Length, m.
    pub length: Option<f64>,
    /// Radius of a circular section, m (at the clamp side if `radius_end` is given).
    pub radius: Option<f64>,
    /// Radius at the free side of a linear taper, m.
    pub radius_end: Option<f64>,
    /// A general section instead of a radius: area (m^2), second moments (m^4), torsion
    /// constant (m^4).
    pub section: Option<(f64, [f64; 2], f64)>,
    /// Young's modulus, Pa.
    pub youngs_modulus: Option<f64>,
    /// Shear modulus, Pa (default: the segment's E with the rod's ratio G/E).
    pub shear_modulus: Option<f64>,
    /// Density, kg/m^3.
    pub density: Option<f64>,
}

impl SegmentSpec {
    /// A uniform circular segment.
    pub fn circle(length: f64, radius: f64) -> Self {
        SegmentSpec {
            length: Some(length),
            radius: Some(radius),
            ..Default::default()
        }
    }
    /// A circular segment whose radius runs linearly from `start` to `end`.
    pub fn taper(length: f64, start: f64, end: f64) -> Self {
        SegmentSpec {
            radius_end: Some(end),
            ..Self::circle(length, start)
        }
    }

    /// Validate against the rod's material (E, G, rho).
    fn build(&self, material: (f64, f64, f64)) -> Result<Segment, RodError> {
        let length = positive(
            "length_m",
            self.length.ok_or(RodError::Missing { field: "length_m" })?,
        )?;
        let section = match (self.radius, self.radius_end, self.section) {
            (Some(r), None, None) => {
                SegmentSection::Uniform(Section::circle(positive("radius_m", r)?))
            }
            (Some(r0), Some(r1), None) => SegmentSection::Taper {
                start: positive("radius_m", r0)?,
                end: positive("radius_end_m", r1)?,
            },
            (None, None, Some((a, [i1, i2], j))) => SegmentSection::Uniform(Section {
                area: positive("area_m2", a)?,
                second_moments: [
                    positive("second_moment_1_m4", i1)?,
                    positive("second_moment_2_m4", i2)?,
                ],
                torsion_constant: positive("torsion_constant_m4", j)?,
            }),
            (None, Some(_), _) => return Err(RodError::Missing { field: "radius_m" }),
            (None, None, None) => return Err(RodError::Missing { field: "radius_m" }),
            (Some(_), _, Some(_)) => {
                return Err(RodError::Conflict {
                    field: "radius_m",
                    other: "area_m2",
                })
            }
        };
        let (e, g, rho) = material;
        let youngs_modulus = positive("youngs_modulus_pa", self.youngs_modulus.unwrap_or(e))?;
        let shear_modulus = positive(
            "shear_modulus_pa",
            self.shear_modulus.unwrap_or(youngs_modulus * g / e),
        )?;
        let density = positive("density_kg_m3", self.density.unwrap_or(rho))?;
        Ok(Segment {
            length,
            section,
            youngs_modulus,
            shear_modulus,
            density,
        })
    }
}

impl RodBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }
    /// The optical fiber of Table II of Perez Ayala et al. (IEEE/ASME Trans. Mechatronics
    /// 28(1), 2023, doi:10.1109/TMECH.2022.3199566): L = 30 mm, r = 126 um, E = 9 GPa,
    /// nu = 0.17 (fused silica), rho = 1930 kg/m^3; geometry and material only, no damping
    /// (the examples add a first-mode damping ratio of 0.005). Every setter called after this
    /// overrides the preset's value.
    pub fn paper_fiber() -> Self {
        Self::new()
            .length(0.030)
            .radius(126e-6)
            .youngs_modulus(9e9)
            .poisson_ratio(0.17)
            .density(1930.0)
    }
    /// Length L, m.
    pub fn length(mut self, v: f64) -> Self {
        self.length = Some(v);
        self
    }
    /// Radius of a circular section, m: A = pi r^2, I1 = I2 = pi r^4 / 4, J = pi r^4 / 2.
    pub fn radius(mut self, v: f64) -> Self {
        self.radius = Some(v);
        self.section = None;
        self
    }
    /// A general section: area (m^2), second moments (m^4), torsion constant (m^4).
    pub fn section(mut self, area: f64, second_moments: [f64; 2], torsion_constant: f64) -> Self {
        self.section = Some((area, second_moments, torsion_constant));
        self.radius = None;
        self
    }
    /// Forget the radius or section given so far (a preset's, when segments replace it).
    pub fn clear_section(mut self) -> Self {
        self.radius = None;
        self.section = None;
        self
    }
    /// Forget the length given so far (a preset's, when segments give it).
    pub fn clear_length(mut self) -> Self {
        self.length = None;
        self
    }
    /// Young's modulus, Pa.
    pub fn youngs_modulus(mut self, v: f64) -> Self {
        self.youngs_modulus = Some(v);
        self
    }
    /// Shear modulus, Pa (overrides the Poisson ratio).
    pub fn shear_modulus(mut self, v: f64) -> Self {
        self.shear_modulus = Some(v);
        self
    }
    /// Poisson ratio (default 0.3): G = E / (2 (1 + nu)).
    pub fn poisson_ratio(mut self, v: f64) -> Self {
        self.poisson_ratio = Some(v);
        self
    }
    /// Density, kg/m^3.
    pub fn density(mut self, v: f64) -> Self {
        self.density = Some(v);
        self
    }
    /// Shear correction coefficient (default 1).
    pub fn shear_coefficient(mut self, v: f64) -> Self {
        self.shear_coefficient = Some(v);
        self
    }
    /// Explicit Kelvin-Voigt damping (default none).
    pub fn damping(mut self, d: Damping) -> Self {
        self.damping = Some(d);
        self
    }
    /// Damping set from the first-mode damping ratio (see [`Rod::damping_from_first_mode_ratio`]);
    /// added to explicit damping, if any.
    pub fn first_mode_damping_ratio(mut self, zeta: f64) -> Self {
        self.first_mode_damping_ratio = Some(zeta);
        self
    }
    /// Rest strain v* (default (0, 0, 1)).
    pub fn rest_shear(mut self, v: [f64; 3]) -> Self {
        self.rest_shear = Some(v);
        self
    }
    /// Rest curvature u*, 1/m (default 0).
    pub fn rest_curvature(mut self, v: [f64; 3]) -> Self {
        self.rest_curvature = Some(v);
        self
    }
    /// The rod as segments from the clamp to the free end (replaces the radius or section;
    /// the rod's E, G and density are the default material of each segment; the length, if
    /// not given, is their sum).
    pub fn segments(mut self, segments: Vec<SegmentSpec>) -> Self {
        self.segments = segments;
        self
    }
    /// A rigid body at the free end: mass (kg) and rotary inertia about the local x, y, z
    /// axes through the end point (kg m^2).
    pub fn tip_body(mut self, mass: f64, rotary_inertia: [f64; 3]) -> Self {
        self.tip_body = Some(TipBody {
            mass,
            rotary_inertia,
        });
        self
    }

    /// Validate and build.
    pub fn build(self) -> Result<Rod, RodError> {
        if !self.segments.is_empty() {
            return self.build_segmented();
        }
        let length = positive(
            "length_m",
            self.length.ok_or(RodError::Missing { field: "length_m" })?,
        )?;
        let (area, second_moments, torsion_constant) = match (self.radius, self.section) {
            (Some(r), None) => {
                let r = positive("radius_m", r)?;
                let i = std::f64::consts::PI * r.powi(4) / 4.0;
                (std::f64::consts::PI * r * r, [i, i], 2.0 * i)
            }
            (None, Some((a, [i1, i2], j))) => (
                positive("area_m2", a)?,
                [
                    positive("second_moment_1_m4", i1)?,
                    positive("second_moment_2_m4", i2)?,
                ],
                positive("torsion_constant_m4", j)?,
            ),
            (Some(_), Some(_)) => {
                return Err(RodError::Conflict {
                    field: "radius_m",
                    other: "area_m2",
                })
            }
            (None, None) => return Err(RodError::Missing { field: "radius_m" }),
        };
        let youngs_modulus = positive(
            "youngs_modulus_pa",
            self.youngs_modulus.ok_or(RodError::Missing {
                field: "youngs_modulus_pa",
            })?,
        )?;
        let shear_modulus = match self.shear_modulus {
            Some(g) => positive("shear_modulus_pa", g)?,
            None => {
                let nu = self.poisson_ratio.unwrap_or(0.3);
                if !(nu > -1.0 && nu <= 0.5) {
                    return Err(RodError::PoissonRatio { value: nu });
                }
                youngs_modulus / (2.0 * (1.0 + nu))
            }
        };
        let density = positive(
            "density_kg_m3",
            self.density.ok_or(RodError::Missing {
                field: "density_kg_m3",
            })?,
        )?;
        let shear_coefficient =
            positive("shear_coefficient", self.shear_coefficient.unwrap_or(1.0))?;
        let mut damping = self.damping.unwrap_or(Damping::NONE);
        for v in damping.shear_extension {
            non_negative("kelvin_voigt_shear_extension_n_s", v)?;
        }
        for v in damping.bending_torsion {
            non_negative("kelvin_voigt_bending_torsion_n_m2_s", v)?;
        }
        non_negative("air_drag_n_s_per_m2", damping.air_drag)?;
        let rest_shear = self.rest_shear.unwrap_or([0.0, 0.0, 1.0]);
        let rest_curvature = self.rest_curvature.unwrap_or([0.0; 3]);
        for v in rest_shear {
            finite("rest_shear", v)?;
        }
        for v in rest_curvature {
            finite("rest_curvature_per_m", v)?;
        }
        let mut rod = Rod {
            length,
            area,
            second_moments,
            torsion_constant,
            youngs_modulus,
            shear_modulus,
            density,
            shear_coefficient,
            damping,
            rest_shear,
            rest_curvature,
            segments: Vec::new(),
            tip_body: None,
        };
        if let Some(body) = self.tip_body {
            non_negative("tip_mass.mass_kg", body.mass)?;
            for v in body.rotary_inertia {
                non_negative("tip_mass.rotary_inertia_kg_m2", v)?;
            }
            rod.tip_body = Some(body);
        }
        if let Some(zeta) = self.first_mode_damping_ratio {
            let zeta = non_negative("first_mode_damping_ratio", zeta)?;
            let extra = rod.damping_from_first_mode_ratio(zeta);
            for i in 0..3 {
                damping.shear_extension[i] += extra.shear_extension[i];
                damping.bending_torsion[i] += extra.bending_torsion[i];
            }
            rod.damping = damping;
        }
        Ok(rod)
    }
}

impl RodBuilder {
    /// [`RodBuilder::build`] for a rod given as segments: the material and the rest of the
    /// rod as for a uniform rod (built on the first segment's section), then the segments.
    fn build_segmented(mut self) -> Result<Rod, RodError> {
        for (field, given) in [
            ("radius_m", self.radius.is_some()),
            ("area_m2", self.section.is_some()),
        ] {
            if given {
                return Err(RodError::SectionWithSegments { field });
            }
        }
        let specs = std::mem::take(&mut self.segments);
        if specs.len() > MAX_SEGMENTS {
            return Err(RodError::TooManySegments {
                count: specs.len(),
                max: MAX_SEGMENTS,
            });
        }
        let length = self.length;
        // the material and damping as for a uniform rod of a placeholder section
        let zeta = self.first_mode_damping_ratio.take();
        let mut rod = self.length(1.0).radius(1.0).build()?;
        let material = (rod.youngs_modulus, rod.shear_modulus, rod.density);
        let segments = specs
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                spec.build(material).map_err(|e| RodError::Segment {
                    index: i + 1,
                    source: Box::new(e),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let sum: f64 = segments.iter().map(|s| s.length).sum();
        if let Some(l) = length {
            let l = positive("length_m", l)?;
            if (l - sum).abs() > 1e-9 * sum {
                return Err(RodError::SegmentLength { length: l, sum });
            }
        }
        let first = &segments[0];
        let clamp = first.section_at(0.0);
        rod.length = sum;
        rod.area = clamp.area;
        rod.second_moments = clamp.second_moments;
        rod.torsion_constant = clamp.torsion_constant;
        rod.youngs_modulus = first.youngs_modulus;
        rod.shear_modulus = first.shear_modulus;
        rod.density = first.density;
        rod.segments = segments;
        if let Some(zeta) = zeta {
            let zeta = non_negative("first_mode_damping_ratio", zeta)?;
            let extra = rod.damping_from_first_mode_ratio(zeta);
            for i in 0..3 {
                rod.damping.shear_extension[i] += extra.shear_extension[i];
                rod.damping.bending_torsion[i] += extra.bending_torsion[i];
            }
        }
        Ok(rod)
    }
}

/// The physical range of each bounded rod field, in its unit: beyond these a rod's stiffness,
/// mass or frequencies leave the floating-point range the solvers work in (an E of 1e-300 Pa
/// made a run of NaN tips). Softest: a gel (100 Pa); stiffest: above diamond (1e13 Pa).
pub const RANGES: &[(&str, f64, f64)] = &[
    ("length_m", 1e-6, 1e3),
    ("radius_m", 1e-9, 1.0),
    ("radius_end_m", 1e-9, 1.0),
    ("area_m2", 1e-18, 1.0),
    ("second_moment_1_m4", 1e-36, 1.0),
    ("second_moment_2_m4", 1e-36, 1.0),
    ("torsion_constant_m4", 1e-36, 1.0),
    ("youngs_modulus_pa", 1e2, 1e13),
    ("shear_modulus_pa", 1e2, 1e13),
    ("density_kg_m3", 1e-1, 1e5),
    ("shear_coefficient", 1e-3, 1e3),
    ("kelvin_voigt_shear_extension_n_s", 0.0, 1e12),
    ("kelvin_voigt_bending_torsion_n_m2_s", 0.0, 1e6),
    ("air_drag_n_s_per_m2", 0.0, 1e6),
    ("first_mode_damping_ratio", 0.0, 1e3),
    ("rest_shear", -10.0, 10.0),
    ("rest_curvature_per_m", -1e6, 1e6),
    ("tip_mass.mass_kg", 0.0, 1e3),
    ("tip_mass.rotary_inertia_kg_m2", 0.0, 1e3),
];

/// Most segments a rod may have (each needs a cell of its own, and a scenario has at most
/// [`crate::scenario::MAX_CELLS`]).
pub const MAX_SEGMENTS: usize = 1000;

/// `value` if it lies in `field`'s range of [`RANGES`] (fields without one: finite).
fn bounded(field: &'static str, value: f64) -> Result<f64, RodError> {
    let (min, max) = RANGES
        .iter()
        .find(|(f, ..)| *f == field)
        .map_or((f64::NEG_INFINITY, f64::INFINITY), |&(_, lo, hi)| (lo, hi));
    if value.is_finite() && value >= min && value <= max {
        Ok(value)
    } else {
        Err(RodError::OutOfRange {
            field,
            value,
            min,
            max,
        })
    }
}

fn positive(field: &'static str, value: f64) -> Result<f64, RodError> {
    if value.is_finite() && value > 0.0 {
        bounded(field, value)
    } else {
        Err(RodError::NotPositive { field, value })
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<f64, RodError> {
    if value.is_finite() && value >= 0.0 {
        bounded(field, value)
    } else {
        Err(RodError::Negative { field, value })
    }
}

fn finite(field: &'static str, value: f64) -> Result<f64, RodError> {
    if value.is_finite() {
        bounded(field, value)
    } else {
        Err(RodError::NotFinite { field, value })
    }
}

/// The steel rod of the paper's Fig. 3 (0.4 m, radius 1.2 mm), undamped: the unit tests'
/// common rod.
#[cfg(test)]
pub(crate) fn steel() -> RodBuilder {
    RodBuilder::new()
        .length(0.4)
        .radius(1.2e-3)
        .youngs_modulus(207e9)
        .density(8000.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_name_the_field() {
        let e = steel().length(-1.0).build().unwrap_err();
        assert_eq!(
            e,
            RodError::NotPositive {
                field: "length_m",
                value: -1.0
            }
        );
        assert!(e.to_string().contains("length_m"));
        let e = steel().density(f64::NAN).build().unwrap_err();
        assert!(e.to_string().contains("density_kg_m3"), "{e}");
        let e = steel().poisson_ratio(0.7).build().unwrap_err();
        assert!(e.to_string().contains("0.7"), "{e}");
        let e = RodBuilder::new().radius(1e-3).build().unwrap_err();
        assert_eq!(e, RodError::Missing { field: "length_m" });
    }

    #[test]
    fn first_mode_ratio_sets_stiffness_proportional_damping() {
        let rod = steel().first_mode_damping_ratio(0.01).build().unwrap();
        let beta = 2.0 * 0.01 / rod.first_bending_omega();
        assert!((rod.damping.bending_torsion[0] / rod.k_bt()[0] - beta).abs() < 1e-15 * beta);
    }
}

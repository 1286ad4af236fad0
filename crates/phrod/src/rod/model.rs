//! The rod: geometry, material, Kelvin-Voigt damping and rest strains, validated on
//! construction (docs/model.md, Continuum rod).

use serde::Serialize;

/// $\beta_1 L$ of the first clamped-free Euler-Bernoulli bending mode.
pub const BETA1_L: f64 = 1.875_104_068_711_961;

/// A value of the rod that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RodError {
    /// A quantity that must be finite and strictly positive is not.
    #[error("rod field `{field}` must be a finite number > 0, got {value}")]
    NotPositive {
        /// Field name (as in the scenario file).
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity that must be finite and non-negative is not.
    #[error("rod field `{field}` must be a finite number >= 0, got {value}")]
    Negative {
        /// Field name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity that must be finite is not.
    #[error("rod field `{field}` must be finite, got {value}")]
    NotFinite {
        /// Field name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The Poisson ratio is outside (-1, 0.5].
    #[error("rod field `poisson_ratio` must lie in (-1, 0.5], got {value}")]
    PoissonRatio {
        /// The value given.
        value: f64,
    },
    /// A required quantity was not given.
    #[error("rod field `{field}` is required")]
    Missing {
        /// Field name.
        field: &'static str,
    },
}

/// Kelvin-Voigt damping of the rod (paper eq. 2): $N = K_{se}(v - v^*) + B_{se}\dot v$,
/// $M = K_{bt}(u - u^*) + B_{bt}\dot u$, plus an optional air drag on the centerline velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Damping {
    /// Diagonal of $B_{se}$ (shear x, shear y, extension), N s.
    pub shear_extension: [f64; 3],
    /// Diagonal of $B_{bt}$ (bending x, bending y, torsion), N m^2 s.
    pub bending_torsion: [f64; 3],
    /// Air drag, force per unit length per unit velocity, N s / m^2.
    pub air_drag: f64,
}

impl Damping {
    /// No damping.
    pub const NONE: Damping = Damping {
        shear_extension: [0.0; 3],
        bending_torsion: [0.0; 3],
        air_drag: 0.0,
    };
    /// The values printed in the paper, eq. 27-28, read as Kelvin-Voigt in SI. They overdamp
    /// the Table II fiber (first-mode damping ratio about 70, docs/model.md, Continuum rod): kept only
    /// to show that.
    pub const PAPER_LITERAL: Damping = Damping {
        shear_extension: [10.9e-7, 9.9e-7, 6.0e-7],
        bending_torsion: [4.7e-7, 3.4e-7, 13.4e-7],
        air_drag: 0.0,
    };
}

/// A validated rod. Build it with [`RodBuilder`].
///
/// ```
/// use phrod::rod::RodBuilder;
/// // the optical fiber of the paper's Table II
/// let fiber = RodBuilder::new()
///     .length(0.030)
///     .radius(126e-6)
///     .youngs_modulus(9e9)
///     .density(1930.0)
///     .build()
///     .unwrap();
/// assert!((fiber.first_bending_frequency_hz() - 84.6).abs() < 0.1);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rod {
    /// Length L, m.
    pub length: f64,
    /// Cross-section area A, m^2.
    pub area: f64,
    /// Second moments of area (I1, I2) about the local x and y axes, m^4.
    pub second_moments: [f64; 2],
    /// Torsion constant J (2 I for a circle), m^4.
    pub torsion_constant: f64,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Shear modulus G, Pa.
    pub shear_modulus: f64,
    /// Density rho, kg/m^3.
    pub density: f64,
    /// Shear correction coefficient kappa (Kse = diag(kappa G A, kappa G A, E A)), 1.
    pub shear_coefficient: f64,
    /// Kelvin-Voigt damping.
    pub damping: Damping,
    /// Rest shear/extension strain v*, 1 (straight: (0, 0, 1)).
    pub rest_shear: [f64; 3],
    /// Rest curvature/twist u*, 1/m (straight: 0).
    pub rest_curvature: [f64; 3],
}

impl Rod {
    /// Diagonal of $K_{se}$ = (kappa G A, kappa G A, E A), N.
    pub fn k_se(&self) -> [f64; 3] {
        let ga = self.shear_coefficient * self.shear_modulus * self.area;
        [ga, ga, self.youngs_modulus * self.area]
    }
    /// Diagonal of $K_{bt}$ = (E I1, E I2, G J), N m^2.
    pub fn k_bt(&self) -> [f64; 3] {
        [
            self.youngs_modulus * self.second_moments[0],
            self.youngs_modulus * self.second_moments[1],
            self.shear_modulus * self.torsion_constant,
        ]
    }
    /// Mass per unit length rho A, kg/m.
    pub fn mass_per_length(&self) -> f64 {
        self.density * self.area
    }
    /// Diagonal of $\rho\mathcal I$ = rho (I1, I2, I1 + I2), kg m.
    pub fn inertia_per_length(&self) -> [f64; 3] {
        let [i1, i2] = self.second_moments;
        [
            self.density * i1,
            self.density * i2,
            self.density * (i1 + i2),
        ]
    }
    /// First clamped-free Euler-Bernoulli bending frequency about the softer axis,
    /// $\omega_1 = (\beta_1 L)^2 \sqrt{E I / (\rho A L^4)}$, in rad/s.
    pub fn first_bending_omega(&self) -> f64 {
        let ei = self.youngs_modulus * self.second_moments[0].min(self.second_moments[1]);
        BETA1_L * BETA1_L * (ei / (self.mass_per_length() * self.length.powi(4))).sqrt()
    }
    /// The same in Hz.
    pub fn first_bending_frequency_hz(&self) -> f64 {
        self.first_bending_omega() / (2.0 * std::f64::consts::PI)
    }
    /// Stiffness-proportional Kelvin-Voigt damping $B = \beta K$ with
    /// $\beta = 2\zeta_1/\omega_1$, which gives the first bending mode the damping ratio
    /// `zeta1` (and mode m the ratio $\zeta_1 \omega_m/\omega_1$), docs/model.md, Continuum rod.
    pub fn damping_from_first_mode_ratio(&self, zeta1: f64) -> Damping {
        let beta = 2.0 * zeta1 / self.first_bending_omega();
        Damping {
            shear_extension: self.k_se().map(|k| beta * k),
            bending_torsion: self.k_bt().map(|k| beta * k),
            air_drag: 0.0,
        }
    }
}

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

    /// Validate and build.
    pub fn build(self) -> Result<Rod, RodError> {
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
                return Err(RodError::NotFinite {
                    field: "radius_m (give either radius_m or the section, not both)",
                    value: f64::NAN,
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
        };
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

fn positive(field: &'static str, value: f64) -> Result<f64, RodError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(RodError::NotPositive { field, value })
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<f64, RodError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(RodError::Negative { field, value })
    }
}

fn finite(field: &'static str, value: f64) -> Result<f64, RodError> {
    if value.is_finite() {
        Ok(value)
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

//! The rod: geometry, material, Kelvin-Voigt damping and rest strains, validated on
//! construction (docs/model.md, Continuum rod).

use super::profile::{Segment, TipBody};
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
    /// A quantity lies outside its physical range ([`crate::rod::RANGES`]).
    #[error("rod field `{field}` must lie in [{min:e}, {max:e}], got {value}")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// Least value allowed.
        min: f64,
        /// Greatest value allowed.
        max: f64,
    },
    /// Two fields that describe the same thing were both given.
    #[error(
        "rod fields `{field}` and `{other}` cannot both be given: give the radius or the section"
    )]
    Conflict {
        /// The one field.
        field: &'static str,
        /// The other.
        other: &'static str,
    },
    /// More segments than a rod may have.
    #[error("rod has {count} segments, more than the {max} allowed")]
    TooManySegments {
        /// Segments given.
        count: usize,
        /// The limit.
        max: usize,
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
    /// A segment is invalid.
    #[error("segment {index} (counted from the clamp, from 1): {source}")]
    Segment {
        /// 1-based index of the segment.
        index: usize,
        /// What is wrong with it.
        source: Box<RodError>,
    },
    /// The rod's length and its segments disagree.
    #[error("rod field `length_m` is {length}, but the segments add up to {sum}: give one or make them agree")]
    SegmentLength {
        /// The length given.
        length: f64,
        /// The sum of the segments' lengths.
        sum: f64,
    },
    /// Something was given that the segments replace.
    #[error(
        "rod field `{field}` cannot be given with segments: each segment gives its own section"
    )]
    SectionWithSegments {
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
    /// The segments from the clamp to the free end (empty: one uniform section, the one
    /// above). With segments, the section and material above are the clamp's.
    pub segments: Vec<Segment>,
    /// A rigid body at the free end, if any.
    pub tip_body: Option<TipBody>,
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

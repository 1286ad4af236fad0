//! The rod along its length: segments (a uniform general section, or a circle whose radius
//! tapers linearly; each with its own material) and a lumped tip body, and the averages over
//! a stretch of rod that the grid takes from them (docs/model.md, Segments and tip body):
//! stiffness as the harmonic mean $\bar K = (b - a) / \int_a^b K^{-1} ds$ (springs in
//! series: exact for the static strain of a cell), inertia as the integral
//! $\int_a^b \rho A\, ds$ (masses side by side).

use serde::Serialize;

/// The geometric constants of a cross-section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Section {
    /// Area A, m^2.
    pub area: f64,
    /// Second moments of area (I1, I2) about the local x and y axes, m^4.
    pub second_moments: [f64; 2],
    /// Torsion constant J, m^4.
    pub torsion_constant: f64,
}

impl Section {
    /// A circle of radius r: A = pi r^2, I1 = I2 = pi r^4 / 4, J = pi r^4 / 2.
    pub fn circle(r: f64) -> Self {
        let i = std::f64::consts::PI * r.powi(4) / 4.0;
        Section {
            area: std::f64::consts::PI * r * r,
            second_moments: [i, i],
            torsion_constant: 2.0 * i,
        }
    }
}

/// The section along one segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentSection {
    /// A circle whose radius runs linearly from `start` (the clamp side) to `end`, m.
    Taper {
        /// Radius at the segment's clamp side, m.
        start: f64,
        /// Radius at the segment's free side, m.
        end: f64,
    },
    /// The same general section all along.
    Uniform(Section),
}

/// One stretch of the rod, from the clamp towards the free end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Segment {
    /// Length, m.
    pub length: f64,
    /// The section along it.
    pub section: SegmentSection,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Shear modulus G, Pa.
    pub shear_modulus: f64,
    /// Density rho, kg/m^3.
    pub density: f64,
}

impl Segment {
    /// The section at distance `t` from the segment's start (0 <= t <= length).
    pub fn section_at(&self, t: f64) -> Section {
        match self.section {
            SegmentSection::Uniform(s) => s,
            SegmentSection::Taper { start, end } => {
                Section::circle(start + (end - start) * (t / self.length).clamp(0.0, 1.0))
            }
        }
    }
}

/// A rigid body fixed at the free end (a lens, a ferrule), its center at the end point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TipBody {
    /// Mass, kg.
    pub mass: f64,
    /// Rotary inertia about the local x, y, z axes through the end point, kg m^2.
    pub rotary_inertia: [f64; 3],
}

/// Stiffness and inertia per unit length at one place of the rod.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Local {
    /// Diagonal of $K_{se}$ = (kappa G A, kappa G A, E A), N.
    pub k_se: [f64; 3],
    /// Diagonal of $K_{bt}$ = (E I1, E I2, G J), N m^2.
    pub k_bt: [f64; 3],
    /// Mass per unit length rho A, kg/m.
    pub rho_a: f64,
    /// Diagonal of $\rho\mathcal I$ = rho (I1, I2, I1 + I2), kg m.
    pub rho_i: [f64; 3],
}

impl Local {
    pub(super) fn new(section: &Section, e: f64, g: f64, rho: f64, kappa: f64) -> Self {
        let [i1, i2] = section.second_moments;
        let ga = kappa * g * section.area;
        Local {
            k_se: [ga, ga, e * section.area],
            k_bt: [e * i1, e * i2, g * section.torsion_constant],
            rho_a: rho * section.area,
            rho_i: [rho * i1, rho * i2, rho * (i1 + i2)],
        }
    }
}

//! The uncertainty a control design is checked against (`[control.uncertainty]`): bounds on
//! the plant's parameters that the controller, designed on the nominal model, does not know
//! exactly, and an extra measurement delay.

/// A parameter of the plant the controller is designed without knowing exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Uncertain {
    /// Tube stiffness K (both axes), N/m.
    Stiffness,
    /// Force factor k_f (both electrodes), N/V.
    ForceFactor,
    /// Tube moving mass M, kg.
    Mass,
    /// Tube damping b (both axes and the cross term), N s/m.
    Damping,
    /// Amplifier gain, V/V.
    AmplifierGain,
    /// The fiber's Young's (and shear) modulus, every segment alike, Pa.
    YoungsModulus,
    /// The fiber's density, every segment alike, kg/m^3.
    Density,
    /// The fiber's damping (first-mode damping ratio and every Kelvin-Voigt value given), 1.
    DampingRatio,
}

impl Uncertain {
    /// Every parameter, in the order of the documentation.
    pub const ALL: [Uncertain; 8] = [
        Self::Stiffness,
        Self::ForceFactor,
        Self::Mass,
        Self::Damping,
        Self::AmplifierGain,
        Self::YoungsModulus,
        Self::Density,
        Self::DampingRatio,
    ];

    /// Its key in `[control.uncertainty]`.
    pub fn key(self) -> &'static str {
        match self {
            Self::Stiffness => "stiffness",
            Self::ForceFactor => "force_factor",
            Self::Mass => "mass",
            Self::Damping => "damping",
            Self::AmplifierGain => "amplifier_gain",
            Self::YoungsModulus => "youngs_modulus",
            Self::Density => "density",
            Self::DampingRatio => "damping_ratio",
        }
    }

    /// Its SI unit (of an absolute bound).
    pub fn unit(self) -> &'static str {
        match self {
            Self::Stiffness => "N/m",
            Self::ForceFactor => "N/V",
            Self::Mass => "kg",
            Self::Damping => "N s/m",
            Self::AmplifierGain => "V/V",
            Self::YoungsModulus => "Pa",
            Self::Density => "kg/m^3",
            Self::DampingRatio => "1",
        }
    }
}

/// Where a parameter may lie.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Range {
    /// nominal (1 + low) to nominal (1 + high), -1 < low <= high.
    Relative {
        /// Lowest relative deviation.
        low: f64,
        /// Highest relative deviation.
        high: f64,
    },
    /// min to max in the parameter's SI unit, 0 < min <= max (of axis 1 for the per-axis
    /// tube values; both axes scaled alike).
    Absolute {
        /// Lowest value.
        min: f64,
        /// Highest value.
        max: f64,
    },
}

/// One parameter's bound.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Bound {
    /// Which parameter.
    pub parameter: Uncertain,
    /// Where it may lie.
    pub range: Range,
}

/// `[control.uncertainty]`: the box of plant parameters a design must hold on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct UncertaintyBox {
    /// The bounded parameters, in the order of [`Uncertain::ALL`].
    pub bounds: Vec<Bound>,
    /// Extra measurement delay, from 0 to this many samples.
    pub delay_samples: usize,
    /// Seeded Latin-hypercube points checked besides the box's vertices.
    pub random_points: usize,
    /// Seed of those points.
    pub seed: u64,
}

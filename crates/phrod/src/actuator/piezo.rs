//! The piezo tube as a two-axis port-Hamiltonian mass-spring-damper (paper eq. 29-33,
//! docs/model.md, Piezo tube).
//!
//! Per principal axis a: state $(p_a, m_a)$ (position, momentum), $H = \tfrac12 (K_a p_a^2 + m_a^2/M)$,
//! $\dot p_a = m_a/M$, $\dot m_a = -K_a p_a - b_a\, m_a/M + F_a$. The principal axes may be rotated
//! by `misalignment_rad` from the electrode axes x, y: with unequal stiffnesses this is the
//! stiffness cross-coupling $K_{xy}$ that makes real tubes whirl, while the Hamiltonian stays
//! diagonal in the principal coordinates. A damping cross-coupling `damping_xy` adds the
//! symmetric off-diagonal term of the (positive definite) damping matrix. The force is
//! $F = k_f V$ along the electrode axes; the conjugate output of the voltage port is
//! $k_f \dot p$ (power $k_f V \dot p$ in, W).
//!
//! Optionally, per axis, Maxwell-slip hysteresis elements between the tube tip and the frame
//! and a Kelvin-Voigt creep chain in series with the stiffness ([`Hysteresis`], [`Creep`]):
//! the first state of an axis is then the elongation e of the stiffness K (the position is
//! $p = e + \sum_j d_j$), and the state is
//! `[e1, m1, e2, m2, d (axis 1), h (axis 1), d (axis 2), h (axis 2)]`:
//! $\dot e = \dot p - \sum_j \dot d_j$, $\dot m = -K e - \sum_i k_i h_i - b \dot p + F$.
//! The Hamiltonian stays diagonal and quadratic, so the energy balance stays exact.

pub use super::hysteresis::{Creep, ElementError, Hysteresis};
use crate::math::Real;

/// One axis of the tube.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PiezoAxis {
    /// Stiffness K, N/m.
    pub stiffness: f64,
    /// Damping b, N s/m.
    pub damping: f64,
    /// Force factor k_f, N/V.
    pub force_factor: f64,
}

/// An invalid piezo parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PiezoError {
    /// A value that must be finite and > 0 (>= 0 for damping) is not.
    #[error("piezo field `{field}` must be a finite number {bound}, got {value}")]
    Bad {
        /// Field.
        field: &'static str,
        /// The bound.
        bound: &'static str,
        /// The value.
        value: f64,
    },
    /// A hysteresis or creep element outside the passivity conditions.
    #[error(transparent)]
    Element(#[from] ElementError),
    /// The damping matrix is not positive semi-definite.
    #[error("piezo field `damping_xy_n_s_per_m` = {value} makes the damping matrix indefinite (|b_xy| must not exceed sqrt(b_x b_y) = {limit})")]
    Indefinite {
        /// The value.
        value: f64,
        /// The limit.
        limit: f64,
    },
}

/// The two-axis piezo tube.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PiezoTube {
    /// Moving mass M (tube tip plus fiber holder), kg.
    pub mass: f64,
    /// Principal axis 1 (x when aligned).
    pub axis1: PiezoAxis,
    /// Principal axis 2 (y when aligned).
    pub axis2: PiezoAxis,
    /// Angle of the principal axes from the electrode axes, rad.
    pub misalignment_rad: f64,
    /// Off-diagonal damping in the principal frame, N s/m.
    pub damping_xy: f64,
    /// Maxwell-slip hysteresis elements of each axis (none: a linear tube).
    pub hysteresis: Hysteresis,
    /// Kelvin-Voigt creep chain of each axis (none: no creep).
    pub creep: Creep,
}

impl PiezoTube {
    /// The paper's Table III read in gram-millimetre-millisecond units (docs/model.md, Piezo tube):
    /// K = 2.757e4 N/m, b = 0.2821 N s/m, M = 1 g, k_f = 0.7557 N / 200 V = 3.779e-3 N/V,
    /// identical axes.
    pub fn paper() -> Self {
        let axis = PiezoAxis {
            stiffness: 27.5713e3,
            damping: 0.2821,
            force_factor: 0.7557 / 200.0,
        };
        Self {
            mass: 1e-3,
            axis1: axis,
            axis2: axis,
            misalignment_rad: 0.0,
            damping_xy: 0.0,
            hysteresis: Hysteresis::default(),
            creep: Creep::default(),
        }
    }

    /// Whether the tube is the linear mass-spring-damper (no hysteresis, no creep).
    pub fn is_linear(&self) -> bool {
        self.hysteresis.is_empty() && self.creep.is_empty()
    }
    /// Number of states: 4, plus per axis one per creep and hysteresis element.
    pub fn state_dim(&self) -> usize {
        4 + 2 * self.extra_per_axis()
    }
    fn extra_per_axis(&self) -> usize {
        self.creep.len() + self.hysteresis.len()
    }
    /// Where the creep elongations of `axis` (0, 1) start in the tube's state.
    fn creep_offset(&self, axis: usize) -> usize {
        4 + axis * self.extra_per_axis()
    }
    /// The hysteresis elongations' indices in the tube's state (both axes): an equilibrium
    /// holds them, since a stuck slider's elongation may take any value within its threshold.
    pub fn hysteresis_states(&self) -> Vec<usize> {
        (0..2)
            .flat_map(|a| {
                let at = self.hysteresis_offset(a);
                at..at + self.hysteresis.len()
            })
            .collect()
    }
    /// The slip elements' pieces of the slip law (stuck, onset or slipping, either way) at
    /// state `x`, as a hash (0 without hysteresis).
    pub fn slip_regime(&self, x: &[f64]) -> u64 {
        let mut hash = 0u64;
        for axis in 0..2 {
            let at = self.hysteresis_offset(axis);
            for (i, &k) in self.hysteresis.stiffness.iter().enumerate() {
                let piece = self.hysteresis.piece(i, k * x[at + i]);
                hash = (hash ^ piece).wrapping_mul(0x0100_0000_01b3);
            }
        }
        hash
    }
    /// Names and units of the tube's states, in the state's order: position and momentum per
    /// axis, then per axis its creep elongations and its slip elements' elongations.
    pub fn state_names(&self) -> Vec<(String, &'static str)> {
        let mut names: Vec<(String, &'static str)> = vec![
            ("tube_p1".into(), "m"),
            ("tube_m1".into(), "kg m/s"),
            ("tube_p2".into(), "m"),
            ("tube_m2".into(), "kg m/s"),
        ];
        for axis in 1..=2 {
            names.extend((1..=self.creep.len()).map(|i| (format!("tube_creep{axis}_{i}"), "m")));
            names
                .extend((1..=self.hysteresis.len()).map(|i| (format!("tube_slip{axis}_{i}"), "m")));
        }
        debug_assert_eq!(names.len(), self.state_dim());
        names
    }
    /// Where the hysteresis elongations of `axis` (0, 1) start in the tube's state.
    fn hysteresis_offset(&self, axis: usize) -> usize {
        self.creep_offset(axis) + self.creep.len()
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), PiezoError> {
        let pos = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(PiezoError::Bad {
                    field,
                    bound: "> 0",
                    value,
                })
            }
        };
        let nonneg = |field, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(PiezoError::Bad {
                    field,
                    bound: ">= 0",
                    value,
                })
            }
        };
        pos("mass_kg", self.mass)?;
        self.hysteresis.validate()?;
        self.creep.validate()?;
        for (a, names) in [
            (
                &self.axis1,
                [
                    "stiffness_x_n_per_m",
                    "damping_x_n_s_per_m",
                    "force_factor_x_n_per_v",
                ],
            ),
            (
                &self.axis2,
                [
                    "stiffness_y_n_per_m",
                    "damping_y_n_s_per_m",
                    "force_factor_y_n_per_v",
                ],
            ),
        ] {
            pos(names[0], a.stiffness)?;
            nonneg(names[1], a.damping)?;
            if !a.force_factor.is_finite() {
                return Err(PiezoError::Bad {
                    field: names[2],
                    bound: "finite",
                    value: a.force_factor,
                });
            }
        }
        if !self.misalignment_rad.is_finite() {
            return Err(PiezoError::Bad {
                field: "misalignment_rad",
                bound: "finite",
                value: self.misalignment_rad,
            });
        }
        let limit = (self.axis1.damping * self.axis2.damping).sqrt();
        if !self.damping_xy.is_finite() || self.damping_xy.abs() > limit {
            return Err(PiezoError::Indefinite {
                value: self.damping_xy,
                limit,
            });
        }
        Ok(())
    }

    /// Static gain of axis 1, m/V: k_f / K (of the linear part, without creep; the slip
    /// elements stiffen small motions and saturate beyond their thresholds).
    pub fn static_gain(&self) -> f64 {
        self.axis1.force_factor / self.axis1.stiffness
    }
    /// Natural frequency of axis 1, Hz.
    pub fn natural_frequency_hz(&self) -> f64 {
        (self.axis1.stiffness / self.mass).sqrt() / (2.0 * std::f64::consts::PI)
    }
    /// Damping ratio of axis 1.
    pub fn damping_ratio(&self) -> f64 {
        self.axis1.damping / (2.0 * (self.axis1.stiffness * self.mass).sqrt())
    }

    /// Hessian diagonal of H in the state order (e1, m1, e2, m2, then each axis' creep and
    /// hysteresis elongations).
    pub fn hessian_diagonal(&self) -> Vec<f64> {
        let mut q = vec![
            self.axis1.stiffness,
            1.0 / self.mass,
            self.axis2.stiffness,
            1.0 / self.mass,
        ];
        for _ in 0..2 {
            q.extend_from_slice(&self.creep.stiffness);
            q.extend_from_slice(&self.hysteresis.stiffness);
        }
        q
    }

    /// Tube position along principal axis `axis` (0, 1): $e + \sum_j d_j$, m.
    fn principal_position(&self, state: &[f64], axis: usize) -> f64 {
        let at = self.creep_offset(axis);
        state[2 * axis] + state[at..at + self.creep.len()].iter().sum::<f64>()
    }

    /// Rotation from the principal frame to the electrode frame: (cos, sin).
    fn rotation(&self) -> (f64, f64) {
        (self.misalignment_rad.cos(), self.misalignment_rad.sin())
    }
    /// Electrode-frame vector from principal-frame components.
    pub fn to_electrode<T: Real>(&self, a: T, b: T) -> (T, T) {
        let (c, s) = self.rotation();
        (a.scale(c) - b.scale(s), a.scale(s) + b.scale(c))
    }
    /// Principal-frame vector from electrode-frame components.
    pub fn to_principal<T: Real>(&self, x: T, y: T) -> (T, T) {
        let (c, s) = self.rotation();
        (x.scale(c) + y.scale(s), -x.scale(s) + y.scale(c))
    }

    /// Position of the tube tip in the electrode frame (x, y), m.
    pub fn position(&self, state: &[f64]) -> (f64, f64) {
        self.to_electrode(
            self.principal_position(state, 0),
            self.principal_position(state, 1),
        )
    }
    /// The tube position along electrode axis `axis` (0: x, 1: y) as a row over the tube's
    /// states (it is linear in them).
    pub fn position_row(&self, axis: usize) -> Vec<f64> {
        let mut row = vec![0.0; self.state_dim()];
        for principal in 0..2 {
            let mut unit = [0.0; 2];
            unit[principal] = 1.0;
            let (x, y) = self.to_electrode(unit[0], unit[1]);
            let w = if axis == 0 { x } else { y };
            row[2 * principal] = w;
            let at = self.creep_offset(principal);
            row[at..at + self.creep.len()].fill(w);
        }
        row
    }
    /// Velocity of the tube tip in the electrode frame (x, y), m/s.
    pub fn velocity<T: Real>(&self, state: &[T]) -> (T, T) {
        self.to_electrode(
            state[1].scale(1.0 / self.mass),
            state[3].scale(1.0 / self.mass),
        )
    }

    /// The piezo's vector field with an external force `f_ext` (electrode frame) and the
    /// voltages `volts` (electrode frame): fills `xdot` (the tube's states), the voltage-port outputs `y_volts`
    /// (k_f times the velocity along each electrode axis) and returns the dissipated power.
    pub fn flow<T: Real>(
        &self,
        x: &[T],
        volts: [T; 2],
        f_ext: (T, T),
        xdot: &mut [T],
        y_volts: &mut [T],
    ) -> T {
        let inv_m = 1.0 / self.mass;
        let (v1, v2) = (x[1].scale(inv_m), x[3].scale(inv_m));
        // electrode-frame forces: k_f V per axis (each electrode pair has its own k_f)
        let fx = volts[0].scale(self.axis1.force_factor) + f_ext.0;
        let fy = volts[1].scale(self.axis2.force_factor) + f_ext.1;
        let (f1, f2) = self.to_principal(fx, fy);
        let d1 = v1.scale(self.axis1.damping) + v2.scale(self.damping_xy);
        let d2 = v1.scale(self.damping_xy) + v2.scale(self.axis2.damping);
        xdot[0] = v1;
        xdot[1] = -x[0].scale(self.axis1.stiffness) - d1 + f1;
        xdot[2] = v2;
        xdot[3] = -x[2].scale(self.axis2.stiffness) - d2 + f2;
        let (vx, vy) = self.to_electrode(v1, v2);
        y_volts[0] = vx.scale(self.axis1.force_factor);
        y_volts[1] = vy.scale(self.axis2.force_factor);
        let mut dissipated = v1 * d1 + v2 * d2;
        if !self.is_linear() {
            for (axis, (v, k)) in [(v1, self.axis1.stiffness), (v2, self.axis2.stiffness)]
                .into_iter()
                .enumerate()
            {
                dissipated += self.element_flow(x, xdot, axis, v, k);
            }
        }
        dissipated
    }

    /// The creep and hysteresis elements of principal axis `axis` with tube velocity `v`:
    /// their rates, their forces on the tube (subtracted from the momentum rate) and the
    /// creep rates' share of the velocity (subtracted from the stiffness' elongation rate);
    /// returns their dissipation $\sum_j c_j \dot d_j^2 + \sum_i \sigma_i \dot z_i$.
    fn element_flow<T: Real>(&self, x: &[T], xdot: &mut [T], axis: usize, v: T, k: f64) -> T {
        let mut dissipated = T::cst(0.0);
        // creep: the chain force K e drives each Kelvin-Voigt element
        let sigma = x[2 * axis].scale(k);
        let at = self.creep_offset(axis);
        for (j, (&kj, &tau)) in self
            .creep
            .stiffness
            .iter()
            .zip(&self.creep.time_constant)
            .enumerate()
        {
            let c = kj * tau;
            let rate = (sigma - x[at + j].scale(kj)).scale(1.0 / c);
            xdot[at + j] = rate;
            xdot[2 * axis] -= rate;
            dissipated += (rate * rate).scale(c);
        }
        // hysteresis: each element's spring pulls the tube back, its slider slips
        let at = self.hysteresis_offset(axis);
        for (i, &ki) in self.hysteresis.stiffness.iter().enumerate() {
            let force = x[at + i].scale(ki);
            let slip = self.hysteresis.slip_rate(i, force);
            xdot[at + i] = v - slip;
            xdot[2 * axis + 1] -= force;
            dissipated += force * slip;
        }
        dissipated
    }
}

/// The piezo alone as a port-Hamiltonian system: inputs `[V_x, V_y, F_x, F_y]` (voltages and
/// external forces in the electrode frame), outputs `[k_f v_x, k_f v_y, v_x, v_y]`.
#[derive(Debug, Clone)]
pub struct PiezoSystem {
    /// The tube.
    pub tube: PiezoTube,
    q: Vec<f64>,
}

impl PiezoSystem {
    /// Wrap a validated tube.
    pub fn new(tube: PiezoTube) -> Result<Self, PiezoError> {
        tube.validate()?;
        let q = tube.hessian_diagonal();
        Ok(Self { tube, q })
    }
}

impl crate::ph::PortHamiltonian for PiezoSystem {
    fn state_dim(&self) -> usize {
        self.tube.state_dim()
    }
    fn input_dim(&self) -> usize {
        4
    }
    fn half_bandwidth(&self) -> usize {
        self.tube.state_dim() - 1
    }
    fn hessian_diagonal(&self) -> &[f64] {
        &self.q
    }
    fn held_at_equilibrium(&self) -> Vec<usize> {
        self.tube.hysteresis_states()
    }
    fn jacobian_regime(&self, x: &[f64]) -> u64 {
        self.tube.slip_regime(x)
    }
    fn ports(&self) -> Vec<crate::ph::Port> {
        vec![
            crate::ph::Port {
                name: "voltage".into(),
                range: 0..2,
            },
            crate::ph::Port {
                name: "force".into(),
                range: 2..4,
            },
        ]
    }
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T {
        let d = self
            .tube
            .flow(x, [u[0], u[1]], (u[2], u[3]), xdot, &mut y[..2]);
        let (vx, vy) = self.tube.velocity(x);
        y[2] = vx;
        y[3] = vy;
        d
    }
}

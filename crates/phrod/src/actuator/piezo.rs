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
        }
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

    /// Static gain of axis 1, m/V: k_f / K.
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

    /// Hessian diagonal of H in the state order (p1, m1, p2, m2).
    pub fn hessian_diagonal(&self) -> [f64; 4] {
        [
            self.axis1.stiffness,
            1.0 / self.mass,
            self.axis2.stiffness,
            1.0 / self.mass,
        ]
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
        self.to_electrode(state[0], state[2])
    }
    /// Velocity of the tube tip in the electrode frame (x, y), m/s.
    pub fn velocity<T: Real>(&self, state: &[T]) -> (T, T) {
        self.to_electrode(
            state[1].scale(1.0 / self.mass),
            state[3].scale(1.0 / self.mass),
        )
    }

    /// The piezo's vector field with an external force `f_ext` (electrode frame) and the
    /// voltages `volts` (electrode frame): fills `xdot` (4), the voltage-port outputs `y_volts`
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
        v1 * d1 + v2 * d2
    }
}

/// The piezo alone as a port-Hamiltonian system: inputs `[V_x, V_y, F_x, F_y]` (voltages and
/// external forces in the electrode frame), outputs `[k_f v_x, k_f v_y, v_x, v_y]`.
#[derive(Debug, Clone)]
pub struct PiezoSystem {
    /// The tube.
    pub tube: PiezoTube,
    q: [f64; 4],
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
        4
    }
    fn input_dim(&self) -> usize {
        4
    }
    fn half_bandwidth(&self) -> usize {
        3
    }
    fn hessian_diagonal(&self) -> &[f64] {
        &self.q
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

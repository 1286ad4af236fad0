//! The structure-preserving staggered-grid discretization of the port-Hamiltonian Cosserat rod
//! (paper eq. 20-26, corrected and completed by docs/model.md, Continuum rod and Staggered grid).
//!
//! n cells, $h = L/(n + \tfrac12)$. Velocity node $j = 1..n$ at $s = jh$ carries the momenta
//! $x_2 = \rho A q$, $x_4 = \rho\mathcal I \omega$; strain node $k = 1..n$ at
//! $s = (k - \tfrac12)h$ carries $x_1 = v - v^*$, $x_3 = u - u^*$. The clamp is the boundary
//! velocity node 0 (inputs $q_0, \omega_0$) and the free end the boundary strain node $n+1$
//! (inputs: tip force and moment in the local frame). The state is ordered node by node,
//! `[x1_k, x3_k, x2_k, x4_k]` for k = 1..n, so the Newton Jacobian is banded (half bandwidth 17).
//!
//! Every coupling between strain node k and its velocity neighbours k-1, k is written once, as
//! the strain-rate map $A_k$:
//! $$\dot x_{1,k} = \tfrac{q_k - q_{k-1}}{h} + \hat u_k \tfrac{q_{k-1}+q_k}{2} + \hat v_k \tfrac{\omega_{k-1}+\omega_k}{2},\qquad
//!   \dot x_{3,k} = \tfrac{\omega_k - \omega_{k-1}}{h} + \hat u_k \tfrac{\omega_{k-1}+\omega_k}{2},$$
//! and its partner in the velocity rows is $-A_k^T$ applied to the strain efforts
//! $(N_k, M_k) = (K_{se} x_{1,k}, K_{bt} x_{3,k})$. With the gyroscopic blocks
//! $-\rho A\,\hat\omega_j$ (on $q_j$) and $\hat x_{4,j}$ (on $\omega_j$) this makes one
//! operator, skew on the extended effort vector (interior and boundary nodes), whose
//! interior-row/boundary-column block is the input matrix $g$; the outputs are $y = h g^T e$.
//! Kelvin-Voigt damping is $R = A^T B A$ on the velocities including the clamp's, so a rigid
//! motion of the clamp strains (and damps) nothing, and the clamp output contains the viscous
//! force. The tip strain node uses the rest strains $u^*, v^*$ in its couplings.

use super::model::Rod;
use crate::math::{Real, V3};
use crate::ph::{Port, PortHamiltonian};

/// Number of states per node: x1, x3 (strain node) and x2, x4 (velocity node).
pub const STATES_PER_NODE: usize = 12;
/// Offsets of the four fields within a node.
pub const X1: usize = 0;
/// Offset of x3 (curvature strain).
pub const X3: usize = 3;
/// Offset of x2 (linear momentum density).
pub const X2: usize = 6;
/// Offset of x4 (angular momentum density).
pub const X4: usize = 9;

/// Input layout: clamp velocity (0..3), clamp angular velocity (3..6), tip force (6..9), tip
/// moment (9..12), all in the local frame, then the distributed force and moment per unit length
/// at velocity node j (12 + 6(j-1) ..).
pub mod input {
    /// Clamp linear velocity, m/s.
    pub const CLAMP_VELOCITY: usize = 0;
    /// Clamp angular velocity, rad/s.
    pub const CLAMP_ANGULAR_VELOCITY: usize = 3;
    /// Tip force, N (local frame of the tip).
    pub const TIP_FORCE: usize = 6;
    /// Tip moment, N m (local frame of the tip).
    pub const TIP_MOMENT: usize = 9;
    /// Start of the distributed loads.
    pub const DISTRIBUTED: usize = 12;
}

/// Which part of the operator to apply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The skew interconnection J (with the input matrix g).
    Skew,
    /// The dissipation R.
    Dissipative,
    /// J - R.
    Full,
}

/// A discretization error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GridError {
    /// The number of cells must be at least 1.
    #[error("discretization field `cells` must be >= 1, got {cells}")]
    NoCells {
        /// The value given.
        cells: usize,
    },
}

/// The discretized rod, a [`PortHamiltonian`] system.
#[derive(Debug, Clone)]
pub struct RodGrid {
    rod: Rod,
    n: usize,
    h: f64,
    k_se: [f64; 3],
    k_bt: [f64; 3],
    rho_a: f64,
    /// $1/(\rho A)$ and $1/(\rho \mathcal I)$, the inverse masses of the efforts.
    inv_rho_a: f64,
    inv_rho_i: [f64; 3],
    b_se: [f64; 3],
    b_bt: [f64; 3],
    drag: f64,
    v_star: [f64; 3],
    u_star: [f64; 3],
    q_diag: Vec<f64>,
}

impl RodGrid {
    /// Discretize `rod` with `cells` cells.
    pub fn new(rod: Rod, cells: usize) -> Result<Self, GridError> {
        if cells == 0 {
            return Err(GridError::NoCells { cells });
        }
        let h = rod.length / (cells as f64 + 0.5);
        let k_se = rod.k_se();
        let k_bt = rod.k_bt();
        let rho_a = rod.mass_per_length();
        let rho_i = rod.inertia_per_length();
        let mut q_diag = Vec::with_capacity(STATES_PER_NODE * cells);
        for _ in 0..cells {
            q_diag.extend(k_se.map(|k| h * k));
            q_diag.extend(k_bt.map(|k| h * k));
            q_diag.extend([h / rho_a; 3]);
            q_diag.extend(rho_i.map(|m| h / m));
        }
        Ok(Self {
            b_se: rod.damping.shear_extension,
            b_bt: rod.damping.bending_torsion,
            drag: rod.damping.air_drag,
            v_star: rod.rest_shear,
            u_star: rod.rest_curvature,
            rod,
            n: cells,
            h,
            k_se,
            k_bt,
            rho_a,
            inv_rho_a: 1.0 / rho_a,
            inv_rho_i: rho_i.map(|m| 1.0 / m),
            q_diag,
        })
    }
    /// The rod.
    pub fn rod(&self) -> &Rod {
        &self.rod
    }
    /// Number of cells n.
    pub fn cells(&self) -> usize {
        self.n
    }
    /// Grid spacing h = L / (n + 1/2), m.
    pub fn spacing(&self) -> f64 {
        self.h
    }
    /// Arc length of strain node k = 1..=n+1, m.
    pub fn strain_node_s(&self, k: usize) -> f64 {
        (k as f64 - 0.5) * self.h
    }
    /// Arc length of velocity node j = 0..=n, m.
    pub fn velocity_node_s(&self, j: usize) -> f64 {
        j as f64 * self.h
    }
    /// Index of field `field` (X1..X4) of node k = 1..=n in the state vector.
    pub fn index(&self, k: usize, field: usize) -> usize {
        STATES_PER_NODE * (k - 1) + field
    }
    /// The rest state (all zeros).
    pub fn rest_state(&self) -> Vec<f64> {
        vec![0.0; STATES_PER_NODE * self.n]
    }
    /// A zero input vector.
    pub fn zero_input(&self) -> Vec<f64> {
        vec![0.0; self.input_dim()]
    }
    /// Diagonal of Kse, Kbt (N, N m^2).
    pub fn stiffness(&self) -> ([f64; 3], [f64; 3]) {
        (self.k_se, self.k_bt)
    }
    /// Strain v and curvature u at strain node k = 1..=n of state `x` (k = n+1: the rest values).
    pub fn strains(&self, x: &[f64], k: usize) -> ([f64; 3], [f64; 3]) {
        if k > self.n {
            return (self.v_star, self.u_star);
        }
        let b = self.index(k, 0);
        let mut v = self.v_star;
        let mut u = self.u_star;
        for i in 0..3 {
            v[i] += x[b + X1 + i];
            u[i] += x[b + X3 + i];
        }
        (v, u)
    }

    /// The co-energy (effort) vector $e = \mathcal L x$ on the interior nodes.
    pub fn efforts<T: Real>(&self, x: &[T], e: &mut [T]) {
        let node = STATES_PER_NODE;
        for (xk, ek) in x.chunks_exact(node).zip(e.chunks_exact_mut(node)) {
            for i in 0..3 {
                ek[X1 + i] = xk[X1 + i].scale(self.k_se[i]);
                ek[X3 + i] = xk[X3 + i].scale(self.k_bt[i]);
                ek[X2 + i] = xk[X2 + i].scale(self.inv_rho_a);
                ek[X4 + i] = xk[X4 + i].scale(self.inv_rho_i[i]);
            }
        }
    }

    /// Apply the operator (J, R or J - R) with coefficients taken from the state `x` to the
    /// extended effort vector (interior efforts `z`, boundary efforts `zb` laid out as the
    /// inputs). Fills `out` (interior rows) and `outb` (boundary rows; the output is
    /// $y = -h\,$`outb`), and returns $\sum$ over nodes of the dissipation density
    /// $z^T R z$ (per unit length; times h it is the dissipated power).
    #[allow(clippy::too_many_arguments)]
    pub fn apply<T: Real>(
        &self,
        x: &[T],
        z: &[T],
        zb: &[T],
        part: Part,
        out: &mut [T],
        outb: &mut [T],
    ) -> T {
        let n = self.n;
        let inv_h = 1.0 / self.h;
        let skew = part != Part::Dissipative;
        let damp = part != Part::Skew;
        for o in out.iter_mut() {
            *o = T::cst(0.0);
        }
        for o in outb.iter_mut() {
            *o = T::cst(0.0);
        }
        let mut dissipation = T::cst(0.0);
        let u_star = V3::<T>::cst(self.u_star);
        let v_star = V3::<T>::cst(self.v_star);
        // the entries of node k (slices of it are indexed at constant offsets: no bounds checks)
        let node = |k: usize| STATES_PER_NODE * (k - 1)..STATES_PER_NODE * k;
        // Strain node k couples velocity nodes k-1 and k; k = n+1 is the tip (boundary).
        for k in 1..=n + 1 {
            let interior = k <= n;
            let (v, u, n_k, m_k) = if interior {
                let (xk, zk) = (&x[node(k)], &z[node(k)]);
                (
                    v_star + V3::load(xk, X1),
                    u_star + V3::load(xk, X3),
                    V3::load(zk, X1),
                    V3::load(zk, X3),
                )
            } else {
                (
                    v_star,
                    u_star,
                    V3::load(zb, input::TIP_FORCE),
                    V3::load(zb, input::TIP_MOMENT),
                )
            };
            // velocity efforts at node k-1 (the clamp for k = 1) and k (absent for k = n+1)
            let (qa, wa) = if k == 1 {
                (
                    V3::load(zb, input::CLAMP_VELOCITY),
                    V3::load(zb, input::CLAMP_ANGULAR_VELOCITY),
                )
            } else {
                let za = &z[node(k - 1)];
                (V3::load(za, X2), V3::load(za, X4))
            };
            let (qb, wb) = if interior {
                let zk = &z[node(k)];
                (V3::load(zk, X2), V3::load(zk, X4))
            } else {
                (V3::zero(), V3::zero())
            };
            // A_k: strain rates
            let q_avg = (qa + qb).scale(0.5);
            let w_avg = (wa + wb).scale(0.5);
            let rate1 = (qb - qa).scale(inv_h) + u.cross(q_avg) + v.cross(w_avg);
            let rate3 = (wb - wa).scale(inv_h) + u.cross(w_avg);
            // strain-dual vector to send back through -A_k^T
            let mut s1 = V3::zero();
            let mut s3 = V3::zero();
            if skew {
                s1 = n_k;
                s3 = m_k;
                if interior {
                    let ok = &mut out[node(k)];
                    rate1.add_to(ok, X1);
                    rate3.add_to(ok, X3);
                } else {
                    rate1.add_to(outb, input::TIP_FORCE);
                    rate3.add_to(outb, input::TIP_MOMENT);
                }
            }
            if damp && interior {
                let sig1 = rate1.diag(self.b_se);
                let sig3 = rate3.diag(self.b_bt);
                dissipation += rate1.dot(sig1) + rate3.dot(sig3);
                s1 = s1 + sig1;
                s3 = s3 + sig3;
            }
            // -A_k^T (s1, s3) into the velocity rows of nodes k-1 and k
            let us1 = u.cross(s1).scale(0.5);
            let us3 = u.cross(s3).scale(0.5);
            let vs1 = v.cross(s1).scale(0.5);
            let to_qa = s1.scale(inv_h) + us1;
            let to_wa = s3.scale(inv_h) + us3 + vs1;
            if k == 1 {
                to_qa.add_to(outb, input::CLAMP_VELOCITY);
                to_wa.add_to(outb, input::CLAMP_ANGULAR_VELOCITY);
            } else {
                let oa = &mut out[node(k - 1)];
                to_qa.add_to(oa, X2);
                to_wa.add_to(oa, X4);
            }
            if interior {
                let ok = &mut out[node(k)];
                (us1 - s1.scale(inv_h)).add_to(ok, X2);
                (us3 + vs1 - s3.scale(inv_h)).add_to(ok, X4);
            }
        }
        // Velocity nodes: gyroscopic blocks, distributed ports, air drag.
        for j in 1..=n {
            let (xj, zj) = (&x[node(j)], &z[node(j)]);
            let oj = &mut out[node(j)];
            let q = V3::load(zj, X2);
            let w = V3::load(zj, X4);
            let d = input::DISTRIBUTED + 6 * (j - 1);
            if skew {
                let x4 = V3::load(xj, X4);
                let w_coef = x4.diag(self.inv_rho_i);
                // -rho A (w x q) and x4 x w
                (-w_coef.cross(q).scale(self.rho_a)).add_to(oj, X2);
                x4.cross(w).add_to(oj, X4);
                let (zd, od) = (&zb[d..d + 6], &mut outb[d..d + 6]);
                V3::load(zd, 0).add_to(oj, X2);
                V3::load(zd, 3).add_to(oj, X4);
                (-q).add_to(od, 0);
                (-w).add_to(od, 3);
            }
            if damp && self.drag > 0.0 {
                let f = q.scale(self.drag);
                dissipation += q.dot(f);
                (-f).add_to(oj, X2);
            }
        }
        dissipation
    }
}

impl RodGrid {
    /// The operator `part` at state `x` assembled as a dense matrix on the extended effort
    /// vector `[interior efforts; boundary efforts]` (size `state_dim + input_dim`): for
    /// [`Part::Skew`] this is $\begin{pmatrix} J & g \\ -g^T & 0 \end{pmatrix}$, for
    /// [`Part::Dissipative`] it is $-R$ (R acting on the velocities including the clamp's).
    /// For tests and analysis; the simulation never forms it.
    pub fn assemble(&self, x: &[f64], part: Part) -> Vec<Vec<f64>> {
        let ni = self.state_dim();
        let nb = self.input_dim();
        let mut cols = Vec::with_capacity(ni + nb);
        let mut z = vec![0.0; ni];
        let mut zb = vec![0.0; nb];
        let mut out = vec![0.0; ni];
        let mut outb = vec![0.0; nb];
        for c in 0..ni + nb {
            if c < ni {
                z[c] = 1.0;
            } else {
                zb[c - ni] = 1.0;
            }
            self.apply(x, &z, &zb, part, &mut out, &mut outb);
            cols.push([out.as_slice(), outb.as_slice()].concat());
            if c < ni {
                z[c] = 0.0;
            } else {
                zb[c - ni] = 0.0;
            }
        }
        (0..ni + nb)
            .map(|i| (0..ni + nb).map(|j| cols[j][i]).collect())
            .collect()
    }
}

impl PortHamiltonian for RodGrid {
    fn state_dim(&self) -> usize {
        STATES_PER_NODE * self.n
    }
    fn input_dim(&self) -> usize {
        input::DISTRIBUTED + 6 * self.n
    }
    fn half_bandwidth(&self) -> usize {
        // velocity rows of node k reach the velocity columns of nodes k-1, k+1 through R
        2 * 6 + 5
    }
    fn hessian_diagonal(&self) -> &[f64] {
        &self.q_diag
    }
    fn ports(&self) -> Vec<Port> {
        vec![
            Port {
                name: "clamp".into(),
                range: 0..6,
            },
            Port {
                name: "tip".into(),
                range: 6..12,
            },
            Port {
                name: "distributed".into(),
                range: 12..self.input_dim(),
            },
        ]
    }
    fn port_state_support(&self, port: usize) -> std::ops::Range<usize> {
        let n = STATES_PER_NODE * self.n;
        match port {
            0 => 0..STATES_PER_NODE,
            1 => n - STATES_PER_NODE..n,
            _ => 0..n,
        }
    }
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T {
        // the efforts are written in full before they are read
        let d = T::with_scratch(x.len(), |e| {
            self.efforts(x, e);
            self.apply(x, e, u, Part::Full, xdot, y)
        });
        for v in y.iter_mut() {
            *v = v.scale(-self.h);
        }
        d.scale(self.h)
    }
}

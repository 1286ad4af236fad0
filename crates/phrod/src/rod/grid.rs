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
///
/// The coefficients are per node: strain node k carries the harmonic mean of the stiffness
/// over its cell [(k-1)h, kh], velocity node j the mass and rotary inertia of its dual cell
/// [(j-1/2)h, (j+1/2)h] (cut at the free end) divided by h, and the tip body's, if any, at
/// the free end (docs/model.md, Segments and tip body).
#[derive(Debug, Clone)]
pub struct RodGrid {
    rod: Rod,
    n: usize,
    h: f64,
    /// Length of the boundary cell at the free end over h: 1/2 when the free end is a strain
    /// node (h = L/(n + 1/2)), 0 when it is velocity node n carrying a tip body (h = L/n).
    tip_arm: f64,
    /// Per strain node k = 1..n (index k - 1), then the free-end cell (index n).
    k_se: Vec<[f64; 3]>,
    k_bt: Vec<[f64; 3]>,
    b_se: Vec<[f64; 3]>,
    b_bt: Vec<[f64; 3]>,
    /// Per velocity node j = 1..n (index j - 1): $1/(\rho A)$ and $1/(\rho \mathcal I)$, the
    /// inverse masses of the efforts.
    rho_a: Vec<f64>,
    inv_rho_a: Vec<f64>,
    inv_rho_i: Vec<[f64; 3]>,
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
        let n = cells;
        let length = rod.length;
        let (h, tip_arm) = match rod.tip_body {
            None => (length / (n as f64 + 0.5), 0.5),
            Some(_) => (length / n as f64, 0.0),
        };
        let uniform = rod.segments.is_empty();
        let (tau_se, tau_bt) = rod.retardation_times();
        let (mut k_se, mut k_bt, mut b_se, mut b_bt) = (vec![], vec![], vec![], vec![]);
        for k in 1..=n + 1 {
            let (a, b) = (
                (k - 1) as f64 * h,
                if k > n { length } else { k as f64 * h },
            );
            let (kse, kbt) = if b > a {
                rod.mean_stiffness(a, b)
            } else {
                let l = rod.local(length);
                (l.k_se, l.k_bt)
            };
            k_se.push(kse);
            k_bt.push(kbt);
            if uniform {
                b_se.push(rod.damping.shear_extension);
                b_bt.push(rod.damping.bending_torsion);
            } else {
                b_se.push([0, 1, 2].map(|i| tau_se[i] * kse[i]));
                b_bt.push([0, 1, 2].map(|i| tau_bt[i] * kbt[i]));
            }
        }
        let (mut rho_a_nodes, mut inv_rho_a, mut inv_rho_i) = (vec![], vec![], vec![]);
        for j in 1..=n {
            let (rho_a, rho_i) = if uniform && (j < n || rod.tip_body.is_none()) {
                (rod.mass_per_length(), rod.inertia_per_length())
            } else {
                let lo = (j as f64 - 0.5) * h;
                let hi = if j == n { length } else { (j as f64 + 0.5) * h };
                let (mut m, mut ri) = rod.stretch_inertia(lo, hi);
                if let (true, Some(body)) = (j == n, rod.tip_body) {
                    m += body.mass;
                    for (r, b) in ri.iter_mut().zip(body.rotary_inertia) {
                        *r += b;
                    }
                }
                (m / h, ri.map(|v| v / h))
            };
            rho_a_nodes.push(rho_a);
            inv_rho_a.push(1.0 / rho_a);
            inv_rho_i.push(rho_i.map(|m| 1.0 / m));
        }
        let mut q_diag = Vec::with_capacity(STATES_PER_NODE * n);
        for k in 0..n {
            q_diag.extend(k_se[k].map(|v| h * v));
            q_diag.extend(k_bt[k].map(|v| h * v));
            q_diag.extend([h * inv_rho_a[k]; 3]);
            q_diag.extend(inv_rho_i[k].map(|v| h * v));
        }
        Ok(Self {
            drag: rod.damping.air_drag,
            v_star: rod.rest_shear,
            u_star: rod.rest_curvature,
            rod,
            n,
            h,
            tip_arm,
            k_se,
            k_bt,
            b_se,
            b_bt,
            rho_a: rho_a_nodes,
            inv_rho_a,
            inv_rho_i,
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
    /// Grid spacing, m: h = L / (n + 1/2), or L / n with a tip body.
    pub fn spacing(&self) -> f64 {
        self.h
    }
    /// Length of the free end's boundary cell, m: h/2 (the free end is a strain node), or 0
    /// with a tip body (the free end is velocity node n).
    pub fn tip_cell_length(&self) -> f64 {
        self.tip_arm * self.h
    }
    /// Arc length of strain node k = 1..=n+1, m (k = n + 1: the free end).
    pub fn strain_node_s(&self, k: usize) -> f64 {
        if k > self.n {
            self.rod.length
        } else {
            (k as f64 - 0.5) * self.h
        }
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
    /// Diagonal of Kse, Kbt (N, N m^2) of strain node k = 1..=n (k = n + 1: the free end's
    /// cell).
    pub fn cell_stiffness(&self, k: usize) -> ([f64; 3], [f64; 3]) {
        (self.k_se[k - 1], self.k_bt[k - 1])
    }
    /// Mass per unit length of velocity node j = 1..=n, kg/m: the mass of its dual cell
    /// (with the tip body at j = n) over h.
    pub fn mass_density(&self, j: usize) -> f64 {
        self.rho_a[j - 1]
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
        for (k, (xk, ek)) in x
            .chunks_exact(node)
            .zip(e.chunks_exact_mut(node))
            .enumerate()
        {
            let (kse, kbt, inv_a, inv_i) = (
                &self.k_se[k],
                &self.k_bt[k],
                self.inv_rho_a[k],
                &self.inv_rho_i[k],
            );
            for i in 0..3 {
                ek[X1 + i] = xk[X1 + i].scale(kse[i]);
                ek[X3 + i] = xk[X3 + i].scale(kbt[i]);
                ek[X2 + i] = xk[X2 + i].scale(inv_a);
                ek[X4 + i] = xk[X4 + i].scale(inv_i[i]);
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
            // A_k: strain rates; the free end's cell has length tip_arm h (its velocity
            // node k is absent), so its averages weigh node k-1 by tip_arm
            let avg = if interior { 0.5 } else { self.tip_arm };
            let q_avg = (qa + qb).scale(avg);
            let w_avg = (wa + wb).scale(avg);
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
                let sig1 = rate1.diag(self.b_se[k - 1]);
                let sig3 = rate3.diag(self.b_bt[k - 1]);
                dissipation += rate1.dot(sig1) + rate3.dot(sig3);
                s1 = s1 + sig1;
                s3 = s3 + sig3;
            }
            // -A_k^T (s1, s3) into the velocity rows of nodes k-1 and k
            let us1 = u.cross(s1).scale(avg);
            let us3 = u.cross(s3).scale(avg);
            let vs1 = v.cross(s1).scale(avg);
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
                let w_coef = x4.diag(self.inv_rho_i[j - 1]);
                // -rho A (w x q) and x4 x w
                (-w_coef.cross(q).scale(self.rho_a[j - 1])).add_to(oj, X2);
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

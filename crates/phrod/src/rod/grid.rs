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

use super::layout::Layout;
use super::model::Rod;
pub use super::scheme::GridError;
use super::scheme::Scheme;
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

/// The discretized rod, a [`PortHamiltonian`] system.
///
/// In the weighted form $\mathcal W \dot x = (S - D)\,e + \ldots$ with $\mathcal W$ the
/// diagonal of node weights (h on the staggered grid), S skew and D the Kelvin-Voigt part:
/// the Hamiltonian is $H = \tfrac12 \sum_i \mathcal W_i e_i x_i$ and `flow` returns
/// $\dot x = \mathcal W^{-1}(\ldots)$. The coefficients are per node (see [`Layout`]).
#[derive(Debug, Clone)]
pub struct RodGrid {
    rod: Rod,
    scheme: Scheme,
    n: usize,
    layout: Layout,
    inv_rho_a: Vec<f64>,
    inv_rho_i: Vec<[f64; 3]>,
    drag: f64,
    v_star: [f64; 3],
    u_star: [f64; 3],
    q_diag: Vec<f64>,
    row_weight: Vec<f64>,
    half_bandwidth: usize,
}

impl RodGrid {
    /// Discretize `rod` with `cells` cells of the staggered grid.
    pub fn new(rod: Rod, cells: usize) -> Result<Self, GridError> {
        Self::with_scheme(rod, cells, Scheme::Staggered)
    }
    /// Discretize `rod` with `cells` cells (elements) of `scheme`.
    pub fn with_scheme(rod: Rod, cells: usize, scheme: Scheme) -> Result<Self, GridError> {
        let layout = Layout::new(&rod, cells, scheme)?;
        let n = layout.rho_a.len();
        let inv_rho_a: Vec<f64> = layout.rho_a.iter().map(|m| 1.0 / m).collect();
        let inv_rho_i: Vec<[f64; 3]> = layout.rho_i.iter().map(|r| r.map(|m| 1.0 / m)).collect();
        let mut q_diag = Vec::with_capacity(STATES_PER_NODE * n);
        let mut row_weight = Vec::with_capacity(STATES_PER_NODE * n);
        for k in 0..n {
            let (w, g) = (layout.stencils[k].weight, layout.velocity_weight[k]);
            q_diag.extend(layout.k_se[k].map(|v| w * v));
            q_diag.extend(layout.k_bt[k].map(|v| w * v));
            q_diag.extend([g * inv_rho_a[k]; 3]);
            q_diag.extend(inv_rho_i[k].map(|v| g * v));
            row_weight.extend([w; 6]);
            row_weight.extend([g; 6]);
        }
        // strain rows (12p + 0..6) reach the velocity columns (12q + 6..12) of their stencil,
        // and through R = A^T B A a velocity row those of every node sharing a stencil
        let mut half_bandwidth = 0;
        for (p, st) in layout.stencils.iter().take(n).enumerate() {
            let nodes = (st.first.max(1)..st.first + st.len).map(|b| b - 1);
            for q in nodes.clone() {
                let reach = if q >= p {
                    STATES_PER_NODE * (q - p) + 11
                } else {
                    STATES_PER_NODE * (p - q) - 1
                };
                half_bandwidth = half_bandwidth.max(reach);
                for r in nodes.clone() {
                    half_bandwidth = half_bandwidth.max(STATES_PER_NODE * q.abs_diff(r) + 5);
                }
            }
        }
        Ok(Self {
            drag: rod.damping.air_drag,
            v_star: rod.rest_shear,
            u_star: rod.rest_curvature,
            rod,
            scheme,
            n,
            layout,
            inv_rho_a,
            inv_rho_i,
            q_diag,
            row_weight,
            half_bandwidth,
        })
    }
    /// The rod.
    pub fn rod(&self) -> &Rod {
        &self.rod
    }
    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }
    /// Number of cells (staggered) or elements (mixed), as in `[discretization] cells`.
    pub fn cells(&self) -> usize {
        self.layout.cells
    }
    /// Number of nodes n: strain points and velocity nodes each (the cells times the scheme's
    /// nodes per cell).
    pub fn nodes(&self) -> usize {
        self.n
    }
    /// The spacing, m: the cell h = L / (n + 1/2), or L / n with a tip body (staggered); the
    /// mean element length L / cells (mixed).
    pub fn spacing(&self) -> f64 {
        self.layout.h
    }
    /// Length of the free end's boundary cell, m: h/2 (the staggered grid's free end is a
    /// strain node), or 0 (the free end is velocity node n: a tip body, or mixed elements).
    pub fn tip_cell_length(&self) -> f64 {
        self.layout.tip_arm * self.layout.h
    }
    /// The elements (start, length), m, of the mixed scheme (empty for the staggered grid).
    pub fn elements(&self) -> &[(f64, f64)] {
        &self.layout.elements
    }
    /// The reference element of the mixed scheme (None for the staggered grid).
    pub fn reference_element(&self) -> Option<&super::scheme::ReferenceElement> {
        self.layout.reference.as_ref()
    }
    /// Arc length of strain point k = 1..=n+1, m (k = n + 1: the free end).
    pub fn strain_node_s(&self, k: usize) -> f64 {
        self.layout.strain_s[k - 1]
    }
    /// Arc length of velocity node j = 0..=n, m.
    pub fn velocity_node_s(&self, j: usize) -> f64 {
        self.layout.velocity_s[j]
    }
    /// Weight $G_j$ (m) of velocity node j = 1..=n: its length of rod.
    pub fn velocity_weight(&self, j: usize) -> f64 {
        self.layout.velocity_weight[j - 1]
    }
    /// The weight of each state's row (m): $W_a$ for strains, $G_b$ for momenta.
    pub fn row_weights(&self) -> &[f64] {
        &self.row_weight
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
    /// Diagonal of Kse, Kbt (N, N m^2) of strain point k = 1..=n (k = n + 1: the free end).
    pub fn cell_stiffness(&self, k: usize) -> ([f64; 3], [f64; 3]) {
        (self.layout.k_se[k - 1], self.layout.k_bt[k - 1])
    }
    /// Mass per unit length of velocity node j = 1..=n, kg/m: its lumped mass (with the tip
    /// body at j = n) over its weight.
    pub fn mass_density(&self, j: usize) -> f64 {
        self.layout.rho_a[j - 1]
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
        let l = &self.layout;
        for (k, (xk, ek)) in x
            .chunks_exact(node)
            .zip(e.chunks_exact_mut(node))
            .enumerate()
        {
            let (kse, kbt, inv_a, inv_i) = (
                &l.k_se[k],
                &l.k_bt[k],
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
    /// inputs). Fills `out` (interior rows, $\mathcal W^{-1}$ times the weighted operator) and
    /// `outb` (boundary rows, weighted: the output is $y = -$`outb`), and returns the
    /// dissipated power $z^T R z$ (W for efforts in SI).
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
        // (two loops, each a fill: a chained iterator is not)
        for o in out.iter_mut() {
            *o = T::cst(0.0);
        }
        for o in outb.iter_mut() {
            *o = T::cst(0.0);
        }
        self.stencil_strain_rows(x, z, zb, part, out, outb)
            + self.velocity_rows(x, z, zb, part, out, outb)
    }

    /// The strain points of either scheme (docs/model.md, Mixed elements; one loop for both:
    /// the staggered grid's Fig. 13 run took 1.8 % more wall time through it than through the
    /// loop it had before, median of 10 paired runs, decision 53): strain point a with
    /// stencil over velocity nodes b sends the rates
    /// $r_1 = \sum_b D_{ab} q_b + \hat u_a \bar q_a + \hat v_a \bar\omega_a$,
    /// $r_3 = \sum_b D_{ab}\omega_b + \hat u_a \bar\omega_a$ ($\bar q_a = \sum_b N_{ab} q_b$)
    /// to its strain rows, and $-A_a^T$ of its stress $(s_1, s_3)$ (plus the viscous stress
    /// $B r$) to the velocity rows, scaled by $W_a / G_b$.
    #[allow(clippy::too_many_arguments)]
    fn stencil_strain_rows<T: Real>(
        &self,
        x: &[T],
        z: &[T],
        zb: &[T],
        part: Part,
        out: &mut [T],
        outb: &mut [T],
    ) -> T {
        let n = self.n;
        let skew = part != Part::Dissipative;
        let damp = part != Part::Skew;
        let mut dissipation = T::cst(0.0);
        let u_star = V3::<T>::cst(self.u_star);
        let v_star = V3::<T>::cst(self.v_star);
        let l = &self.layout;
        let node = |k: usize| STATES_PER_NODE * (k - 1)..STATES_PER_NODE * k;
        let velocity = |b: usize| -> (V3<T>, V3<T>) {
            if b == 0 {
                (
                    V3::load(zb, input::CLAMP_VELOCITY),
                    V3::load(zb, input::CLAMP_ANGULAR_VELOCITY),
                )
            } else {
                let zk = &z[node(b)];
                (V3::load(zk, X2), V3::load(zk, X4))
            }
        };
        for (a, st) in l.stencils.iter().enumerate() {
            let (k, interior) = (a + 1, a < n);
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
            let (mut dq, mut dw, mut q_avg, mut w_avg) =
                (V3::zero(), V3::zero(), V3::zero(), V3::zero());
            for i in 0..st.len {
                let (q, w) = velocity(st.first + i);
                dq = dq + q.scale(st.d[i]);
                dw = dw + w.scale(st.d[i]);
                q_avg = q_avg + q.scale(st.avg[i]);
                w_avg = w_avg + w.scale(st.avg[i]);
            }
            let rate1 = dq + u.cross(q_avg) + v.cross(w_avg);
            let rate3 = dw + u.cross(w_avg);
            // strain-dual vector to send back through -A_a^T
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
                let sig1 = rate1.diag(l.b_se[a]);
                let sig3 = rate3.diag(l.b_bt[a]);
                dissipation += (rate1.dot(sig1) + rate3.dot(sig3)).scale(st.weight);
                s1 = s1 + sig1;
                s3 = s3 + sig3;
            }
            // -A_a^T (s1, s3) into the velocity rows of the stencil's nodes
            let us1 = u.cross(s1);
            let to_w = u.cross(s3) + v.cross(s1);
            for i in 0..st.len {
                let b = st.first + i;
                let (d, c) = (st.back_d[i], st.back_avg[i]);
                let to_q = us1.scale(c) - s1.scale(d);
                let to_w = to_w.scale(c) - s3.scale(d);
                if b == 0 {
                    to_q.add_to(outb, input::CLAMP_VELOCITY);
                    to_w.add_to(outb, input::CLAMP_ANGULAR_VELOCITY);
                } else {
                    let ob = &mut out[node(b)];
                    to_q.add_to(ob, X2);
                    to_w.add_to(ob, X4);
                }
            }
        }
        dissipation
    }

    /// The velocity nodes: gyroscopic blocks, distributed ports (outputs weighted by $G_j$),
    /// air drag.
    #[allow(clippy::too_many_arguments)]
    fn velocity_rows<T: Real>(
        &self,
        x: &[T],
        z: &[T],
        zb: &[T],
        part: Part,
        out: &mut [T],
        outb: &mut [T],
    ) -> T {
        let skew = part != Part::Dissipative;
        let damp = part != Part::Skew;
        let mut dissipation = T::cst(0.0);
        let l = &self.layout;
        let node = |k: usize| STATES_PER_NODE * (k - 1)..STATES_PER_NODE * k;
        let n = self.n;
        for j in 1..=n {
            let (xj, zj) = (&x[node(j)], &z[node(j)]);
            let oj = &mut out[node(j)];
            let q = V3::load(zj, X2);
            let w = V3::load(zj, X4);
            let g = l.velocity_weight[j - 1];
            let d = input::DISTRIBUTED + 6 * (j - 1);
            if skew {
                let x4 = V3::load(xj, X4);
                let w_coef = x4.diag(self.inv_rho_i[j - 1]);
                // -rho A (w x q) and x4 x w
                (-w_coef.cross(q).scale(l.rho_a[j - 1])).add_to(oj, X2);
                x4.cross(w).add_to(oj, X4);
                let (zd, od) = (&zb[d..d + 6], &mut outb[d..d + 6]);
                V3::load(zd, 0).add_to(oj, X2);
                V3::load(zd, 3).add_to(oj, X4);
                (-q.scale(g)).add_to(od, 0);
                (-w.scale(g)).add_to(od, 3);
            }
            if damp && self.drag > 0.0 {
                let f = q.scale(self.drag);
                dissipation += q.dot(f).scale(g);
                (-f).add_to(oj, X2);
            }
        }
        dissipation
    }
}

impl RodGrid {
    /// The operator `part` at state `x` in its weighted form, assembled as a dense matrix on
    /// the extended effort vector `[interior efforts; boundary efforts]` (size `state_dim +
    /// input_dim`; interior rows times their weights $\mathcal W$): for [`Part::Skew`] this is
    /// $\begin{pmatrix} S & g \\ -g^T & 0 \end{pmatrix}$ with $S$ skew, for
    /// [`Part::Dissipative`] it is $-D$ (D acting on the velocities including the clamp's).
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
            for (o, w) in out.iter_mut().zip(&self.row_weight) {
                *o *= w;
            }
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
        self.half_bandwidth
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
            0 => 0..STATES_PER_NODE * self.scheme.nodes_per_cell(),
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
            *v = v.scale(-1.0);
        }
        d
    }
}

//! A reduced model of the fiber on its tube that keeps the port-Hamiltonian structure
//! (docs/linear.md, Reduced model).
//!
//! The scanner linearized about rest, $\dot x = (J - R) Q x + G u$, is written in energy
//! coordinates $\xi = Q^{1/2} x$: $\dot\xi = (J_\xi - R_\xi)\xi + G_\xi u$ with
//! $J_\xi = Q^{1/2} J Q^{1/2}$ skew, $R_\xi = Q^{1/2} R Q^{1/2} \ge 0$, $G_\xi = Q^{1/2} G$,
//! $H = \tfrac12 |\xi|^2$. A Galerkin projection on an orthonormal basis $W$ ($\xi \approx W z$,
//! $W^T W = I$) gives
//!
//! $$\dot z = (J_r - R_r) z + G_r u,\quad y = G_r^T z,\quad H_r = \tfrac12 |z|^2,$$
//!
//! $J_r = W^T J_\xi W$ skew, $R_r = W^T R_\xi W \ge 0$, $G_r = W^T G_\xi$: a port-Hamiltonian
//! system again, passive for every basis, whose energy is the full model's energy of the lifted
//! state $x = Q^{-1/2} W z$ exactly. The basis: the rigid motion of tube and fiber along x and
//! y, displaced (tube position, no strain) and moving (tube momentum $M v$, fiber momentum
//! density $\rho A v$), and the real invariant planes of the lowest `modes_per_plane` undamped
//! modes per plane of the fiber clamped on a tube held still (eigenvectors of the rod block of
//! $J_\xi$), orthonormalized: a port-Hamiltonian Craig-Bampton basis. The static response to
//! the voltages, a rigid displacement, lies in it, so the reduced static gain is the full linear
//! model's exactly.
//!
//! The outputs are the linearized ones: tip position $p_{tip} = p_{rest} + C_{tip} Q^{-1/2} W z$,
//! tube position and velocity. The model is linear: it is right where the fiber's geometric
//! nonlinearity is negligible (docs/linear.md gives the amplitude where it errs by 1 %).

use crate::actuator::FiberScanner;
use crate::math::Real;
use crate::ph::{Port, PortHamiltonian};
use faer::linalg::solvers::Solve;
use faer::Mat;

/// Why a reduced model cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReducedError {
    /// More modes asked for than the discretized model has.
    #[error("model.modes = {asked} per plane, but this discretization has {available} bending modes per plane (take fewer modes or more cells)")]
    TooManyModes {
        /// Modes per plane asked for.
        asked: usize,
        /// Bending modes per plane available.
        available: usize,
    },
    /// A dense factorization or eigen decomposition failed.
    #[error("reduced model: {0}")]
    Failed(&'static str),
    /// The tube has hysteresis or creep, which a linear modal model cannot carry.
    #[error("model.kind = \"reduced\" needs a linear tube: remove [piezo.hysteresis] and [piezo.creep], or use the full model")]
    NonlinearTube,
}

/// The states of the linear tube (p1, m1, p2, m2) that lead the full model's state.
const PIEZO_STATES: usize = 4;

/// The reduced scanner (see the module doc).
#[derive(Debug, Clone)]
pub struct ReducedScanner {
    full: FiberScanner,
    modes_per_plane: usize,
    /// J_r - R_r, row-major r x r.
    a: Vec<f64>,
    /// R_r, row-major r x r.
    r: Vec<f64>,
    /// G_r^T, row-major m x r (input k's column of G_r is contiguous).
    gt: Vec<f64>,
    ones: Vec<f64>,
    /// Q^{-1/2} W, n x r: the lifted full state of z.
    lift: Mat<f64>,
    /// Rows over z: tip x, tip y (displacement), tube x, tube y, tube vx, tube vy.
    rows: [Vec<f64>; 6],
    /// The rod's rest state and the tip's rest position (global frame), m.
    rod_rest: Vec<f64>,
    rest_tip: [f64; 3],
}

/// Orthonormalize `v` against `basis` (modified Gram-Schmidt, twice) and append it if what is
/// left is more than `keep` of its norm.
fn append_orthonormal(basis: &mut Vec<Vec<f64>>, mut v: Vec<f64>, keep: f64) {
    let norm0 = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    if norm0 == 0.0 {
        return;
    }
    for _ in 0..2 {
        for b in basis.iter() {
            let d: f64 = b.iter().zip(&v).map(|(a, c)| a * c).sum();
            for (vi, bi) in v.iter_mut().zip(b) {
                *vi -= d * bi;
            }
        }
    }
    let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    if norm > keep * norm0 {
        v.iter_mut().for_each(|a| *a /= norm);
        basis.push(v);
    }
}

/// $a \cdot b$ with four partial sums (vectorizable).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// The rigid motion of tube and fiber along x and y, orthonormalized in energy coordinates
/// (`s`: the square roots of Q): displaced (tube position, no strain) and moving (tube
/// momentum M v, fiber momentum density rho A v). With these in the basis, the static response
/// to the voltages, a rigid displacement, lies in it exactly.
fn rigid_motion(full: &FiberScanner, s: &[f64]) -> Vec<Vec<f64>> {
    let n = full.state_dim();
    let tube = full.piezo();
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for d in [(1.0, 0.0), (0.0, 1.0)] {
        let (a, b) = tube.to_principal(d.0, d.1);
        let mut position = vec![0.0; n];
        position[0] = a;
        position[2] = b;
        let mut moving = vec![0.0; n];
        moving[1] = tube.mass * a;
        moving[3] = tube.mass * b;
        for node in 0..full.rod().nodes() {
            let at = PIEZO_STATES + node * crate::rod::grid::STATES_PER_NODE + 6;
            let rho_a = full.rod().mass_density(node + 1);
            moving[at] = rho_a * d.0;
            moving[at + 1] = rho_a * d.1;
        }
        for v in [position, moving] {
            let xi: Vec<f64> = v.iter().zip(s).map(|(a, si)| a * si).collect();
            append_orthonormal(&mut basis, xi, 1e-8);
        }
    }
    basis
}

/// The output rows of the reduced state: tip x, y, tube x, y and tube velocity x, y, each a
/// full model's row through the lift from reduced to full states.
fn output_rows(full: &FiberScanner, x0: &[f64], lift: &Mat<f64>) -> [Vec<f64>; 6] {
    let (n, r) = (lift.nrows(), lift.ncols());
    let over_z = |row: &[f64]| -> Vec<f64> {
        (0..r)
            .map(|j| (0..n).map(|i| row[i] * lift[(i, j)]).sum())
            .collect()
    };
    let mass = full.piezo().mass;
    let velocity_row = |axis: usize| {
        let p = full.piezo_output_row(axis);
        let mut v = vec![0.0; n];
        v[1] = p[0] / mass;
        v[3] = p[2] / mass;
        v
    };
    [
        over_z(&full.tip_output_row(x0, 0)),
        over_z(&full.tip_output_row(x0, 1)),
        over_z(&full.piezo_output_row(0)),
        over_z(&full.piezo_output_row(1)),
        over_z(&velocity_row(0)),
        over_z(&velocity_row(1)),
    ]
}

impl ReducedScanner {
    /// The reduced model of `full` with `modes_per_plane` modes in each lateral plane.
    pub fn new(full: FiberScanner, modes_per_plane: usize) -> Result<Self, ReducedError> {
        if !full.piezo().is_linear() {
            return Err(ReducedError::NonlinearTube);
        }
        let n = full.state_dim();
        let m = full.input_dim();
        let x0 = full.rest_state();
        let u0 = full.zero_input();
        let q = full.hessian_diagonal().to_vec();
        let s: Vec<f64> = q.iter().map(|v| v.sqrt()).collect();
        let band = crate::ph::state_jacobian(&full, &x0, &u0);
        let bw = full.half_bandwidth();
        // energy coordinates: M_xi = S A S^-1 = J_xi - R_xi
        let mxi = Mat::from_fn(n, n, |i, j| {
            if i.abs_diff(j) <= bw {
                s[i] * band.get(i, j) / s[j]
            } else {
                0.0
            }
        });
        let jxi = Mat::from_fn(n, n, |i, j| 0.5 * (mxi[(i, j)] - mxi[(j, i)]));
        let rxi = Mat::from_fn(n, n, |i, j| -0.5 * (mxi[(i, j)] + mxi[(j, i)]));
        let gxi: Vec<Vec<f64>> = (0..m)
            .map(|k| {
                let c = crate::ph::input_column(&full, &x0, &u0, k);
                c.iter().zip(&s).map(|(a, si)| a * si).collect()
            })
            .collect();
        // the clamped fiber's undamped modes: the rod block of J_xi (tube held) is skew
        // (normal), its eigenvalues +-i w with orthogonal eigenvectors; the real and imaginary
        // parts of the one for +i w span the mode's invariant plane
        let nr = n - PIEZO_STATES;
        let rod_block = Mat::from_fn(nr, nr, |i, j| jxi[(PIEZO_STATES + i, PIEZO_STATES + j)]);
        let eig = rod_block
            .eigen()
            .map_err(|_| ReducedError::Failed("the modal eigen decomposition did not converge"))?;
        let lambda: Vec<faer::c64> = eig.S().column_vector().iter().copied().collect();
        let vectors = eig.U();
        let top = lambda.iter().map(|l| l.im.abs()).fold(0.0, f64::max);
        let mut order: Vec<usize> = (0..lambda.len())
            .filter(|&k| lambda[k].im > 1e-12 * top)
            .collect();
        order.sort_by(|&a, &b| lambda[a].im.total_cmp(&lambda[b].im));
        // bending modes per plane: two planes; the rod's torsion, extension and shear lie far
        // above the first bending modes of a slender fiber
        let available = full.rod().nodes() / 2;
        if modes_per_plane == 0 || modes_per_plane > available {
            return Err(ReducedError::TooManyModes {
                asked: modes_per_plane,
                available,
            });
        }
        let mut count = (2 * modes_per_plane).min(order.len());
        // never split a set of equal frequencies (the x and y planes of a symmetric fiber)
        while count < order.len()
            && (lambda[order[count]].im - lambda[order[count - 1]].im).abs()
                <= 1e-6 * lambda[order[count - 1]].im
        {
            count += 1;
        }
        let mut basis = rigid_motion(&full, &s);
        for &k in &order[..count] {
            for part in [0, 1] {
                let mut v = vec![0.0; n];
                for i in 0..nr {
                    let c = vectors[(i, k)];
                    v[PIEZO_STATES + i] = if part == 0 { c.re } else { c.im };
                }
                append_orthonormal(&mut basis, v, 1e-8);
            }
        }
        let r = basis.len();
        let w = Mat::from_fn(n, r, |i, j| basis[j][i]);
        let jr = w.transpose() * &jxi * &w;
        let rr = w.transpose() * &rxi * &w;
        let mut a = vec![0.0; r * r];
        let mut rsym = vec![0.0; r * r];
        for i in 0..r {
            for j in 0..r {
                let jij = 0.5 * (jr[(i, j)] - jr[(j, i)]);
                let rij = 0.5 * (rr[(i, j)] + rr[(j, i)]);
                a[i * r + j] = jij - rij;
                rsym[i * r + j] = rij;
            }
        }
        let mut gt = vec![0.0; m * r];
        for (k, col) in gxi.iter().enumerate() {
            for i in 0..r {
                gt[k * r + i] = (0..n).map(|l| w[(l, i)] * col[l]).sum();
            }
        }
        let lift = Mat::from_fn(n, r, |i, j| w[(i, j)] / s[i]);
        let rows = output_rows(&full, &x0, &lift);
        if a.iter().chain(&gt).any(|v| !v.is_finite()) {
            return Err(ReducedError::Failed(
                "the projected matrices are not finite",
            ));
        }
        let rod_rest = full.rod().rest_state();
        let tip = crate::rod::reconstruct::tip_position(
            full.rod(),
            &rod_rest,
            &crate::rod::BasePose::default(),
        );
        Ok(Self {
            rod_rest,
            rest_tip: [tip.x, tip.y, tip.z],
            full,
            modes_per_plane,
            a,
            r: rsym,
            gt,
            ones: vec![1.0; r],
            lift,
            rows,
        })
    }

    /// The full model it reduces.
    pub fn full(&self) -> &FiberScanner {
        &self.full
    }
    /// Modes per lateral plane.
    pub fn modes_per_plane(&self) -> usize {
        self.modes_per_plane
    }
    /// The rod's rest state (strains at rest, at rest).
    pub fn rod_rest_state(&self) -> &[f64] {
        &self.rod_rest
    }
    /// The tip's rest position (global frame), m.
    pub fn rest_tip(&self) -> [f64; 3] {
        self.rest_tip
    }
    /// The zero state.
    pub fn rest_state(&self) -> Vec<f64> {
        vec![0.0; self.ones.len()]
    }
    /// Tip displacement (x, y) from rest, linearized, m.
    pub fn tip_displacement(&self, z: &[f64]) -> [f64; 2] {
        [dot(&self.rows[0], z), dot(&self.rows[1], z)]
    }
    /// Tube position and velocity (x, y, vx, vy), m and m/s.
    pub fn piezo_motion(&self, z: &[f64]) -> [f64; 4] {
        [2, 3, 4, 5].map(|k| dot(&self.rows[k], z))
    }
    /// The full model's state of `z`: $x = Q^{-1/2} W z$.
    pub fn lift(&self, z: &[f64]) -> Vec<f64> {
        let n = self.lift.nrows();
        (0..n)
            .map(|i| (0..z.len()).map(|j| self.lift[(i, j)] * z[j]).sum())
            .collect()
    }
    /// The lifted tube states (p1, m1, p2, m2).
    pub fn tube_state(&self, z: &[f64]) -> Vec<f64> {
        (0..PIEZO_STATES)
            .map(|i| (0..z.len()).map(|j| self.lift[(i, j)] * z[j]).sum())
            .collect()
    }
    /// The output rows over z (tip x, tip y, tube x, tube y), for frequency responses.
    pub fn output_rows(&self) -> [&[f64]; 4] {
        [&self.rows[0], &self.rows[1], &self.rows[2], &self.rows[3]]
    }
}

impl PortHamiltonian for ReducedScanner {
    fn state_dim(&self) -> usize {
        self.ones.len()
    }
    fn input_dim(&self) -> usize {
        self.full.input_dim()
    }
    fn half_bandwidth(&self) -> usize {
        self.ones.len().saturating_sub(1)
    }
    fn hessian_diagonal(&self) -> &[f64] {
        &self.ones
    }
    fn ports(&self) -> Vec<Port> {
        self.full.ports()
    }
    /// $\dot z = (J_r - R_r) z + G_r u$, $y = G_r^T z$, dissipation $z^T R_r z$ (inputs that
    /// are exactly zero, most of the rod's distributed loads, are skipped).
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T {
        let r = self.ones.len();
        let mut dissipated = T::cst(0.0);
        for i in 0..r {
            let (a, rr) = (&self.a[i * r..(i + 1) * r], &self.r[i * r..(i + 1) * r]);
            let mut acc = T::cst(0.0);
            let mut rz = T::cst(0.0);
            for j in 0..r {
                acc += x[j].scale(a[j]);
                rz += x[j].scale(rr[j]);
            }
            xdot[i] = acc;
            dissipated += x[i] * rz;
        }
        for (k, (uk, yk)) in u.iter().zip(y.iter_mut()).enumerate() {
            let g = &self.gt[k * r..(k + 1) * r];
            let mut acc = T::cst(0.0);
            for i in 0..r {
                acc += x[i].scale(g[i]);
            }
            *yk = acc;
            if !uk.is_zero() {
                for i in 0..r {
                    xdot[i] += uk.scale(g[i]);
                }
            }
        }
        dissipated
    }
}

/// The implicit midpoint step of the reduced model, solved once for a step `dt`: the model is
/// linear and time-invariant, so $z_1 = P z_0 + \Gamma u$ with
/// $P = (I - \tfrac{h}{2} A)^{-1}(I + \tfrac{h}{2} A)$, $\Gamma = h (I - \tfrac{h}{2} A)^{-1} G_r$,
/// $A = J_r - R_r$: the same midpoint solution that Newton's method converges to, exact in one
/// matrix product. The discrete balance $H_1 - H_0 = h\,(y_m \cdot u - z_m^T R_r z_m)$ with
/// $z_m = (z_0 + z_1)/2$ holds to round-off (the skew part cancels in $z_m^T A z_m$).
#[derive(Debug, Clone)]
pub struct LinearStep {
    dt: f64,
    /// P, row-major r x r.
    p: Vec<f64>,
    /// Gamma^T, row-major m x r.
    gamma_t: Vec<f64>,
    /// (I - h/2 A)^-1, row-major r x r, for one refinement per step.
    inverse: Vec<f64>,
    residual: Vec<f64>,
    /// The port of each input.
    port_of: Vec<usize>,
    ports: usize,
    z0: Vec<f64>,
    zm: Vec<f64>,
    active: Vec<usize>,
}

impl LinearStep {
    /// The step of `dt` s for `model`.
    pub fn new(model: &ReducedScanner, dt: f64) -> Result<Self, ReducedError> {
        let r = model.state_dim();
        let m = model.input_dim();
        let h = 0.5 * dt;
        let eye = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
        let lhs = Mat::from_fn(r, r, |i, j| eye(i, j) - h * model.a[i * r + j]);
        let rhs = Mat::from_fn(r, r, |i, j| eye(i, j) + h * model.a[i * r + j]);
        let g = Mat::from_fn(r, m, |i, k| dt * model.gt[k * r + i]);
        let lu = lhs.partial_piv_lu();
        let p = lu.solve(&rhs);
        let gamma = lu.solve(&g);
        let inverse = lu.solve(Mat::<f64>::identity(r, r));
        let inverse: Vec<f64> = (0..r * r).map(|k| inverse[(k / r, k % r)]).collect();
        let p: Vec<f64> = (0..r * r).map(|k| p[(k / r, k % r)]).collect();
        let gamma_t: Vec<f64> = (0..m * r).map(|k| gamma[(k % r, k / r)]).collect();
        if p.iter().chain(&gamma_t).any(|v| !v.is_finite()) {
            return Err(ReducedError::Failed(
                "the midpoint step matrix is not finite",
            ));
        }
        let ports = model.ports();
        Ok(Self {
            dt,
            p,
            gamma_t,
            inverse,
            residual: vec![0.0; r],
            port_of: (0..m)
                .map(|k| ports.iter().position(|p| p.range.contains(&k)).unwrap_or(0))
                .collect(),
            ports: ports.len(),
            z0: Vec::with_capacity(r),
            zm: Vec::with_capacity(r),
            active: Vec::with_capacity(m),
        })
    }

    /// Advance `z` by one step with the inputs `u` held (`rod_loaded`: whether any of the
    /// rod's load inputs, after the voltages, may be non-zero): the energy flows of the step and
    /// the tip port's midpoint output (the tip's velocity along x and y, m/s).
    pub fn step(
        &mut self,
        model: &ReducedScanner,
        z: &mut [f64],
        u: &[f64],
        rod_loaded: bool,
    ) -> (crate::ph::StepEnergy, [f64; 2]) {
        let r = z.len();
        self.z0.clear();
        self.z0.extend_from_slice(z);
        for (i, zi) in z.iter_mut().enumerate() {
            *zi = dot(&self.p[i * r..(i + 1) * r], &self.z0);
        }
        // the inputs that are on: the voltages, and the rod's loads if any
        self.active.clear();
        self.active
            .extend((0..2.min(u.len())).filter(|&k| u[k] != 0.0));
        if rod_loaded {
            self.active.extend((2..u.len()).filter(|&k| u[k] != 0.0));
        }
        for &k in &self.active {
            let g = &self.gamma_t[k * r..(k + 1) * r];
            for (zi, gi) in z.iter_mut().zip(g) {
                *zi += u[k] * gi;
            }
        }
        // one refinement: the product with the precomputed P carries the same rounding every
        // step, which the ledger would accumulate; the residual of the midpoint equation
        // rho = z1 - z0 - dt (A z_m + G u) and z1 -= (I - dt/2 A)^-1 rho leave only round-off
        self.zm.clear();
        self.zm
            .extend(z.iter().zip(&self.z0).map(|(a, b)| 0.5 * (a + b)));
        let zm = &mut self.zm;
        for (i, rho) in self.residual.iter_mut().enumerate() {
            let a = &model.a[i * r..(i + 1) * r];
            *rho = z[i] - self.z0[i] - self.dt * dot(a, zm);
        }
        for &k in &self.active {
            let g = &model.gt[k * r..(k + 1) * r];
            for (ri, gi) in self.residual.iter_mut().zip(g) {
                *ri -= self.dt * u[k] * gi;
            }
        }
        for i in 0..r {
            z[i] -= dot(&self.inverse[i * r..(i + 1) * r], &self.residual);
            zm[i] = 0.5 * (z[i] + self.z0[i]);
        }
        let mut supplied = vec![0.0; self.ports];
        for &k in &self.active {
            let y = dot(&model.gt[k * r..(k + 1) * r], zm);
            supplied[self.port_of[k]] += self.dt * y * u[k];
        }
        // the scanner's inputs: voltages, then the rod's tip force (x, y, z)
        let tip = [2, 3].map(|k| dot(&model.gt[k * r..(k + 1) * r], zm));
        let mut dissipation = 0.0;
        for i in 0..r {
            dissipation += zm[i] * dot(&model.r[i * r..(i + 1) * r], zm);
        }
        let energy = crate::ph::StepEnergy {
            before: 0.5 * self.z0.iter().map(|v| v * v).sum::<f64>(),
            after: 0.5 * z.iter().map(|v| v * v).sum::<f64>(),
            dissipated: self.dt * dissipation,
            supplied,
        };
        (energy, tip)
    }
}

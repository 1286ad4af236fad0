//! Centerline and frames from the strains (docs/model.md, Staggered grid): positions and rotations are
//! not states; they are marched from the clamp with the exponential map,
//! $\Phi_k = \Phi_{k-1}\exp(h\hat u_k)$, $p_k = p_{k-1} + h\,\Phi_{k-1}\exp(\tfrac h2\hat u_k)\,v_k$,
//! and the last half cell to the tip with the tip strains $u_{n+1}, v_{n+1}$:
//! $\Phi_{tip} = \Phi_n \exp(\tfrac h2 \hat u_{n+1})$,
//! $p_{tip} = p_n + \tfrac h2\,\Phi_n \exp(\tfrac h4\hat u_{n+1})\,v_{n+1}$ (the midpoint rule of the
//! interior cells applied to the half cell).

use super::grid::{RodGrid, STATES_PER_NODE, X1, X3};
use crate::math::{Real, M3, V3};
use nalgebra::{Matrix3, Vector3};

/// The pose of the clamp: position (m) and rotation (local to global).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasePose {
    /// Position of the clamp, m.
    pub position: [f64; 3],
    /// Rotation matrix of the clamp frame (columns: local axes in the global frame).
    pub rotation: [[f64; 3]; 3],
}

impl Default for BasePose {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        }
    }
}

/// The centerline and frames of a rod configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Arc length of each point (clamp, velocity nodes 1..n, tip), m.
    pub s: Vec<f64>,
    /// Positions of the clamp, the velocity nodes and the tip, m.
    pub positions: Vec<Vector3<f64>>,
    /// Frames at the same points.
    pub frames: Vec<Matrix3<f64>>,
}

impl Shape {
    /// The tip position, m.
    pub fn tip_position(&self) -> Vector3<f64> {
        *self.positions.last().expect("a shape has points")
    }
    /// The tip frame.
    pub fn tip_frame(&self) -> Matrix3<f64> {
        *self.frames.last().expect("a shape has points")
    }
}

/// The tip position along global `axis` (0: x, 1: y, 2: z) linearized at the rod state `x`,
/// fixed clamp, as a row over the states: $c_j = \partial p_{tip}/\partial x_j$, exact by
/// dual numbers through the reconstruction.
pub fn tip_position_row(grid: &RodGrid, x: &[f64], axis: usize) -> Vec<f64> {
    use crate::math::Dual;
    let mut xd: Vec<Dual> = x.iter().map(|&v| Dual::new(v, 0.0)).collect();
    let rest = tip_strains(grid, V3::<Dual>::zero(), V3::zero());
    (0..x.len())
        .map(|j| {
            xd[j].eps = 1.0;
            let tip = tip_from_strains(grid, &xd, rest, &BasePose::default());
            xd[j].eps = 0.0;
            tip.0[axis].eps
        })
        .collect()
}

/// Strains at the tip from the tip loads in the local frame:
/// $v_{n+1} = v^* + K_{se}^{-1} N_{tip}$, $u_{n+1} = u^* + K_{bt}^{-1} M_{tip}$.
pub fn tip_strains<T: Real>(grid: &RodGrid, tip_force: V3<T>, tip_moment: V3<T>) -> (V3<T>, V3<T>) {
    let (kse, kbt) = grid.cell_stiffness(grid.nodes() + 1);
    let rod = grid.rod();
    (
        V3::cst(rod.rest_shear) + tip_force.diag(kse.map(|k| 1.0 / k)),
        V3::cst(rod.rest_curvature) + tip_moment.diag(kbt.map(|k| 1.0 / k)),
    )
}

/// March the centerline: calls `visit(point index, position, frame)` for the clamp (0), the
/// velocity nodes (1..=n) and the tip (n+1). Generic so that statics can differentiate it.
pub fn march<T: Real>(
    grid: &RodGrid,
    x: &[T],
    tip: (V3<T>, V3<T>),
    base: &BasePose,
    mut visit: impl FnMut(usize, V3<T>, &M3<T>),
) {
    if grid.reference_element().is_some() {
        let mut phi = M3::<T>::cst(base.rotation);
        let mut p = V3::<T>::cst(base.position);
        visit(0, p, &phi);
        for (i, (r, t)) in mixed_steps(grid, x).iter().enumerate() {
            p = p + phi.apply(*t);
            phi = phi.mul(r);
            visit(i + 1, p, &phi);
        }
        visit(grid.nodes() + 1, p, &phi);
        return;
    }
    let h = grid.spacing();
    let rod = grid.rod();
    let v_star = V3::<T>::cst(rod.rest_shear);
    let u_star = V3::<T>::cst(rod.rest_curvature);
    let mut phi = M3::<T>::cst(base.rotation);
    let mut p = V3::<T>::cst(base.position);
    visit(0, p, &phi);
    for k in 1..=grid.nodes() {
        let b = STATES_PER_NODE * (k - 1);
        let v = v_star + V3::load(x, b + X1);
        let u = u_star + V3::load(x, b + X3);
        // exp(u h) = exp(u h / 2)^2: one exponential per cell
        let e_half = M3::exp_so3(u.scale(0.5 * h));
        let half = phi.mul(&e_half);
        p = p + half.apply(v).scale(h);
        phi = half.mul(&e_half);
        visit(k, p, &phi);
    }
    // the free end's cell: h/2 long, or none with a tip body
    let (v_tip, u_tip) = tip;
    let tip_len = grid.tip_cell_length();
    let e_quarter = M3::exp_so3(u_tip.scale(0.5 * tip_len));
    let quarter = phi.mul(&e_quarter);
    p = p + quarter.apply(v_tip).scale(tip_len);
    phi = quarter.mul(&e_quarter);
    visit(grid.nodes() + 1, p, &phi);
}

/// The rigid motions (rotation, translation in the frame at its start) of the stretches
/// between consecutive velocity nodes of mixed elements, one Magnus step each.
fn mixed_steps<T: Real>(grid: &RodGrid, x: &[T]) -> Vec<(M3<T>, V3<T>)> {
    let re = grid.reference_element().expect("mixed elements");
    let k = re.degree();
    let rod = grid.rod();
    let v_star = V3::<T>::cst(rod.rest_shear);
    let u_star = V3::<T>::cst(rod.rest_curvature);
    let c = 3f64.sqrt() / 12.0;
    let mut steps = Vec::with_capacity(grid.nodes());
    for (e, &(_, len)) in grid.elements().iter().enumerate() {
        let at = |weights: &[f64]| {
            let (mut v, mut u) = (v_star, u_star);
            for (a, &w) in weights.iter().enumerate() {
                let b = STATES_PER_NODE * (k * e + a);
                v = v + V3::load(x, b + X1).scale(w);
                u = u + V3::load(x, b + X3).scale(w);
            }
            (v, u)
        };
        for (fraction, [w1, w2]) in &re.magnus {
            let hs = fraction * len;
            let ((v1, u1), (v2, u2)) = (at(w1), at(w2));
            let theta = (u1 + u2).scale(0.5 * hs) + u1.cross(u2).scale(c * hs * hs);
            let rho = (v1 + v2).scale(0.5 * hs) + (u1.cross(v2) - u2.cross(v1)).scale(c * hs * hs);
            steps.push(M3::exp_se3(theta, rho));
        }
    }
    steps
}

/// The shape of state `x` with the tip loads `tip_force`, `tip_moment` (local frame) acting.
pub fn reconstruct(
    grid: &RodGrid,
    x: &[f64],
    tip_force: [f64; 3],
    tip_moment: [f64; 3],
    base: &BasePose,
) -> Shape {
    let n = grid.nodes();
    let mut shape = Shape {
        s: Vec::with_capacity(n + 2),
        positions: Vec::with_capacity(n + 2),
        frames: Vec::with_capacity(n + 2),
    };
    let tip = tip_strains(grid, V3::<f64>(tip_force), V3(tip_moment));
    march(grid, x, tip, base, |i, p, phi| {
        shape.s.push(if i <= n {
            grid.velocity_node_s(i)
        } else {
            grid.rod().length
        });
        shape.positions.push(Vector3::from(p.0));
        let m = phi.re();
        shape.frames.push(Matrix3::from_fn(|r, c| m[r][c]));
    });
    shape
}

/// The tip position alone (m), for a free tip.
pub fn tip_position(grid: &RodGrid, x: &[f64], base: &BasePose) -> Vector3<f64> {
    let rest = tip_strains(grid, V3::<f64>::zero(), V3::zero());
    Vector3::from(tip_from_strains(grid, x, rest, base).0)
}

/// The tip position of [`march`] without its frames, summed from the tip by Horner's rule:
/// with $E_k = \exp(\tfrac h2 \hat u_k)$, $S_{n+1} = \ell \exp(\tfrac{\ell}{2}\hat u_{n+1})
/// v_{n+1}$ ($\ell$ the free end's cell) and $S_k = E_k (h v_k + E_k S_{k+1})$,
/// $p_{tip} = p_0 + \Phi_0 S_1$ (matrix-vector products only: a third of the march's work).
fn tip_from_strains<T: Real>(
    grid: &RodGrid,
    x: &[T],
    tip: (V3<T>, V3<T>),
    base: &BasePose,
) -> V3<T> {
    if grid.reference_element().is_some() {
        let mut sum = V3::<T>::zero();
        for (r, t) in mixed_steps(grid, x).iter().rev() {
            sum = *t + r.apply(sum);
        }
        return V3::<T>::cst(base.position) + M3::<T>::cst(base.rotation).apply(sum);
    }
    let h = grid.spacing();
    let rod = grid.rod();
    let v_star = V3::<T>::cst(rod.rest_shear);
    let u_star = V3::<T>::cst(rod.rest_curvature);
    let (v_tip, u_tip) = tip;
    let tip_len = grid.tip_cell_length();
    let mut sum = M3::exp_so3(u_tip.scale(0.5 * tip_len))
        .apply(v_tip)
        .scale(tip_len);
    for k in (1..=grid.nodes()).rev() {
        let b = STATES_PER_NODE * (k - 1);
        let v = v_star + V3::load(x, b + X1);
        let u = u_star + V3::load(x, b + X3);
        let e_half = M3::exp_so3(u.scale(0.5 * h));
        sum = e_half.apply(v.scale(h) + e_half.apply(sum));
    }
    V3::<T>::cst(base.position) + M3::<T>::cst(base.rotation).apply(sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ph::PortHamiltonian;
    use crate::rod::RodBuilder;

    /// Horner's sum from the tip gives the march's tip to round-off, on a rod bent, twisted
    /// and stretched well past the small-angle series (h |u| up to 0.3 rad per cell), from a
    /// turned and moved clamp, with a tip load's strains.
    #[test]
    fn the_tip_alone_is_the_marched_tip() {
        let rod = RodBuilder::paper_fiber().build().unwrap();
        let grid = RodGrid::new(rod, 17).unwrap();
        let h = grid.spacing();
        let x: Vec<f64> = (0..grid.state_dim())
            .map(|i| {
                let c = (0.7 * i as f64 + 0.3).sin();
                match i % STATES_PER_NODE {
                    j if (X3..X3 + 3).contains(&j) => 0.3 * c / h,
                    j if (X1..X1 + 3).contains(&j) => 0.05 * c,
                    _ => c,
                }
            })
            .collect();
        let (a, b) = (0.4f64, -1.1f64);
        let base = BasePose {
            position: [1e-3, -2e-3, 5e-4],
            rotation: [
                [a.cos(), -a.sin() * b.cos(), a.sin() * b.sin()],
                [a.sin(), a.cos() * b.cos(), -a.cos() * b.sin()],
                [0.0, b.sin(), b.cos()],
            ],
        };
        let (force, moment) = ([1e-3, -2e-3, 3e-3], [2e-5, 1e-5, -3e-5]);
        let marched = reconstruct(&grid, &x, force, moment, &base).tip_position();
        let tip = tip_strains(&grid, V3(force), V3(moment));
        let alone = Vector3::from(tip_from_strains(&grid, &x, tip, &base).0);
        let length = grid.rod().length;
        assert!(
            (marched - alone).norm() < 1e-14 * length,
            "{marched} {alone}"
        );
        let free = reconstruct(&grid, &x, [0.0; 3], [0.0; 3], &base).tip_position();
        assert!((free - tip_position(&grid, &x, &base)).norm() < 1e-14 * length);
    }
}

//! Static equilibrium under loads fixed in the global frame (large deflection).
//!
//! With all velocities zero the strain rows of the discrete system vanish identically and the
//! velocity rows are the discrete equilibrium equations (paper eq. 25 with $\dot x = 0$):
//! $$0 = \tfrac{N_{j+1} - N_j}{h} + \tfrac12(\hat u_j N_j + \hat u_{j+1} N_{j+1}) + f_j,\quad
//!   0 = \tfrac{M_{j+1} - M_j}{h} + \tfrac12(\hat u_j M_j + \hat u_{j+1} M_{j+1})
//!      + \tfrac12(\hat v_j N_j + \hat v_{j+1} N_{j+1}) + l_j.$$
//! The unknowns are the 6n strains and the 6 tip loads in the tip frame, which must equal the
//! global loads rotated into the tip frame: $N_{n+1} = \Phi_{tip}^T F$, $M_{n+1} = \Phi_{tip}^T M$.
//! A dead load needs the tip frame, which depends on every strain, so the Jacobian is dense:
//! it is computed exactly by dual numbers and solved by faer's dense LU. Loads are applied
//! in increments (continuation) for robustness at large deflection.

use super::grid::{input, Part, RodGrid, STATES_PER_NODE, X1, X2, X3, X4};
use super::reconstruct::{march, reconstruct, tip_strains, BasePose};
use crate::math::{Dual, Real, V3};
use crate::ph::PortHamiltonian;
use faer::linalg::solvers::Solve;
use faer::Mat;

/// Loads of a static problem, in the global frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StaticLoads {
    /// Tip force, N.
    pub tip_force: [f64; 3],
    /// Tip moment, N m.
    pub tip_moment: [f64; 3],
    /// Gravitational acceleration acting on the rod's mass, m/s^2.
    pub gravity: [f64; 3],
}

/// Settings of the static solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticSettings {
    /// Number of load increments.
    pub increments: usize,
    /// Newton iterations allowed per increment.
    pub max_iterations: usize,
    /// Tolerance on the residual relative to the load scale, 1.
    pub rtol: f64,
}

impl Default for StaticSettings {
    fn default() -> Self {
        Self {
            increments: 8,
            max_iterations: 30,
            rtol: 1e-11,
        }
    }
}

/// The static equilibrium could not be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StaticError {
    /// Newton did not converge.
    #[error("static equilibrium not found at load fraction {fraction}: {iterations} Newton iterations, relative residual {residual:.3e}; try more `increments`")]
    NoConvergence {
        /// Load fraction reached.
        fraction: f64,
        /// Iterations of the failed increment.
        iterations: usize,
        /// Relative residual.
        residual: f64,
    },
    /// A load is not finite.
    #[error("static load `{field}` is not finite")]
    NotFinite {
        /// The field.
        field: &'static str,
    },
}

/// A static equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// The state (strains; momenta zero), usable as the initial state of a dynamic run.
    pub state: Vec<f64>,
    /// The tip loads in the tip frame (force, moment).
    pub tip_loads_local: ([f64; 3], [f64; 3]),
    /// Newton iterations over all increments.
    pub iterations: usize,
    /// Final relative residual.
    pub residual: f64,
}

/// Residual of the static equations; `w` holds the 6n strains then the 6 local tip loads.
fn residual<T: Real>(
    grid: &RodGrid,
    w: &[T],
    loads: &StaticLoads,
    fraction: f64,
    base: &BasePose,
    out: &mut [T],
) {
    let n = grid.nodes();
    let ns = STATES_PER_NODE * n;
    let mut x = vec![T::cst(0.0); ns];
    for k in 0..n {
        for i in 0..3 {
            x[STATES_PER_NODE * k + X1 + i] = w[6 * k + i];
            x[STATES_PER_NODE * k + X3 + i] = w[6 * k + 3 + i];
        }
    }
    let tip_force = V3::load(w, 6 * n);
    let tip_moment = V3::load(w, 6 * n + 3);
    // frames at the velocity nodes (for gravity) and at the tip
    let mut frames = Vec::with_capacity(n + 2);
    march(
        grid,
        &x,
        tip_strains(grid, tip_force, tip_moment),
        base,
        |_, _, phi| frames.push(*phi),
    );
    let mut zb = vec![T::cst(0.0); grid.input_dim()];
    tip_force.add_to(&mut zb, input::TIP_FORCE);
    tip_moment.add_to(&mut zb, input::TIP_MOMENT);
    if loads.gravity != [0.0; 3] {
        for (j, frame) in frames.iter().enumerate().take(n + 1).skip(1) {
            let rho_a = grid.mass_density(j);
            let g = V3::<T>::cst(loads.gravity.map(|v| v * rho_a * fraction));
            frame
                .apply_transpose(g)
                .add_to(&mut zb, input::DISTRIBUTED + 6 * (j - 1));
        }
    }
    let mut e = vec![T::cst(0.0); ns];
    grid.efforts(&x, &mut e);
    let mut rates = vec![T::cst(0.0); ns];
    let mut outb = vec![T::cst(0.0); grid.input_dim()];
    grid.apply(&x, &e, &zb, Part::Skew, &mut rates, &mut outb);
    for k in 0..n {
        let g = grid.velocity_weight(k + 1);
        for i in 0..3 {
            out[6 * k + i] = rates[STATES_PER_NODE * k + X2 + i].scale(g);
            out[6 * k + 3 + i] = rates[STATES_PER_NODE * k + X4 + i].scale(g);
        }
    }
    let tip_frame = frames[n + 1];
    let f = tip_frame.apply_transpose(V3::cst(loads.tip_force.map(|v| v * fraction)));
    let m = tip_frame.apply_transpose(V3::cst(loads.tip_moment.map(|v| v * fraction)));
    let df = tip_force - f;
    // moments scaled by 1/L to share the force unit
    let dm = (tip_moment - m).scale(1.0 / grid.rod().length);
    out[6 * n..6 * n + 3].copy_from_slice(&df.0);
    out[6 * n + 3..6 * n + 6].copy_from_slice(&dm.0);
}

/// Solve for the static equilibrium of the clamped rod (clamp at `base`) under `loads`.
pub fn solve_statics(
    grid: &RodGrid,
    loads: &StaticLoads,
    base: &BasePose,
    settings: &StaticSettings,
) -> Result<Equilibrium, StaticError> {
    for (field, v) in [
        ("tip_force_n", loads.tip_force),
        ("tip_moment_nm", loads.tip_moment),
        ("gravity_m_s2", loads.gravity),
    ] {
        if v.iter().any(|c| !c.is_finite()) {
            return Err(StaticError::NotFinite { field });
        }
    }
    let n = grid.nodes();
    let m = 6 * n + 6;
    let length = grid.rod().length;
    let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let load_scale = norm(loads.tip_force)
        + norm(loads.tip_moment) / length
        + norm(loads.gravity) * grid.rod().stretch_inertia(0.0, length).0;
    let mut w = vec![0.0; m];
    let mut r = vec![0.0; m];
    let mut iterations = 0;
    let mut rel = 0.0;
    if load_scale == 0.0 {
        return Ok(Equilibrium {
            state: grid.rest_state(),
            tip_loads_local: ([0.0; 3], [0.0; 3]),
            iterations: 0,
            residual: 0.0,
        });
    }
    let increments = settings.increments.max(1);
    for inc in 1..=increments {
        let fraction = inc as f64 / increments as f64;
        let mut it = 0;
        loop {
            residual(grid, &w, loads, fraction, base, &mut r);
            rel = r.iter().map(|v| v * v).sum::<f64>().sqrt() / load_scale;
            if rel <= settings.rtol {
                break;
            }
            if it >= settings.max_iterations || !rel.is_finite() {
                return Err(StaticError::NoConvergence {
                    fraction,
                    iterations: it,
                    residual: rel,
                });
            }
            let jac = dense_jacobian(m, &w, |wd, out| {
                residual(grid, wd, loads, fraction, base, out)
            });
            let lu = jac.partial_piv_lu();
            let rhs = Mat::<f64>::from_fn(m, 1, |i, _| -r[i]);
            let delta = lu.solve(&rhs);
            for (i, wi) in w.iter_mut().enumerate() {
                *wi += delta[(i, 0)];
            }
            it += 1;
            iterations += 1;
        }
    }
    let mut state = grid.rest_state();
    for k in 0..n {
        for i in 0..3 {
            state[STATES_PER_NODE * k + X1 + i] = w[6 * k + i];
            state[STATES_PER_NODE * k + X3 + i] = w[6 * k + 3 + i];
        }
    }
    Ok(Equilibrium {
        state,
        tip_loads_local: (
            [w[6 * n], w[6 * n + 1], w[6 * n + 2]],
            [w[6 * n + 3], w[6 * n + 4], w[6 * n + 5]],
        ),
        iterations,
        residual: rel,
    })
}

/// The dense Jacobian of `f` at `w`, one dual evaluation per column.
pub(crate) fn dense_jacobian(
    m: usize,
    w: &[f64],
    mut f: impl FnMut(&[Dual], &mut [Dual]),
) -> Mat<f64> {
    let mut jac = Mat::<f64>::zeros(m, m);
    let mut wd: Vec<Dual> = w.iter().map(|&v| Dual::new(v, 0.0)).collect();
    let mut out = vec![Dual::default(); m];
    for c in 0..m {
        wd[c].eps = 1.0;
        f(&wd, &mut out);
        wd[c].eps = 0.0;
        for (r, o) in out.iter().enumerate() {
            jac[(r, c)] = o.eps;
        }
    }
    jac
}

/// The inputs that realize the global dead loads `loads` on state `x`: tip loads rotated into
/// the tip frame and gravity into each node's frame (held over the step).
pub fn dead_load_input(grid: &RodGrid, x: &[f64], loads: &StaticLoads, u: &mut [f64]) {
    let shape = reconstruct(grid, x, [0.0; 3], [0.0; 3], &BasePose::default());
    let tip = shape.tip_frame().transpose();
    let f = tip * nalgebra::Vector3::from(loads.tip_force);
    let m = tip * nalgebra::Vector3::from(loads.tip_moment);
    u[input::TIP_FORCE..input::TIP_FORCE + 3].copy_from_slice(f.as_slice());
    u[input::TIP_MOMENT..input::TIP_MOMENT + 3].copy_from_slice(m.as_slice());
    let g = nalgebra::Vector3::from(loads.gravity);
    for j in 1..=grid.nodes() {
        let local = shape.frames[j].transpose() * g * grid.mass_density(j);
        let at = input::DISTRIBUTED + 6 * (j - 1);
        u[at..at + 3].copy_from_slice(local.as_slice());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Under a small tip force P the discrete moment at strain node k is P (L - s_k) to
    /// round-off: the free-end couplings put the load at s = L, not at L - h/2 (docs/model.md, Staggered grid).
    #[test]
    fn tip_force_moment_is_linear_in_distance_to_the_tip() {
        let rod = crate::rod::steel().build().unwrap();
        let grid = RodGrid::new(rod.clone(), 10).unwrap();
        let p = 1e-7;
        let eq = solve_statics(
            &grid,
            &StaticLoads {
                tip_force: [p, 0.0, 0.0],
                ..Default::default()
            },
            &BasePose::default(),
            &StaticSettings::default(),
        )
        .unwrap();
        let (_, kbt) = grid.cell_stiffness(1);
        for k in 1..=10 {
            let m = kbt[1] * eq.state[grid.index(k, X3) + 1];
            let expected = p * (rod.length - grid.strain_node_s(k));
            // geometric nonlinearity at this load: relative O(P L^2 / EI) ~ 1e-7
            assert!(
                (m - expected).abs() < 1e-6 * expected,
                "k = {k}: {m:e} vs {expected:e}"
            );
        }
    }
}

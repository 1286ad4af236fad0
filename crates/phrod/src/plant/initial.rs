//! The state a run starts from: at rest, or in static equilibrium under loads or under the tip
//! force that gives a tip displacement (found by a fixed point on the cantilever's stiffness).

use super::Plant;
use crate::ph::{equilibrium, PortHamiltonian};
use crate::rod::reconstruct::tip_position;
use crate::rod::{solve_statics, BasePose, RodGrid, StaticError, StaticLoads, StaticSettings};

/// How the run starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Preload {
    /// At rest, undeformed.
    Rest,
    /// In static equilibrium under these loads, released at t = 0.
    Loads(StaticLoads),
    /// In static equilibrium under the perpendicular tip force that displaces the tip by this
    /// vector (m, global x and y), released at t = 0.
    TipDisplacement([f64; 3]),
}

/// The state `preload` starts the rod of `grid` from, and the global tip force that holds it
/// there (static equilibria by `statics`).
pub fn initial_state(
    preload: &Preload,
    grid: &RodGrid,
    statics: &StaticSettings,
) -> Result<(Vec<f64>, StaticLoads), StaticError> {
    let base = BasePose::default();
    match preload {
        Preload::Rest => Ok((grid.rest_state(), StaticLoads::default())),
        Preload::Loads(loads) => Ok((solve_statics(grid, loads, &base, statics)?.state, *loads)),
        Preload::TipDisplacement(target) => {
            // fixed point on the linear cantilever stiffness per axis (3 EI / L^3 when
            // uniform): a displacement along x bends about y
            let rod = grid.rod();
            let k = [1.0 / rod.tip_compliance(1), 1.0 / rod.tip_compliance(0)];
            let rest = tip_position(grid, &grid.rest_state(), &base);
            let mut loads = StaticLoads {
                tip_force: [k[0] * target[0], k[1] * target[1], 0.0],
                ..Default::default()
            };
            let scale = (target[0].powi(2) + target[1].powi(2)).sqrt();
            let mut last = 0.0;
            for _ in 0..30 {
                let eq = solve_statics(grid, &loads, &base, statics)?;
                let tip = tip_position(grid, &eq.state, &base);
                let err = [target[0] - (tip.x - rest.x), target[1] - (tip.y - rest.y)];
                last = (err[0].powi(2) + err[1].powi(2)).sqrt();
                if last <= 1e-10 * scale || scale == 0.0 {
                    return Ok((eq.state, loads));
                }
                loads.tip_force[0] += k[0] * err[0];
                loads.tip_force[1] += k[1] * err[1];
            }
            Err(StaticError::NoConvergence {
                fraction: 1.0,
                iterations: 30,
                residual: last / scale,
            })
        }
    }
}

/// Why a plant could not be brought to its initial state.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PreloadError {
    /// The rod's static preload failed.
    #[error(transparent)]
    Statics(#[from] StaticError),
    /// A tip displacement asked of the fiber on the tube.
    #[error("initial.tip_displacement_m needs a fixed clamp; on the piezo tube give initial.tip_force_n")]
    TipDisplacementOnTube,
    /// The equilibrium under the settle voltages and the loads failed.
    #[error("settling under [{}, {}] V with the tip force [{}, {}, {}] N failed: {reason}", volts[0], volts[1], force[0], force[1], force[2])]
    Settle {
        /// The settle voltages at the tube, V.
        volts: [f64; 2],
        /// The preload's tip force, N.
        force: [f64; 3],
        /// Why the equilibrium failed.
        reason: crate::ph::EquilibriumError,
    },
    /// The fixed point on the dead load's direction did not converge.
    #[error("the dead-load preload on the tube did not converge in 30 fixed-point iterations")]
    NoConvergence,
}

impl Plant {
    /// The plant's initial state and the global tip force of the preload: the rod's static
    /// preload ([`initial_state`]); on the scanner, the equilibrium under the settle voltages
    /// `volts` (at the tube, V) and the `preload`'s loads (dead loads: a fixed point on the
    /// load's direction in the tip frame).
    pub fn initial_state(
        &self,
        preload: &Preload,
        statics: &StaticSettings,
        volts: Option<[f64; 2]>,
    ) -> Result<(Vec<f64>, StaticLoads), PreloadError> {
        let loads = match (self, preload) {
            (Plant::Rod(grid), _) => return Ok(initial_state(preload, grid, statics)?),
            (_, Preload::Rest) => StaticLoads::default(),
            (_, Preload::Loads(l)) => *l,
            (_, Preload::TipDisplacement(_)) => return Err(PreloadError::TipDisplacementOnTube),
        };
        let rest = self.rest_state();
        if volts.is_none() && loads == StaticLoads::default() {
            return Ok((rest, loads));
        }
        let mut u = self.zero_input();
        if let Some(v) = volts {
            u[0] = v[0];
            u[1] = v[1];
        }
        let grid = self.rod();
        let offset = self.rod_ports_offset();
        let mut rod_u = grid.zero_input();
        let mut x = rest.clone();
        for _ in 0..30 {
            if loads != StaticLoads::default() {
                self.rod_load_input(&x, &loads, &mut rod_u);
                u[offset..].copy_from_slice(&rod_u[crate::rod::grid::input::TIP_FORCE..]);
            }
            let next = equilibrium(self, &rest, &u).map_err(|e| PreloadError::Settle {
                volts: volts.unwrap_or([0.0; 2]),
                force: loads.tip_force,
                reason: e,
            })?;
            let change =
                self.energy_norm_sq(&next.iter().zip(&x).map(|(a, b)| a - b).collect::<Vec<_>>());
            let scale = self.energy_norm_sq(&next);
            x = next;
            if loads == StaticLoads::default() || change <= 1e-24 * scale {
                return Ok((x, loads));
            }
        }
        Err(PreloadError::NoConvergence)
    }
}

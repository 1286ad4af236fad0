//! Natural modes of the rod about the rest state or a static state: frequencies, damping
//! ratios, the dominant deformation of each mode and its shape (centerline displacement).

use super::grid::{RodGrid, STATES_PER_NODE};
use super::reconstruct::{reconstruct, BasePose};
use crate::ph::{modal_analysis, ModalError, PortHamiltonian};
use serde::Serialize;

/// What a mode mostly deforms (by its share of strain energy).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// Bending (curvature u1 or u2).
    Bending,
    /// Torsion (twist u3).
    Torsion,
    /// Extension (v3).
    Axial,
    /// Transverse shear (v1 or v2).
    Shear,
}

/// A rod mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RodMode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio, 1.
    pub damping_ratio: f64,
    /// Dominant deformation.
    pub kind: ModeKind,
    /// Share of the strain energy in (shear 1, shear 2, extension, bending 1, bending 2,
    /// torsion), summing to 1.
    pub energy_shares: [f64; 6],
    /// Arc length of the shape points (clamp, velocity nodes, tip), m.
    pub s: Vec<f64>,
    /// Displacement of the centerline at those points, normalized to a largest component of 1.
    pub displacement: Vec<[f64; 3]>,
}

/// Modes of the rod linearized at state `x` with inputs `u` (e.g. the rest state and zero
/// input), sorted by frequency.
pub fn rod_modes(grid: &RodGrid, x: &[f64], u: &[f64]) -> Result<Vec<RodMode>, ModalError> {
    let modes = modal_analysis(grid, x, u, true)?;
    let q = grid.hessian_diagonal();
    let base = BasePose::default();
    let tip_f = [u[6], u[7], u[8]];
    let tip_m = [u[9], u[10], u[11]];
    let reference = reconstruct(grid, x, tip_f, tip_m, &base);
    Ok(modes
        .into_iter()
        .map(|m| {
            let (re, im) = m.vector.expect("vectors requested");
            let mut shares = [0.0; 6];
            for (i, (a, b)) in re.iter().zip(&im).enumerate() {
                let field = i % STATES_PER_NODE;
                if field < 6 {
                    shares[field] += q[i] * (a * a + b * b);
                }
            }
            let total: f64 = shares.iter().sum();
            if total > 0.0 {
                shares.iter_mut().for_each(|s| *s /= total);
            }
            let (best, _) =
                shares.iter().enumerate().fold(
                    (0, -1.0),
                    |acc, (i, &v)| if v > acc.1 { (i, v) } else { acc },
                );
            let kind = match best {
                0 | 1 => ModeKind::Shear,
                2 => ModeKind::Axial,
                3 | 4 => ModeKind::Bending,
                _ => ModeKind::Torsion,
            };
            // linearized displacement of Re and Im parts, by central differences of the
            // reconstruction (exact for the linear part up to O(eps^2))
            let disp = |v: &[f64]| -> Vec<[f64; 3]> {
                let norm = grid.energy_norm_sq(v).sqrt();
                let xnorm = grid.energy_norm_sq(x).sqrt().max(grid.rod().length * 1e-6);
                let eps = if norm > 0.0 { 1e-6 * xnorm / norm } else { 0.0 };
                if eps == 0.0 {
                    return vec![[0.0; 3]; reference.positions.len()];
                }
                let plus: Vec<f64> = x.iter().zip(v).map(|(a, b)| a + eps * b).collect();
                let minus: Vec<f64> = x.iter().zip(v).map(|(a, b)| a - eps * b).collect();
                let sp = reconstruct(grid, &plus, tip_f, tip_m, &base);
                let sm = reconstruct(grid, &minus, tip_f, tip_m, &base);
                sp.positions
                    .iter()
                    .zip(&sm.positions)
                    .map(|(a, b)| {
                        let d = (a - b) / (2.0 * eps);
                        [d.x, d.y, d.z]
                    })
                    .collect()
            };
            let dr = disp(&re);
            let di = disp(&im);
            // rotate the complex shape so that its largest entry is real, then keep the real part
            let (mut br, mut bi, mut bmag) = (1.0, 0.0, 0.0);
            for (a, b) in dr.iter().zip(&di) {
                for c in 0..3 {
                    let mag = a[c].hypot(b[c]);
                    if mag > bmag {
                        bmag = mag;
                        br = a[c];
                        bi = b[c];
                    }
                }
            }
            let displacement = dr
                .iter()
                .zip(&di)
                .map(|(a, b)| {
                    let mut out = [0.0; 3];
                    for c in 0..3 {
                        // Re((a + i b) / (br + i bi))
                        out[c] = if bmag > 0.0 {
                            (a[c] * br + b[c] * bi) / (bmag * bmag)
                        } else {
                            0.0
                        };
                    }
                    out
                })
                .collect();
            RodMode {
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
                kind,
                energy_shares: shares,
                s: reference.s.clone(),
                displacement,
            }
        })
        .collect())
}

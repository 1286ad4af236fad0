//! The rod along its length: the stiffness and inertia at an arc length and their averages over
//! a stretch of rod that the grid takes (docs/model.md, Segments and tip body): stiffness as the
//! harmonic mean $\bar K = (b - a) / \int_a^b K^{-1} ds$ (springs in series: exact for the
//! static strain of a cell), inertia as the integral $\int_a^b \rho A\, ds$ (masses side by
//! side), by four-point Gauss-Legendre quadrature per piece.

use super::model::Rod;
use super::profile::{Local, Section, SegmentSection};

/// Gauss-Legendre nodes and weights on [0, 1], four points (exact to degree 7).
const GAUSS4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// Sub-intervals per tapered piece, so that $\int K^{-1}$ of a radius falling by a factor of
/// several is integrated to about 1e-10.
const TAPER_PIECES: usize = 8;

impl Rod {
    /// True if the rod is one uniform section with no tip body.
    pub fn is_uniform(&self) -> bool {
        self.segments.is_empty() && self.tip_body.is_none()
    }

    /// Stiffness and inertia per unit length at arc length s.
    pub fn local(&self, s: f64) -> Local {
        let kappa = self.shear_coefficient;
        let mut start = 0.0;
        for (i, seg) in self.segments.iter().enumerate() {
            if s <= start + seg.length || i + 1 == self.segments.len() {
                let sec = seg.section_at(s - start);
                return Local::new(
                    &sec,
                    seg.youngs_modulus,
                    seg.shear_modulus,
                    seg.density,
                    kappa,
                );
            }
            start += seg.length;
        }
        let sec = Section {
            area: self.area,
            second_moments: self.second_moments,
            torsion_constant: self.torsion_constant,
        };
        Local::new(
            &sec,
            self.youngs_modulus,
            self.shear_modulus,
            self.density,
            kappa,
        )
    }

    /// $\int_a^b f(\text{local}(s))\,ds$, by 4-point Gauss on each piece between segment
    /// boundaries (tapered pieces cut further).
    fn integrate<const N: usize>(
        &self,
        a: f64,
        b: f64,
        f: impl Fn(f64, &Local) -> [f64; N],
    ) -> [f64; N] {
        let mut total = [0.0; N];
        if b <= a {
            return total;
        }
        let mut start = 0.0;
        let mut pieces_of = Vec::new();
        for seg in &self.segments {
            let end = start + seg.length;
            if end > a && start < b {
                pieces_of.push((
                    start.max(a),
                    end.min(b),
                    matches!(seg.section, SegmentSection::Taper { .. }),
                ));
            }
            start = end;
        }
        if pieces_of.is_empty() {
            pieces_of.push((a, b, false));
        }
        for (lo, hi, taper) in pieces_of {
            let m = if taper { TAPER_PIECES } else { 1 };
            for p in 0..m {
                let x0 = lo + (hi - lo) * p as f64 / m as f64;
                let x1 = lo + (hi - lo) * (p + 1) as f64 / m as f64;
                for (t, w) in GAUSS4 {
                    let at = x0 + t * (x1 - x0);
                    let v = f(at, &self.local(at));
                    for i in 0..N {
                        total[i] += w * (x1 - x0) * v[i];
                    }
                }
            }
        }
        total
    }

    /// Harmonic means of $K_{se}$ and $K_{bt}$ over [a, b] (b > a).
    pub fn mean_stiffness(&self, a: f64, b: f64) -> ([f64; 3], [f64; 3]) {
        if self.segments.is_empty() {
            return (self.k_se(), self.k_bt());
        }
        let c = self.integrate(a, b, |_, l| {
            let mut v = [0.0; 6];
            for i in 0..3 {
                v[i] = 1.0 / l.k_se[i];
                v[3 + i] = 1.0 / l.k_bt[i];
            }
            v
        });
        let len = b - a;
        (
            [len / c[0], len / c[1], len / c[2]],
            [len / c[3], len / c[4], len / c[5]],
        )
    }

    /// The mass $\int_a^b \rho A\,ds$ (kg) and rotary inertia $\int_a^b \rho\mathcal I\,ds$
    /// (kg m^2) of the stretch [a, b].
    pub fn stretch_inertia(&self, a: f64, b: f64) -> (f64, [f64; 3]) {
        if self.segments.is_empty() {
            let len = (b - a).max(0.0);
            let ri = self.inertia_per_length();
            return (
                self.mass_per_length() * len,
                [ri[0] * len, ri[1] * len, ri[2] * len],
            );
        }
        let m = self.integrate(a, b, |_, l| [l.rho_a, l.rho_i[0], l.rho_i[1], l.rho_i[2]]);
        (m[0], [m[1], m[2], m[3]])
    }

    /// The Euler-Bernoulli compliance of the cantilever to a tip force bending it about local
    /// axis `axis`, $\int_0^L (L - s)^2 / K_{bt,axis}(s)\,ds$ (m/N; $L^3/(3EI)$ when uniform).
    pub fn tip_compliance(&self, axis: usize) -> f64 {
        let l = self.length;
        if self.segments.is_empty() {
            return l.powi(3) / (3.0 * self.k_bt()[axis]);
        }
        self.integrate(0.0, l, |s, local| [(l - s).powi(2) / local.k_bt[axis]])[0]
    }

    /// The retardation times $\tau = B/K$ of the Kelvin-Voigt damping, s: the rod's damping
    /// coefficients are those of the section at the clamp, and every other section has the
    /// same retardation times (a material property), $B(s) = \tau K(s)$.
    pub fn retardation_times(&self) -> ([f64; 3], [f64; 3]) {
        let (kse, kbt) = (self.k_se(), self.k_bt());
        let d = &self.damping;
        (
            [0, 1, 2].map(|i| d.shear_extension[i] / kse[i]),
            [0, 1, 2].map(|i| d.bending_torsion[i] / kbt[i]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rod::{RodBuilder, SegmentSpec};

    fn stepped() -> Rod {
        RodBuilder::new()
            .youngs_modulus(70e9)
            .density(2200.0)
            .segments(vec![
                SegmentSpec::circle(0.01, 100e-6),
                SegmentSpec::taper(0.01, 100e-6, 40e-6),
            ])
            .build()
            .unwrap()
    }

    #[test]
    fn harmonic_mean_of_a_step_is_series_springs() {
        let rod = stepped();
        let k1 = rod.local(0.005).k_bt[0];
        let k2 = rod.local(0.0101).k_bt[0];
        let (_, kbt) = rod.mean_stiffness(0.009, 0.0101);
        // 1 mm of the thick part and 0.1 mm of the taper's start (nearly k at 100 um)
        let series = 1.1e-3 / (1e-3 / k1 + 0.1e-3 / k2);
        assert!(
            (kbt[0] / series - 1.0).abs() < 2e-3,
            "{} {}",
            kbt[0],
            series
        );
    }

    #[test]
    fn stretch_mass_of_a_cone_is_exact() {
        let rod = stepped();
        let (m, _) = rod.stretch_inertia(0.01, 0.02);
        let (r0, r1, l) = (100e-6_f64, 40e-6_f64, 0.01);
        let exact = 2200.0 * std::f64::consts::PI * l * (r0 * r0 + r0 * r1 + r1 * r1) / 3.0;
        assert!((m / exact - 1.0).abs() < 1e-13, "{m} {exact}");
        assert_eq!(rod.length, 0.02);
    }
}

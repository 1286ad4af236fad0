//! A small 3-vector generic over [`Real`], used inside the discretization kernels so that the
//! same code runs on `f64` and on dual numbers. (nalgebra is used everywhere else.)

use super::real::Real;

/// A 3-vector of `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<T>(pub [T; 3]);

impl<T: Real> V3<T> {
    /// The zero vector.
    #[inline]
    pub fn zero() -> Self {
        V3([T::cst(0.0); 3])
    }
    /// Lift a plain vector.
    #[inline]
    pub fn cst(a: [f64; 3]) -> Self {
        V3([T::cst(a[0]), T::cst(a[1]), T::cst(a[2])])
    }
    /// Read three consecutive entries of a slice.
    #[inline]
    pub fn load(s: &[T], at: usize) -> Self {
        V3([s[at], s[at + 1], s[at + 2]])
    }
    /// Add into three consecutive entries of a slice.
    #[inline]
    pub fn add_to(self, s: &mut [T], at: usize) {
        s[at] += self.0[0];
        s[at + 1] += self.0[1];
        s[at + 2] += self.0[2];
    }
    /// The cross product $a \times b = \hat a\, b$.
    #[inline]
    pub fn cross(self, b: Self) -> Self {
        let a = self.0;
        let b = b.0;
        V3([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }
    /// The dot product.
    #[inline]
    pub fn dot(self, b: Self) -> T {
        self.0[0] * b.0[0] + self.0[1] * b.0[1] + self.0[2] * b.0[2]
    }
    /// Multiply by a plain number.
    #[inline]
    pub fn scale(self, s: f64) -> Self {
        V3([self.0[0].scale(s), self.0[1].scale(s), self.0[2].scale(s)])
    }
    /// Component-wise product with a plain diagonal.
    #[inline]
    pub fn diag(self, d: [f64; 3]) -> Self {
        V3([
            self.0[0].scale(d[0]),
            self.0[1].scale(d[1]),
            self.0[2].scale(d[2]),
        ])
    }
    /// Values as plain numbers.
    #[inline]
    pub fn re(self) -> [f64; 3] {
        [self.0[0].re(), self.0[1].re(), self.0[2].re()]
    }
}

impl<T: Real> std::ops::Add for V3<T> {
    type Output = Self;
    #[inline]
    fn add(self, b: Self) -> Self {
        V3([self.0[0] + b.0[0], self.0[1] + b.0[1], self.0[2] + b.0[2]])
    }
}
impl<T: Real> std::ops::Sub for V3<T> {
    type Output = Self;
    #[inline]
    fn sub(self, b: Self) -> Self {
        V3([self.0[0] - b.0[0], self.0[1] - b.0[1], self.0[2] - b.0[2]])
    }
}
impl<T: Real> std::ops::Neg for V3<T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        V3([-self.0[0], -self.0[1], -self.0[2]])
    }
}

/// A 3x3 matrix of `T`, row-major, for the rotations of the reconstruction under dual numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct M3<T>(pub [[T; 3]; 3]);

impl<T: Real> M3<T> {
    /// The identity.
    pub fn identity() -> Self {
        let o = T::cst(0.0);
        let l = T::cst(1.0);
        M3([[l, o, o], [o, l, o], [o, o, l]])
    }
    /// Lift a plain matrix.
    pub fn cst(m: [[f64; 3]; 3]) -> Self {
        M3(m.map(|r| r.map(T::cst)))
    }
    /// Matrix product.
    pub fn mul(&self, b: &Self) -> Self {
        let mut c = [[T::cst(0.0); 3]; 3];
        for (i, ci) in c.iter_mut().enumerate() {
            for (j, cij) in ci.iter_mut().enumerate() {
                *cij =
                    self.0[i][0] * b.0[0][j] + self.0[i][1] * b.0[1][j] + self.0[i][2] * b.0[2][j];
            }
        }
        M3(c)
    }
    /// Matrix-vector product.
    pub fn apply(&self, v: V3<T>) -> V3<T> {
        let m = &self.0;
        let v = v.0;
        V3([
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ])
    }
    /// Transposed matrix-vector product.
    pub fn apply_transpose(&self, v: V3<T>) -> V3<T> {
        let m = &self.0;
        let v = v.0;
        V3([
            m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
        ])
    }
    /// Values as plain numbers.
    pub fn re(&self) -> [[f64; 3]; 3] {
        self.0.map(|r| r.map(|x| x.re()))
    }

    /// The exponential of the twist $(\rho, \theta)$ of se(3): the rotation
    /// $\exp(\hat\theta)$ and the translation $V\rho$,
    /// $V = I + \frac{1 - \cos t}{t^2}\hat\theta + \frac{t - \sin t}{t^3}\hat\theta^2$, $t = |\theta|$
    /// (series to $t^6$ below the switch of [`M3::exp_so3`]).
    pub fn exp_se3(theta: V3<T>, rho: V3<T>) -> (Self, V3<T>) {
        let t2 = theta.dot(theta);
        let (b, c) = if t2.re() < EXP_SERIES_BELOW {
            let t4 = t2 * t2;
            let t6 = t4 * t2;
            (
                T::cst(0.5) - t2.scale(1.0 / 24.0) + t4.scale(1.0 / 720.0)
                    - t6.scale(1.0 / 40320.0),
                T::cst(1.0 / 6.0) - t2.scale(1.0 / 120.0) + t4.scale(1.0 / 5040.0)
                    - t6.scale(1.0 / 362880.0),
            )
        } else {
            let t = t2.sqrt();
            ((T::cst(1.0) - t.cos()) / t2, (t - t.sin()) / (t2 * t))
        };
        let tr = theta.cross(rho);
        let ttr = theta.cross(tr);
        let translation = V3([
            rho.0[0] + b * tr.0[0] + c * ttr.0[0],
            rho.0[1] + b * tr.0[1] + c * ttr.0[1],
            rho.0[2] + b * tr.0[2] + c * ttr.0[2],
        ]);
        (Self::exp_so3(theta), translation)
    }

    /// The exponential map of $\mathfrak{so}(3)$, $\exp(\hat\theta)$ (Rodrigues' formula), with a
    /// Taylor expansion near zero so that dual derivatives stay exact at $\theta = 0$.
    pub fn exp_so3(theta: V3<T>) -> Self {
        let t2 = theta.dot(theta);
        let t2r = t2.re();
        // a = sin t / t, b = (1 - cos t) / t^2; below the switch their series to t^6, whose
        // remainders (t^8 / 9!, t^8 / 10!: 1e-20) and their derivatives (1e-15 of a's) lie
        // below the rounding of a and b: most cells of a bent rod turn less than 0.016 rad
        let (a, b) = if t2r < EXP_SERIES_BELOW {
            let t4 = t2 * t2;
            let t6 = t4 * t2;
            (
                T::cst(1.0) - t2.scale(1.0 / 6.0) + t4.scale(1.0 / 120.0) - t6.scale(1.0 / 5040.0),
                T::cst(0.5) - t2.scale(1.0 / 24.0) + t4.scale(1.0 / 720.0)
                    - t6.scale(1.0 / 40320.0),
            )
        } else {
            let t = t2.sqrt();
            (t.sin() / t, (T::cst(1.0) - t.cos()) / t2)
        };
        // R = I + a K + b K^2 with K = hat(theta) and K^2 = theta theta^T - |theta|^2 I
        let [x, y, z] = theta.0;
        let o = T::cst(0.0);
        let k = [[o, -z, y], [z, o, -x], [-y, x, o]];
        let t = theta.0;
        let mut r = Self::identity().0;
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] += a * k[i][j] + b * (t[i] * t[j]);
            }
            r[i][i] -= b * t2;
        }
        M3(r)
    }
}

/// The squared angle below which [`M3::exp_so3`] takes its series.
const EXP_SERIES_BELOW: f64 = 2.5e-4;

#[cfg(test)]
mod tests {
    use super::*;

    /// exp(hat(theta)) is a rotation (R^T R = I, det R = 1) that fixes its axis and turns a
    /// perpendicular vector by |theta|, on both sides of the small-angle switch.
    #[test]
    fn exponential_is_the_rotation_about_theta() {
        for theta in [[0.3, -1.2, 0.5], [2e-5, 1e-5, -3e-5], [9e-3, -6e-3, 1e-2]] {
            let angle = V3(theta).dot(V3(theta)).sqrt();
            let r = M3::exp_so3(V3(theta)).0;
            for i in 0..3 {
                for j in 0..3 {
                    let rtr: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
                    assert!((rtr - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15);
                }
            }
            let axis = V3(theta).scale(1.0 / angle);
            let fixed = M3(r).apply(axis);
            assert!((fixed - axis).dot(fixed - axis).sqrt() < 1e-15);
            // a unit vector perpendicular to the axis turns by the angle
            let p = axis.cross(V3([1.0, 0.0, 0.0]));
            let p = p.scale(1.0 / p.dot(p).sqrt());
            let cos = M3(r).apply(p).dot(p);
            assert!(
                (cos - angle.cos()).abs() < 1e-15,
                "{cos} vs {}",
                angle.cos()
            );
        }
    }

    /// Just below the switch the series gives the closed form's matrix, and its derivative
    /// (dual numbers) the closed form's derivative, to round-off.
    #[test]
    fn the_series_meets_the_closed_form_at_the_switch() {
        use crate::math::{Dual, Real};
        let dir = [0.6, -0.48, 0.64];
        let t = Dual::new((0.999 * EXP_SERIES_BELOW).sqrt(), 1.0);
        // I + a K + b (theta theta^T - t^2 I), a and b in closed form
        let (a, b) = (t.sin() / t, (Dual::cst(1.0) - t.cos()) / (t * t));
        let th = dir.map(|d| t.scale(d));
        let o = Dual::cst(0.0);
        let k = [[o, -th[2], th[1]], [th[2], o, -th[0]], [-th[1], th[0], o]];
        let series = M3::exp_so3(V3(th)).0;
        for i in 0..3 {
            for j in 0..3 {
                let mut r = a * k[i][j] + b * th[i] * th[j];
                if i == j {
                    r = r + Dual::cst(1.0) - b * t * t;
                }
                assert!((series[i][j].re - r.re).abs() < 2e-16, "{i} {j}");
                assert!((series[i][j].eps - r.eps).abs() < 2e-15, "{i} {j}");
            }
        }
    }
}

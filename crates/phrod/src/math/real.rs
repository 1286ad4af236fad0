//! Scalars the model kernels are generic over: `f64` for simulation and [`Dual`] for exact
//! Jacobians by forward-mode automatic differentiation.
//!
//! A dual number $a + b\,\varepsilon$ with $\varepsilon^2 = 0$ carries a value and one directional
//! derivative: evaluating $f(x + \varepsilon d)$ gives $f(x) + \varepsilon\, Df(x)\, d$ exactly,
//! so a Jacobian column (or a colour group of columns, see [`crate::math::banded`]) costs one
//! evaluation and has no truncation error.

use std::cell::RefCell;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};
use std::thread::LocalKey;

/// The arithmetic the model kernels need.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + std::fmt::Debug
{
    /// A constant.
    fn cst(v: f64) -> Self;
    /// The value part (for `f64` the number itself).
    fn re(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Exactly zero, value and derivative (a term it multiplies can be skipped).
    fn is_zero(self) -> bool;
    /// Multiply by a plain number.
    #[inline]
    fn scale(self, s: f64) -> Self {
        self * Self::cst(s)
    }
    /// Run `f` on a scratch slice of `len` entries taken from a per-thread pool (no allocation
    /// once the pool holds buffers of that size). The entries hold whatever an earlier user
    /// left there: `f` must write an entry before it reads it.
    fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [Self]) -> R) -> R;
}

/// A per-thread stack of reusable buffers (nested users each get their own).
type Pool<T> = RefCell<Vec<Vec<T>>>;

fn pooled<T: Copy, R>(
    pool: &'static LocalKey<Pool<T>>,
    fill: T,
    len: usize,
    f: impl FnOnce(&mut [T]) -> R,
) -> R {
    let mut buf = pool.with(|p| p.borrow_mut().pop()).unwrap_or_default();
    if buf.len() < len {
        buf.resize(len, fill);
    }
    let result = f(&mut buf[..len]);
    pool.with(|p| p.borrow_mut().push(buf));
    result
}

thread_local! {
    static F64_POOL: Pool<f64> = const { RefCell::new(Vec::new()) };
    static DUAL_POOL: Pool<Dual> = const { RefCell::new(Vec::new()) };
}

impl Real for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline]
    fn re(self) -> f64 {
        self
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn scale(self, s: f64) -> Self {
        self * s
    }
    fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [Self]) -> R) -> R {
        pooled(&F64_POOL, 0.0, len, f)
    }
}

/// A first-order dual number: value `re` and derivative `eps`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Dual {
    /// Value.
    pub re: f64,
    /// Directional derivative.
    pub eps: f64,
}

impl Dual {
    /// A value with the given derivative seed.
    pub fn new(re: f64, eps: f64) -> Self {
        Self { re, eps }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.re + o.re, self.eps + o.eps)
    }
}
impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.re - o.re, self.eps - o.eps)
    }
}
impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.re * o.re, self.re * o.eps + self.eps * o.re)
    }
}
impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let q = self.re / o.re;
        Dual::new(q, (self.eps - q * o.eps) / o.re)
    }
}
impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual::new(-self.re, -self.eps)
    }
}
impl AddAssign for Dual {
    #[inline]
    fn add_assign(&mut self, o: Dual) {
        *self = *self + o;
    }
}
impl SubAssign for Dual {
    #[inline]
    fn sub_assign(&mut self, o: Dual) {
        *self = *self - o;
    }
}
impl MulAssign for Dual {
    #[inline]
    fn mul_assign(&mut self, o: Dual) {
        *self = *self * o;
    }
}

impl Real for Dual {
    #[inline]
    fn cst(v: f64) -> Self {
        Dual::new(v, 0.0)
    }
    #[inline]
    fn is_zero(self) -> bool {
        self.re == 0.0 && self.eps == 0.0
    }
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        let d = if s > 0.0 { self.eps / (2.0 * s) } else { 0.0 };
        Dual::new(s, d)
    }
    #[inline]
    fn sin(self) -> Self {
        Dual::new(self.re.sin(), self.eps * self.re.cos())
    }
    #[inline]
    fn cos(self) -> Self {
        Dual::new(self.re.cos(), -self.eps * self.re.sin())
    }
    #[inline]
    fn scale(self, s: f64) -> Self {
        Dual::new(self.re * s, self.eps * s)
    }
    fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [Self]) -> R) -> R {
        pooled(&DUAL_POOL, Dual::default(), len, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dual_derivatives_match_calculus() {
        let x = Dual::new(0.7, 1.0);
        let f = x * x.sin() / (x + Dual::cst(2.0)).sqrt();
        let xr: f64 = 0.7;
        let df = (xr.sin() + xr * xr.cos()) / (xr + 2.0).sqrt()
            - 0.5 * xr * xr.sin() / (xr + 2.0).powf(1.5);
        assert!((f.eps - df).abs() < 1e-14, "derivative {} vs {}", f.eps, df);
    }
}

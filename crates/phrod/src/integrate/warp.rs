//! What each time integrator does to the frequency of a linear undamped mode: the discrete
//! frequency at a step, the relative bias, and the steps per period the step check asks for.

use super::Method;

/// Fewest steps per period of a drive or a checked mode before a warning, for the implicit
/// midpoint rule (its frequency bias there, 0.82 %, is the accuracy asked of every method:
/// [`min_steps_per_period`]).
pub const MIN_STEPS_PER_PERIOD: f64 = 20.0;

/// Fewest steps per period of a mode, or of a drive the method takes at its own stage times,
/// before a warning: the steps at which `method`'s frequency bias equals the midpoint rule's
/// at [`MIN_STEPS_PER_PERIOD`] (20 for the midpoint rule, 3.9 for gauss4, whose bias is about
/// $(\omega \Delta t)^4/720$ against $(\omega \Delta t)^2/12$).
pub fn min_steps_per_period(method: Method) -> f64 {
    let tau = 2.0 * std::f64::consts::PI;
    let target = frequency_bias(Method::Midpoint, tau / MIN_STEPS_PER_PERIOD);
    tau / omega_dt_at_bias(method, target)
}

/// The largest omega dt at which `method`'s frequency bias ([`frequency_bias`]) is at most
/// `bias`, by bisection (the bias grows with omega dt).
pub fn omega_dt_at_bias(method: Method, bias: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 3.0f64);
    while frequency_bias(method, hi) <= bias && hi < 1e6 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if frequency_bias(method, mid) <= bias {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The frequency, Hz, that the implicit midpoint rule gives a linear undamped mode of
/// frequency `hz` at step `dt`: $\omega_d = (2/\Delta t)\arctan(\omega\Delta t/2)$.
pub fn midpoint_hz(hz: f64, dt: f64) -> f64 {
    let half = std::f64::consts::PI * hz * dt;
    if half == 0.0 {
        hz
    } else {
        hz * half.atan() / half
    }
}

/// The frequency, Hz, that `method` gives a linear undamped mode of frequency `hz` at step
/// `dt` ([`Method::discrete_omega`]).
pub fn discrete_hz(method: Method, hz: f64, dt: f64) -> f64 {
    if hz == 0.0 {
        return 0.0;
    }
    let w = 2.0 * std::f64::consts::PI * hz;
    method.discrete_omega(w, dt) / (2.0 * std::f64::consts::PI)
}

/// The relative slow-down $1 - \omega_d/\omega$ of a mode under `method` at omega dt = `x`
/// (midpoint about $x^2/12$, gauss4 about $x^4/720$).
pub fn frequency_bias(method: Method, x: f64) -> f64 {
    match method {
        Method::Midpoint => midpoint_frequency_bias(x),
        Method::Gauss4 if x < 1e-3 => x.powi(4) / 720.0,
        Method::Gauss4 => 1.0 - method.discrete_omega(x, 1.0) / x,
    }
}

/// The relative slow-down of a mode under the implicit midpoint rule at omega dt = `x`:
/// $1 - \omega_d/\omega = 1 - (2/x)\arctan(x/2) \approx x^2/12$.
pub fn midpoint_frequency_bias(x: f64) -> f64 {
    if x < 1e-4 {
        x * x / 12.0
    } else {
        1.0 - (2.0 / x) * (x / 2.0).atan()
    }
}

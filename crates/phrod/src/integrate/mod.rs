//! Time integration: the implicit midpoint rule solved by Newton's method with a
//! block-tridiagonal (or pivoted banded) LU (docs/model.md, Time integration).

mod chord;
pub mod gauss;
mod midpoint;
mod newton_matrix;
mod predictor_error;
mod step;
mod warp;

pub use gauss::GaussLegendre4;
pub use midpoint::ImplicitMidpoint;
// (the Newton matrix and its factorizations are the integrators' own: `kernels` times them)
pub(crate) use newton_matrix::{newton_matrix, NewtonMatrix};
pub use step::{gauss4_omega, Method, MidpointSettings, SolverStats, StepError, StepReport};
pub use warp::{
    discrete_hz, frequency_bias, midpoint_frequency_bias, midpoint_hz, min_steps_per_period,
    omega_dt_at_bias, MIN_STEPS_PER_PERIOD,
};

/// The integrator of a run: the solver of [`MidpointSettings::method`].
#[derive(Debug, Clone)]
// (one per simulation: the variants' sizes do not matter)
#[allow(clippy::large_enum_variant)]
pub enum Integrator {
    /// The implicit midpoint rule.
    Midpoint(ImplicitMidpoint),
    /// The 2-stage Gauss-Legendre method.
    Gauss4(GaussLegendre4),
}

impl Integrator {
    /// The solver of `settings.method`.
    pub fn new(settings: MidpointSettings) -> Self {
        match settings.method {
            Method::Midpoint => Self::Midpoint(ImplicitMidpoint::new(settings)),
            Method::Gauss4 => Self::Gauss4(GaussLegendre4::new(settings)),
        }
    }
    /// One step (see [`ImplicitMidpoint::step`], [`GaussLegendre4::step`]).
    pub fn step<S: crate::ph::PortHamiltonian>(
        &mut self,
        sys: &S,
        time: f64,
        x: &mut [f64],
        u: &[f64],
        dt: f64,
    ) -> Result<StepReport, StepError> {
        match self {
            Self::Midpoint(s) => s.step(sys, time, x, u, dt),
            Self::Gauss4(s) => s.step(sys, time, x, u, dt),
        }
    }
    /// One step with the inputs at gauss4's stage times as well (`stage_u(c)`: the inputs
    /// at `time + c dt`); the midpoint rule uses `u`, the midpoint value.
    pub fn step_varying<S: crate::ph::PortHamiltonian>(
        &mut self,
        sys: &S,
        time: f64,
        x: &mut [f64],
        u: &[f64],
        stage_u: impl Fn(f64) -> Vec<f64>,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        match self {
            Self::Midpoint(s) => s.step(sys, time, x, u, dt),
            Self::Gauss4(s) => {
                let (u1, u2) = (stage_u(gauss::C[0]), stage_u(gauss::C[1]));
                s.step_with_stage_inputs(sys, time, x, u, [&u1, &u2], dt)
            }
        }
    }
    /// The cost counters so far.
    pub fn stats(&self) -> SolverStats {
        match self {
            Self::Midpoint(s) => s.stats(),
            Self::Gauss4(s) => s.stats(),
        }
    }
    /// Forget the factorization and the predictor.
    pub fn invalidate(&mut self) {
        match self {
            Self::Midpoint(s) => s.invalidate(),
            Self::Gauss4(s) => s.invalidate(),
        }
    }
}

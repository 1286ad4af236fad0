//! The energy ledger: stored energy, dissipated energy, energy supplied through each port, and
//! the balance residual $H(t) - H(0) + D(t) - \sum_p S_p(t)$, step by step.

use serde::Serialize;

/// The energy flows of one step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepEnergy {
    /// H before the step, J.
    pub before: f64,
    /// H after the step, J.
    pub after: f64,
    /// Energy dissipated during the step, dt * (grad H^T R grad H)(x_mid), J.
    pub dissipated: f64,
    /// Energy supplied through each port during the step, dt * y_mid . u_mid, J.
    pub supplied: Vec<f64>,
}

impl StepEnergy {
    /// The discrete balance residual of the step, $H^+ - H - (-D + \sum S)$, J.
    pub fn residual(&self) -> f64 {
        self.after - self.before + self.dissipated - self.supplied.iter().sum::<f64>()
    }
}

/// Running totals of a simulation's energy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyLedger {
    /// Port names, in the order of `supplied`.
    pub ports: Vec<String>,
    /// Initial stored energy, J.
    pub initial: f64,
    /// Current stored energy, J.
    pub stored: f64,
    /// Total dissipated energy, J.
    pub dissipated: f64,
    /// Total energy supplied per port, J.
    pub supplied: Vec<f64>,
    /// Largest |step residual| seen, J.
    pub max_step_residual: f64,
    /// Largest |cumulative balance error| seen, J.
    pub max_balance_error: f64,
    /// Largest energy scale seen (max of H, D and |S|), J, for relative errors.
    pub scale: f64,
}

impl EnergyLedger {
    /// A ledger starting at stored energy `initial`.
    pub fn new(ports: Vec<String>, initial: f64) -> Self {
        let n = ports.len();
        Self {
            ports,
            initial,
            stored: initial,
            dissipated: 0.0,
            supplied: vec![0.0; n],
            max_step_residual: 0.0,
            max_balance_error: 0.0,
            scale: initial.abs(),
        }
    }
    /// Book one step.
    pub fn record(&mut self, step: &StepEnergy) {
        self.stored = step.after;
        self.dissipated += step.dissipated;
        for (s, d) in self.supplied.iter_mut().zip(&step.supplied) {
            *s += d;
        }
        self.max_step_residual = self.max_step_residual.max(step.residual().abs());
        self.max_balance_error = self.max_balance_error.max(self.balance_error().abs());
        let supplied_abs: f64 = self.supplied.iter().map(|s| s.abs()).sum();
        self.scale = self
            .scale
            .max(self.stored.abs())
            .max(self.dissipated)
            .max(supplied_abs);
    }
    /// Total supplied through all ports, J.
    pub fn total_supplied(&self) -> f64 {
        self.supplied.iter().sum()
    }
    /// $H(t) - H(0) + D(t) - S(t)$, J: zero for an exact balance.
    pub fn balance_error(&self) -> f64 {
        self.stored - self.initial + self.dissipated - self.total_supplied()
    }
    /// The largest balance error relative to the energy scale of the run.
    pub fn max_relative_balance_error(&self) -> f64 {
        if self.scale > 0.0 {
            self.max_balance_error / self.scale
        } else {
            0.0
        }
    }
}

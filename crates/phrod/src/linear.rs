//! The plant linearized for control design: the discretized port-Hamiltonian system about rest
//! (or about the static equilibrium of a scenario's `[initial]` loads) as matrices, with every
//! state, input and output named and its unit given.
//!
//! The pH form: $\dot x = (J - R) Q x + G u$, $y = G^T Q x$, with $Q$ the (diagonal) Hessian
//! of the quadratic Hamiltonian, $M = A Q^{-1}$ split into its skew part $J = (M - M^T)/2$
//! and $R = -(M + M^T)/2$, $A = \partial f/\partial x$ and $G = \partial f/\partial u$ exact
//! (dual numbers). About rest, $M = J(0) - R(0)$ of the model exactly; about a preloaded
//! equilibrium the split is that of the linearization (geometric stiffness enters $J$ and $R$
//! through the derivative of $J(x) - R(x)$, so $R \ge 0$ is reported, not assumed).
//!
//! The input-output form: $\dot x = A x + B v$, $z = C x + D v$ with the commanded voltages
//! (amplifier gain included) as $v$ and the tip and tube positions as $z$ for a scanner, the
//! tip force and the tip position for a rod alone.

use crate::analysis::AnalysisError;
use crate::ph::PortHamiltonian;
use crate::rod::grid::{input, STATES_PER_NODE};
use crate::rod::RodGrid;
use crate::scenario::{Plant, Scenario};
use faer::Mat;

/// A named signal (state, input or output) with its unit.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Signal {
    /// Name, e.g. `u2_3` (curvature u2 - u2* at strain node 3) or `tip_x`.
    pub name: String,
    /// SI unit, e.g. `1/m`.
    pub unit: String,
}

fn signal(name: impl Into<String>, unit: &str) -> Signal {
    Signal {
        name: name.into(),
        unit: unit.into(),
    }
}

/// The linearized plant.
#[derive(Debug, Clone)]
pub struct Linearization {
    /// "rest" or "preload".
    pub about: &'static str,
    /// The states.
    pub states: Vec<Signal>,
    /// The inputs of the pH form (every port).
    pub ph_inputs: Vec<Signal>,
    /// Diagonal of Q.
    pub q: Vec<f64>,
    /// Structure matrix J (skew).
    pub j: Mat<f64>,
    /// Dissipation matrix R (symmetric).
    pub r: Mat<f64>,
    /// Input matrix G.
    pub g: Mat<f64>,
    /// The inputs of the input-output form.
    pub inputs: Vec<Signal>,
    /// The outputs of the input-output form.
    pub outputs: Vec<Signal>,
    /// A = (J - R) Q.
    pub a: Mat<f64>,
    /// B: the columns of G for the inputs (times the amplifier gain for voltages).
    pub b: Mat<f64>,
    /// C: the output rows.
    pub c: Mat<f64>,
    /// D (zero: no feedthrough).
    pub d: Mat<f64>,
}

/// Names and units of a rod's states, node by node (`v1_k .. v3_k` strain v - v*, `u1_k ..
/// u3_k` curvature and twist u - u*, `p1_k ..` momentum density rho A q, `l1_k ..` angular
/// momentum density rho I omega).
fn rod_states(grid: &RodGrid) -> Vec<Signal> {
    let mut s = Vec::with_capacity(STATES_PER_NODE * grid.nodes());
    for k in 1..=grid.nodes() {
        for (field, unit) in [("v", "1"), ("u", "1/m"), ("p", "kg/s"), ("l", "kg m/s")] {
            for c in 1..=3 {
                s.push(signal(format!("{field}{c}_{k}"), unit));
            }
        }
    }
    s
}

/// Names of a rod's load inputs after the clamp: tip force and moment, distributed loads.
fn rod_loads(grid: &RodGrid) -> Vec<Signal> {
    let mut s = Vec::new();
    for c in 1..=3 {
        s.push(signal(format!("tip_force_{c}"), "N"));
    }
    for c in 1..=3 {
        s.push(signal(format!("tip_moment_{c}"), "N m"));
    }
    for j in 1..=grid.nodes() {
        for c in 1..=3 {
            s.push(signal(format!("force_per_length_{c}_{j}"), "N/m"));
        }
        for c in 1..=3 {
            s.push(signal(format!("moment_per_length_{c}_{j}"), "N m/m"));
        }
    }
    s
}

/// A = df/dx and G = df/du at (x, u), dense.
fn jacobians<S: PortHamiltonian>(sys: &S, x: &[f64], u: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let n = x.len();
    let band = crate::ph::state_jacobian(sys, x, u);
    let bw = sys.half_bandwidth();
    let a = Mat::from_fn(n, n, |i, j| {
        if i.abs_diff(j) <= bw {
            band.get(i, j)
        } else {
            0.0
        }
    });
    let columns: Vec<Vec<f64>> = (0..u.len())
        .map(|k| crate::ph::input_column(sys, x, u, k))
        .collect();
    (a, Mat::from_fn(n, u.len(), |i, k| columns[k][i]))
}

/// The pH split of A: (J, R) with J - R = A Q^-1.
fn split(a: &Mat<f64>, q: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let n = q.len();
    let m = |i: usize, j: usize| a[(i, j)] / q[j];
    let j = Mat::from_fn(n, n, |i, k| 0.5 * (m(i, k) - m(k, i)));
    let r = Mat::from_fn(n, n, |i, k| -0.5 * (m(i, k) + m(k, i)));
    (j, r)
}

fn rows(rows: &[Vec<f64>]) -> Mat<f64> {
    let n = rows.first().map_or(0, Vec::len);
    Mat::from_fn(rows.len(), n, |i, j| rows[i][j])
}

/// The plant's Jacobians at its operating point, with the names of what they map.
struct Operating {
    states: Vec<Signal>,
    ph_inputs: Vec<Signal>,
    /// df/dx.
    a: Mat<f64>,
    /// df/du.
    g: Mat<f64>,
    /// The Hessian diagonal Q.
    q: Vec<f64>,
    /// The columns of G the inputs of the input-output form enter by.
    input_columns: Vec<usize>,
    /// The output rows (positions over the states).
    output_rows: Vec<Vec<f64>>,
    inputs: Vec<Signal>,
    outputs: Vec<Signal>,
    /// The amplifier gain on the inputs (1 for the rod).
    gain: f64,
}

/// The rod on a fixed clamp about rest, or about the preload `rod_x` (its state and loads),
/// driven by tip forces, observed at the tip.
fn rod_operating(
    grid: &RodGrid,
    rod_x: Option<&(Vec<f64>, crate::rod::StaticLoads)>,
) -> Result<Operating, AnalysisError> {
    let mut states = Vec::new();
    let mut ph_inputs = Vec::new();
    let (x, u) = match rod_x {
        Some((x, loads)) => {
            let mut u = grid.zero_input();
            crate::rod::statics::dead_load_input(grid, x, loads, &mut u);
            (x.clone(), u)
        }
        None => (grid.rest_state(), grid.zero_input()),
    };
    states.extend(rod_states(grid));
    for c in 1..=3 {
        ph_inputs.push(signal(format!("clamp_velocity_{c}"), "m/s"));
    }
    for c in 1..=3 {
        ph_inputs.push(signal(format!("clamp_angular_velocity_{c}"), "rad/s"));
    }
    ph_inputs.extend(rod_loads(grid));
    let (a, g) = jacobians(grid, &x, &u);
    let q = grid.hessian_diagonal().to_vec();
    let c_rows = vec![
        crate::rod::reconstruct::tip_position_row(grid, &x, 0),
        crate::rod::reconstruct::tip_position_row(grid, &x, 1),
    ];
    Ok(Operating {
        states,
        ph_inputs,
        a,
        g,
        q,
        input_columns: vec![input::TIP_FORCE, input::TIP_FORCE + 1],
        output_rows: c_rows,
        inputs: vec![signal("tip_force_x", "N"), signal("tip_force_y", "N")],
        outputs: vec![signal("tip_x", "m"), signal("tip_y", "m")],
        gain: 1.0,
    })
}

/// The scanner (full or reduced) about rest, driven by the commanded voltages, observed at
/// the tip and the tube (`preloaded`: refused, with why).
fn scanner_operating(
    plant: &Plant,
    scenario: &Scenario,
    preloaded: bool,
) -> Result<Operating, AnalysisError> {
    let mut states = Vec::new();
    let mut ph_inputs = Vec::new();
    if preloaded {
        return Err(AnalysisError::Setting {
            field: "preloaded",
            value: "true".into(),
            reason: if matches!(plant, Plant::Reduced(_)) {
                "a reduced model is linear about rest: it has no preloaded operating point"
            } else {
                "a scanner is linearized about rest (its preload is a settle voltage: linearize the rod alone for a preloaded fiber)"
            },
        });
    }
    let x = plant.rest_state();
    let u = plant.zero_input();
    match plant {
        Plant::Reduced(_) => {
            for k in 1..=x.len() {
                states.push(signal(format!("z{k}"), "sqrt(J)"));
            }
        }
        _ => {
            let tube = &scenario.drive.as_ref().expect("a scanner has a drive").tube;
            for (name, unit) in tube.state_names() {
                states.push(signal(name, unit));
            }
            states.extend(rod_states(plant.rod()));
        }
    }
    ph_inputs.push(signal("voltage_x", "V"));
    ph_inputs.push(signal("voltage_y", "V"));
    ph_inputs.extend(rod_loads(plant.rod()));
    let (a, g) = jacobians(plant, &x, &u);
    let q = plant.hessian_diagonal().to_vec();
    let c_rows = plant
        .position_rows(&x)
        .expect("a scanner has tip and tube rows")
        .to_vec();
    let gain = scenario.drive.as_ref().map_or(1.0, |d| d.amplifier_gain);
    Ok(Operating {
        states,
        ph_inputs,
        a,
        g,
        q,
        input_columns: vec![0, 1],
        output_rows: c_rows,
        inputs: vec![
            signal("commanded_voltage_x", "V"),
            signal("commanded_voltage_y", "V"),
        ],
        outputs: vec![
            signal("tip_x", "m"),
            signal("tip_y", "m"),
            signal("tube_x", "m"),
            signal("tube_y", "m"),
        ],
        gain,
    })
}

/// The scenario's plant linearized about rest, or (`preloaded`) about the static equilibrium of
/// its `[initial]` loads. At most [`crate::analysis::MAX_MODAL_CELLS`] cells (dense matrices).
pub fn linearize(scenario: &Scenario, preloaded: bool) -> Result<Linearization, AnalysisError> {
    scenario
        .check()
        .map_err(|e| AnalysisError::Failed(e.to_string()))?;
    if scenario.nodes() > crate::analysis::MAX_MODAL_CELLS {
        return Err(AnalysisError::Setting {
            field: "discretization.cells",
            value: scenario.cells.to_string(),
            reason: "a linearization takes at most 150 nodes, dense matrices (150 cells on the staggered grid, 75 at order 4); use fewer cells",
        });
    }
    let grid = scenario.grid();
    // a preload's loads stay applied: they are part of the operating point
    let rod_x = if preloaded {
        Some(
            scenario
                .initial_state(&grid)
                .map_err(|e| AnalysisError::Failed(e.to_string()))?,
        )
    } else {
        None
    };
    let about = if preloaded { "preload" } else { "rest" };
    let plant = scenario.plant();
    let Operating {
        states,
        ph_inputs,
        a,
        g,
        q,
        input_columns: b_cols,
        output_rows: c_rows,
        inputs,
        outputs,
        gain,
    } = match &plant {
        Plant::Rod(grid) => rod_operating(grid, rod_x.as_ref())?,
        plant => scanner_operating(plant, scenario, rod_x.is_some())?,
    };
    let (j, r) = split(&a, &q);
    let n = q.len();
    let b = Mat::from_fn(n, b_cols.len(), |i, k| gain * g[(i, b_cols[k])]);
    let c = rows(&c_rows);
    let d = Mat::zeros(outputs.len(), inputs.len());
    if let Some(i) = (0..n).find(|&i| (0..n).any(|k| !a[(i, k)].is_finite())) {
        return Err(AnalysisError::NotFinite {
            what: "linearization",
            where_: format!("row {i} of A"),
        });
    }
    Ok(Linearization {
        about,
        states,
        ph_inputs,
        q,
        j,
        r,
        g,
        inputs,
        outputs,
        a,
        b,
        c,
        d,
    })
}

/// How well a linearization keeps the pH structure, in energy coordinates
/// ($\xi = Q^{1/2} x$, where J and R are scaled as $Q^{1/2} J Q^{1/2}$).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StructureCheck {
    /// max |J + J^T| over max |J| (0: skew).
    pub skew_error: f64,
    /// Smallest eigenvalue of R over its largest (>= 0 up to round-off: R positive
    /// semi-definite).
    pub r_min_over_max_eigenvalue: f64,
    /// Smallest entry of Q (> 0: positive definite).
    pub q_min: f64,
}

impl Linearization {
    /// Dimensions: states, pH inputs, inputs, outputs.
    pub fn dims(&self) -> (usize, usize, usize, usize) {
        (
            self.q.len(),
            self.ph_inputs.len(),
            self.inputs.len(),
            self.outputs.len(),
        )
    }

    /// The structure of J, R and Q, checked.
    pub fn check(&self) -> Result<StructureCheck, AnalysisError> {
        let n = self.q.len();
        let s: Vec<f64> = self.q.iter().map(|q| q.abs().sqrt()).collect();
        let js = Mat::from_fn(n, n, |i, k| s[i] * self.j[(i, k)] * s[k]);
        let rs = Mat::from_fn(n, n, |i, k| s[i] * self.r[(i, k)] * s[k]);
        let mut jmax = 0.0f64;
        let mut asym = 0.0f64;
        for i in 0..n {
            for k in 0..n {
                jmax = jmax.max(js[(i, k)].abs());
                asym = asym.max((js[(i, k)] + js[(k, i)]).abs());
            }
        }
        let eig = rs
            .self_adjoint_eigenvalues(faer::Side::Lower)
            .map_err(|_| AnalysisError::Failed("eigenvalues of R did not converge".into()))?;
        let (lo, hi) = (
            eig.first().copied().unwrap_or(0.0),
            eig.last().copied().unwrap_or(0.0),
        );
        Ok(StructureCheck {
            skew_error: if jmax > 0.0 { asym / jmax } else { 0.0 },
            r_min_over_max_eigenvalue: if hi > 0.0 { lo / hi } else { 0.0 },
            q_min: self.q.iter().copied().fold(f64::INFINITY, f64::min),
        })
    }
}

//! The building blocks of a time step timed alone: the flow, the Newton matrix, its
//! factorizations and solves, a control sample and a trajectory row. Measured here, where the
//! integrator's internals are visible; `cargo bench -p phrod --bench kernels` prints them and
//! `phrod bench` reports them beside its full runs.

use crate::control::Controller;
use crate::integrate::{newton_matrix, NewtonMatrix};
use crate::ph::PortHamiltonian;
use crate::run::{FileError, Observer, ResultFiles};
use crate::scenario::{Plant, Scenario};
use crate::simulation::{Simulation, SimulationError};
use std::time::Instant;

/// The operation name of one IDA-PBC control sample.
pub const CONTROL_IDAPBC: &str = "control sample, IDA-PBC";
/// The operation name of one output-regulator control sample.
pub const CONTROL_REGULATOR: &str = "control sample, regulator (1 osc./axis)";

/// The cost of one operation, the fastest mean of several batches (robust to the noise of a
/// shared machine).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Kernel {
    /// What was timed.
    pub operation: String,
    /// Its cost, us.
    pub microseconds: f64,
}

/// A case the kernels cannot be timed on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KernelError {
    /// The case is not what the kernels need (`what` says what it must be).
    #[error("the kernels' case: {what}")]
    Case {
        /// What the case must be.
        what: &'static str,
    },
    /// The case's Newton matrix is singular.
    #[error("the kernels' Newton matrix is singular at row {row}")]
    Singular {
        /// The row of the zero pivot.
        row: usize,
    },
    /// The case cannot be simulated.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// The trajectory row's file cannot be written.
    #[error(transparent)]
    File(#[from] FileError),
}

/// The fastest mean cost of `f`, us, over 20 batches of about 2 ms.
fn fastest_mean_us(mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    f();
    let once = start.elapsed().as_secs_f64();
    let reps = ((2e-3 / once.max(1e-9)) as usize).clamp(1, 500);
    let mut best = f64::INFINITY;
    for _ in 0..20 {
        let start = Instant::now();
        for _ in 0..reps {
            f();
        }
        best = best.min(start.elapsed().as_secs_f64() / reps as f64 * 1e6);
    }
    best
}

/// The building blocks of a Newton iteration of the fiber scanner `scanner` (a rod on the
/// tube, at its cells and step): one flow evaluation, the Newton matrix, each factorization of
/// the energy-scaled matrix and a solve with it; one control sample of each law of
/// `controlled` (an output regulator: with and without its internal model) and one row of a
/// scanner run's trajectory.csv.
pub fn kernels(scanner: &Scenario, controlled: &Scenario) -> Result<Vec<Kernel>, KernelError> {
    let Plant::Scanner(sys) = scanner.plant() else {
        return Err(KernelError::Case {
            what: "a rod on the piezo tube",
        });
    };
    let n = sys.state_dim();
    let q = sys.hessian_diagonal();
    // a state of the size of a 10 um deflection, in energy units per entry
    let x: Vec<f64> = (0..n)
        .map(|i| 1e-3 * (i as f64 * 0.37).sin() / q[i].sqrt())
        .collect();
    let u = vec![0.0; sys.input_dim()];
    let (mut xdot, mut y) = (vec![0.0; n], vec![0.0; u.len()]);
    let flow = fastest_mean_us(|| {
        std::hint::black_box(sys.flow(&x, &u, &mut xdot, &mut y));
    });
    let dt = scanner.dt();
    let jacobian = fastest_mean_us(|| {
        std::hint::black_box(newton_matrix(&sys, &x, &u, dt));
    });
    // the integrator's own factorizations of the energy-scaled Newton matrix
    let m = newton_matrix(&sys, &x, &u, dt);
    let factor = |pivoted| {
        NewtonMatrix::factor(m.clone(), q, dt, pivoted)
            .map_err(|e| KernelError::Singular { row: e.index })
    };
    let block = factor(false)?;
    if block.is_banded() {
        return Err(KernelError::Case {
            what: "one the block LU factors",
        });
    }
    let banded = factor(true)?;
    let block_factor = fastest_mean_us(|| {
        std::hint::black_box(factor(false).ok());
    });
    let banded_factor = fastest_mean_us(|| {
        std::hint::black_box(factor(true).ok());
    });
    let mut b = x.clone();
    let mut solve = |solve: &dyn Fn(&mut [f64])| {
        fastest_mean_us(|| {
            b.copy_from_slice(&x);
            solve(std::hint::black_box(&mut b));
        })
    };
    let block_solve = solve(&|b| block.solve_in_place(b));
    let portable_solve = solve(&|b| block.solve_in_place_portable(b));
    let banded_solve = solve(&|b| banded.solve_in_place(b));
    let (idapbc_sample, regulator_sample) = control_samples(controlled)?;
    let csv_row = trajectory_row(scanner)?;
    let cells = scanner.cells();
    let kernel = |operation: String, microseconds| Kernel {
        operation,
        microseconds,
    };
    Ok(vec![
        kernel(format!("scanner flow evaluation, n = {cells}"), flow),
        kernel(
            format!("block-tridiagonal LU solve, n = {cells}"),
            block_solve,
        ),
        kernel(
            "  the same, portable build (no AVX2)".into(),
            portable_solve,
        ),
        kernel(
            format!("pivoted banded LU solve, n = {cells}"),
            banded_solve,
        ),
        kernel("Newton matrix (35 dual evaluations)".into(), jacobian),
        kernel("block-tridiagonal LU factorization".into(), block_factor),
        kernel("pivoted banded LU factorization".into(), banded_factor),
        kernel(CONTROL_IDAPBC.into(), idapbc_sample),
        kernel(CONTROL_REGULATOR.into(), regulator_sample),
        kernel("trajectory.csv row, scanner run".into(), csv_row),
    ])
}

/// One control sample of `controlled`'s law without and with its internal model (the tip
/// reconstruction, common to both, excluded), us.
fn control_samples(controlled: &Scenario) -> Result<(f64, f64), KernelError> {
    let settings = controlled.control().as_ref().ok_or(KernelError::Case {
        what: "a controlled scenario",
    })?;
    let tube = crate::actuator::PiezoTube::paper();
    let period = 1.0 / settings.rate_hz;
    let controller = |with_model: bool| {
        let c = Controller::new(settings.controller, &tube, settings.estimator, period);
        match (&settings.internal_model, with_model) {
            (Some(m), true) => c.with_internal_model(m, period),
            _ => c,
        }
    };
    let sample_cost = |mut c: Controller| {
        let mut k = 0u32;
        fastest_mean_us(|| {
            k = k.wrapping_add(1);
            let p = 1e-6 * (k as f64 * 0.01).sin();
            std::hint::black_box(c.update(
                [p, 0.0],
                [p, 0.0],
                [0.0; 2],
                [0.0; 2],
                ([0.0; 2], [0.0; 2]),
            ));
        })
    };
    Ok((
        sample_cost(controller(false)),
        sample_cost(controller(true)),
    ))
}

/// One row of `scanner`'s trajectory.csv: the numbers' text and the buffered write, us.
fn trajectory_row(scanner: &Scenario) -> Result<f64, KernelError> {
    let dir = std::env::temp_dir().join(format!("phrod-bench-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|source| FileError::Io {
        action: "creating",
        path: dir.clone(),
        source,
    })?;
    let sim = Simulation::new(scanner)?;
    let sample = sim.sample();
    let mut csv = ResultFiles::create(&dir, sim.rest_tip_position(), true, false)?;
    let us = fastest_mean_us(|| {
        let _ = std::hint::black_box(csv.on_sample(&sample));
    });
    let _ = std::fs::remove_dir_all(&dir);
    Ok(us)
}

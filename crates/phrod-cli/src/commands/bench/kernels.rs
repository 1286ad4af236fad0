//! The building blocks of a step timed alone: the flow, the Newton matrix, its
//! factorizations and solves, a control sample and a trajectory row.

use super::{scenario, CIRCLE, CONTROL_IDAPBC, CONTROL_REGULATOR, SCANNER};
use anyhow::{Context, Result};
use phrod::control::Controller;
use phrod::integrate::{newton_matrix, NewtonMatrix};
use phrod::ph::PortHamiltonian;
use phrod::scenario::Scenario;
use std::time::Instant;

/// The cost of one operation, the fastest of several batches (robust to the noise of a
/// shared machine).
#[derive(serde::Serialize)]
pub(super) struct Kernel {
    pub(super) operation: String,
    pub(super) microseconds: f64,
}

fn fastest_mean_us(mut f: impl FnMut()) -> f64 {
    // batches of about 2 ms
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

/// The building blocks of a Newton iteration for the fiber scanner at n = 20 and dt = 1e-4 s:
/// one flow evaluation, one solve with each factorization of the (energy-scaled) Newton matrix.
pub(super) fn kernels() -> Result<Vec<Kernel>> {
    let s = scenario("kernels", SCANNER, 20, 1e-4, 1e-4)?;
    let phrod::scenario::Plant::Scanner(sys) = s.plant() else {
        anyhow::bail!("the kernel case is a scanner");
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
    let dt = 1e-4;
    let jacobian = fastest_mean_us(|| {
        std::hint::black_box(newton_matrix(&sys, &x, &u, dt));
    });
    // the integrator's own factorizations of the energy-scaled Newton matrix
    let m = newton_matrix(&sys, &x, &u, dt);
    let factor = |pivoted| NewtonMatrix::factor(m.clone(), q, dt, pivoted);
    let block = factor(false)?;
    if block.is_banded() {
        anyhow::bail!("the block LU declined the kernel case");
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
    let kernel = |operation: &str, microseconds| Kernel {
        operation: operation.into(),
        microseconds,
    };
    // one control sample of each law (the tip reconstruction, common to both, excluded)
    let circle = Scenario::from_toml(CIRCLE, "circle")?;
    let settings = circle
        .control()
        .as_ref()
        .context("the circle is controlled")?;
    let tube = phrod::actuator::PiezoTube::paper();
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
    let idapbc_sample = sample_cost(controller(false));
    let regulator_sample = sample_cost(controller(true));
    // one row of a scanner run's trajectory.csv: the numbers' text and the buffered write
    let csv_row = {
        use phrod::run::Observer;
        let dir = std::env::temp_dir().join(format!("phrod-bench-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let sim = phrod::simulation::Simulation::new(&s)?;
        let sample = sim.sample();
        let mut csv = phrod::run::ResultFiles::create(&dir, sim.rest_tip_position(), true, false)?;
        let us = fastest_mean_us(|| {
            let _ = std::hint::black_box(csv.on_sample(&sample));
        });
        let _ = std::fs::remove_dir_all(&dir);
        us
    };
    Ok(vec![
        kernel("scanner flow evaluation, n = 20", flow),
        kernel("block-tridiagonal LU solve, n = 20", block_solve),
        kernel("  the same, portable build (no AVX2)", portable_solve),
        kernel("pivoted banded LU solve, n = 20", banded_solve),
        kernel("Newton matrix (35 dual evaluations)", jacobian),
        kernel("block-tridiagonal LU factorization", block_factor),
        kernel("pivoted banded LU factorization", banded_factor),
        kernel(CONTROL_IDAPBC, idapbc_sample),
        kernel(CONTROL_REGULATOR, regulator_sample),
        kernel("trajectory.csv row, scanner run", csv_row),
    ])
}

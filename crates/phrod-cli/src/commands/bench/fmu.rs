//! The FMU's cost: a communication step of one internal step against `Simulation::step` on
//! the 20-cell scanner, and the time to load and instantiate a unit from its resources.

use anyhow::Result;
use phrod::fmu::Unit;
use phrod::simulation::Simulation;
use std::time::Instant;

/// The 20-cell fiber on the paper's tube, driven open loop at 200 Hz.
const SCANNER: &str = r#"
name = "fmu bench"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 20
[piezo]
preset = "paper"
[time]
duration_s = 1.0
dt_s = 1e-5
[voltage]
x = { kind = "sine", amplitude = 50.0, frequency_hz = 200 }
"#;

/// What the FMU benchmark measured (medians of `runs`).
#[derive(serde::Serialize)]
pub struct FmuBench {
    steps: usize,
    runs: usize,
    simulation_us_per_step: f64,
    fmu_us_per_step: f64,
    /// `fmu_us_per_step - simulation_us_per_step`: the unit's bookkeeping (inputs, the step
    /// check, the history); the C layer adds a mutex lock and a panic guard.
    overhead_us_per_step: f64,
    load_and_instantiate_ms: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Measure over `steps` internal steps, `runs` times each.
pub fn fmu_bench(steps: usize, runs: usize) -> Result<FmuBench> {
    let dir = std::env::temp_dir().join(format!("phrod-bench-fmu-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let template = Unit::new(SCANNER, "fmu bench", &dir, true)?;
    for (name, text) in template.resources() {
        std::fs::write(dir.join(name), text)?;
    }
    let dt = template.scenario().dt();
    let (mut sim_us, mut fmu_us, mut load_ms) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..runs {
        let mut sim = Simulation::new(template.scenario())?;
        let start = Instant::now();
        for k in 0..steps {
            let t = k as f64 * dt;
            sim.set_voltage([50.0 * (1256.6 * t).sin(), 0.0])?;
            sim.step()?;
        }
        sim_us.push(1e6 * start.elapsed().as_secs_f64() / steps as f64);

        let start = Instant::now();
        let mut unit = Unit::load(&dir)?;
        unit.enter_initialization()?;
        unit.exit_initialization()?;
        load_ms.push(1e3 * start.elapsed().as_secs_f64());
        let start = Instant::now();
        for k in 0..steps {
            let t = k as f64 * dt;
            unit.set(1, 50.0 * (1256.6 * t).sin())?;
            unit.step(t, dt)?;
        }
        fmu_us.push(1e6 * start.elapsed().as_secs_f64() / steps as f64);
    }
    std::fs::remove_dir_all(&dir).ok();
    let (s, f) = (median(sim_us), median(fmu_us));
    Ok(FmuBench {
        steps,
        runs,
        simulation_us_per_step: s,
        fmu_us_per_step: f,
        overhead_us_per_step: f - s,
        load_and_instantiate_ms: median(load_ms),
    })
}

/// One line of the bench's text output.
pub fn print_fmu(b: &FmuBench) {
    crate::ui::outln!(
        "\nFMU, 20-cell scanner, one internal step per communication step: {:.2} us/step against {:.2} us for Simulation::step ({:+.3} us of overhead); load and instantiate {:.1} ms (medians of {} runs of {} steps)",
        b.fmu_us_per_step,
        b.simulation_us_per_step,
        b.overhead_us_per_step,
        b.load_and_instantiate_ms,
        b.runs,
        b.steps
    );
}

//! `phrod bench`: the cost of a time step on the reference cases, measured on full runs.

use anyhow::Result;
use phrod::integrate::ImplicitMidpoint;
use phrod::rod::grid::{X1, X3};
use phrod::run::{Recorder, RunOptions};
use phrod::scenario::overrides::Override;
use phrod::scenario::Scenario;
use std::time::Instant;

mod fmu;

use phrod::kernels::{Kernel, CONTROL_IDAPBC, CONTROL_REGULATOR};

/// The paper's fiber (with the zeta1 = 0.005 damping preset), shared by the fiber cases.
macro_rules! fiber_rod {
    () => {
        r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
"#
    };
}

/// No recording beyond the summary: the bench measures the time loop.
macro_rules! no_recording {
    () => {
        "[output]\nrecord_every = 1000000000\nshape_snapshots = 0\n"
    };
}

const FIBER: &str = concat!(
    fiber_rod!(),
    "[initial]\ntip_displacement_m = [10e-6, 0.0, 0.0]\n",
    no_recording!()
);

/// The fiber at rest (the scaling cases set their initial state by hand).
const FIBER_AT_REST: &str = concat!(fiber_rod!(), no_recording!());

const STEEL: &str = concat!(
    r#"
[rod]
length_m = 0.4
radius_m = 1.2e-3
youngs_modulus_pa = 207e9
density_kg_m3 = 8000
[initial]
tip_force_n = [0.5, 0.0, 0.0]
"#,
    no_recording!()
);

/// The fourth-order method.
const GAUSS4: &str = "[solver]\nmethod = \"gauss4\"\n";

const SCANNER: &str = concat!(
    fiber_rod!(),
    "[piezo]\npreset = \"paper\"\n",
    no_recording!()
);

#[derive(serde::Serialize)]
struct Case {
    case: String,
    cells: usize,
    dt_s: f64,
    steps: u64,
    /// The fastest of the runs (a shared machine only ever adds time).
    microseconds_per_step: f64,
    /// The median of the runs.
    median_microseconds_per_step: f64,
    runs: usize,
    newton_iterations_per_step: f64,
    /// Residual evaluations per step (the predictor's and one per iteration).
    residual_evaluations_per_step: f64,
    factorizations: u64,
    /// Of the fastest run.
    real_time_factor: f64,
    /// The whole run's wall time (preload, time loop, imaging), s.
    wall_seconds: f64,
}

/// Run a case `runs` times: the fastest run, with the median time per step beside it.
fn repeated(runs: usize, mut run: impl FnMut() -> Result<Case>) -> Result<Case> {
    let mut all = (0..runs.max(1))
        .map(|_| run())
        .collect::<Result<Vec<_>>>()?;
    all.sort_by(|a, b| a.microseconds_per_step.total_cmp(&b.microseconds_per_step));
    let median = all[all.len() / 2].microseconds_per_step;
    let mut fastest = all.swap_remove(0);
    fastest.median_microseconds_per_step = median;
    fastest.runs = runs.max(1);
    Ok(fastest)
}

/// `s` with its keys changed, validated as `--set` would.
fn with(s: &Scenario, changes: &[(&str, toml::Value)]) -> Result<Scenario> {
    let changes: Vec<Override> = changes
        .iter()
        .map(|(k, v)| Override::new(k, v.clone()))
        .collect();
    Ok(s.with(&changes, "bench")?)
}

fn scenario(name: &str, base: &str, cells: usize, dt: f64, duration: f64) -> Result<Scenario> {
    let text = format!(
        "{base}\n[discretization]\ncells = {cells}\n[time]\ndt_s = {dt}\nduration_s = {duration}\n"
    );
    Ok(Scenario::from_toml(&text, name)?)
}

/// The paper's Fig. 13 scenario as shipped (recording included), for the spiral case.
const FIG13: &str = include_str!("../../../../../examples/paper/fig13_spiral.toml");

/// The output regulator's 50 Hz circle, for the regulator's cost against IDA-PBC's.
const CIRCLE: &str = include_str!("../../../../../examples/regulation/circle_50hz.toml");
/// The endoscope-class scanner imaging a chart, for the cost of one frame.
const ENDOSCOPE: &str = include_str!("../../../../../examples/scanning/endoscope_spiral.toml");
const ENDOSCOPE_FRAME: &str = "endoscope 1/15 s frame + imaging";
const ENDOSCOPE_GAUSS4_AUTO: &str = "  the same, gauss4 at its auto step";
/// The Fig. 9 sine at 1 Hz (with the literature-typical hysteresis and creep).
const FIG09: &str = include_str!("../../../../../examples/paper/fig09_sine_1Hz.toml");
/// The Fig. 9 sine's simulated time, s.
const FIG09_SECONDS: f64 = 3.0;
const SINE_LINEAR: &str = "3 s sine 1 Hz, linear tube";
const SINE_HYSTERESIS: &str = "  the same, hysteresis and creep";
const SINE_COMPENSATED: &str = "  the same, compensated";
const SPIRAL_FULL: &str = "45 s spiral, IDA-PBC at 10 kHz (Fig. 13)";
const SPIRAL_REDUCED: &str = "  the same, reduced model, 3 modes/plane";
const CIRCLE_IDAPBC: &str = "2 s circle 50 Hz, IDA-PBC";
const CIRCLE_REGULATOR: &str = "2 s circle 50 Hz, regulator";

/// A full scenario run (preload by statics, then the time loop).
fn case(name: &str, base: &str, cells: usize, dt: f64, duration: f64) -> Result<Case> {
    scenario_case(name, scenario(name, base, cells, dt, duration)?)
}

/// A scenario file's run, shortened to `duration` s (the spiral is held point by point, so a
/// quick look keeps its cost per step), with the keys `set` changed and `remove` taken out
/// (validated as `--set` would).
fn edited_case(
    name: &str,
    text: &str,
    duration: f64,
    set: &[Override],
    remove: &[&str],
) -> Result<Case> {
    let s = Scenario::from_toml(text, name)?;
    let mut changes = vec![Override::new("time.duration_s", s.duration().min(duration))];
    changes.extend_from_slice(set);
    scenario_case(name, s.edited(&changes, remove, "bench")?)
}

/// One frame of the endoscope scenario with `changes` (as `--set` gives them), imaged against
/// itself: the cost of simulating and imaging a frame (`k`: the share of the frame simulated).
fn endoscope_frame(changes: &[&str], name: &str, k: f64) -> Result<Case> {
    let changes = changes
        .iter()
        .map(|c| c.parse())
        .collect::<Result<Vec<phrod::scenario::overrides::Override>, _>>()?;
    let text = phrod::scenario::overrides::apply(ENDOSCOPE, &changes)?;
    let s = Scenario::from_toml(&text, name)?;
    let Some(frame) = s.imaging().as_ref().map(|i| i.frame_s * k) else {
        anyhow::bail!("the endoscope scenario images a frame");
    };
    let s = with(
        &s,
        &[
            ("imaging.frame_s", frame.into()),
            ("time.duration_s", frame.into()),
            ("imaging.frame_start_s", 0.0.into()),
            ("imaging.calibration_start_s", 0.0.into()),
        ],
    )?;
    scenario_case(name, s)
}

fn scenario_case(name: &str, scenario: Scenario) -> Result<Case> {
    let (cells, dt) = (scenario.cells(), scenario.dt());
    let start = std::time::Instant::now();
    let summary = phrod::run::run(&scenario, Recorder::default(), &RunOptions::UNCHECKED)?;
    let wall_seconds = start.elapsed().as_secs_f64();
    if let phrod::run::RunStatus::Failed(e) = &summary.status {
        anyhow::bail!("bench case {name} failed: {e}");
    }
    Ok(Case {
        case: name.into(),
        cells,
        dt_s: dt,
        steps: summary.steps,
        microseconds_per_step: summary.microseconds_per_step,
        median_microseconds_per_step: summary.microseconds_per_step,
        runs: 1,
        newton_iterations_per_step: summary.newton_iterations as f64 / summary.steps.max(1) as f64,
        residual_evaluations_per_step: summary.residual_evaluations as f64
            / summary.steps.max(1) as f64,
        factorizations: summary.factorizations,
        real_time_factor: summary.real_time_factor,
        wall_seconds,
    })
}

/// The time loop alone from the linear cantilever state under a tip force P along x
/// (curvature P (L - s) / EI, shear P / GA): the dense statics solve would dominate at large n.
fn scaling_case(cells: usize, dt: f64, steps: usize) -> Result<Case> {
    let s = scenario("fiber scaling", FIBER_AT_REST, cells, dt, dt * steps as f64)?;
    let grid = s.grid();
    let (kse, kbt) = grid.cell_stiffness(1);
    let p = 3.0 * kbt[1] * 10e-6 / s.rod().length.powi(3);
    let mut x = grid.rest_state();
    for k in 1..=cells {
        x[grid.index(k, X1)] = p / kse[0];
        x[grid.index(k, X3) + 1] = p * (s.rod().length - grid.strain_node_s(k)) / kbt[1];
    }
    let u = grid.zero_input();
    let mut solver = ImplicitMidpoint::new(*s.solver());
    let start = Instant::now();
    for i in 0..steps {
        solver.step(&grid, i as f64 * dt, &mut x, &u, dt)?;
    }
    let wall = start.elapsed().as_secs_f64();
    let stats = solver.stats();
    Ok(Case {
        case: "fiber scaling, dt 1e-4".into(),
        cells,
        dt_s: dt,
        steps: stats.steps,
        microseconds_per_step: 1e6 * wall / steps as f64,
        median_microseconds_per_step: 1e6 * wall / steps as f64,
        runs: 1,
        newton_iterations_per_step: stats.newton_iterations as f64 / steps as f64,
        residual_evaluations_per_step: stats.residual_evaluations as f64 / steps as f64,
        factorizations: stats.factorizations,
        real_time_factor: dt * steps as f64 / wall,
        wall_seconds: wall,
    })
}

/// Run the benchmark cases and print the table (or JSON); `precision`: only the
/// work-precision table.
pub fn run(json: bool, quick: bool, precision: bool) -> Result<()> {
    if precision {
        let precision = work_precision(quick)?;
        if json {
            let all = serde_json::json!({ "work_precision": precision });
            crate::ui::outln!("{}", serde_json::to_string_pretty(&all)?);
        } else {
            print_precision(&precision);
        }
        return Ok(());
    }
    let k = if quick { 0.2 } else { 1.0 };
    let runs = if quick { 1 } else { 5 };
    let mut cases = scenario_cases(k, runs)?;
    for n in [10, 20, 40, 80, 160, 320, 640] {
        // at least 500 steps, so that the two Jacobian factorizations of a run amortize
        let steps = ((4000.0 * k * 20.0 / n as f64) as usize).max((500.0 * k) as usize);
        cases.push(repeated(runs, || scaling_case(n, 1e-4, steps))?);
    }
    // the building blocks of a step, on the scanner at n = 20 and dt = 1e-4 s
    let kernels = phrod::kernels::kernels(
        &scenario("kernels", SCANNER, 20, 1e-4, 1e-4)?,
        &Scenario::from_toml(CIRCLE, "circle")?,
    )?;
    let sweeps = sweep_scaling(if quick { 50 } else { 200 })?;
    let precision = work_precision(quick)?;
    let fmu = fmu::fmu_bench(if quick { 2000 } else { 10000 }, runs)?;
    if json {
        let all = serde_json::json!({ "cases": cases, "kernels": kernels, "sweep": sweeps, "work_precision": precision, "fmu": fmu });
        crate::ui::outln!("{}", serde_json::to_string_pretty(&all)?);
    } else {
        print_cases(&cases);
        print_comparisons(&cases, &kernels);
        print_kernels(&kernels);
        print_precision(&precision);
        print_sweeps(&sweeps);
        fmu::print_fmu(&fmu);
    }
    Ok(())
}

/// The benchmark's scenario cases, each the fastest of `runs` (durations scaled by `k`).
fn scenario_cases(k: f64, runs: usize) -> Result<Vec<Case>> {
    Ok(vec![
        repeated(runs, || {
            case("fiber release, dt 1e-5", FIBER, 20, 1e-5, 0.1 * k)
        })?,
        repeated(runs, || {
            case("fiber release, dt 1e-4", FIBER, 20, 1e-4, 1.0 * k)
        })?,
        repeated(runs, || {
            case(
                "  gauss4, n = 40, dt 2e-4",
                &format!("{FIBER}\n{GAUSS4}"),
                40,
                2e-4,
                1.0 * k,
            )
        })?,
        repeated(runs, || {
            case("Fig. 3 steel release, dt 1e-4", STEEL, 40, 1e-4, 1.0 * k)
        })?,
        repeated(runs, || {
            case(
                "Fig. 5 release 60 V (piezo)",
                &format!("{SCANNER}\n[initial]\nsettle_voltage_v = [60.0, 0.0]\n"),
                20,
                1e-5,
                0.1 * k,
            )
        })?,
        repeated(runs, || {
            case(
                "5 s sine 50 V 2 Hz (piezo)",
                &format!("{SCANNER}\n[voltage]\nx = {{ kind = \"sine\", amplitude = 50.0, frequency_hz = 2.0 }}\n"),
                20,
                1e-4,
                5.0 * k,
            )
        })?,
        repeated(runs, || {
            case(
                "0.5 s sine 50 V 20 Hz, gauss4",
                &format!("{SCANNER}\n[voltage]\nx = {{ kind = \"sine\", amplitude = 50.0, frequency_hz = 20.0 }}\n{GAUSS4}"),
                20,
                1e-4,
                0.5 * k,
            )
        })?,
        repeated(runs, || {
            let creep = ["piezo.hysteresis", "piezo.creep"];
            edited_case(SINE_LINEAR, FIG09, FIG09_SECONDS * k, &[], &creep)
        })?,
        repeated(runs, || {
            edited_case(SINE_HYSTERESIS, FIG09, FIG09_SECONDS * k, &[], &[])
        })?,
        repeated(runs, || {
            let plant = [
                Override::new("compensation.hysteresis", "plant"),
                Override::new("compensation.creep", "plant"),
            ];
            edited_case(SINE_COMPENSATED, FIG09, FIG09_SECONDS * k, &plant, &[])
        })?,
        repeated(runs, || edited_case(SPIRAL_FULL, FIG13, 45.0 * k, &[], &[]))?,
        repeated(runs, || {
            let reduced = [
                Override::new("model.kind", "reduced"),
                Override::new("model.modes", 3),
            ];
            edited_case(SPIRAL_REDUCED, FIG13, 45.0 * k, &reduced, &[])
        })?,
        repeated(runs, || {
            let law = [Override::new("control.law", "idapbc")];
            let regulator = phrod::scenario::REGULATOR_KEYS;
            edited_case(CIRCLE_IDAPBC, CIRCLE, 2.0 * k, &law, &regulator)
        })?,
        repeated(runs, || {
            edited_case(CIRCLE_REGULATOR, CIRCLE, 2.0 * k, &[], &[])
        })?,
        repeated(runs, || endoscope_frame(&[], ENDOSCOPE_FRAME, k))?,
        repeated(runs, || {
            // at the step that holds the lowest modes' bias to 1e-3 (decision 42)
            endoscope_frame(
                &["time.dt_s=\"auto\"", "solver.method=\"gauss4\""],
                ENDOSCOPE_GAUSS4_AUTO,
                k,
            )
        })?,
        repeated(runs, || {
            // what the Newton error test saves: every step converged to rtol
            case(
                "fiber release, dt 1e-4, to rtol",
                &format!("{FIBER}\n[solver]\nnewton_fraction = 0\n"),
                20,
                1e-4,
                1.0 * k,
            )
        })?,
    ])
}

/// The table of the cases.
fn print_cases(cases: &[Case]) {
    crate::ui::outln!(
        "{:<32} {:>6} {:>8} {:>8} {:>10} {:>10} {:>10} {:>10} {:>8} {:>12}",
        "case",
        "cells",
        "dt_s",
        "steps",
        "us/step",
        "median",
        "solves/st",
        "resid./st",
        "factor.",
        "real-time x"
    );
    for c in cases {
        crate::ui::outln!(
            "{:<32} {:>6} {:>8.0e} {:>8} {:>10.2} {:>10.2} {:>10.2} {:>10.2} {:>8} {:>12.1}",
            c.case,
            c.cells,
            c.dt_s,
            c.steps,
            c.microseconds_per_step,
            c.median_microseconds_per_step,
            c.newton_iterations_per_step,
            c.residual_evaluations_per_step,
            c.factorizations,
            c.real_time_factor
        );
    }
}

/// What the cases say beside each other: the reduced model's speed-up, hysteresis's cost, the
/// endoscope's frame, the regulator's cost, the growth of the cost with the cells.
fn print_comparisons(cases: &[Case], kernels: &[Kernel]) {
    let named = |n: &str| cases.iter().find(|c| c.case == n);
    if let (Some(a), Some(b)) = (named(SPIRAL_FULL), named(SPIRAL_REDUCED)) {
        crate::ui::outln!(
            "reduced model (3 modes per plane, {} states) on the Fig. 13 spiral: {:.1} x faster per step than the full model",
            4 + 4 * 3,
            a.microseconds_per_step / b.microseconds_per_step
        );
    }
    if let (Some(a), Some(b), Some(c)) = (
        named(SINE_LINEAR),
        named(SINE_HYSTERESIS),
        named(SINE_COMPENSATED),
    ) {
        crate::ui::outln!(
            "hysteresis and creep (6 slip + 4 creep elements per axis) on the Fig. 9 sine: {:+.1} % per step over the linear tube, {:+.1} % with the compensation",
            100.0 * (b.microseconds_per_step / a.microseconds_per_step - 1.0),
            100.0 * (c.microseconds_per_step / a.microseconds_per_step - 1.0)
        );
    }
    if let Some(e) = named(ENDOSCOPE_FRAME) {
        crate::ui::outln!(
            "endoscope-class scanner: one frame of {:.1} ms ({} steps of {:.0e} s, 16 cells, tapered fiber with a lens) simulated and imaged in {:.2} s of wall time",
            1e3 * e.dt_s * e.steps as f64,
            e.steps,
            e.dt_s,
            e.wall_seconds
        );
        if let Some(g) = named(ENDOSCOPE_GAUSS4_AUTO) {
            crate::ui::outln!(
                "  with gauss4 at its auto step (bias 1e-3 on the two lowest modes): {} steps of {:.2e} s, {:.2} solves each, {:.2} s of wall time",
                g.steps, g.dt_s, g.newton_iterations_per_step, g.wall_seconds
            );
        }
    }
    let kernel = |n: &str| kernels.iter().find(|k| k.operation == n);
    if let (Some(a), Some(b), Some(ka), Some(kb)) = (
        named(CIRCLE_IDAPBC),
        named(CIRCLE_REGULATOR),
        kernel(CONTROL_IDAPBC),
        kernel(CONTROL_REGULATOR),
    ) {
        // the whole runs differ also by their motion (20 um against IDA-PBC's 0.1 um):
        // the controller's own share is the kernels' difference per step
        crate::ui::outln!(
            "output regulator on the 50 Hz circle: {:+.1} % per step over IDA-PBC's run ({:.2} against {:.2} Newton solves per step); the regulator's own cost {:+.3} us per control sample, {:+.2} % of IDA-PBC's step",
            100.0 * (b.microseconds_per_step / a.microseconds_per_step - 1.0),
            b.newton_iterations_per_step,
            a.newton_iterations_per_step,
            kb.microseconds - ka.microseconds,
            100.0 * (kb.microseconds - ka.microseconds) / a.microseconds_per_step
        );
    }
    let scaling: Vec<&Case> = cases
        .iter()
        .filter(|c| c.case.starts_with("fiber scaling"))
        .collect();
    let exponent = |a: &Case, b: &Case| {
        (b.microseconds_per_step / a.microseconds_per_step).ln()
            / ((b.cells as f64) / (a.cells as f64)).ln()
    };
    if let (Some(a), Some(b)) = (scaling.first(), scaling.last()) {
        crate::ui::outln!(
            "cost growth exponent in n over {}..{} cells: {:.2} (1 = linear)",
            a.cells,
            b.cells,
            exponent(a, b)
        );
        if let Some(mid) = scaling.iter().find(|c| c.cells == 160) {
            crate::ui::outln!(
                "  over {}..160: {:.2}, over 160..{}: {:.2} (the factors outgrow the caches)",
                a.cells,
                exponent(a, mid),
                b.cells,
                exponent(mid, b)
            );
        }
    }
}

/// The kernels' table.
fn print_kernels(kernels: &[Kernel]) {
    crate::ui::outln!("\n{:<40} {:>12}", "kernel (fastest of 20 batches)", "us");
    for k in kernels {
        crate::ui::outln!("{:<40} {:>12.3}", k.operation, k.microseconds);
    }
}

/// The work-precision table and each method's cheapest 99 % fit.
fn print_precision(precision: &[WorkPoint]) {
    crate::ui::outln!(
        "\nwork against precision: the undamped fiber released from 10 um, 0.1 s, against the Euler-Bernoulli modal solution and against the converged rod (mixed elements, gauss4, the finest grid and step: shear and rotary inertia included)"
    );
    crate::ui::outln!(
        "{:>9} {:>9} {:>6} {:>7} {:>9} {:>10} {:>10} {:>12} {:>14}",
        "scheme",
        "method",
        "cells",
        "states",
        "dt_s",
        "fit_EB_%",
        "fit_rod_%",
        "f1_error_%",
        "wall_s/sim_s"
    );
    for p in precision {
        crate::ui::outln!(
            "{:>9} {:>9} {:>6} {:>7} {:>9.1e} {:>10.4} {:>10.4} {:>+12.4} {:>14.4}",
            p.scheme,
            p.method,
            p.cells,
            p.states,
            p.dt_s,
            p.fit_percent,
            p.fit_rod_percent,
            p.f1_error_percent,
            p.wall_per_simulated_second
        );
    }
    // the cheapest point of each scheme and method at a 99 % and a 99.9 % fit
    for fit in [99.0, 99.9] {
        for scheme in ["staggered", "mixed_p2"] {
            for method in ["midpoint", "gauss4"] {
                if let Some(best) = precision
                    .iter()
                    .filter(|p| {
                        p.scheme == scheme && p.method == method && p.fit_rod_percent >= fit
                    })
                    .min_by(|a, b| {
                        a.wall_per_simulated_second
                            .total_cmp(&b.wall_per_simulated_second)
                    })
                {
                    crate::ui::outln!(
                        "cheapest {fit} % fit to the converged rod, {scheme} {method}: n = {} ({} states), dt = {:.1e} s, {:.3} s of wall per simulated second",
                        best.cells, best.states, best.dt_s, best.wall_per_simulated_second
                    );
                }
            }
        }
    }
}

/// The sweep benchmark's line.
fn print_sweeps(sweeps: &SweepBench) {
    crate::ui::outln!(
        "\nsweep of {} short runs ({} steps each): {:.3} s on 1 thread, {:.3} s on 2 ({:.2} x); per-point overhead beyond the time loop {:.2} ms ({:.2} ms outside the point's own evaluation)",
        sweeps.points,
        sweeps.steps_per_point,
        sweeps.wall_1_thread_s,
        sweeps.wall_2_threads_s,
        sweeps.speedup_2_threads,
        1e3 * sweeps.overhead_per_point_s,
        1e3 * sweeps.bookkeeping_per_point_s
    );
}

/// What the sweep benchmark measured.
#[derive(serde::Serialize)]
struct SweepBench {
    points: usize,
    steps_per_point: usize,
    wall_1_thread_s: f64,
    wall_2_threads_s: f64,
    speedup_2_threads: f64,
    /// Wall time per point beyond the run's time loop and preload, on one thread: building the
    /// point's scenario, setting up the simulation, the summary, the record store, scheduling.
    overhead_per_point_s: f64,
    /// Of that, the part outside the point's own evaluation (store, progress, scheduling).
    bookkeeping_per_point_s: f64,
}

/// `points` short fiber runs as a sweep through the command's own code path, on 1 and on 2
/// threads.
fn sweep_scaling(points: usize) -> Result<SweepBench> {
    let dir = std::env::temp_dir().join(format!("phrod-bench-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    let steps = 2000;
    std::fs::write(
        dir.join("base.toml"),
        format!("{FIBER}\n[discretization]\ncells = 10\n[time]\nduration_s = 0.2\ndt_s = 1e-4\n"),
    )?;
    std::fs::write(
        dir.join("spec.toml"),
        format!(
            "[sweep]\nbase = \"base.toml\"\nmetrics = [\"wall_seconds\", \"preload_wall_seconds\"]\n[[axis]]\nkey = \"rod.length_m\"\nlinspace = {{ from = 0.028, to = 0.032, count = {points} }}\n"
        ),
    )?;
    let was_quiet = crate::ui::quiet();
    crate::ui::set_quiet(true);
    let timed = |threads: usize| -> Result<(f64, Vec<phrod::sweep::Record>)> {
        let out = dir.join(format!("t{threads}"));
        let start = Instant::now();
        crate::commands::sweep::run(
            &dir.join("spec.toml"),
            &crate::commands::sweep::Options {
                out: out.clone(),
                threads: Some(threads),
                shard: None,
                save_points: false,
                plots: false,
            },
        )?;
        let wall = start.elapsed().as_secs_f64();
        Ok((
            wall,
            phrod::sweep::results::read_store(&out.join("points.jsonl"))?,
        ))
    };
    let one = timed(1);
    let two = timed(2);
    crate::ui::set_quiet(was_quiet);
    let _ = std::fs::remove_dir_all(&dir);
    let ((t1, records), (t2, _)) = (one?, two?);
    let n = records.len().max(1) as f64;
    let loop_s: f64 = records
        .iter()
        .map(|r| r.metrics.iter().filter_map(|m| m.as_f64()).sum::<f64>())
        .sum();
    let evaluated: f64 = records.iter().map(|r| r.wall_s).sum();
    Ok(SweepBench {
        points,
        steps_per_point: steps,
        wall_1_thread_s: t1,
        wall_2_threads_s: t2,
        speedup_2_threads: t1 / t2,
        overhead_per_point_s: (t1 - loop_s) / n,
        bookkeeping_per_point_s: (t1 - evaluated) / n,
    })
}

/// One point of the work-precision table.
#[derive(serde::Serialize)]
struct WorkPoint {
    /// `staggered` (order 2) or `mixed_p2` (order 4).
    scheme: &'static str,
    /// `midpoint` or `gauss4`.
    method: &'static str,
    cells: usize,
    /// States of the rod.
    states: usize,
    dt_s: f64,
    /// Fit of the tip's x displacement to the Euler-Bernoulli release over 0.1 s, percent.
    fit_percent: f64,
    /// Fit to the converged rod's release (shear and rotary inertia included), percent.
    fit_rod_percent: f64,
    /// The first bending frequency the run has (discrete model, the method's warp) against
    /// Euler-Bernoulli's, percent.
    f1_error_percent: f64,
    /// Wall seconds of the time loop per simulated second.
    wall_per_simulated_second: f64,
}

/// The undamped fiber released from a 10 um tip deflection over 0.1 s on `cells` cells of
/// `scheme` with `method` and step `dt`.
fn release_scenario(
    scheme: phrod::rod::Scheme,
    cells: usize,
    method: phrod::integrate::Method,
    dt: f64,
) -> Result<Scenario> {
    let base = concat!(
        "[rod]\npreset = \"paper_fiber\"\n[initial]\ntip_displacement_m = [10e-6, 0.0, 0.0]\n",
        "[output]\nrecord_every = 1\nshape_snapshots = 0\n"
    );
    let s = scenario("work-precision", base, cells, dt, 0.1)?;
    let method = match method {
        phrod::integrate::Method::Midpoint => "midpoint",
        phrod::integrate::Method::Gauss4 => "gauss4",
    };
    with(
        &s,
        &[
            ("discretization.order", (scheme.order() as i64).into()),
            ("solver.method", method.into()),
        ],
    )
}

/// The run of [`release_scenario`]: the scenario, the run's summary, the sample times and the
/// tip's x displacement.
fn release(
    scheme: phrod::rod::Scheme,
    cells: usize,
    method: phrod::integrate::Method,
    dt: f64,
) -> Result<(Scenario, phrod::run::RunSummary, Vec<f64>, Vec<f64>)> {
    let s = release_scenario(scheme, cells, method, dt)?;
    let mut rec = Recorder::default();
    let summary = phrod::run::run(&s, &mut rec, &RunOptions::UNCHECKED)?;
    let times = rec.samples.iter().map(|p| p.time).collect();
    let y = rec.samples.iter().map(|p| p.tip[0]).collect();
    Ok((s, summary, times, y))
}

/// The work-precision table: the release of [`release`] at n cells of each scheme and step
/// dt, against the Euler-Bernoulli modal solution (10 modes) and against the converged rod
/// (mixed elements at the most elements and the smallest step, gauss4), whose shear and
/// rotary inertia Euler-Bernoulli leaves out.
fn work_precision(quick: bool) -> Result<Vec<WorkPoint>> {
    use phrod::integrate::Method;
    use phrod::rod::Scheme;
    let grids: &[(Scheme, &[usize])] = if quick {
        &[(Scheme::Staggered, &[10, 40]), (Scheme::MixedP2, &[5, 10])]
    } else {
        &[
            (Scheme::Staggered, &[10, 20, 40, 80]),
            (Scheme::MixedP2, &[3, 5, 10, 20]),
        ]
    };
    let steps: &[f64] = if quick {
        &[1e-4, 2.5e-5]
    } else {
        &[4e-4, 2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5]
    };
    let finest = steps[steps.len() - 1];
    let most = grids[1].1[grids[1].1.len() - 1];
    let (_, _, _, converged) = release(Scheme::MixedP2, 2 * most, Method::Gauss4, finest)?;
    let mut out = Vec::new();
    for (&n, scheme) in grids
        .iter()
        .flat_map(|(scheme, cells)| cells.iter().map(move |n| (n, *scheme)))
    {
        // the discrete model's first frequency does not depend on the step
        let s = release_scenario(scheme, n, Method::Midpoint, steps[0])?;
        let f1 = phrod::analysis::modes(&s, false)?
            .first()
            .map_or(f64::NAN, |m| m.frequency_hz);
        for (method, &dt) in [Method::Midpoint, Method::Gauss4]
            .into_iter()
            .flat_map(|m| steps.iter().map(move |dt| (m, dt)))
        {
            let (s, summary, times, y) = release(scheme, n, method, dt)?;
            let rod = &s.rod();
            // the Euler-Bernoulli tip force that holds 10 um: P = 3 EI delta / L^3
            let ei = rod.youngs_modulus * rod.second_moments[0].min(rod.second_moments[1]);
            let force = 3.0 * ei * 10e-6 / rod.length.powi(3);
            let reference = phrod::rod::reference::cantilever_release_tip(rod, force, 10, &times);
            // the converged run at the same times (every step is a whole multiple of the finest)
            let stride = (dt / finest).round() as usize;
            let rod_reference: Vec<f64> = converged.iter().step_by(stride).copied().collect();
            let warped = phrod::integrate::discrete_hz(method, f1, dt);
            let f1_eb = rod.first_bending_frequency_hz();
            out.push(WorkPoint {
                scheme: s.scheme().name(),
                method: method.name(),
                cells: n,
                states: 12 * s.nodes(),
                dt_s: dt,
                fit_percent: phrod::rod::reference::fit_percent(&y, &reference),
                fit_rod_percent: phrod::rod::reference::fit_percent(
                    &y,
                    &rod_reference[..y.len().min(rod_reference.len())],
                ),
                f1_error_percent: 100.0 * (warped / f1_eb - 1.0),
                wall_per_simulated_second: summary.wall_seconds / summary.simulated_seconds,
            });
        }
    }
    Ok(out)
}

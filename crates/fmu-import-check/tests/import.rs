//! phrod's FMI 2.0 Co-Simulation FMU in an importer phrod did not write: fmu-runner (crates.io,
//! its own FMI bindings and loader). The FMU exported by the `phrod` executable that the
//! README's `cargo test --release --workspace` builds (or `PHROD_CLI`) is unpacked, loaded,
//! instantiated and stepped by fmu-runner at the scenario's step, and every step's tip equals
//! `phrod run`'s trajectory.csv to 1e-12; its FMU state restores bit for bit, and a step that
//! is not a multiple of dt is refused with the error status.

use fmu_runner::{fmi2Type, Fmu, FmuInstance};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const SINE: &str = r#"
name = "sine"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 8
[time]
duration_s = 0.003
dt_s = 1e-5
[piezo]
preset = "paper"
[voltage]
x = { kind = "sine", amplitude = 50.0, frequency_hz = 200 }
[output]
record_every = 1
shape_snapshots = 0
"#;

fn cli() -> PathBuf {
    let path = std::env::var_os("PHROD_CLI")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/release/phrod")
        });
    assert!(
        path.is_file(),
        "{} is missing: run `cargo build --release --workspace` first (or set PHROD_CLI)",
        path.display()
    );
    path
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("phrod-fmu-import-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `phrod fmu --open-loop --fmi 2` of SINE into `dir`, and `phrod run` of it: the FMU and the
/// run's (time, tip x, tip y) rows.
fn export_and_run(dir: &Path) -> (PathBuf, Vec<[f64; 3]>) {
    let scenario = dir.join("sine.toml");
    std::fs::write(&scenario, SINE).unwrap();
    let out = Command::new(cli())
        .args(["fmu", "--open-loop", "--fmi", "2", "--out"])
        .arg(dir.join("fmu"))
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(cli())
        .args(["run", "--no-plots", "--quiet", "--out"])
        .arg(dir.join("run"))
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(dir.join("run/trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name} in {header:?}"))
    };
    let (t, x, y) = (col("time_s"), col("tip_x_m"), col("tip_y_m"));
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|s| s.parse().unwrap_or(f64::NAN))
                .collect();
            [v[t], v[x], v[y]]
        })
        .collect();
    (dir.join("fmu/sine-fmi2.fmu"), rows)
}

/// A started instance of `fmu` (setup, initialization entered and left).
fn started(lib: &fmu_runner::FmuLibrary) -> FmuInstance<&fmu_runner::FmuLibrary> {
    let fmu = FmuInstance::instantiate(lib, false).expect("instantiate");
    fmu.setup_experiment(0.0, None, None).expect("setup");
    fmu.enter_initialization_mode()
        .expect("enter initialization");
    fmu.exit_initialization_mode().expect("exit initialization");
    fmu
}

#[test]
fn fmu_runner_steps_the_fmu_to_phrod_runs_numbers() {
    let dir = scratch("parity");
    let (path, run) = export_and_run(&dir);
    let lib = Fmu::unpack(&path)
        .unwrap()
        .load(fmi2Type::fmi2CoSimulation)
        .unwrap();
    let vars = lib.variables();
    let var = |name: &str| vars.get(name).unwrap_or_else(|| panic!("variable {name}"));
    let (vx, tip_x, tip_y) = (var("voltage_x"), var("tip_x"), var("tip_y"));
    let fmu = started(&lib);
    let dt = 1e-5;
    let mut checked = 0;
    for (k, row) in run.iter().enumerate().skip(1) {
        // the scenario's schedule holds the sine at the step's midpoint: the input does the same
        let t0 = (k - 1) as f64 * dt;
        let v = 50.0 * (2.0 * std::f64::consts::PI * 200.0 * (t0 + 0.5 * dt)).sin();
        fmu.set_reals(&HashMap::from([(vx, v)])).unwrap();
        fmu.do_step(t0, dt, true).unwrap();
        let got = fmu.get_reals(&[tip_x, tip_y]).unwrap();
        for (var, want) in [(tip_x, row[1]), (tip_y, row[2])] {
            let got = got[var];
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1e-9),
                "step {k}: {} = {got:e}, phrod run {want:e}",
                var.name
            );
        }
        checked += 1;
    }
    assert_eq!(checked, run.len() - 1);
    assert!(
        run.iter().map(|r| r[1].abs()).fold(0.0, f64::max) > 1e-6,
        "the sine moves the tip"
    );
}

#[test]
fn fmu_runner_restores_the_state_and_sees_a_refused_step() {
    let dir = scratch("state");
    let (path, _) = export_and_run(&dir);
    let lib = Fmu::unpack(&path)
        .unwrap()
        .load(fmi2Type::fmi2CoSimulation)
        .unwrap();
    let vars = lib.variables();
    let (vx, tip_x) = (&vars["voltage_x"], &vars["tip_x"]);
    let fmu = started(&lib);
    let dt = 1e-5;
    let steps = |from: usize, count: usize| -> Vec<f64> {
        (from..from + count)
            .map(|k| {
                fmu.set_reals(&HashMap::from([(vx, 40.0 * (k as f64 * 0.01).sin())]))
                    .unwrap();
                fmu.do_step(k as f64 * dt, dt, false).unwrap();
                fmu.get_reals(&[tip_x]).unwrap()[tip_x]
            })
            .collect()
    };
    steps(0, 50);
    let capability = fmu
        .get_set_state_capability()
        .expect("canGetAndSetFMUstate");
    let saved = capability.get_state().unwrap();
    let first = steps(50, 100);
    capability.set_state(saved).unwrap();
    let again = steps(50, 100);
    assert_eq!(first, again, "restored bit for bit");
    // 1.5 dt is not a whole number of internal steps
    assert!(fmu.do_step(150.0 * dt, 1.5 * dt, false).is_err());
}

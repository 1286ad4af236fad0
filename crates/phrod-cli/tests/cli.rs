//! The command line as a user meets it: outputs of `run`, JSON of `modes` and `statics`, and
//! one readable error line (non-zero exit, no panic) for every kind of bad input.

use crate::fixtures::{edit, without};
use std::path::PathBuf;
use std::process::Command;

fn phrod() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phrod"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("phrod-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn example(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(rel)
}

const SMALL: &str = r#"
[rod]
preset = "paper_fiber"
length_m = 0.030
density_kg_m3 = 1930
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 8
[time]
duration_s = 0.01
dt_s = 1e-4
[initial]
tip_displacement_m = [10e-6, 0.0, 0.0]
"#;

#[test]
fn run_writes_csv_json_and_plots() {
    let dir = tmp("run");
    let scenario = dir.join("small.toml");
    std::fs::write(&scenario, SMALL).unwrap();
    let out = dir.join("out");
    let o = phrod()
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "trajectory.csv",
        "shapes.csv",
        "summary.json",
        "tip_displacement.png",
        "tip_displacement.svg",
        "energy.png",
        "energy.svg",
    ] {
        assert!(out.join(f).exists(), "missing {f}");
    }
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header = traj.lines().next().unwrap();
    assert!(
        header.starts_with("time_s,tip_x_m,tip_y_m,tip_z_m"),
        "{header}"
    );
    assert!(
        header.contains("energy_stored_j")
            && header.contains("energy_dissipated_j")
            && header.contains("energy_supplied_j")
    );
    assert_eq!(
        traj.lines().count(),
        1 + 101,
        "header plus t = 0 and 100 steps"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], 100);
    assert_eq!(summary["status"], "completed");
    for key in ["simulated_seconds", "wall_seconds", "newton_iterations"] {
        assert!(summary[key].is_number(), "{key}");
    }
    for key in [
        "initial",
        "final",
        "dissipated",
        "supplied",
        "balance_max_abs_error",
        "balance_max_rel_error",
    ] {
        assert!(summary["energy"][key].is_number(), "energy.{key}");
    }
    assert!(summary["energy"]["balance_max_rel_error"].as_f64().unwrap() < 1e-10);
    let d = summary["tip"]["max_displacement_m"].as_f64().unwrap();
    assert!((d - 10e-6).abs() < 1e-8, "max displacement {d}");
    assert_eq!(
        summary["tip"]["final_position_m"].as_array().unwrap().len(),
        3
    );
}

#[test]
fn modes_and_statics_print_json() {
    let o = phrod()
        .args(["modes", "--json"])
        .arg(example("paper/fig03_steel_release.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f1 = v["frequencies_hz"][0].as_f64().unwrap();
    let eb = v["euler_bernoulli_first_hz"].as_f64().unwrap();
    assert!(
        (f1 - eb).abs() < 1e-3 * eb,
        "f1 {f1} vs Euler-Bernoulli {eb}"
    );
    assert_eq!(
        v["damping_ratios"].as_array().unwrap().len(),
        v["frequencies_hz"].as_array().unwrap().len()
    );
    assert!(
        v.get("on_the_tube_hz").is_none(),
        "a clamped rod has no tube"
    );
    // on a tube, the coupled frequencies the text prints ("on the tube"), below the clamped
    // fiber's first (the tube's compliance softens it)
    let o = phrod()
        .args(["modes", "--json", "--count", "4"])
        .arg(example("paper/fig08_piezo_step_200V.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let tube = v["on_the_tube_hz"].as_array().unwrap();
    assert_eq!(tube.len(), 4);
    let (coupled, clamped) = (
        tube[0].as_f64().unwrap(),
        v["frequencies_hz"][0].as_f64().unwrap(),
    );
    assert!(
        coupled < clamped && coupled > 0.99 * clamped,
        "{coupled} {clamped}"
    );

    let o = phrod()
        .args(["statics", "--json"])
        .arg(example("paper/fig03_steel_release.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let x = v["tip_position_m"][0].as_f64().unwrap();
    // linear estimate P L^3 / 3 EI = 31.6 mm; the large-deflection answer is a little less
    assert!(x > 0.029 && x < 0.0316, "tip x {x}");
    assert_eq!(v["tip_rotation"].as_array().unwrap().len(), 3);
}

fn expect_one_line_error(args: &[&str], scenario_text: Option<&str>, needle: &str) {
    let dir = tmp(&format!("bad-{}", needle.replace(['.', ' ', '/'], "_")));
    let mut cmd = phrod();
    cmd.args(args);
    if let Some(text) = scenario_text {
        let p = dir.join("bad.toml");
        std::fs::write(&p, text).unwrap();
        cmd.arg(&p).arg("--out").arg(dir.join("out"));
    }
    let o = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected failure for {needle}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "{needle} not in: {err}");
}

#[test]
fn bad_input_is_one_readable_line() {
    // (the key of the small scenario, its bad value, what the error must name)
    for (key, value, needle) in [
        ("rod.length_m", "-0.03", "length_m"),
        ("rod.length_m", "0.0", "length_m"),
        ("rod.density_kg_m3", "nan", "density_kg_m3"),
        ("discretization.cells", "0", "cells"),
        ("time.dt_s", "-1e-4", "time.dt_s"),
        ("time.dt_s", "0", "time.dt_s"),
        ("time.step_s", "1", "step_s"),
    ] {
        let text = edit(SMALL, &[(key, value)]);
        expect_one_line_error(&["run"], Some(&text), needle);
    }
    expect_one_line_error(&["run"], Some("[rod\nlength_m = 1"), "invalid scenario");
    expect_one_line_error(
        &["run", "/nonexistent/scenario.toml"],
        None,
        "cannot read scenario file",
    );
}

/// A step that cannot be solved (Newton capped at one iteration on a large deflection with a
/// large step) fails with the time and residual, and what was computed before stays on disk.
#[test]
fn unsolvable_step_keeps_earlier_results() {
    let dir = tmp("unsolvable");
    let text = edit(
        SMALL,
        &[
            ("initial.tip_displacement_m", "[5e-3, 0.0, 0.0]"),
            ("solver.max_iterations", "1"),
        ],
    );
    let p = dir.join("bad.toml");
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let o = phrod()
        .arg("run")
        .arg(&p)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("did not converge") && err.contains("t = "),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["status"]["failed"].is_string(), "{summary}");
    let rows = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(rows.lines().count() >= 2, "the t = 0 sample is kept");
    assert!(!rows.contains("NaN"));
}

const DRIVEN: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 8
[time]
duration_s = 0.005
dt_s = 1e-5
[piezo]
preset = "paper"
amplifier_gain = 20.0
[voltage]
x = { kind = "table", file = "volts.csv", column = "volts" }
y = { kind = "sum", terms = [{ kind = "constant", value = 1.0 }, { kind = "sine", amplitude = 0.5, frequency_hz = 100.0 }] }
"#;

#[test]
fn driven_run_books_the_electrical_supply_and_bode_writes_its_files() {
    let dir = tmp("driven");
    std::fs::write(
        dir.join("volts.csv"),
        "time_s,volts\n0,0\n0.001,5\n0.01,5\n",
    )
    .unwrap();
    let scenario = dir.join("driven.toml");
    std::fs::write(&scenario, DRIVEN).unwrap();
    let out = dir.join("out");
    let o = phrod()
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header: Vec<&str> = traj.lines().next().unwrap().split(',').collect();
    for col in ["piezo_x_m", "piezo_vx_m_s", "voltage_x_v", "voltage_y_v"] {
        assert!(header.contains(&col), "{col} missing");
    }
    let last: Vec<f64> = traj
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let vx = last[header.iter().position(|h| *h == "voltage_x_v").unwrap()];
    assert_eq!(vx, 100.0, "20 x 5 V from the table");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let ports = summary["energy"]["supplied_by_port"].as_array().unwrap();
    assert_eq!(ports[0][0], "voltage");
    assert!(ports[0][1].as_f64().unwrap() > 0.0);
    assert!(out.join("tip_vs_voltage.png").exists());

    let bode = dir.join("bode");
    let o = phrod()
        .arg("bode")
        .arg(&scenario)
        .arg("--out")
        .arg(&bode)
        .args(["--points", "20"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(bode.join("bode.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 20);
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    // 1 Hz: static gain of tube and tip, 20 x 0.137 um/V
    let tip: f64 = first[2].parse().unwrap();
    assert!(
        (tip - 20.0 * 0.137e-6).abs() < 0.01 * 20.0 * 0.137e-6,
        "tip gain {tip}"
    );
    for f in ["bode.json", "bode_magnitude.png", "bode_phase.svg"] {
        assert!(bode.join(f).exists(), "missing {f}");
    }
}

#[test]
fn bad_drive_input_is_one_readable_line() {
    let run = ["run"];
    let with_table = |csv: &str, text: &str, needle: &str| {
        let dir = tmp(&format!(
            "drive-{}",
            needle.replace(['.', ' ', '/', '`'], "_")
        ));
        std::fs::write(dir.join("volts.csv"), csv).unwrap();
        let p = dir.join("s.toml");
        std::fs::write(&p, text).unwrap();
        let o = phrod()
            .arg("run")
            .arg(&p)
            .arg("--out")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.trim().lines().count() == 1 && err.contains(needle),
            "{needle}: {err}"
        );
    };
    with_table("time_s,volts\n0,0\n0,1\n", DRIVEN, "line 3");
    with_table("time_s,volts\n0,0\n1,nan\n", DRIVEN, "not finite");
    with_table("time_s,amps\n0,0\n", DRIVEN, "missing column `volts`");
    expect_one_line_error(
        &run,
        Some(&edit(DRIVEN, &[("piezo.mass_kg", "-1.0")])),
        "mass_kg",
    );
    let no_piezo = SMALL.to_string() + "\n[voltage]\nx = { kind = \"constant\", value = 1.0 }\n";
    expect_one_line_error(&run, Some(&no_piezo), "[piezo]");
    let bad_kind = edit(
        &without(DRIVEN, &["voltage.x"]),
        &[("voltage.x", "{ kind = \"square\" }")],
    );
    expect_one_line_error(&run, Some(&bad_kind), "square");
}

#[test]
fn identify_example_recovers_the_synthetic_tube_and_writes_its_report() {
    let out = tmp("identify");
    let o = phrod()
        .arg("identify")
        .arg(example("identify/piezo_step.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let params = report["report"]["parameters"].as_array().unwrap();
    for (p, truth) in params.iter().zip([2.5e4, 0.35, 3.5e-3]) {
        let v = p["value"].as_f64().unwrap();
        assert!((v - truth).abs() < 0.05 * truth, "{}: {v}", p["name"]);
    }
    let fragment = std::fs::read_to_string(out.join("identified.toml")).unwrap();
    assert!(fragment.contains("[piezo]") && fragment.contains("stiffness_n_per_m"));
    assert!(out.join("step_200V_piezo_x.png").exists());
}

#[test]
fn bad_identification_input_is_one_readable_line() {
    let dir = tmp("identify-bad");
    let scenario = example("identify/model_piezo_step.toml");
    let write = |csv: &str, param: &str, fit: &str| {
        std::fs::write(dir.join("d.csv"), csv).unwrap();
        let cfg = format!(
            "[[experiment]]\nname = \"e\"\nscenario = \"{}\"\ndata = \"d.csv\"\n[[parameter]]\nname = \"{param}\"\ninitial = 1.0\nlower = 0.1\nupper = 10.0\n{fit}",
            scenario.display()
        );
        std::fs::write(dir.join("c.toml"), cfg).unwrap();
        let o = phrod()
            .arg("identify")
            .arg(dir.join("c.toml"))
            .arg("--out")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!o.status.success());
        err.lines()
            .filter(|l| !l.starts_with("[identify]"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let good_rows: String = (0..=2000)
        .map(|i| format!("{},{}\n", i as f64 * 1e-5, 0.0))
        .collect();
    for (csv, param, fit, needle) in [
        (
            "time_s,piezo_x_um\n0,1\n1e-5,nan\n".to_string(),
            "piezo_damping_n_s_per_m",
            "",
            "line 3",
        ),
        (
            "time_s,piezo_x_um\n0,1\n0,2\n".to_string(),
            "piezo_damping_n_s_per_m",
            "",
            "does not increase",
        ),
        (
            "time_s,piezo_q_um\n0,1\n1,2\n".to_string(),
            "piezo_damping_n_s_per_m",
            "",
            "unknown column `piezo_q`",
        ),
        (
            "time_s,piezo_x_in\n0,1\n1,2\n".to_string(),
            "piezo_damping_n_s_per_m",
            "",
            "unknown unit `in`",
        ),
        (
            "time_s,piezo_x_um\n0,1\n0.001,2\n".to_string(),
            "piezo_damping_n_s_per_m",
            "",
            "shorter than the experiment",
        ),
        (
            format!("time_s,piezo_x_um\n{good_rows}"),
            "piezo_colour",
            "",
            "\"piezo_colour\" is not a parameter",
        ),
        (
            format!("time_s,piezo_x_um\n{good_rows}"),
            "piezo_damping_n_s_per_m",
            "[fit]\nfd_step = 0.0\n",
            "fit.fd_step must be a number in (0, 0.5], got 0",
        ),
    ] {
        let err = write(&csv, param, fit);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{needle}: {err}"
        );
    }
}

/// Ctrl-C (SIGINT) and SIGTERM stop a run at the next step: every CSV row complete, a
/// summary with status `interrupted` and the time reached, exit 130 / 143.
#[test]
fn a_signal_stops_a_run_with_complete_files() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tmp(&format!("signal-{signal}"));
        let scenario = dir.join("long.toml");
        // about 20 s of work: far longer than the test waits
        std::fs::write(
            &scenario,
            edit(
                SMALL,
                &[
                    ("time.duration_s", "20.0"),
                    ("discretization.cells", "40"),
                    ("time.dt_s", "1e-5"),
                ],
            ),
        )
        .unwrap();
        let out = dir.join("out");
        let child = phrod()
            .args(["run", "--no-plots", "--out"])
            .arg(&out)
            .arg(&scenario)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // wait until the run is stepping (rows are written), then signal it
        let csv = out.join("trajectory.csv");
        let start = std::time::Instant::now();
        while std::fs::metadata(&csv).map_or(0, |m| m.len()) < 100_000 {
            assert!(start.elapsed().as_secs() < 60, "the run did not start");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let kill = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(kill.success());
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{stderr}");
        assert!(stderr.contains("interrupted"), "{stderr}");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["status"], "interrupted");
        let reached = summary["simulated_seconds"].as_f64().unwrap();
        assert!(reached > 0.0 && reached < 20.0, "{reached}");
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(text.ends_with('\n'));
        let mut lines = text.lines();
        let columns = lines.next().unwrap().split(',').count();
        let mut last = 0.0;
        for line in lines {
            assert_eq!(line.split(',').count(), columns, "cut row: {line}");
            last = line.split(',').next().unwrap().parse::<f64>().unwrap();
        }
        assert!((last - reached).abs() < 1e-12, "{last} vs {reached}");
    }
}

/// A second run into the folder of a first removes the first run's files (its plots, which
/// the second run does not make, included), and leaves files of the user's alone.
#[test]
fn a_run_into_an_old_folder_does_not_mix_two_runs() {
    let dir = tmp("reuse");
    let out = dir.join("out");
    let run = |scenario: &std::path::Path| {
        let o = phrod()
            .args(["run", "--quiet", "--out"])
            .arg(&out)
            .arg(scenario)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let controlled = dir.join("controlled.toml");
    std::fs::write(
        &controlled,
        edit(
            &std::fs::read_to_string(example("paper/fig12_setpoint_2d.toml")).unwrap(),
            &[("time.duration_s", "0.01")],
        ),
    )
    .unwrap();
    run(&controlled);
    assert!(out.join("tracking.png").exists());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let plain = dir.join("plain.toml");
    std::fs::write(&plain, SMALL).unwrap();
    run(&plain);
    assert!(!out.join("tracking.png").exists());
    assert!(!out.join("path_xy.svg").exists());
    assert!(out.join("tip_displacement.png").exists());
    assert!(out.join("notes.txt").exists());
}
/// `phrod reproduce` with `set`: every claim keeps the verdict it has on the staggered grid
/// (the six the report shows as disagreeing with the paper, each explained there).
fn reproduce_verdicts(label: &str, set: &[&str]) {
    let out = tmp(label);
    let mut cmd = phrod();
    cmd.args(["reproduce", "--out"]).arg(&out);
    for s in set {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("report.html").exists());
    one_line_per_run(&o);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let disagree = [
        ("fig05", "identified model fits the measured release"),
        ("fig12", "the desired position is reached in about 1 s"),
        ("fig13", "the tip follows the spiral in a satisfactory way"),
        ("fig14", "important overshoot at K~ = 5000"),
        ("fig15", "PD is slower than IDA-PBC"),
        ("fig17", "the tracking error stays within"),
    ];
    let mut claims = 0;
    for figure in report.as_array().unwrap() {
        let id = figure["id"].as_str().unwrap();
        for c in figure["claims"].as_array().unwrap() {
            claims += 1;
            let text = c["claim"].as_str().unwrap();
            let expected = !disagree
                .iter()
                .any(|(f, prefix)| *f == id && text.starts_with(prefix));
            assert_eq!(
                c["agree"].as_bool().unwrap(),
                expected,
                "{label}: {id}: {text}: {}",
                c["ours"]
            );
        }
    }
    assert!(claims >= 26, "{claims} claims");
    if set.is_empty() {
        same_table_as_the_docs(&std::fs::read_to_string(out.join("results.md")).unwrap());
        identify_doc_says(
            &out.join("identify/piezo_step"),
            &[(0, "{:.5e}"), (1, "{:.4}"), (2, "{:.4e}")],
        );
        identify_doc_says(&out.join("identify/fiber_damping"), &[(4, "{:.4e}")]);
        crate::browser::printed_as_a_reader_would(&out);
    }
}

/// Off a terminal `reproduce` says one line per run on stderr (`[reproduce] name: ...`), and a
/// warning of an inner run names the run; no inner progress or tables (an identification's
/// `[identify] ...` lines, its table of parameters). Stdout holds only the report's summary.
fn one_line_per_run(o: &std::process::Output) {
    let err = String::from_utf8_lossy(&o.stderr);
    let runs = err
        .lines()
        .filter(|l| l.starts_with("[reproduce] "))
        .count();
    assert!(runs >= 30, "{runs} run lines:\n{err}");
    for line in err.lines() {
        let named_warning = line
            .strip_prefix("warning: ")
            .and_then(|w| w.split_once(": "))
            .is_some_and(|(name, _)| !name.contains(' '));
        assert!(
            line.starts_with("[reproduce] ") || named_warning,
            "a line that is not a run's: {line:?}"
        );
    }
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.lines().count() <= 5, "reproduce's stdout:\n{stdout}");
}

/// docs/identify.md states what the identification report in `dir` gives: its simulation
/// count and the values of the `parameters` (index, format: `{:.4e}` or `{:.5e}` or `{:.4}`).
fn identify_doc_says(dir: &std::path::Path, parameters: &[(usize, &str)]) {
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/identify.md"),
    )
    .unwrap();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let r = &report["report"];
    let mut want = vec![format!("{} simulations", r["simulations"])];
    for (i, form) in parameters {
        let v = r["parameters"][*i]["value"].as_f64().unwrap();
        want.push(match *form {
            "{:.5e}" => format!("{v:.5e}"),
            "{:.4}" => format!("{v:.4}"),
            _ => format!("{v:.4e}"),
        });
    }
    for w in want {
        assert!(
            doc.contains(&w),
            "docs/identify.md does not say {w:?} ({})",
            dir.display()
        );
    }
}

/// The hysteresis and creep example of docs/identify.md gives the numbers the doc states.
#[test]
fn the_identification_examples_give_what_the_docs_say() {
    let out = tmp("identify-hysteresis");
    let o = phrod()
        .args(["identify", "-q", "--out"])
        .arg(&out)
        .arg(example("identify/hysteresis_creep.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    identify_doc_says(&out, &[(1, "{:.4e}"), (2, "{:.4e}")]);
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/identify.md"),
    )
    .unwrap();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let p = &report["report"]["parameters"];
    let total = format!("{:.0} N/m", p[0]["value"].as_f64().unwrap());
    let shortest = format!("{:.5} s", p[3]["value"].as_f64().unwrap());
    for w in [total, shortest] {
        assert!(doc.contains(&w), "docs/identify.md does not say {w:?}");
    }
}

/// docs/results.md carries the table `phrod reproduce` writes to results.md, row for row:
/// equal once the wall times ("in 28.1 s") are taken out.
fn same_table_as_the_docs(generated: &str) {
    let docs = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results.md"),
    )
    .unwrap();
    let rows = |text: &str| -> Vec<String> {
        text.lines()
            .filter(|l| l.starts_with("| "))
            .map(|l| {
                // wall times: "in 28.1 s", "in 0.25 s of wall time"
                let mut out = String::new();
                let mut rest = l;
                while let Some(at) = rest.find(" in ") {
                    out.push_str(&rest[..at + 4]);
                    rest = &rest[at + 4..];
                    let number = rest
                        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                        .unwrap_or(rest.len());
                    if number > 0 && rest[number..].starts_with(" s") {
                        out.push('_');
                        rest = &rest[number..];
                    }
                }
                out.push_str(rest);
                out
            })
            .collect()
    };
    let (want, have) = (rows(generated), rows(&docs));
    let missing: Vec<&String> = want.iter().filter(|r| !have.contains(r)).collect();
    let stale: Vec<&String> = have.iter().filter(|r| !want.contains(r)).collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "docs/results.md differs from phrod reproduce's results.md (copy it over):\nmissing {missing:#?}\nstale {stale:#?}"
    );
}

/// `phrod reproduce` writes its report and every claim keeps its verdict: the claims where
/// the physics agrees with the paper stay agreeing, and the documented disagreements
/// (docs/results.md) stay disagreements, so a change of either shows here.
#[test]
fn reproduce_keeps_every_claims_verdict() {
    reproduce_verdicts("reproduce", &[]);
}

/// The same on the mixed elements of order 4: every figure's claims keep their verdicts.
#[test]
fn reproduce_keeps_every_claims_verdict_on_mixed_elements() {
    reproduce_verdicts("reproduce-order4", &["discretization.order=4"]);
}

/// `phrod synthesize` writes a data CSV that `phrod identify` reads: the header in the unit
/// asked for and one row per step.
#[test]
fn synthesize_writes_measured_data_in_the_unit_asked_for() {
    let dir = tmp("synthesize");
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, SMALL).unwrap();
    let csv = dir.join("d.csv");
    let o = phrod()
        .args([
            "synthesize",
            "--signals",
            "tip_x,tip_y",
            "--unit",
            "mm",
            "--noise",
            "0",
            "--out",
        ])
        .arg(&csv)
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "time_s,tip_x_mm,tip_y_mm");
    assert_eq!(lines.count(), 101); // 0.01 s at 1e-4 s, both ends
    let data = phrod::identify::read_data(&text, "d.csv").unwrap();
    // the 10 um release, in metres after the unit is read back
    assert!((data.signals[0].values[0] - 10e-6).abs() < 1e-8);
    expect_one_line_error(&["synthesize", "--unit", "inch"], Some(SMALL), "--unit");
}

/// `phrod fmu` writes an archive per FMI version with the model description, the shared
/// library in its platform folder and the scenario; what cannot be exported is one line.
#[test]
fn fmu_writes_both_versions_and_refuses_what_cannot_travel() {
    let dir = tmp("fmu-export");
    let driven = without(
        &format!(
            "name = \"scanner\"\n{SMALL}[piezo]\npreset = \"paper\"\n[voltage]\nx = {{ kind = \"sine\", amplitude = 10.0, frequency_hz = 100.0 }}\n"
        ),
        &["initial"],
    );
    std::fs::write(dir.join("d.toml"), &driven).unwrap();
    let o = phrod()
        .args([
            "fmu",
            "d.toml",
            "--open-loop",
            "--set",
            "piezo.amplifier_gain=2",
            "-o",
            "out",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (version, platform) in [("2", "linux64"), ("3", "x86_64-linux")] {
        let bytes = std::fs::read(dir.join(format!("out/scanner-fmi{version}.fmu"))).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        // a stored zip: the entries' names and the text files are readable in the archive
        assert!(text.contains("modelDescription.xml"));
        assert!(text.contains(&format!("binaries/{platform}/phrod_fmu.so")));
        assert!(text.contains("resources/scenario.toml"));
        assert!(text.contains(&format!("fmiVersion=\"{version}.0\"")));
        assert!(
            text.contains("name=\"voltage_x\""),
            "open loop: the voltages are inputs"
        );
        assert!(
            text.contains("amplifier_gain = 2"),
            "the --set is in the resources"
        );
    }
    expect_one_line_error(
        &["fmu", "--binary", "/nonexistent/libphrod_fmu.so"],
        Some(&driven),
        "/nonexistent/libphrod_fmu.so",
    );
    // a drive read from a CSV beside the scenario loads here but not inside the FMU
    let table = edit(
        &without(&driven, &["voltage.x"]),
        &[("voltage.x", "{ kind = \"table\", file = \"v.csv\" }")],
    );
    std::fs::write(dir.join("t.toml"), table).unwrap();
    std::fs::write(dir.join("v.csv"), "time_s,voltage_v\n0,0\n1,10\n").unwrap();
    let o = phrod()
        .args(["fmu", "t.toml", "-o", "t"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot travel inside an FMU") && err.contains("v.csv"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// `phrod bench --quick --json` measures every case: steps taken, finite costs, and the
/// Newton iterations per step of a converged implicit midpoint (about 1 to 7).
#[test]
fn bench_reports_every_case() {
    let o = phrod()
        .args(["bench", "--quick", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cases = v["cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    for c in cases {
        assert!(c["steps"].as_u64().unwrap() > 0);
        let us = c["microseconds_per_step"].as_f64().unwrap();
        assert!(us.is_finite() && us > 0.0);
        let it = c["newton_iterations_per_step"].as_f64().unwrap();
        assert!((0.5..8.0).contains(&it), "{}: {it}", c["case"]);
    }
    // the FMU's step is the simulation's plus its bookkeeping: both measured, both finite
    let fmu = &v["fmu"];
    for key in [
        "simulation_us_per_step",
        "fmu_us_per_step",
        "load_and_instantiate_ms",
    ] {
        let x = fmu[key].as_f64().unwrap_or(f64::NAN);
        assert!(x.is_finite() && x > 0.0, "fmu.{key} = {x}");
    }
    assert!(fmu["overhead_us_per_step"].as_f64().unwrap().is_finite());
}

/// `phrod modes --dt` on a scanner names the coupled resonances and where the run's step puts
/// them: the frequency to drive a resonant scan at (the spiral example's 84.65 Hz).
#[test]
fn modes_name_the_coupled_resonance_at_the_step() {
    let o = phrod()
        .args(["modes", "--count", "2", "--dt", "1e-4"])
        .arg(example("scanning/spiral_drive.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("midpoint method gives them"))
        .unwrap_or_else(|| panic!("{text}"));
    let first: f64 = line
        .split(": ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!((first - 84.65).abs() < 0.01, "{line}");
    assert!(
        text.contains("on the tube (fiber and tube coupled)"),
        "{text}"
    );
}

/// `phrod drive` on the elliptical endoscope fiber prints the two `[voltage]` lines of a
/// circle (unequal amplitudes: the axes answer differently) and a Lissajous pair; a bad radius
/// or a scenario without a tube is one line.
#[test]
fn drive_prints_the_virtual_electrodes_and_refuses_bad_input() {
    let whirl = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scanning/endoscope_whirl.toml"
    );
    let o = phrod()
        .args([
            "drive",
            whirl,
            "--frequency",
            "4204.254",
            "--radius",
            "2e-5",
            "--lissajous-fill",
            "0.8",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("kind = \"sine\""))
        .collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(lines[0] != lines[1] && text.contains("Lissajous"), "{text}");
    let o = phrod()
        .args(["drive", whirl, "--frequency", "4204.254", "--radius=-1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--radius") && err.trim().lines().count() == 1,
        "{err}"
    );
    let dir = tmp("drive-no-tube");
    let p = dir.join("rod.toml");
    std::fs::write(&p, SMALL).unwrap();
    let o = phrod()
        .args(["drive"])
        .arg(&p)
        .args(["--frequency", "80", "--radius", "1e-5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("piezo"), "{err}");
}

/// Run `cmd` with the read ends of the pipes named (`stdout`, `stderr`) closed at once.
fn with_closed_pipes(cmd: &mut Command, stdout: bool, stderr: bool) -> std::process::Output {
    use std::process::Stdio;
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if stdout {
        drop(child.stdout.take());
    }
    if stderr {
        drop(child.stderr.take());
    }
    child.wait_with_output().unwrap()
}

/// A reader that closes the pipe early (`phrod modes | head -1`) ends the output quietly
/// (exit 0, no panic); a stdout that cannot be written (a full disk) gives one warning and
/// exit code 1; a run's files are complete either way.
#[test]
fn a_closed_or_failing_stdout_is_not_a_panic() {
    let scenario = example("paper/fig09_sine_5Hz.toml");
    // the read end closed before anything is printed
    let closed_stdout = |cmd: &mut Command| with_closed_pipes(cmd, true, false);
    let out = closed_stdout(phrod().arg("modes").arg(&scenario));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    // a run's status lines into a closed pipe: the run and its files complete
    let dir = tmp("closed-stdout");
    std::fs::write(dir.join("s.toml"), SMALL).unwrap();
    let out = closed_stdout(
        phrod()
            .args(["run", "s.toml", "--out", "out", "--no-plots"])
            .current_dir(&dir),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = std::fs::read_to_string(dir.join("out/summary.json")).unwrap();
    assert!(summary.contains("\"completed\""));
    let rows = std::fs::read_to_string(dir.join("out/trajectory.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 101);
    if let Ok(full) = std::fs::File::create("/dev/full") {
        let out = phrod()
            .arg("modes")
            .arg(&scenario)
            .stdout(full)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains("cannot write to stdout"), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// Progress, warnings and errors into a stderr whose reader has gone (`phrod sweep ... 2>&1 |
/// head -1`) or that cannot be written (`/dev/full`) are dropped: no panic, the files
/// complete, and the exit code still tells how the command ended (0 for a run that completed,
/// 1 for a bad input).
#[test]
fn a_closed_or_full_stderr_is_not_a_panic() {
    use std::process::Stdio;
    let dir = tmp("closed-stderr");
    // a step the check warns of (2 ms at the fiber's 84 Hz): a warning on stderr
    std::fs::write(dir.join("s.toml"), edit(SMALL, &[("time.dt_s", "1e-3")])).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "[sweep]\nbase = \"s.toml\"\nmetrics = [\"steps\"]\n[[axis]]\nkey = \"rod.length_m\"\nvalues = [0.029, 0.03, 0.031]\n",
    )
    .unwrap();
    let closed_stderr = |args: &[&str]| {
        let mut child = phrod()
            .args(args)
            .current_dir(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stderr.take());
        child.wait().unwrap()
    };
    let full_stderr = |args: &[&str]| {
        let full = std::fs::File::create("/dev/full").ok()?;
        Some(
            phrod()
                .args(args)
                .current_dir(&dir)
                .stdout(Stdio::null())
                .stderr(full)
                .status()
                .unwrap(),
        )
    };
    for (args, code, files) in [
        (
            &["run", "s.toml", "--out", "run", "--no-plots"][..],
            0,
            "run/summary.json",
        ),
        (
            &["sweep", "sweep.toml", "--out", "sweep"][..],
            0,
            "sweep/results.csv",
        ),
        (&["run", "missing.toml", "--out", "none"][..], 1, ""),
    ] {
        let runs: [&dyn Fn() -> Option<std::process::ExitStatus>; 2] =
            [&|| Some(closed_stderr(args)), &|| full_stderr(args)];
        for status in runs.iter().filter_map(|run| run()) {
            assert_eq!(status.code(), Some(code), "{args:?}: {status:?}");
            if !files.is_empty() {
                assert!(dir.join(files).is_file(), "{args:?}: {files}");
                std::fs::remove_dir_all(dir.join(files.split('/').next().unwrap())).unwrap();
            }
        }
    }
}

/// Every command with both stdout and stderr closed, then both on `/dev/full`: it exits 0
/// with its files complete or 1, never with a panic (exit code 101) or a signal. (`reproduce`
/// is its runs' and plots', and `bench` prints through the same writer after 10 s of timing:
/// both are left out for the suite's time.)
#[test]
fn every_command_survives_closed_and_full_pipes() {
    let dir = tmp("every-command-pipes");
    std::fs::write(dir.join("s.toml"), SMALL).unwrap();
    let driven = without(
        &format!(
            "{SMALL}[piezo]\npreset = \"paper\"\n[voltage]\nx = {{ kind = \"sine\", amplitude = 10.0, frequency_hz = 100.0 }}\n"
        ),
        &["initial"],
    );
    std::fs::write(dir.join("d.toml"), driven).unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "[sweep]\nbase = \"s.toml\"\nmetrics = [\"steps\"]\n[[axis]]\nkey = \"rod.length_m\"\nvalues = [0.029, 0.031]\n",
    )
    .unwrap();
    let control = example("paper/fig12_setpoint_2d.toml");
    let control = control.to_str().unwrap();
    let identify = example("identify/piezo_step.toml");
    let identify = identify.to_str().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["run", "s.toml", "--out", "run"],
            &["run/summary.json", "run/energy.png"],
        ),
        (&["modes", "s.toml"], &[]),
        (&["statics", "s.toml"], &[]),
        (
            &["drive", "d.toml", "--frequency", "100", "--radius", "1e-6"],
            &[],
        ),
        (&["bode", "d.toml", "--out", "bode"], &["bode/bode.json"]),
        (
            &["linearize", "d.toml", "--out", "lin"],
            &["lin/linearization.json"],
        ),
        (
            &[
                "margins",
                control,
                "--set",
                "discretization.cells=6",
                "--out",
                "margins",
            ],
            &[],
        ),
        (&["synthesize", "s.toml", "--out", "syn.csv"], &["syn.csv"]),
        (
            &["sweep", "sweep.toml", "--out", "sweep"],
            &["sweep/results.csv"],
        ),
        (
            &["identify", identify, "--out", "identify"],
            &["identify/report.json"],
        ),
        (&["animate", "anim", "--out", "a.gif"], &["a.gif"]),
        (
            &["fmu", "d.toml", "--open-loop", "--out", "fmu"],
            &["fmu/d-fmi2.fmu", "fmu/d-fmi3.fmu"],
        ),
    ];
    // (animate reads a run with snapshots)
    let o = phrod()
        .args(["run", "s.toml", "--out", "anim", "--no-plots", "-q"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    for (args, files) in cases {
        for mode in ["closed", "full"] {
            let mut cmd = phrod();
            cmd.args(*args).current_dir(&dir);
            let status = if mode == "closed" {
                with_closed_pipes(&mut cmd, true, true).status
            } else {
                let Ok(full) = std::fs::File::create("/dev/full") else {
                    continue;
                };
                cmd.stdout(full.try_clone().unwrap())
                    .stderr(full)
                    .status()
                    .unwrap()
            };
            let code = status.code();
            assert!(
                matches!(code, Some(0) | Some(1)),
                "{args:?} with {mode} pipes: {status:?}"
            );
            if code == Some(0) {
                for f in *files {
                    assert!(dir.join(f).is_file(), "{args:?} with {mode} pipes: no {f}");
                }
            }
            for f in *files {
                let top = dir.join(f.split('/').next().unwrap());
                if top.is_dir() {
                    std::fs::remove_dir_all(&top).unwrap();
                } else if top.is_file() {
                    std::fs::remove_file(&top).unwrap();
                }
            }
        }
    }
}

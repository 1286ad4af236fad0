//! `phrod sweep` as a user meets it: sharded and merged results equal the unsharded ones byte
//! for byte whatever the thread count, a resumed sweep equals an uninterrupted one, a point's
//! overrides equal the edited file, failed points are recorded while the others complete, and
//! a bad sweep file is one clear error line.

use crate::fixtures::edit;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn phrod() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phrod"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("phrod-sweep-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A short controlled run with sensor noise, so that draws and per-point seeds all matter.
const BASE: &str = r#"
name = "base"
[rod]
preset = "paper_fiber"
youngs_modulus_pa = 9e9
[rod.damping]
first_mode_damping_ratio = 0.005
[discretization]
cells = 6
[piezo]
preset = "paper"
stiffness_n_per_m = [27571.3, 27571.3]
[time]
duration_s = 0.02
dt_s = 1e-4
[control]
law = "idapbc"
k_tilde = 2000.0
k_tilde_unit = "mN/m"
b_tilde_n_s_per_m = 1.0
rate_hz = 10000
noise_piezo_m = 1e-9
[control.model]
preset = "paper"
[reference]
x = { kind = "step", at_s = 0.0, after = 5e-6 }
[output]
record_every = 10
shape_snapshots = 0
"#;

const SPEC: &str = r#"
[sweep]
name = "t"
base = "base.toml"
seed = 11
seed_key = "control.seed"
metrics = ["tip.max_displacement_m", "control.axes[0].rms_error_m", "energy.balance_max_rel_error", "steps"]
[[axis]]
key = "control.k_tilde"
values = [1000.0, 3000.0]
[[axis]]
key = "rod.length_m"
linspace = { from = 0.028, to = 0.032, count = 2 }
[random]
samples = 3
latin_hypercube = true
[[random.draw]]
key = "piezo.stiffness_n_per_m"
distribution = "uniform"
low = 0.95
high = 1.05
relative = true
[[random.draw]]
key = "rod.youngs_modulus_pa"
distribution = "normal"
mean = 9e9
std = 2e8
"#;

fn setup(name: &str, spec: &str, base: &str) -> PathBuf {
    let dir = tmp(name);
    std::fs::write(dir.join("spec.toml"), spec).unwrap();
    std::fs::write(dir.join("base.toml"), base).unwrap();
    dir
}

fn sweep(dir: &Path, out: &str, extra: &[&str]) -> Output {
    let out = phrod()
        .arg("sweep")
        .arg(dir.join("spec.toml"))
        .arg("--out")
        .arg(dir.join(out))
        .args(["--no-plots", "-q"])
        .args(extra)
        .output()
        .unwrap();
    out
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn results(dir: &Path, out: &str) -> String {
    std::fs::read_to_string(dir.join(out).join("results.csv")).unwrap()
}

#[test]
fn shards_merged_equal_the_whole_sweep_byte_for_byte_on_one_and_two_threads() {
    let dir = setup("shards", SPEC, BASE);
    ok(&sweep(&dir, "whole1", &["--threads", "1"]));
    ok(&sweep(&dir, "whole2", &["--threads", "2"]));
    let whole = results(&dir, "whole1");
    assert_eq!(whole, results(&dir, "whole2"), "1 against 2 threads");
    assert_eq!(whole.lines().count(), 1 + 12, "{whole}");
    // (short runs of drawn plants: some loops diverge, and are counted warned)
    assert!(
        whole
            .lines()
            .skip(1)
            .all(|l| l.ends_with(",ok,") || l.contains(",warned,\"the closed loop went unstable")),
        "{whole}"
    );
    for k in 1..=3 {
        ok(&sweep(
            &dir,
            &format!("s{k}"),
            &["--shard", &format!("{k}/3"), "--threads", "2"],
        ));
        let part = results(&dir, &format!("s{k}"));
        assert_eq!(part.lines().count(), 1 + 4, "shard {k}: {part}");
    }
    let merged = phrod()
        .args(["sweep", "merge"])
        .args((1..=3).map(|k| dir.join(format!("s{k}"))))
        .arg("--out")
        .arg(dir.join("merged"))
        .args(["--no-plots", "-q"])
        .output()
        .unwrap();
    ok(&merged);
    assert_eq!(results(&dir, "merged"), whole);
    // every point differs: draws and seeds derive from the index
    let rows: Vec<&str> = whole.lines().skip(1).collect();
    let params: std::collections::HashSet<String> = rows
        .iter()
        .map(|r| r.split(',').skip(1).take(5).collect::<Vec<_>>().join(","))
        .collect();
    assert_eq!(params.len(), rows.len());
    // the counts and the spec are in sweep.json
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("merged/sweep.json")).unwrap())
            .unwrap();
    let warned = rows.iter().filter(|r| r.contains(",warned,")).count();
    assert_eq!(info["ok"], 12 - warned as u64);
    assert_eq!(info["warned"], warned as u64);
    assert_eq!(info["pending"], 0);
    assert_eq!(info["spec"]["random"]["samples"], 3);
}

#[test]
fn slurm_array_variables_pick_the_shard() {
    let dir = setup("slurm", SPEC, BASE);
    let o = phrod()
        .arg("sweep")
        .arg(dir.join("spec.toml"))
        .arg("--out")
        .arg(dir.join("task"))
        .args(["--no-plots", "-q", "--shard"])
        .env("SLURM_ARRAY_TASK_ID", "5")
        .env("SLURM_ARRAY_TASK_MIN", "4")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .output()
        .unwrap();
    ok(&o);
    // task 5 of 4..=7 is shard 2/4: points 1, 5, 9
    let idx: Vec<String> = results(&dir, "task")
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect();
    assert_eq!(idx, ["1", "5", "9"]);
    let o = phrod()
        .arg("sweep")
        .arg(dir.join("spec.toml"))
        .arg("--out")
        .arg(dir.join("none"))
        .args(["--shard"])
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("SLURM_ARRAY_TASK_ID"));
}

#[test]
fn a_resumed_sweep_equals_an_uninterrupted_one() {
    let dir = setup("resume", SPEC, BASE);
    ok(&sweep(&dir, "whole", &["--threads", "2"]));
    ok(&sweep(&dir, "part", &["--threads", "2"]));
    // as an interruption leaves it: some points done, the last line cut short
    let store = dir.join("part/points.jsonl");
    let text = std::fs::read_to_string(&store).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let cut = format!(
        "{}\n{}",
        lines[..5].join("\n"),
        &lines[5][..lines[5].len() / 2]
    );
    std::fs::write(&store, cut).unwrap();
    let o = phrod()
        .arg("sweep")
        .arg(dir.join("spec.toml"))
        .arg("--out")
        .arg(dir.join("part"))
        .args(["--no-plots", "--threads", "2"])
        .output()
        .unwrap();
    ok(&o);
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("5 done before, 7 to run"), "{said}");
    assert_eq!(results(&dir, "part"), results(&dir, "whole"));
    // and a rerun of a finished sweep runs nothing
    let o = sweep(&dir, "part", &[]);
    ok(&o);
    assert_eq!(results(&dir, "part"), results(&dir, "whole"));
    // a changed sweep file is not mixed into the folder
    std::fs::write(dir.join("spec.toml"), edit(SPEC, &[("sweep.seed", "12")])).unwrap();
    let o = sweep(&dir, "part", &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("another sweep"), "{err}");
}

#[test]
fn a_points_overrides_equal_the_edited_file() {
    let spec = r#"
[sweep]
base = "base.toml"
metrics = ["tip.max_displacement_m", "energy.final", "control.axes[0].rms_error_m"]
[[axis]]
key = "control.k_tilde"
values = [1500.0, 2500.0]
"#;
    let dir = setup("edited", spec, BASE);
    ok(&sweep(&dir, "s", &[]));
    let edited = edit(BASE, &[("control.k_tilde", "2500.0")]);
    std::fs::write(dir.join("edited.toml"), edited).unwrap();
    ok(&phrod()
        .arg("run")
        .arg(dir.join("edited.toml"))
        .arg("--out")
        .arg(dir.join("run"))
        .args(["--no-plots", "-q"])
        .output()
        .unwrap());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
            .unwrap();
    let row: Vec<String> = results(&dir, "s")
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    assert_eq!(row[1], "2500");
    let cell = |v: &serde_json::Value| phrod::sweep::results::json_cell(v);
    assert_eq!(row[2], cell(&summary["tip"]["max_displacement_m"]));
    assert_eq!(row[3], cell(&summary["energy"]["final"]));
    assert_eq!(row[4], cell(&summary["control"]["axes"][0]["rms_error_m"]));
}

#[test]
fn failed_and_invalid_points_are_recorded_and_the_others_complete() {
    let spec = r#"
[sweep]
base = "base.toml"
task = "modes"
metrics = ["frequencies_hz[0]"]
[sweep.modes]
count = 4
[[axis]]
key = "rod.length_m"
values = [0.03, -0.01]
[[axis]]
key = "discretization.cells"
values = [8, 200]
"#;
    let dir = setup("failed", spec, BASE);
    let o = sweep(&dir, "s", &[]);
    ok(&o);
    let text = results(&dir, "s");
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert!(
        rows[0].starts_with("0,0.03,8,") && rows[0].contains(",ok,"),
        "{text}"
    );
    assert!(
        rows[1].contains(",failed,") && rows[1].contains("150 cells"),
        "{text}"
    );
    assert!(
        rows[2].contains(",invalid,") && rows[2].contains("length"),
        "{text}"
    );
    assert!(rows[3].contains(",invalid,"), "{text}");
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("s/sweep.json")).unwrap()).unwrap();
    assert_eq!(
        (
            info["ok"].as_u64(),
            info["failed"].as_u64(),
            info["invalid"].as_u64()
        ),
        (Some(1), Some(1), Some(2))
    );
}

#[test]
fn bad_sweep_files_are_one_clear_error() {
    let axis = "[[axis]]\nkey = \"control.k_tilde\"\nvalues = [1.0]\n";
    let head = "[sweep]\nbase = \"base.toml\"\nmetrics = [\"steps\"]\n";
    for (spec, expect) in [
        (
            format!("{head}[[axis]]\nkey = \"rod.lenght_m\"\nvalues = [0.03]\n"),
            "lenght_m",
        ),
        (
            format!("{head}[[axis]]\nkey = \"rod.length_m\"\nvalues = []\n"),
            "is empty",
        ),
        (
            format!("{head}[[axis]]\nkey = \"rod.length_m\"\nlogspace = {{ from = 0.0, to = 1.0, count = 3 }}\n"),
            "logspace.from",
        ),
        (
            format!("{head}[random]\nsamples = 4\n[[random.draw]]\nkey = \"rod.length_m\"\ndistribution = \"normal\"\nmean = 0.03\n"),
            "std",
        ),
        (
            format!("{head}[random]\nsamples = 4\n[[random.draw]]\nkey = \"rod.length_m\"\ndistribution = \"lognormal\"\nmedian = 0.03\nsigma = -1.0\n"),
            "sigma",
        ),
        (
            format!("{head}[random]\nsamples = 4\n[[random.draw]]\nkey = \"rod.length_m\"\ndistribution = \"cauchy\"\nlow = 1.0\n"),
            "cauchy",
        ),
        (
            format!("{head}[random]\nsamples = 4\n[[random.draw]]\nkey = \"rod.radius_m\"\ndistribution = \"uniform\"\nlow = 0.9\nhigh = 1.1\nrelative = true\n"),
            "rod.radius_m",
        ),
        (
            "[sweep]\nbase = \"base.toml\"\nmetrics = [\"tip.maxx\"]\n".to_string() + axis,
            "tip.maxx",
        ),
        (
            "[sweep]\nbase = \"base.toml\"\nmetrics = [\"a[\"]\n".to_string() + axis,
            "a[",
        ),
        (
            "[sweep]\nbase = \"missing.toml\"\nmetrics = [\"steps\"]\n".to_string() + axis,
            "missing.toml",
        ),
        ("[sweep]\nbase = \"base.toml\"\nmetrics = [\"steps\"]\n".to_string(), "at least one"),
        (format!("{head}[[axis]]\nkey = \"a\"\nvalues = [1]\ncount = 3\n"), "count"),
    ] {
        let dir = setup("bad", &spec, BASE);
        let o = sweep(&dir, "s", &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{spec}: accepted");
        assert!(err.contains(expect), "{spec}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

/// Ctrl-C stops a sweep between points (the running ones end at their next step and are not
/// recorded): exit 130, whole lines in points.jsonl, a results.csv of the points done; a rerun
/// finishes the rest and equals an uninterrupted sweep.
#[test]
fn ctrl_c_stops_a_sweep_and_a_rerun_finishes_it() {
    let spec = r#"
[sweep]
base = "base.toml"
set = ["time.duration_s = 0.3"]
metrics = ["tip.max_displacement_m", "control.axes[0].rms_error_m"]
[[axis]]
key = "control.k_tilde"
linspace = { from = 1000.0, to = 3000.0, count = 60 }
"#;
    let dir = setup("sigint", spec, BASE);
    let store = dir.join("cut/points.jsonl");
    let child = phrod()
        .arg("sweep")
        .arg(dir.join("spec.toml"))
        .arg("--out")
        .arg(dir.join("cut"))
        .args(["--no-plots", "--threads", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&store).map_or(0, |t| t.lines().count()) < 3 {
        assert!(start.elapsed().as_secs() < 60, "the sweep did not start");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("run the same command again"), "{err}");
    let done = std::fs::read_to_string(&store).unwrap();
    assert!(done.ends_with('\n'));
    let n = done.lines().count();
    assert!((3..60).contains(&n), "{n} points done");
    assert_eq!(results(&dir, "cut").lines().count(), 1 + n);
    ok(&sweep(&dir, "cut", &["--threads", "2"]));
    ok(&sweep(&dir, "whole", &["--threads", "2"]));
    assert_eq!(results(&dir, "cut"), results(&dir, "whole"));
}

#[test]
fn save_points_writes_each_points_outputs_and_merge_names_a_missing_folder() {
    let spec = r#"
[sweep]
base = "base.toml"
metrics = ["steps"]
[[axis]]
key = "control.k_tilde"
values = [1000.0, 2000.0]
"#;
    let dir = setup("save", spec, BASE);
    ok(&sweep(&dir, "s", &["--save-points"]));
    for i in 0..2 {
        let p = dir.join(format!("s/points/{i:06}"));
        assert!(p.join("trajectory.csv").is_file() && p.join("summary.json").is_file());
    }
    assert_eq!(results(&dir, "s"), {
        ok(&sweep(&dir, "plain", &[]));
        results(&dir, "plain")
    });
    let o = phrod()
        .args(["sweep", "merge"])
        .arg(dir.join("s"))
        .arg(dir.join("nowhere"))
        .arg("--out")
        .arg(dir.join("m"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("nowhere"), "{err}");
}

/// `--threads` is bounded: 0 or more than 1024 is one clear error naming the flag; a count
/// above the points left to run starts no more workers than points (the 12-point sweep with
/// `--threads 1000` records 12 threads and the same results as on one thread).
#[test]
fn the_thread_count_is_bounded() {
    let dir = setup("threads", SPEC, BASE);
    for bad in ["0", "10000"] {
        let o = sweep(&dir, &format!("bad{bad}"), &["--threads", bad]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains("--threads") && err.trim().lines().count() == 1,
            "{err}"
        );
    }
    ok(&sweep(&dir, "many", &["--threads", "1000"]));
    ok(&sweep(&dir, "one", &["--threads", "1"]));
    assert_eq!(results(&dir, "many"), results(&dir, "one"));
    let info: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("many").join("sweep.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(info["threads"], 12, "{info}");
}

/// A sweep killed outright (SIGKILL: an OOM kill, Slurm past its grace period, a dead node) at
/// any moment, before its first point, during one, between two or in its final writes,
/// resumes when run again and ends with the results.csv of an uninterrupted run, byte for
/// byte: the sweep's identity (sweep.json) is on disk before its store, and the store keeps
/// whole lines.
#[test]
fn a_sweep_killed_at_any_moment_resumes_to_the_same_results() {
    // points of a few tens of milliseconds each, so that the kills fall within the sweep
    let base = edit(BASE, &[("time.duration_s", "0.2")]);
    let dir = setup("sigkill", SPEC, &base);
    ok(&sweep(&dir, "whole", &["--threads", "1"]));
    let whole = results(&dir, "whole");
    let mut interrupted = 0;
    for (k, delay_ms) in [0u64, 5, 15, 40, 80, 150, 250, 400].into_iter().enumerate() {
        let out = format!("killed{k}");
        let mut child = phrod()
            .arg("sweep")
            .arg(dir.join("spec.toml"))
            .arg("--out")
            .arg(dir.join(&out))
            .args(["--no-plots", "-q", "--threads", "1"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let finished = child.try_wait().unwrap().is_some();
        child.kill().ok();
        child.wait().unwrap();
        interrupted += usize::from(!finished);
        ok(&sweep(&dir, &out, &["--threads", "1"]));
        assert_eq!(results(&dir, &out), whole, "killed after {delay_ms} ms");
    }
    assert!(
        interrupted >= 4,
        "only {interrupted} of 8 kills fell within the sweep"
    );
}

/// One writer per folder, and a store that holds only this sweep's points, each once: a
/// second sweep into a folder another is writing is refused (it ran every point again and a
/// rerun then wrote each twice), and a store edited to hold a point outside the sweep or one
/// point twice is refused by resume and by merge, naming the point.
#[test]
fn a_folder_has_one_writer_and_a_store_only_its_own_points() {
    let base = edit(BASE, &[("time.duration_s", "0.5")]);
    let dir = setup("one-writer", SPEC, &base);
    let mut first = phrod()
        .arg("sweep")
        .arg(dir.join("spec.toml"))
        .arg("--out")
        .arg(dir.join("busy"))
        .args(["--no-plots", "-q", "--threads", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // wait until the first holds the folder
    for _ in 0..200 {
        if dir.join("busy/sweep.json").is_file() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let second = sweep(&dir, "busy", &["--threads", "1"]);
    let running = first.try_wait().unwrap().is_none();
    first.kill().ok();
    first.wait().unwrap();
    assert!(running, "the first sweep ended before the second started");
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        !second.status.success() && err.contains("another phrod sweep is writing"),
        "{err}"
    );
    // the folder resumes once the first is gone
    ok(&sweep(&dir, "busy", &["--threads", "1"]));
    let store = dir.join("busy/points.jsonl");
    let text = std::fs::read_to_string(&store).unwrap();
    let first_line = text.lines().next().unwrap().to_string();
    for (edit, needle) in [
        (
            first_line.replacen("\"index\":", "\"index\":9", 1),
            "is not in the sweep",
        ),
        (first_line.clone(), "is stored twice"),
    ] {
        std::fs::write(&store, format!("{text}{edit}\n")).unwrap();
        for o in [
            sweep(&dir, "busy", &[]),
            phrod()
                .args(["sweep", "merge"])
                .arg(dir.join("busy"))
                .arg("--out")
                .arg(dir.join("merged"))
                .arg("--no-plots")
                .output()
                .unwrap(),
        ] {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!o.status.success() && err.contains(needle), "{err}");
        }
    }
}

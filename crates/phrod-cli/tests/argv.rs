//! Hostile command lines: random subcommands, flags and values (empty, signs, NaN, huge and
//! tiny numbers, overflowing integers, unicode, long strings, `key=value` pairs that break a
//! scenario) never make `phrod` panic, die of a signal or run away: every one exits 0, 1 (an
//! error, one line on stderr) or 2 (a usage error). 150 cases in the suite, from a fixed seed;
//! more: `PHROD_FUZZ_CASES=5000 cargo test --release -p phrod-cli --test tests argv`.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SMALL: &str = "[rod]\npreset = \"paper_fiber\"\n[discretization]\ncells = 6\n[time]\nduration_s = 0.002\ndt_s = 1e-4\n[initial]\ntip_displacement_m = [5e-6, 0.0, 0.0]\n[output]\nshape_snapshots = 2\n";

const DRIVEN: &str = "[rod]\npreset = \"paper_fiber\"\n[discretization]\ncells = 6\n[time]\nduration_s = 0.002\ndt_s = 1e-4\n[piezo]\npreset = \"paper\"\n[voltage]\nx = { kind = \"sine\", amplitude = 10.0, frequency_hz = 100.0 }\n";

/// Subcommands, but not the ones whose defaults run for minutes (`reproduce`, `bench`).
const COMMANDS: [&str; 13] = [
    "run",
    "modes",
    "statics",
    "drive",
    "bode",
    "linearize",
    "margins",
    "animate",
    "identify",
    "synthesize",
    "sweep",
    "fmu",
    "nonsense",
];

const FLAGS: [&str; 26] = [
    "--out",
    "-o",
    "--set",
    "--json",
    "--count",
    "--dt",
    "--preloaded",
    "--shapes",
    "--frequency",
    "--radius",
    "--from",
    "--to",
    "--points",
    "--fmi",
    "--open-loop",
    "--binary",
    "--no-plots",
    "-q",
    "--quiet",
    "--help",
    "--unit",
    "--noise",
    "--threads",
    "--seed",
    "-x",
    "--",
];

/// Values; no absolute path or `..` (a run may write where `--out` says).
fn values() -> Vec<String> {
    let mut v: Vec<String> = [
        "",
        "-",
        "--",
        "nan",
        "NaN",
        "inf",
        "-inf",
        "-1",
        "0",
        "1",
        "2",
        "3",
        "100",
        "1e-5",
        "-1e-5",
        "1e400",
        "-1e-400",
        "1e-320",
        "18446744073709551616",
        "-9223372036854775809",
        "0x10",
        "1,2",
        "1 2",
        "a=b",
        "=",
        "=1",
        "key=",
        "both",
        "é",
        "\u{202e}rtl",
        "日本",
        "s.toml",
        "d.toml",
        "missing.toml",
        "out",
        "anim",
        "x.csv",
        "rod.length_m=nan",
        "rod.length_m=-1",
        "rod.length_m=1e300",
        "time.dt_s=1e-300",
        "time.duration_s=1e300",
        "discretization.cells=1000000",
        "discretization.cells=-3",
        "rod=1",
        "rod.preset=steel",
        "piezo.amplifier_gain=inf",
        "control.k_tilde=1e9",
        "time.dt_s=\"auto\"",
        "output.record_every=0",
        "[rod]",
        "a.b.c.d.e.f=1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    v.push("x".repeat(5000));
    v.push("rod.length_m=".to_string() + &"9".repeat(400));
    v
}

/// xorshift64*: a fixed, dependency-free stream of cases.
struct Stream(u64);
impl Stream {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 33) as usize % n
    }
}

fn cases() -> usize {
    std::env::var("PHROD_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(150)
}

#[test]
fn hostile_command_lines_exit_cleanly() {
    let dir: PathBuf = std::env::temp_dir().join(format!("phrod-argv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s.toml"), SMALL).unwrap();
    std::fs::write(dir.join("d.toml"), DRIVEN).unwrap();
    let values = values();
    let mut s = Stream(0x9E3779B97F4A7C15);
    for case in 0..cases() {
        let mut args = vec![COMMANDS[s.below(COMMANDS.len())].to_string()];
        for _ in 0..s.below(7) {
            args.push(if s.below(2) == 0 {
                FLAGS[s.below(FLAGS.len())].to_string()
            } else {
                values[s.below(values.len())].clone()
            });
        }
        let mut child = Command::new(env!("CARGO_BIN_EXE_phrod"))
            .args(&args)
            .current_dir(&dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // stderr read beside the wait, so that a chatty child never blocks on a full pipe
        let mut pipe = child.stderr.take().unwrap();
        let reader = std::thread::spawn(move || {
            let mut err = String::new();
            use std::io::Read;
            pipe.read_to_string(&mut err).ok();
            err
        });
        let start = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if start.elapsed() > Duration::from_secs(120) {
                child.kill().ok();
                panic!("case {case}: {args:?} ran for more than 120 s");
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        let err = reader.join().unwrap();
        assert!(
            matches!(status.code(), Some(0..=2)),
            "case {case}: {args:?} exited {status:?}: {err}"
        );
        assert!(!err.contains("panicked"), "case {case}: {args:?}: {err}");
        if status.code() == Some(1) {
            assert!(
                !err.trim().is_empty(),
                "case {case}: {args:?}: an error says why"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

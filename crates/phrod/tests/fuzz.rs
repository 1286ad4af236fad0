//! Fuzzing the readers: arbitrary text and mutations of every example scenario, identification
//! config and data CSV. Whatever the input, reading it returns a value or a one-line error,
//! never a panic; a scenario that reads is valid (its invariants hold), and a short simulation
//! and the analyses of it end in a value or an error, never a panic or a non-finite result
//! reported as success.
//!
//! The suite runs 200 cases per property; a longer run:
//! `PHROD_FUZZ_CASES=20000 cargo test --release -p phrod --test tests fuzz::`.

use phrod::identify::{read_data, IdentifyConfig};
use phrod::scenario::Scenario;
use phrod::signal::read_table;
use phrod::simulation::Simulation;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn files(ext: &str) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut dirs = vec![examples()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == ext) {
                let text = std::fs::read_to_string(&p).unwrap();
                out.push((p, text));
            }
        }
    }
    out.sort();
    out
}

fn scenario_files() -> Vec<(PathBuf, String)> {
    files("toml")
        .into_iter()
        .filter(|(_, t)| t.contains("[rod]"))
        .collect()
}

fn config_files() -> Vec<(PathBuf, String)> {
    files("toml")
        .into_iter()
        .filter(|(_, t)| t.contains("[[experiment]]"))
        .collect()
}

fn sweep_files() -> Vec<(PathBuf, String)> {
    files("toml")
        .into_iter()
        .filter(|(_, t)| t.contains("[sweep]"))
        .collect()
}

fn cases() -> u32 {
    std::env::var("PHROD_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

/// Values a mutation puts in place of a number, a string or a whole line.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "0.0",
    "-0.0",
    "1e-30",
    "1e300",
    "-1e300",
    "1e9",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "100000",
    "1e7",
    "\"x\"",
    "\"\"",
    "true",
    "[]",
    "[1.0]",
    "[0.0, 0.0, 0.0, 0.0]",
    "{}",
    "idapbc",
    "\"../escaped\"",
    "[nan, 0.0, 0.0]",
    "1e-300",
    "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
    "\"auto\"",
    "4294967296",
];

/// One mutation of `text`: replace the value of line `line`, delete or duplicate the line, or
/// insert a key (`cells`, or `order`: the scheme in space, 4 every other time).
fn mutate(text: &str, kind: usize, line: usize, value: usize) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        return VALUES[value % VALUES.len()].to_string();
    }
    let i = line % lines.len();
    let v = VALUES[value % VALUES.len()];
    match kind % 6 {
        0 | 1 => {
            if let Some((key, _)) = lines[i].split_once('=') {
                lines[i] = format!("{key}= {v}");
            } else {
                lines[i] = v.to_string();
            }
        }
        2 => {
            lines.remove(i);
        }
        3 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        4 => lines.insert(i, format!("cells = {v}")),
        _ => {
            let order = if value.is_multiple_of(2) { "4" } else { v };
            lines.insert(i, format!("order = {order}"));
        }
    }
    lines.join("\n")
}

/// A message a user reads: one line, no Rust words.
fn readable(msg: &str) {
    assert!(!msg.contains('\n'), "more than one line: {msg}");
    for word in [
        "f64",
        "usize",
        "i64",
        "Some(",
        "None",
        "panicked",
        "unwrap",
        "struct ",
        "enum ",
        "Os {",
        "ChunkType",
        "IOError",
        "kind:",
    ] {
        assert!(!msg.contains(word), "Rust word `{word}` in: {msg}");
    }
}

/// Read, and if it reads, simulate a few steps (cells and duration cut down so that a case
/// stays fast) and analyse.
fn exercise(text: &str, dir: &Path) {
    match Scenario::from_toml_in(text, "fuzz", dir) {
        Err(e) => readable(&e.to_string()),
        Ok(s) => {
            s.check().expect("a scenario that reads is valid");
            // shortened by its keys: (a mixed grid keeps an element per segment)
            use phrod::scenario::overrides::Override;
            let duration = s.duration().min(20.0 * s.dt());
            let steps = (duration / s.dt()).round() as i64;
            let mut changes = vec![
                Override::new(
                    "discretization.cells",
                    s.cells().min(12).max(s.rod().segments.len()) as i64,
                ),
                Override::new("time.duration_s", duration),
                Override::new(
                    "output.shape_snapshots",
                    (s.shape_snapshots() as i64).min(steps + 1),
                ),
            ];
            // an imaged frame within the shortened run (calibrated on its first half, imaged
            // on the second), with at most 1e5 samples
            let imaging = s.imaging().is_some();
            if let Some(i) = s.imaging() {
                let frame = duration / 2.0;
                changes.extend([
                    Override::new("imaging.frame_s", frame),
                    Override::new("imaging.calibration_start_s", 0.0),
                    Override::new("imaging.frame_start_s", frame),
                    Override::new(
                        "imaging.pixel_clock_hz",
                        i.pixel_clock_hz.unwrap_or(1.0 / s.dt()).min(1e5 / frame),
                    ),
                ]);
            }
            // (a shortened run that no longer holds a drive's schedule says so in words)
            let s = match s.with(&changes, "fuzz") {
                Ok(s) => s,
                Err(e) => return readable(&e.to_string()),
            };
            if imaging {
                let mut rec = phrod::run::Recorder::default();
                match phrod::run::run(&s, &mut rec, &phrod::run::RunOptions::UNCHECKED) {
                    Ok(summary) => {
                        if let Some(i) = summary.imaging {
                            assert!(i.ideal.psnr_db.is_finite() && i.calibrated.ssim.is_finite());
                        }
                    }
                    Err(e) => readable(&e.to_string()),
                }
            }
            let accuracy = phrod::analysis::step_accuracy(&s);
            assert!(accuracy.modes.iter().all(|m| m.hz.is_finite()));
            match Simulation::new(&s) {
                Err(e) => readable(&e.to_string()),
                Ok(mut sim) => {
                    for _ in 0..5 {
                        match sim.step() {
                            Ok(_) => {
                                assert!(sim.state().iter().all(|v| v.is_finite()));
                                assert!(sim.ledger().stored.is_finite());
                            }
                            Err(e) => {
                                readable(&e.to_string());
                                break;
                            }
                        }
                    }
                }
            }
            if s.drive().is_none() {
                match phrod::analysis::modes(&s, false) {
                    Ok(m) => assert!(m.iter().all(|m| m.frequency_hz.is_finite())),
                    Err(e) => readable(&e.to_string()),
                }
                if let Err(e) = phrod::analysis::statics(&s) {
                    readable(&e.to_string());
                }
            } else {
                if let Err(e) = phrod::analysis::bode(&s, 1.0, 1000.0, 8) {
                    readable(&e.to_string());
                }
                // a linear model names every one of its states
                match phrod::linear::linearize(&s, false) {
                    Ok(lin) => {
                        assert_eq!(lin.states.len(), lin.a.nrows());
                        assert!((0..lin.a.nrows()).all(|i| lin.a[(i, i)].is_finite()));
                    }
                    Err(e) => readable(&e.to_string()),
                }
            }
        }
    }
}

/// A small PNG: `w` x `h` grey pixels.
fn png_bytes(w: u32, h: u32) -> Vec<u8> {
    let mut out = Vec::new();
    let mut e = png::Encoder::new(&mut out, w, h);
    e.set_color(png::ColorType::Grayscale);
    e.set_depth(png::BitDepth::Eight);
    let mut writer = e.write_header().unwrap();
    let data: Vec<u8> = (0..w * h).map(|i| (i * 37 % 256) as u8).collect();
    writer.write_image_data(&data).unwrap();
    writer.finish().unwrap();
    out
}

/// A PNG whose header claims a size beyond the limit (a decompression bomb: its few bytes
/// would inflate to gigabytes) is refused from its header, before any pixel is decoded.
#[test]
fn a_png_bomb_is_refused_from_its_header() {
    let mut bytes = png_bytes(4, 4);
    // IHDR's width and height, then its CRC (the header chunk starts at byte 8)
    bytes[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    bytes[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    let crc = png_crc(&bytes[12..29]);
    bytes[29..33].copy_from_slice(&crc.to_be_bytes());
    let e = phrod::imaging::Gray::from_png(&bytes)
        .unwrap_err()
        .to_string();
    assert!(e.contains("100000 x 100000"), "{e}");
    readable(&e);
}

/// CRC-32 of PNG chunks (ISO 3309).
fn png_crc(data: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for b in data {
        c ^= *b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    /// Mutated PNG bytes read to an image within the size limit or a one-line error in words.
    #[test]
    fn mutated_pngs_never_panic(w in 1u32..40, h in 1u32..40, at in 0usize..4000, byte in 0u8..=255, cut in 0usize..4000) {
        let mut bytes = png_bytes(w, h);
        let n = bytes.len();
        bytes[at % n] = byte;
        if cut % 3 == 0 {
            bytes.truncate(cut % n);
        }
        match phrod::imaging::Gray::from_png(&bytes) {
            Ok(g) => {
                assert!(g.width * g.height <= phrod::imaging::MAX_PIXELS);
                assert!(g.pixels.iter().all(|p| (0.0..=1.0).contains(p)));
            }
            Err(e) => readable(&e.to_string()),
        }
    }

    #[test]
    fn mutated_example_scenarios_never_panic(file in 0usize..64, kind in 0usize..6, line in 0usize..200, value in 0usize..64, kind2 in 0usize..6, line2 in 0usize..200, value2 in 0usize..64) {
        let all = scenario_files();
        let (path, text) = &all[file % all.len()];
        let once = mutate(text, kind, line, value);
        let twice = mutate(&once, kind2, line2, value2);
        let dir = path.parent().unwrap();
        exercise(&once, dir);
        exercise(&twice, dir);
    }

    #[test]
    fn arbitrary_text_never_panics_a_reader(text in "\\PC{0,300}") {
        exercise(&text, Path::new("."));
        if let Err(e) = read_data(&text, "fuzz.csv") {
            readable(&e.to_string());
        }
        if let Err(e) = read_table(&text, None, "fuzz.csv") {
            readable(&e.to_string());
        }
        if let Err(e) = IdentifyConfig::from_toml_in(&text, Path::new(".")) {
            readable(&e.to_string());
        }
    }

    #[test]
    fn mutated_csv_data_never_panics(file in 0usize..16, kind in 0usize..5, line in 0usize..4000, value in 0usize..64) {
        let all = files("csv");
        let (_, text) = &all[file % all.len()];
        let text = mutate(&text.replace(',', " = ").replace(" = ", ","), kind, line, value);
        match read_data(&text, "fuzz.csv") {
            Ok(d) => {
                assert!(d.time.windows(2).all(|w| w[1] > w[0]));
                assert!(d.signals.iter().all(|s| s.values.iter().all(|v| v.is_finite())));
            }
            Err(e) => readable(&e.to_string()),
        }
    }

    #[test]
    fn mutated_identification_configs_never_panic(file in 0usize..16, kind in 0usize..5, line in 0usize..100, value in 0usize..64) {
        let all = config_files();
        let (path, text) = &all[file % all.len()];
        let text = mutate(text, kind, line, value);
        match IdentifyConfig::from_toml_in(&text, path.parent().unwrap()) {
            Ok(c) => {
                assert!(!c.parameters.is_empty() && !c.experiments.is_empty());
                c.settings.check().unwrap();
            }
            Err(e) => readable(&e.to_string()),
        }
    }

    #[test]
    fn mutated_sweep_files_never_panic(file in 0usize..16, kind in 0usize..5, line in 0usize..80, value in 0usize..64, point in 0usize..100_000) {
        let all = sweep_files();
        let (path, text) = &all[file % all.len()];
        let text = mutate(text, kind, line, value);
        let dir = path.parent().unwrap();
        // the base scenario as the file names it (if the mutation left a readable name)
        let base = phrod::sweep::spec::Spec::from_toml(&text, "fuzz.toml")
            .ok()
            .and_then(|s| std::fs::read_to_string(dir.join(&s.base)).ok())
            .unwrap_or_default();
        match phrod::sweep::Sweep::from_texts(&text, "fuzz.toml", &base, dir) {
            Err(e) => readable(&e.to_string()),
            Ok(s) => {
                assert!(!s.is_empty());
                for i in [0, point % s.len(), s.len() - 1] {
                    match s.scenario(i) {
                        Ok(sc) => sc.check().expect("a point's scenario that reads is valid"),
                        Err(e) => readable(&e.to_string()),
                    }
                    assert_eq!(
                        s.parameters(i).map(|p| p.len()).unwrap_or(s.parameter_columns().len()),
                        s.parameter_columns().len()
                    );
                }
            }
        }
    }
}

//! The documentation and the examples stay in step with the code: every scenario key is
//! documented, every example reads, and no file of the project points to a document the
//! repository does not contain.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.is_dir() {
            if !matches!(
                name.as_str(),
                "target" | ".git" | ".venv" | "__pycache__" | "out"
            ) {
                walk(&p, out);
            }
        } else {
            out.push(p);
        }
    }
}

/// The field names of the raw structs in a source file (`pub name: Type`).
fn fields(source: &str) -> Vec<String> {
    source
        .lines()
        .filter_map(|l| {
            let l = l.trim();
            let rest = l.strip_prefix("pub ")?;
            let (name, _) = rest.split_once(':')?;
            (name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                && !name.is_empty())
            .then(|| name.to_string())
        })
        .collect()
}

#[test]
fn every_scenario_key_is_documented() {
    let docs = std::fs::read_to_string(root().join("docs/scenarios.md")).unwrap();
    let schema =
        std::fs::read_to_string(root().join("crates/phrod/src/scenario/schema.rs")).unwrap();
    let signal = std::fs::read_to_string(root().join("crates/phrod/src/signal.rs")).unwrap();
    let spec = &signal[signal.find("pub enum SignalSpec").unwrap()..];
    let spec = &spec[..spec.find("\n}\n").unwrap()];
    let spec_fields: Vec<String> = spec
        .lines()
        .filter_map(|l| {
            let (name, _) = l.trim().split_once(':')?;
            (name.chars().all(|c| c.is_ascii_lowercase() || c == '_') && !name.is_empty())
                .then(|| name.to_string())
        })
        .collect();
    let keys: Vec<String> = fields(&schema).into_iter().chain(spec_fields).collect();
    assert!(keys.len() > 40, "{keys:?}");
    let missing: Vec<&String> = keys
        .iter()
        .filter(|k| {
            !docs.contains(&format!("`{k}`"))
                && !docs.contains(&format!("`{k} ="))
                && !docs.contains(&format!(".{k}]"))
                && !docs.contains(&format!("[{k}]"))
        })
        .collect();
    assert!(
        missing.is_empty(),
        "undocumented scenario keys: {missing:?}"
    );
}

#[test]
fn every_example_reads() {
    let mut files = Vec::new();
    walk(&root().join("examples"), &mut files);
    let mut scenarios = 0;
    for p in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
    {
        let text = std::fs::read_to_string(p).unwrap();
        if text.contains("[[experiment]]") {
            phrod::identify::IdentifyConfig::load(p)
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        } else if text.contains("[sweep]") {
            let s = phrod::sweep::Sweep::load(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            // every point's scenario is valid
            for i in 0..s.len() {
                s.scenario(i)
                    .unwrap_or_else(|e| panic!("{} point {i}: {e}", p.display()));
            }
        } else {
            phrod::scenario::Scenario::load(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            scenarios += 1;
        }
    }
    assert!(scenarios >= 20, "{scenarios}");
}

#[test]
fn no_file_points_to_a_document_the_repository_does_not_hold() {
    let mut files = Vec::new();
    walk(&root(), &mut files);
    let needles = [
        ["DESIGN", ".md"].concat(),
        ["shared", "/"].concat(),
        ["energy-based-piezo", "-fiber"].concat(),
    ];
    let mut found = Vec::new();
    for p in files {
        let Ok(text) = std::fs::read_to_string(&p) else {
            continue; // binary files
        };
        for n in &needles {
            if text.contains(n.as_str()) {
                found.push(format!("{} names {n}", p.display()));
            }
        }
    }
    assert!(found.is_empty(), "{found:#?}");
}

/// The paper is cited by one title everywhere (its words may break across lines): every
/// "modeling and control of a" in the repository's text files continues with it.
#[test]
fn the_paper_is_cited_by_one_title() {
    let mut files = Vec::new();
    walk(&root(), &mut files);
    let title = "energy-based modeling and control of a piezo tube actuated optical fiber";
    let mut cited = 0;
    let mut wrong = Vec::new();
    for p in files {
        let Ok(text) = std::fs::read_to_string(&p) else {
            continue;
        };
        // words only: comment markers and line breaks between them do not count
        let words: Vec<String> = text
            .split_whitespace()
            .filter(|w| !matches!(*w, "//!" | "///" | "//" | "#"))
            .map(|w| w.to_lowercase())
            .collect();
        let joined = words.join(" ");
        for (at, _) in joined.match_indices("modeling and control of a") {
            let from = joined[..at].rfind("energy-based").unwrap_or(at);
            let snippet: String = joined[from..].chars().take(title.len()).collect();
            if snippet == title {
                cited += 1;
            } else if joined[at.saturating_sub(20)..at].contains("energy-based") {
                wrong.push(format!("{}: {snippet}", p.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
    assert!(cited >= 5, "{cited}");
}

#[test]
fn every_sweep_key_is_documented() {
    let docs = std::fs::read_to_string(root().join("docs/sweep.md")).unwrap();
    let spec = std::fs::read_to_string(root().join("crates/phrod/src/sweep/spec.rs")).unwrap();
    let mut keys = Vec::new();
    for block in spec.split("#[serde(deny_unknown_fields)]").skip(1) {
        let body = &block[..block.find("\n}\n").unwrap()];
        for l in body.lines() {
            if let Some((name, _)) = l.trim().split_once(':') {
                if !name.is_empty() && name.chars().all(|c| c.is_ascii_lowercase() || c == '_') {
                    keys.push(name.to_string());
                }
            }
        }
    }
    assert!(keys.len() > 20, "{keys:?}");
    let missing: Vec<&String> = keys
        .iter()
        .filter(|k| {
            ![
                format!("`{k}`"),
                format!(".{k}`"),
                format!("{k} ="),
                format!("[{k}]"),
                format!(".{k}]"),
            ]
            .iter()
            .any(|n| docs.contains(n.as_str()))
        })
        .collect();
    assert!(missing.is_empty(), "undocumented sweep keys: {missing:?}");
}

/// docs/scenarios.md's table of limits holds the code's constants: a limit changed in one
/// place and not the other fails here.
#[test]
fn the_limits_table_is_the_code() {
    let doc = std::fs::read_to_string(root().join("docs/scenarios.md")).unwrap();
    let rows: std::collections::HashMap<String, String> = doc
        .lines()
        .filter(|l| l.starts_with("| "))
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells.len() >= 4).then(|| (cells[1].to_string(), cells[2].to_string()))
        })
        .collect();
    use phrod::scenario as s;
    let expected: &[(&str, f64)] = &[
        ("time steps (`duration_s / dt_s`)", s::MAX_STEPS as f64),
        ("cells times steps", s::MAX_CELL_STEPS as f64),
        ("`discretization.cells`", s::MAX_CELLS as f64),
        (
            "cells of a static preload of a clamped rod",
            s::MAX_STATIC_CELLS as f64,
        ),
        ("`static_increments` times cells^3", s::MAX_STATIC_WORK),
        (
            "`solver.static_increments`",
            s::MAX_STATIC_INCREMENTS as f64,
        ),
        ("`solver.max_iterations`", s::MAX_NEWTON_ITERATIONS as f64),
        ("`solver.rtol`", s::MAX_RTOL),
        ("`solver.energy_rtol`", s::MAX_ENERGY_RTOL),
        ("`time.auto_modes`", s::MAX_AUTO_MODES as f64),
        (
            "cells of a modal analysis or frequency response",
            phrod::plant::MAX_MODAL_CELLS as f64,
        ),
        ("`control.delay_samples`", s::MAX_DELAY_SAMPLES as f64),
        (
            "nodes of a loop `phrod margins` analyses",
            phrod::margins::MAX_LOOP_NODES as f64,
        ),
        (
            "`control.delay_samples` of a loop `phrod margins` analyses",
            phrod::margins::MAX_LOOP_DELAY as f64,
        ),
        (
            "regulator frequencies per axis",
            s::MAX_REGULATOR_FREQUENCIES as f64,
        ),
        ("`[[rod.segment]]` entries", phrod::rod::MAX_SEGMENTS as f64),
        (
            "pixels of an `imaging.target` PNG",
            phrod::imaging::MAX_PIXELS as f64,
        ),
    ];
    for (row, value) in expected {
        let cell = rows
            .get(*row)
            .unwrap_or_else(|| panic!("docs/scenarios.md has no limit row `{row}`"));
        let given: f64 = cell.parse().unwrap_or_else(|_| panic!("{row}: {cell}"));
        assert_eq!(given, *value, "docs/scenarios.md: {row}");
    }
}

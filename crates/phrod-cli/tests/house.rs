//! The house rules that keep the code and its front page true: the README lists every
//! command `phrod --help` has and every document under docs/, and no source file or function
//! of any crate grows past the sizes a reader can take in (800 lines a file, 120 a function).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).unwrap()
}

#[test]
fn the_readme_lists_every_command_and_every_document() {
    let help = Command::new(env!("CARGO_BIN_EXE_phrod"))
        .arg("--help")
        .output()
        .unwrap();
    let help = String::from_utf8(help.stdout).unwrap();
    let commands: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    assert!(commands.len() >= 13, "{commands:?}");
    let readme = readme();
    let table = &readme[readme.find("## Commands").expect("a Commands section")..];
    for c in &commands {
        assert!(
            table.contains(&format!("| `phrod {c}")),
            "README's command table lacks `phrod {c}`"
        );
    }
    let docs = std::fs::read_dir(root().join("docs")).unwrap();
    for entry in docs {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".md") {
            assert!(
                readme.contains(&format!("](docs/{name})")),
                "README's documentation list lacks docs/{name}"
            );
        }
    }
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The lines of each `fn` item of `text` (from its signature to its closing brace), found by
/// counting braces outside strings, characters and comments: (name, first line, lines).
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        let t = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub(super) "))
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        let Some(rest) = t.strip_prefix("fn ") else {
            continue;
        };
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let mut depth = 0i64;
        let mut opened = false;
        for (j, l) in lines.iter().enumerate().skip(i) {
            let code = strip_literals(l);
            for ch in code.chars() {
                match ch {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if (opened && depth == 0) || (!opened && code.trim_end().ends_with(';')) {
                if opened {
                    found.push((name.clone(), i + 1, j - i + 1));
                }
                break;
            }
        }
    }
    found
}

/// A line without its comment, string and character literals (braces in them do not count).
fn strip_literals(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => break,
            '"' => {
                while let Some(d) = chars.next() {
                    match d {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => {}
                    }
                }
            }
            '\'' => {
                // a character literal ('{', '\n') or a lifetime ('a)
                let ahead: String = chars.clone().take(3).collect();
                if ahead.starts_with('\\') {
                    chars.nth(2);
                } else if ahead.chars().nth(1) == Some('\'') {
                    chars.nth(1);
                }
            }
            _ => out.push(c),
        }
    }
    out
}

#[test]
fn no_source_file_or_function_is_too_long() {
    const MAX_FILE_LINES: usize = 800;
    const MAX_FUNCTION_LINES: usize = 120;
    let mut files = Vec::new();
    for krate in ["phrod", "phrod-cli", "phrod-py"] {
        sources(&root().join("crates").join(krate).join("src"), &mut files);
    }
    let mut too_long = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let rel = path
            .strip_prefix(root())
            .unwrap_or(path)
            .display()
            .to_string();
        let n = text.lines().count();
        if n > MAX_FILE_LINES {
            too_long.push(format!("{rel}: {n} lines"));
        }
        for (name, line, lines) in functions(&text) {
            if lines <= MAX_FUNCTION_LINES {
                continue;
            }
            too_long.push(format!("{rel}:{line}: fn {name}, {lines} lines"));
        }
    }
    assert!(
        too_long.is_empty(),
        "files over {MAX_FILE_LINES} lines or functions over {MAX_FUNCTION_LINES}:\n{}",
        too_long.join("\n")
    );
}

#[test]
fn the_function_finder_counts_braces_outside_literals() {
    let text = "fn a() {\n    let s = \"{\";\n    let c = '}';\n    // }\n}\nfn b(x: &'static str) -> usize {\n    1\n}\n";
    assert_eq!(
        functions(text),
        vec![("a".to_string(), 1, 5), ("b".to_string(), 6, 3)]
    );
}

/// The tests change a scenario through its dotted keys (`overrides::edit`, `without`), as
/// `--set` does, never by matching its text: no `.replace(` in a test file but where text is
/// the subject (the fuzzer's mutations, the overrides' own test against a text edit, this
/// check) or a name is made a file name.
#[test]
fn tests_edit_scenarios_through_their_keys() {
    let mut files = Vec::new();
    for krate in ["phrod", "phrod-cli", "phrod-fmu"] {
        sources(&root().join("crates").join(krate).join("tests"), &mut files);
    }
    let mut found = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy();
        if ["fuzz.rs", "overrides.rs", "house.rs"].contains(&&*name) {
            continue;
        }
        let text = std::fs::read_to_string(path).unwrap();
        for (i, line) in text.lines().enumerate() {
            if line.contains(".replace(") && !line.contains("needle.replace(") {
                found.push(format!("{}:{}: {}", path.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "text edits of scenarios:\n{}",
        found.join("\n")
    );
}

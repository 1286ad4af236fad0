//! A user's text in messages: quoted and cut short, and a TOML parse error turned into one
//! line that names the dotted key it is about.

/// A user's text cut to a few dozen characters and quoted, for error messages.
pub fn quoted(text: &str) -> String {
    const KEEP: usize = 40;
    let mut chars = text.chars();
    let head: String = chars.by_ref().take(KEEP).collect();
    if chars.next().is_some() {
        format!("\"{head}...\"")
    } else {
        format!("\"{head}\"")
    }
}

/// A TOML error of a user's text: where (line and column, when the text is the user's own),
/// the dotted key it is about (when known), and what is wrong in the scenario's words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TomlError {
    /// 1-based line and column of the error in the text.
    pub at: Option<(usize, usize)>,
    /// The dotted key whose value is wrong, if the error points at one.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
    /// The key is not one the schema knows (a misspelt key).
    pub unknown_key: bool,
}

impl std::fmt::Display for TomlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some((line, column)) = self.at {
            write!(f, "line {line}, column {column}: ")?;
        }
        if let Some(k) = &self.key {
            write!(f, "`{k}`: ")?;
        }
        f.write_str(&self.message)
    }
}

impl TomlError {
    /// The same error without its line and column (a text the user did not write: a dict
    /// turned into TOML, a rewritten file).
    pub fn without_position(self) -> Self {
        TomlError { at: None, ..self }
    }
}

/// A TOML error as one line: where (line, column), what, and for a bare word where a
/// string is expected, the hint to quote it.
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    toml_error(text, e).to_string()
}

/// A TOML error of `text` as a [`TomlError`]: serde's names of the schema's types
/// (`struct RawRod`, `untagged enum DtSpec`) put in the scenario's words.
pub fn toml_error(text: &str, e: &toml::de::Error) -> TomlError {
    let at = e.span().map(|span| {
        let before = &text[..span.start.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
        (line, column)
    });
    let key = e.span().and_then(|span| key_at(text, span.start));
    let mut message: String = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    // (serde says so in its message only: read once, here, where the error is made)
    let unknown_key = message.starts_with("unknown field");
    // the rest of the line where the error is: a bare word there is an unquoted text value
    let bare = e.span().is_some_and(|span| {
        let rest = text.get(span.start..).unwrap_or("");
        let v = rest.lines().next().unwrap_or("");
        let v = v.split('#').next().unwrap_or("").trim();
        !v.is_empty()
            && v.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '/')
            && v.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && !matches!(v, "true" | "false" | "nan" | "inf")
    });
    if bare {
        message.push_str(" (text values are quoted: key = \"value\")");
    }
    message = schema_words(&message);
    TomlError {
        at,
        key,
        message,
        unknown_key,
    }
}

/// serde's words for the schema's Rust types replaced by the scenario's: `struct RawRod` is a
/// table, an untagged enum is what its variants accept.
fn schema_words(message: &str) -> String {
    let mut m = message
        .replace("f64", "number")
        .replace("i64", "integer")
        .replace("usize", "integer")
        .replace("u64", "integer");
    for (rust, words) in [
        (
            "data did not match any variant of untagged enum RawCompensated",
            "expected \"plant\", \"none\" or a table of the model",
        ),
        (
            "data did not match any variant of untagged enum RawBound",
            "expected a relative half-width (0.05), a relative range [-0.05, 0.1] or { min = .., max = .. } in SI units",
        ),
        (
            "data did not match any variant of untagged enum DtSpec",
            "expected a number of seconds or \"auto\"",
        ),
        (
            "internally tagged enum SignalSpec",
            "a signal table with its `kind`",
        ),
    ] {
        m = m.replace(rust, words);
    }
    // `struct RawRod`, `struct SignalSpec`, ...: a table; any other enum: one of its names
    m = replace_type_names(&m, "struct ", "a table");
    m = replace_type_names(&m, "untagged enum ", "the forms this key accepts");
    m = replace_type_names(
        &m,
        "internally tagged enum ",
        "one of the names this key accepts",
    );
    replace_type_names(&m, "enum ", "one of the names this key accepts")
}

/// `message` with every `prefix` followed by a Rust type's name replaced by `words`.
fn replace_type_names(message: &str, prefix: &str, words: &str) -> String {
    let mut m = message.to_string();
    while let Some(i) = m.find(prefix) {
        let name = i + prefix.len();
        let end = m[name..]
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .map_or(m.len(), |j| name + j);
        m.replace_range(i..end, words);
    }
    m
}

/// The dotted key whose value holds byte `at` of a TOML text: the last `[table]` header
/// before it and the key of its line (`key = value`), when the line has one.
fn key_at(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let (key, _) = line.split_once('=')?;
    let key = key.trim();
    if key.is_empty() || key.starts_with('[') || key.contains(['{', '"', '#']) {
        return None;
    }
    let table = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_string(),
    })
}

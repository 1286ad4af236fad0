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

/// A TOML error as one line: where (line, column), what, and for a bare word where a
/// string is expected, the hint to quote it.
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let at = e.span().map(|span| {
        let before = &text[..span.start.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
        let key = e
            .span()
            .and_then(|span| key_at(text, span.start))
            .map(|k| format!("`{k}`: "))
            .unwrap_or_default();
        format!("line {line}, column {column}: {key}")
    });
    let mut message: String = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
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
    message = message
        .replace("f64", "number")
        .replace("i64", "integer")
        .replace("usize", "integer")
        .replace("u64", "integer");
    format!("{}{message}", at.unwrap_or_default())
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

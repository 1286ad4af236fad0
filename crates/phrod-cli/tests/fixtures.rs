//! Scenario text edited as `--set` edits it: a test changes a fixture through its dotted keys
//! (the library's own overrides), never by matching its text.

use phrod::scenario::overrides;

/// `text` with each `(key, value)` set as `--set key=value` sets it (the value read as TOML).
pub fn edit(text: &str, set: &[(&str, &str)]) -> String {
    overrides::edit(text, set).unwrap()
}

/// `text` without the dotted keys `keys` (values or whole tables).
pub fn without(text: &str, keys: &[&str]) -> String {
    overrides::without(text, keys).unwrap()
}

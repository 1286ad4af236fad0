//! Numbers in messages: a value echoed back in an error keeps the digits that identify it.
//!
//! Rust's `Display` for `f64` never uses an exponent, so `1e-300` prints as 300 zeros and a
//! one; [`compact_numbers`] rewrites such long decimal numbers in a finished message in
//! scientific notation (`1e-300`), and leaves every other number and word as it is.

/// Longest decimal number (digits and a point) kept as it is written.
const LONGEST_PLAIN: usize = 16;

/// `text` with every decimal number longer than 16 characters (huge or tiny values written
/// out in full) rewritten in scientific notation where that is shorter (the shortest form
/// that reads back the same value).
pub fn compact_numbers(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < bytes.len() {
        let starts_number = bytes[i].is_ascii_digit()
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'));
        if !starts_number {
            let c = text[i..].chars().next().expect("a char at a char boundary");
            out.push(c);
            i += c.len_utf8();
            continue;
        }
        let mut end = i;
        while end < bytes.len() && (bytes[end].is_ascii_digit() || bytes[end] == b'.') {
            end += 1;
        }
        // (a number that runs into a word or an exponent is left alone)
        let followed =
            end < bytes.len() && (bytes[end].is_ascii_alphabetic() || bytes[end] == b'_');
        let token = &text[i..end];
        let scientific = token
            .parse::<f64>()
            .ok()
            .filter(|v| token.len() > LONGEST_PLAIN && !followed && v.is_finite())
            .map(|v| format!("{v:e}"))
            .filter(|s| s.len() < token.len());
        out.push_str(scientific.as_deref().unwrap_or(token));
        i = end;
    }
    out
}

/// `x` in scientific notation with at most `digits` significant digits, trailing zeros
/// dropped (`2e-3`, `1.6667e-3`): a computed value (an automatic step) in a message.
pub fn significant(x: f64, digits: usize) -> String {
    let full = format!("{:.*e}", digits.max(1) - 1, x);
    match full.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        _ => full,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn computed_values_keep_a_few_significant_digits() {
        assert_eq!(significant(2e-3, 5), "2e-3");
        assert_eq!(significant(1.0 / 600.0, 5), "1.6667e-3");
        assert_eq!(significant(3.529993525441696e-05, 5), "3.53e-5");
        assert_eq!(significant(-1250.0, 3), "-1.25e3");
        assert_eq!(significant(f64::NAN, 3), "NaN");
    }

    #[test]
    fn long_numbers_are_written_with_an_exponent() {
        let tiny = format!("dt_s = {}: {} steps", 1e-300, 1e298);
        assert_eq!(compact_numbers(&tiny), "dt_s = 1e-300: 1e298 steps");
        let mixed = format!("got {} (max {}), 10^7 steps", -1.25e-20, 123456.5);
        assert_eq!(
            compact_numbers(&mixed),
            "got -1.25e-20 (max 123456.5), 10^7 steps"
        );
        // names, short numbers, exponents and long digit runs inside words stay
        for kept in [
            "field `x2_k` = 0.001, 1e-5, 3.5e300",
            "cells 123456789012",
            "id abc12345678901234567890",
            "µm 0.5",
            "sum 0.30000000000000004",
        ] {
            assert_eq!(compact_numbers(kept), kept);
        }
    }
}

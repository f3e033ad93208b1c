//! Cutting echoed input in error messages: a value the user gave is quoted back at most
//! [`ECHO_LIMIT`] characters long (a 10 MB bad string must not become 30 MB of error output).

use std::borrow::Cow;

/// Characters of an echoed value (or of one line of a message) kept in error messages.
pub const ECHO_LIMIT: usize = 200;

/// `s` if it has at most [`ECHO_LIMIT`] characters, else its first [`ECHO_LIMIT`] characters
/// followed by `… (N more bytes)`.
pub fn cut(s: &str) -> Cow<'_, str> {
    match s.char_indices().nth(ECHO_LIMIT) {
        None => Cow::Borrowed(s),
        Some((at, _)) => Cow::Owned(format!("{}… ({} more bytes)", &s[..at], s.len() - at)),
    }
}

/// [`cut`] applied to every line of `s` (a multi-line message keeps its structure: the
/// parser's line and column, the caret, the reason).
pub fn cut_lines(s: &str) -> String {
    let mut out = String::with_capacity(s.len().min(64 * 1024));
    for (i, line) in s.split('\n').enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&cut(line));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_cut_and_short_ones_kept() {
        assert_eq!(cut("abc"), "abc");
        let long = "é".repeat(ECHO_LIMIT + 10);
        let c = cut(&long);
        assert!(c.starts_with(&"é".repeat(ECHO_LIMIT)), "{c}");
        assert!(c.ends_with("… (20 more bytes)"), "{c}");
        let text = format!("line 1\n{}\nline 3", "x".repeat(10_000_000));
        let cut = cut_lines(&text);
        assert!(cut.len() < 400, "{}", cut.len());
        assert!(
            cut.starts_with("line 1\nxxx") && cut.ends_with("bytes)\nline 3"),
            "{cut}"
        );
    }
}

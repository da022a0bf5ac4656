//! Text from outside (file names, DEF names, metadata, source lines in diagnostics) made inert before it
//! is shown: a terminal acts on control characters and escape sequences, and a file could set the
//! window title, write to the clipboard (OSC 52) or reorder what the user reads (bidirectional
//! overrides). Each such character is shown as a visible escape instead, as rustc and ripgrep do. Every
//! output path, the command line's and the application's, goes through this one function.

use std::borrow::Cow;

/// Whether a character would act on the terminal (or on how the line reads) rather than show.
pub fn is_active(c: char) -> bool {
    matches!(c,
        '\u{0}'..='\u{8}' | '\u{b}'..='\u{1f}' | '\u{7f}'..='\u{9f}'
        // Bidirectional embeddings, overrides and isolates (the "Trojan Source" characters).
        | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{200e}' | '\u{200f}' | '\u{61c}')
}

/// `s` with every active character shown as `\u{..}` (`\t` and `\n` kept: they only move the cursor
/// forward and down).
pub fn inert(s: &str) -> Cow<'_, str> {
    if !s.chars().any(is_active) {
        return Cow::Borrowed(s);
    }
    Cow::Owned(s.chars().map(|c| if is_active(c) { format!("\\u{{{:x}}}", c as u32) } else { c.to_string() }).collect())
}

/// The same for text that must stay on one line (a name in a list): newlines and tabs shown too.
pub fn inert_line(s: &str) -> Cow<'_, str> {
    // Printable ASCII, what nearly every name is, is seen a byte at a time (a listing of a library
    // passes 400,000 texts here).
    if s.bytes().all(|b| (0x20..0x7f).contains(&b))
        || !s.chars().any(|c| is_active(c) || c == '\n' || c == '\t' || c == '\r')
    {
        return Cow::Borrowed(s);
    }
    Cow::Owned(
        s.chars()
            .map(|c| match c {
                '\n' => "\\n".to_string(),
                '\t' => "\\t".to_string(),
                c if is_active(c) || c == '\r' => format!("\\u{{{:x}}}", c as u32),
                c => c.to_string(),
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_escapes_c1_and_bidi_overrides_are_shown_not_done() {
        assert_eq!(inert("DEF A\u{1b}]0;pwned\u{7} Group"), "DEF A\\u{1b}]0;pwned\\u{7} Group");
        assert_eq!(inert("a\u{9b}31mb"), "a\\u{9b}31mb", "C1 CSI");
        assert_eq!(inert("\u{1b}]52;c;ZXZpbA==\u{7}"), "\\u{1b}]52;c;ZXZpbA==\\u{7}", "OSC 52");
        assert_eq!(inert("x\u{202e}gnp.exe"), "x\\u{202e}gnp.exe");
        assert_eq!(inert("nul\u{0}byte\u{7f}"), "nul\\u{0}byte\\u{7f}");
        assert!(matches!(inert("plain text, é, 日本, ⠿"), Cow::Borrowed(_)), "ordinary text is not copied");
        assert_eq!(inert("two\nlines\tand a tab"), "two\nlines\tand a tab");
        assert_eq!(inert_line("two\nlines\r"), "two\\nlines\\u{d}");
    }
}

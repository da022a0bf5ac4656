//! Keystroke scripts (`tests/keys/*.keys`): what a user types, a line a step. Text is typed as it
//! stands; `<Enter>`, `<Esc>`, `<Tab>` and `<BS>` (or `<BS*n>`, n backspaces) are those keys; a line
//! starting with `#` is a comment, and whitespace at either end of a line is not typed.

#[derive(Debug, Clone, PartialEq)]
pub enum Key {
    Char(char),
    Enter,
    Esc,
    Tab,
    Backspace,
}

/// The keys of a script, in order.
pub fn parse(script: &str) -> Vec<Key> {
    let mut out = Vec::new();
    for line in script.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')) {
        let mut rest = line;
        while !rest.is_empty() {
            if let Some(after) = rest.strip_prefix('<')
                && let Some(end) = after.find('>')
            {
                let (name, times) = match after[..end].split_once('*') {
                    Some((n, k)) => (n, k.parse().unwrap_or(1)),
                    None => (&after[..end], 1),
                };
                let key = match name {
                    "Enter" => Some(Key::Enter),
                    "Esc" => Some(Key::Esc),
                    "Tab" => Some(Key::Tab),
                    "BS" => Some(Key::Backspace),
                    _ => None,
                };
                if let Some(k) = key {
                    out.extend(std::iter::repeat_n(k, times));
                    rest = &after[end + 1..];
                    continue;
                }
            }
            let c = rest.chars().next().unwrap();
            out.push(Key::Char(c));
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

/// How many statements a script says it makes: its comments that start with a number (`# 3 EDIT …`).
pub fn meant(script: &str) -> usize {
    let numbered =
        |l: &&str| l.trim_start().strip_prefix("# ").is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit()));
    script.lines().filter(numbered).count()
}

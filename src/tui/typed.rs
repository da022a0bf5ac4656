//! Keys typed while the terminal was being asked what it can draw: they came with its answer, before
//! crossterm reads the terminal, and are given to the key loop from here so that none is lost. Only
//! what a person types in that first moment needs reading: characters, Enter, Tab, Backspace, Esc,
//! control letters, arrows and the keys of the editing block.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

pub fn keys(bytes: &[u8]) -> Vec<KeyEvent> {
    let text = String::from_utf8_lossy(bytes);
    let mut chars = text.chars().peekable();
    let mut out = Vec::new();
    let key = |code| KeyEvent::new(code, KeyModifiers::NONE);
    while let Some(c) = chars.next() {
        let ev = match c {
            '\r' | '\n' => key(KeyCode::Enter),
            '\t' => key(KeyCode::Tab),
            '\u{7f}' | '\u{8}' => key(KeyCode::Backspace),
            '\u{1b}' if chars.peek() == Some(&'[') => {
                chars.next();
                let mut seq = String::new();
                while let Some(&n) = chars.peek() {
                    chars.next();
                    seq.push(n);
                    if ('\u{40}'..='\u{7e}').contains(&n) {
                        break;
                    }
                }
                match seq.as_str() {
                    "A" => key(KeyCode::Up),
                    "B" => key(KeyCode::Down),
                    "C" => key(KeyCode::Right),
                    "D" => key(KeyCode::Left),
                    "H" | "1~" => key(KeyCode::Home),
                    "F" | "4~" => key(KeyCode::End),
                    "5~" => key(KeyCode::PageUp),
                    "6~" => key(KeyCode::PageDown),
                    "3~" => key(KeyCode::Delete),
                    "Z" => KeyEvent::new(KeyCode::BackTab, KeyModifiers::SHIFT),
                    _ => continue,
                }
            }
            '\u{1b}' => key(KeyCode::Esc),
            c @ '\u{1}'..='\u{1a}' => KeyEvent::new(KeyCode::Char((b'a' + c as u8 - 1) as char), KeyModifiers::CONTROL),
            c if c.is_control() => continue,
            c => key(KeyCode::Char(c)),
        };
        out.push(ev);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_a_person_types_first_reads_as_its_keys() {
        let k = keys(b"2?\x1b[Aq\r\x12\x1b");
        let codes: Vec<(KeyCode, KeyModifiers)> = k.iter().map(|e| (e.code, e.modifiers)).collect();
        assert_eq!(
            codes,
            [
                (KeyCode::Char('2'), KeyModifiers::NONE),
                (KeyCode::Char('?'), KeyModifiers::NONE),
                (KeyCode::Up, KeyModifiers::NONE),
                (KeyCode::Char('q'), KeyModifiers::NONE),
                (KeyCode::Enter, KeyModifiers::NONE),
                (KeyCode::Char('r'), KeyModifiers::CONTROL),
                (KeyCode::Esc, KeyModifiers::NONE),
            ]
        );
    }
}

//! Typing into a line: the `:` line, a prompt, a picker's filter. The keys a shell's line takes:
//! characters, Backspace, Ctrl-U (the whole line, as a prompt offers the value there to change) and
//! Ctrl-W (the last word).

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// Applies `ev` to `text`; `false` when it is no key of typing (for the caller to handle).
pub fn edit(text: &mut String, ev: &KeyEvent) -> bool {
    let ctrl = ev.modifiers.contains(KeyModifiers::CONTROL);
    match ev.code {
        KeyCode::Backspace => {
            text.pop();
        }
        KeyCode::Char('u') if ctrl => text.clear(),
        KeyCode::Char('w') if ctrl => {
            let kept = text.trim_end().rfind(char::is_whitespace).map_or(0, |k| k + 1);
            text.truncate(kept);
        }
        KeyCode::Char(c) if !ctrl => text.push(c),
        _ => return false,
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode, m: KeyModifiers) -> KeyEvent {
        KeyEvent::new(code, m)
    }

    #[test]
    fn a_line_is_typed_as_a_shell_types_it() {
        let mut t = String::from("1");
        assert!(edit(&mut t, &key(KeyCode::Char('0'), KeyModifiers::NONE)));
        assert_eq!(t, "10");
        assert!(edit(&mut t, &key(KeyCode::Char('u'), KeyModifiers::CONTROL)));
        assert_eq!(t, "");
        t.push_str("EDIT dog POSITION ");
        assert!(edit(&mut t, &key(KeyCode::Char('w'), KeyModifiers::CONTROL)));
        assert_eq!(t, "EDIT dog ");
        assert!(edit(&mut t, &key(KeyCode::Backspace, KeyModifiers::NONE)));
        assert_eq!(t, "EDIT dog");
        assert!(edit(&mut t, &key(KeyCode::Char('w'), KeyModifiers::CONTROL)));
        assert_eq!(t, "EDIT ");
        // Other keys are the caller's.
        assert!(!edit(&mut t, &key(KeyCode::Char('r'), KeyModifiers::CONTROL)));
        assert!(!edit(&mut t, &key(KeyCode::Tab, KeyModifiers::NONE)));
        assert_eq!(t, "EDIT ");
    }
}

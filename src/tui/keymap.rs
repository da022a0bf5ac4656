//! The keys of the commands: the defaults of [`COMMANDS`], overridden command by command by a TOML
//! file (yazi's and helix's way). A section a view (`[global]`, `[query]`, `[scene_graph]` …), a line a
//! command, its key or keys:
//!
//! ```toml
//! [global]
//! undo = ["u", "C-z"]
//! [scene_graph]
//! delete = "x"
//! ```
//! A command not named keeps its keys. A mistake (an unknown section, command or key, a key given two
//! commands of one view) is an error naming the line, with the closest name where there is one.

use animdb::diagnostic::{Diagnostic, Place, toml_place};
use crossterm::event::KeyEvent;

use super::app::Tab;
use super::commands::{COMMANDS, Command, Scope, matches};

/// Keys as [`Command::keys`] writes them besides a single character.
const NAMED: &[&str] = &[
    "Enter",
    "Esc",
    "Tab",
    "BackTab",
    "Space",
    "Up",
    "Down",
    "Left",
    "Right",
    "PageUp",
    "PageDown",
    "Backspace",
    "Home",
    "End",
];

#[derive(Debug, Clone, PartialEq)]
pub struct Keymap {
    /// The keys of `COMMANDS[k]`.
    keys: Vec<Vec<String>>,
}

impl Default for Keymap {
    fn default() -> Keymap {
        Keymap { keys: COMMANDS.iter().map(|c| c.keys.iter().map(|k| k.to_string()).collect()).collect() }
    }
}

/// The section of a scope in a keymap file.
pub fn section(scope: Scope) -> &'static str {
    match scope {
        Scope::Global => "global",
        Scope::View(tab) => match tab {
            Tab::Query => "query",
            Tab::SceneGraph => "scene_graph",
            Tab::Metadata => "metadata",
            Tab::Adjust => "adjust",
            Tab::Timeline => "timeline",
            Tab::Retarget => "retarget",
            Tab::Mapping => "mapping",
            Tab::Vrml => "vrml",
            Tab::Database => "database",
        },
    }
}

fn scopes() -> impl Iterator<Item = Scope> {
    std::iter::once(Scope::Global).chain(Tab::ALL.into_iter().map(Scope::View))
}

fn valid(key: &str) -> bool {
    let one = |s: &str| s.chars().count() == 1 && !s.starts_with(char::is_whitespace);
    NAMED.contains(&key) || one(key) || key.strip_prefix("C-").is_some_and(one)
}

impl Keymap {
    /// The keys of a command of the list.
    pub fn keys(&self, cmd: &Command) -> &[String] {
        let k = COMMANDS.iter().position(|c| c == cmd).unwrap_or(0);
        &self.keys[k]
    }

    /// The command a key runs in `tab`: the view's own first, then the global ones.
    pub fn lookup(&self, tab: Tab, ev: &KeyEvent) -> Option<&'static Command> {
        let find = |scope: Scope| {
            COMMANDS.iter().zip(&self.keys).find(|(c, keys)| c.scope == scope && keys.iter().any(|k| matches(k, ev)))
        };
        find(Scope::View(tab)).or_else(|| find(Scope::Global)).map(|(c, _)| c)
    }

    /// The defaults overridden by the file `text` (`origin` names it in errors).
    pub fn from_toml(text: &str, origin: &str) -> Result<Keymap, Box<Diagnostic>> {
        let at = |place: Place, msg: String| Box::new(Diagnostic::error(msg).origin(origin).place(place));
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            let place = toml_place::of_error(text, &e).unwrap_or_else(|| toml_place::of_key(text, None, ""));
            at(place, e.message().to_string())
        })?;
        let mut map = Keymap::default();
        let suggest = |name: &str, among: Vec<&'static str>| {
            animdb::vrml::error::suggest(name, among).map(|s| format!("; did you mean {s}?")).unwrap_or_default()
        };
        for (sec, body) in &table {
            let place = toml_place::of_key(text, None, sec);
            let Some(scope) = scopes().find(|s| section(*s) == sec) else {
                let msg = format!("no view [{sec}]{}", suggest(sec, scopes().map(section).collect()));
                return Err(at(place, msg));
            };
            let toml::Value::Table(body) = body else {
                return Err(at(place, format!("{sec} must be a section: [{sec}]")));
            };
            for (name, keys) in body {
                let place = toml_place::of_key(text, Some(sec), name);
                let Some(k) = COMMANDS.iter().position(|c| c.scope == scope && c.name == name) else {
                    let here = COMMANDS.iter().filter(|c| c.scope == scope).map(|c| c.name).collect();
                    return Err(at(place, format!("no command {name} in [{sec}]{}", suggest(name, here))));
                };
                let keys: Vec<String> = match keys {
                    toml::Value::String(s) => vec![s.clone()],
                    toml::Value::Array(a) if a.iter().all(toml::Value::is_str) => {
                        a.iter().filter_map(|v| v.as_str().map(str::to_string)).collect()
                    }
                    _ => return Err(at(place, format!("{name}: a key (\"x\") or a list of keys ([\"x\", \"C-x\"])"))),
                };
                if let Some(bad) = keys.iter().find(|k| !valid(k)) {
                    let msg = format!(
                        "{bad:?} is not a key: one character, C-<character> (Ctrl), or one of {}",
                        NAMED.join(", ")
                    );
                    return Err(at(place, msg));
                }
                map.keys[k] = keys;
            }
        }
        map.check().map_err(|m| at(toml_place::of_key(text, None, ""), m))?;
        Ok(map)
    }

    /// No key runs two commands of one view (a view's key may shadow a global one).
    fn check(&self) -> Result<(), String> {
        for scope in scopes() {
            let mut seen: Vec<(&str, &str)> = Vec::new();
            for (c, keys) in COMMANDS.iter().zip(&self.keys).filter(|(c, _)| c.scope == scope) {
                for k in keys {
                    if let Some((_, other)) = seen.iter().find(|(s, _)| s == k) {
                        return Err(format!("{k} is bound to both {other} and {} in [{}]", c.name, section(scope)));
                    }
                    seen.push((k, c.name));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use animdb::diagnostic::Form;
    use crossterm::event::{KeyCode, KeyModifiers};

    fn key(c: char) -> KeyEvent {
        KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE)
    }

    #[test]
    fn the_defaults_bind_no_key_twice_in_one_view() {
        assert_eq!(Keymap::default().check(), Ok(()));
    }

    #[test]
    fn keys_are_found_by_view_then_globally() {
        let m = Keymap::default();
        assert_eq!(m.lookup(Tab::SceneGraph, &key('d')).unwrap().name, "delete");
        assert_eq!(m.lookup(Tab::Query, &key('d')), None);
        assert_eq!(m.lookup(Tab::Vrml, &key('n')).unwrap().name, "next_match");
        assert_eq!(m.lookup(Tab::SceneGraph, &key('n')).unwrap().name, "new_scene");
        assert_eq!(m.lookup(Tab::Query, &key('q')).unwrap().name, "quit");
        let ctrl_r = KeyEvent::new(KeyCode::Char('r'), KeyModifiers::CONTROL);
        assert_eq!(m.lookup(Tab::Query, &ctrl_r).unwrap().name, "redo");
    }

    #[test]
    fn a_file_overrides_what_it_names_and_nothing_else() {
        let m = Keymap::from_toml("[global]\nundo = [\"u\", \"C-z\"]\n[scene_graph]\ndelete = \"x\"\n", "keys.toml")
            .unwrap();
        let ctrl_z = KeyEvent::new(KeyCode::Char('z'), KeyModifiers::CONTROL);
        assert_eq!(m.lookup(Tab::Query, &ctrl_z).unwrap().name, "undo");
        assert_eq!(m.lookup(Tab::SceneGraph, &key('x')).unwrap().name, "delete");
        assert_eq!(m.lookup(Tab::SceneGraph, &key('d')), None, "d no longer deletes");
        assert_eq!(m.lookup(Tab::SceneGraph, &key('e')).unwrap().name, "extract", "the rest keep their keys");
    }

    #[test]
    fn mistakes_name_their_line_and_the_closest_name() {
        let err = |t: &str| Keymap::from_toml(t, "keys.toml").unwrap_err().render(Form::Line);
        assert_eq!(
            err("[global]\nundo = \"u\"\n\n[scene_grap]\n"),
            "keys.toml:4:2: error: no view [scene_grap]; did you mean scene_graph?"
        );
        assert_eq!(
            err("[scene_graph]\n# x\ndelet = \"x\"\n"),
            "keys.toml:3:1: error: no command delet in [scene_graph]; did you mean delete?"
        );
        assert!(err("[global]\nundo = \"Ctrl-z\"\n").starts_with("keys.toml:2:1: error: \"Ctrl-z\" is not a key"));
        assert!(err("[global]\nundo = 3\n").starts_with("keys.toml:2:1: error: undo: a key"));
        assert_eq!(
            err("[global]\nundo = \"q\"\n"),
            "keys.toml:1:1: error: q is bound to both undo and quit in [global]"
        );
        assert!(err("[global\n").starts_with("keys.toml:1:"), "{}", err("[global\n"));
        // Drawn in full, the line is quoted and the name marked.
        let full = Keymap::from_toml("[scene_graph]\ndelet = \"x\"\n", "keys.toml").unwrap_err().to_string();
        assert!(
            full.contains("--> keys.toml:2:1") && full.contains("2 | delet = \"x\"") && full.contains("^^^^^"),
            "{full}"
        );
    }
}

#[cfg(test)]
mod fuzz {
    use proptest::prelude::*;

    const TOKENS: &[&str] = &[
        "[global]\n",
        "[scene_graph]\n",
        "[query]\n",
        "[nosuch]\n",
        "undo = ",
        "delete = ",
        "quit = ",
        "nosuch = ",
        "\"x\"",
        "\"C-z\"",
        "\"F13\"",
        "[\"u\", \"C-z\"]",
        "[1, 2]",
        " = ",
        "=",
        "\"",
        "[",
        "]",
        "\n",
        "é",
        "\u{0}",
    ];

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

        /// A keymap file of random tokens reads, or is refused at a line of the file named first.
        #[test]
        fn a_keymap_of_random_tokens_reads_or_is_refused_at_a_line(toks in proptest::collection::vec(0..TOKENS.len(), 0..30)) {
            let text: String = toks.iter().map(|t| TOKENS[*t]).collect();
            if let Err(e) = super::Keymap::from_toml(&text, "keys.toml") {
                let e = e.render(animdb::diagnostic::Form::Line);
                let line: usize = e
                    .strip_prefix("keys.toml:")
                    .and_then(|r| r.split(':').next())
                    .and_then(|n| n.parse().ok())
                    .unwrap_or_else(|| panic!("not located: {e}"));
                // The end of a file that ends with a newline is the line after its last.
                prop_assert!(line >= 1 && line <= text.lines().count() + 1, "{e} in {text:?}");
            }
        }
    }
}

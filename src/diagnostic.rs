//! One way to show what is wrong with an input, whatever the input: a VRML97 or BVH file, a statement
//! of the operation language, a query, a keymap, a theme. Every error and warning becomes a
//! [`Diagnostic`] and is drawn by one renderer, annotate-snippets (rustc's own), so that all of them
//! read alike: the message, `--> file:line:column`, the line quoted with the place marked, a help.
//!
//! Text from the input (the quoted line, names in messages) is made inert ([`crate::text::inert`])
//! before it is drawn: a diagnostic never carries a file's escape sequences to a terminal.

use std::fmt;

use annotate_snippets::{AnnotationKind, Group, Level, Renderer, Snippet};

use crate::text::inert;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
}

/// How many characters of a line are kept on either side of a place: enough for any terminal's
/// width, and a line of a hundred megabytes costs no more.
const AROUND: usize = 160;

/// A line of an input as a diagnostic quotes it: the whole line, or of a long line the part around
/// the place, with how many characters were cut before it (so that columns stay the line's own).
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize)]
pub struct Excerpt {
    pub text: String,
    pub skipped: usize,
}

impl Excerpt {
    /// The line `src[line_start..]` up to its end, around the byte `at` of it.
    pub fn of_line(src: &[u8], line_start: usize, at: usize) -> Excerpt {
        let at = at.clamp(line_start, src.len());
        let line_end = src[at..]
            .iter()
            .take(AROUND * 4)
            .position(|&b| b == b'\n')
            .map_or_else(|| (at + AROUND * 4).min(src.len()), |p| at + p);
        let before = String::from_utf8_lossy(&src[line_start..at]);
        let chars_before = before.chars().count();
        let keep_before: String = before.chars().skip(chars_before.saturating_sub(AROUND)).collect();
        let after: String = String::from_utf8_lossy(&src[at..line_end]).chars().take(AROUND).collect();
        Excerpt {
            text: format!("{keep_before}{after}").trim_end_matches('\r').to_string(),
            skipped: chars_before.saturating_sub(AROUND),
        }
    }

    /// A line given whole (a statement's, a query's).
    pub fn whole(text: &str) -> Excerpt {
        Excerpt { text: text.trim_end_matches(['\r', '\n']).to_string(), skipped: 0 }
    }
}

/// Where in the input: a line and column (from 1, columns in characters), how many characters the
/// mark covers, the line, and what the mark says.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Place {
    pub line: usize,
    pub col: usize,
    pub len: usize,
    pub excerpt: Excerpt,
    pub label: Option<String>,
}

impl Place {
    /// A place whose mark covers the word at `col` (a name, a number), or one character.
    pub fn at(line: usize, col: usize, excerpt: Excerpt) -> Place {
        let from = col.saturating_sub(1).saturating_sub(excerpt.skipped);
        let word = |c: char| c.is_alphanumeric() || "_-+.".contains(c);
        let len = excerpt.text.chars().skip(from).take_while(|&c| word(c)).count().max(1);
        Place { line, col, len, excerpt, label: None }
    }

    pub fn len(mut self, len: usize) -> Place {
        self.len = len.max(1);
        self
    }

    pub fn label(mut self, label: impl Into<String>) -> Place {
        self.label = Some(label.into());
        self
    }
}

#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Diagnostic {
    pub severity: Severity,
    pub message: String,
    /// What the input is: a file's path, `<stdin>`, `query`, a script's name.
    pub origin: Option<String>,
    pub place: Option<Place>,
    pub help: Option<String>,
    /// More to know (`in: <the statement>`).
    pub notes: Vec<String>,
}

/// How a diagnostic is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// The message, where, the line quoted with its mark, the help: for a terminal or a log.
    Full { width: usize },
    /// One line, `file:line:col: error: message (help)`: a status bar, a list of many.
    Line,
}

impl Diagnostic {
    pub fn error(message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            message: message.into(),
            origin: None,
            place: None,
            help: None,
            notes: Vec::new(),
        }
    }

    pub fn warning(message: impl Into<String>) -> Diagnostic {
        Diagnostic { severity: Severity::Warning, ..Diagnostic::error(message) }
    }

    pub fn origin(mut self, origin: impl Into<String>) -> Diagnostic {
        self.origin = Some(origin.into());
        self
    }

    pub fn place(mut self, place: Place) -> Diagnostic {
        self.place = Some(place);
        self
    }

    pub fn help(mut self, help: Option<impl Into<String>>) -> Diagnostic {
        self.help = help.map(Into::into);
        self
    }

    pub fn note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(note.into());
        self
    }

    /// `file:line:col`, or what of it is known.
    pub fn location(&self) -> Option<String> {
        match (&self.origin, &self.place) {
            (Some(o), Some(p)) => Some(format!("{o}:{}:{}", p.line, p.col)),
            (None, Some(p)) => Some(format!("{}:{}", p.line, p.col)),
            (Some(o), None) => Some(o.clone()),
            (None, None) => None,
        }
    }

    pub fn render(&self, form: Form) -> String {
        let word = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        let message = shortened(&inert(&self.message));
        if form == Form::Line {
            let help = self.help.as_deref().map(|h| format!(" ({})", inert(h))).unwrap_or_default();
            return match self.location() {
                Some(at) => format!("{}: {word}: {message}{help}", inert(&at)),
                None => format!("{word}: {message}{help}"),
            };
        }
        let Form::Full { width } = form else { unreachable!() };
        let level = match self.severity {
            Severity::Error => Level::ERROR,
            Severity::Warning => Level::WARNING,
        };
        let origin = self.origin.as_deref().map(inert);
        // Without a place, the input is named in the message itself.
        let title = match (&origin, &self.place) {
            (Some(o), None) => format!("{o}: {message}"),
            _ => message.to_string(),
        };
        let mut group = Group::with_title(level.primary_title(title));
        let source;
        let label;
        if let Some(p) = &self.place {
            // The line as drawn: inert, and padded where a long line was cut, so that the column the
            // renderer counts is the line's own.
            let mut chars: Vec<char> = p.excerpt.text.chars().collect();
            let from = p.col.saturating_sub(1).saturating_sub(p.excerpt.skipped);
            // A place past the end of its line (the end of the file) is marked where it is.
            chars.resize(chars.len().max(from + 1), ' ');
            let to = (from + p.len).min(chars.len());
            let piece = |a: usize, b: usize| inert(&chars[a..b].iter().collect::<String>()).into_owned();
            let (pre, mid, post) = (piece(0, from), piece(from, to), piece(to, chars.len()));
            source = format!("{}{pre}{mid}{post}", " ".repeat(p.excerpt.skipped));
            let start = p.excerpt.skipped + pre.len();
            let span = start..start + mid.len();
            label = p.label.as_deref().map(|l| inert(l).into_owned());
            let mut annotation = AnnotationKind::Primary.span(span);
            if let Some(l) = &label {
                annotation = annotation.label(l.as_str());
            }
            let snippet = Snippet::source(source.as_str())
                .line_start(p.line)
                .path(origin.as_deref().unwrap_or("<input>").to_string())
                .annotation(annotation);
            group = group.element(snippet);
        }
        let help = self.help.as_deref().map(|h| inert(h).into_owned());
        if let Some(h) = &help {
            group = group.element(Level::HELP.message(h.as_str()));
        }
        let notes: Vec<String> = self.notes.iter().map(|n| inert(n).into_owned()).collect();
        for n in &notes {
            group = group.element(Level::NOTE.message(n.as_str()));
        }
        Renderer::plain().term_width(width).render(&[group])
    }
}

/// A message past a few lines' length (a forty-thousand-character name in it) with its middle
/// left out: the quoted line shows the place whole.
fn shortened(message: &str) -> String {
    const MOST: usize = 400;
    let n = message.chars().count();
    if n <= MOST {
        return message.to_string();
    }
    let head: String = message.chars().take(MOST / 2).collect();
    let tail: String = message.chars().skip(n - MOST / 4).collect();
    format!("{head}… ({} characters) …{tail}", n - MOST / 2 - MOST / 4)
}

/// The width full diagnostics are drawn for where nobody says: a common terminal's.
pub const WIDTH: usize = 100;

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(Form::Full { width: WIDTH }))
    }
}

/// Places in a TOML file (a keymap, a theme), found from what the file says.
pub mod toml_place {
    use super::{Excerpt, Place};

    /// Where a syntax error of the TOML reader is.
    pub fn of_error(text: &str, e: &toml::de::Error) -> Option<Place> {
        let span = e.span()?;
        let (line, col, excerpt) = crate::vrml::error::locate(text.as_bytes(), span.start);
        let len = text.get(span.clone()).map_or(1, |s| s.lines().next().unwrap_or("").chars().count());
        Some(Place::at(line, col, excerpt).len(len))
    }

    /// Where `key =` is written under `[section]` (`Some("")`: before any section), or with no
    /// section the `[key]` header itself; the file's first line when neither is found.
    pub fn of_key(text: &str, section: Option<&str>, key: &str) -> Place {
        let mut inside = section == Some("");
        for (k, line) in text.lines().enumerate() {
            let t = line.trim();
            let found = if let Some(h) = t.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
                inside = section == Some(h.trim());
                section.is_none() && h.trim() == key
            } else {
                inside && section.is_some() && t.split('=').next().map(str::trim) == Some(key)
            };
            if found {
                let col = line.find(key).map_or(1, |b| line[..b].chars().count() + 1);
                return Place::at(k + 1, col, Excerpt::whole(line)).len(key.chars().count());
            }
        }
        Place::at(1, 1, Excerpt::whole(text.lines().next().unwrap_or("")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn use_bal() -> Diagnostic {
        Diagnostic::error("`USE Bal`: no node DEFined before this point has that name")
            .origin("use.wrl")
            .place(Place::at(3, 22, Excerpt::whole("Group { children USE Bal }")))
            .help(Some("did you mean `Ball`?"))
    }

    #[test]
    fn full_form_marks_the_word_and_ends_with_the_help() {
        let text = use_bal().to_string();
        let want = "error: `USE Bal`: no node DEFined before this point has that name\n \
                    --> use.wrl:3:22\n  |\n3 | Group { children USE Bal }\n  |                      ^^^\n  |\n  \
                    = help: did you mean `Ball`?";
        assert_eq!(text, want);
    }

    #[test]
    fn line_form_is_one_line() {
        assert_eq!(
            use_bal().render(Form::Line),
            "use.wrl:3:22: error: `USE Bal`: no node DEFined before this point has that name (did you mean `Ball`?)"
        );
    }

    #[test]
    fn a_long_line_is_cut_around_the_place_and_the_column_is_the_line_s() {
        let line = format!("{}translation 1 2 x }}{}", "a ".repeat(3000), " b".repeat(3000));
        let at = line.find('x').unwrap();
        let e = Excerpt::of_line(line.as_bytes(), 0, at);
        assert!(e.text.len() <= 2 * AROUND + 1 && e.skipped > 0);
        let d = Diagnostic::warning("expected a number").origin("long.wrl").place(Place::at(12, at + 1, e));
        let text = d.render(Form::Full { width: 80 });
        assert!(text.contains(&format!("--> long.wrl:12:{}", at + 1)), "{text}");
        let lines: Vec<&str> = text.lines().collect();
        let quoted = lines.iter().find(|l| l.starts_with("12 |")).unwrap();
        let mark = lines.iter().find(|l| l.trim_end().ends_with('^')).unwrap();
        assert_eq!(quoted.chars().nth(mark.find('^').unwrap()), Some('x'), "{text}");
        assert!(lines.iter().all(|l| l.chars().count() <= 80), "{text}");
    }

    #[test]
    fn nothing_of_the_input_reaches_the_terminal_raw() {
        let d = Diagnostic::error("bad name `\u{1b}[31mX`").origin("f\u{7}.wrl").place(Place::at(
            1,
            7,
            Excerpt::whole("DEF A\u{1b}[2J B {}"),
        ));
        for form in [Form::Line, Form::Full { width: 80 }] {
            let text = d.render(form);
            assert!(!text.contains('\u{1b}') && !text.contains('\u{7}'), "{text:?}");
        }
    }

    #[test]
    fn an_error_at_the_end_of_the_file_is_marked_after_the_last_line() {
        let d = Diagnostic::error("unexpected end of file").origin("t.wrl").place(Place::at(
            4,
            8,
            Excerpt::whole("Group {"),
        ));
        let text = d.to_string();
        assert!(text.contains("--> t.wrl:4:8") && text.contains("4 | Group {"), "{text}");
        assert!(text.lines().any(|l| l.ends_with('^')), "{text}");
    }

    #[test]
    fn toml_keys_are_found_under_their_section() {
        let text = "[global]\nundo = \"u\"\n\n[scene_graph]\n  delet = \"x\"\n";
        let p = toml_place::of_key(text, Some("scene_graph"), "delet");
        assert_eq!((p.line, p.col, p.len), (5, 3, 5));
        assert_eq!(toml_place::of_key(text, None, "scene_graph").line, 4);
        let e = toml::from_str::<toml::Table>("a = 1\n[b\n").unwrap_err();
        assert_eq!(toml_place::of_error("a = 1\n[b\n", &e).map(|p| p.line), Some(2));
    }

    #[test]
    fn a_message_of_a_huge_name_is_shortened() {
        let name = "B".repeat(40_000);
        let d = Diagnostic::error(format!("`USE {name}`: no node has that name"));
        let text = d.render(Form::Line);
        assert!(text.len() < 600 && text.ends_with("no node has that name"), "{text}");
    }

    #[test]
    fn without_a_place_the_input_is_named_in_the_message() {
        let d = Diagnostic::error("cannot read: No such file or directory (os error 2)").origin("/x.wrl");
        assert_eq!(d.to_string(), "error: /x.wrl: cannot read: No such file or directory (os error 2)");
        assert_eq!(d.render(Form::Line), "/x.wrl: error: cannot read: No such file or directory (os error 2)");
    }
}

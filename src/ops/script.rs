//! Running a script: statements in order, each recorded in the journal, stopping at the first that
//! fails. A failure is located at the statement's line and column, and at the part of it that failed
//! (the name that is unknown), so that the CLI and the TUI can point at it.

use super::journal::Journal;
use super::parse::Located;
use super::session::{ExecError, Session};

/// A statement that ran: its result and what it had to say.
#[derive(Debug, Clone)]
pub struct Ran {
    pub line: usize,
    pub col: usize,
    pub statement: String,
    pub result: String,
    pub notes: Vec<String>,
}

/// The statement a script stopped at.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{line}:{col}: {statement}: {error}")]
pub struct StatementError {
    /// Where the statement starts.
    pub line: usize,
    pub col: usize,
    /// Its canonical text.
    pub statement: String,
    /// Where the part that failed is written (the statement's start when no single part did), and how
    /// long it is.
    pub part: (usize, usize, usize),
    pub error: ExecError,
}

impl StatementError {
    /// The error as [`crate::diagnostic`] shows it, in the script `text` called `origin`: the part
    /// that failed marked, the statement named.
    pub fn diagnostic(&self, origin: &str, text: &str) -> crate::diagnostic::Diagnostic {
        use crate::diagnostic::{Diagnostic, Excerpt, Place};
        let (l, c, n) = self.part;
        let line = text.lines().nth(l.saturating_sub(1)).unwrap_or("");
        Diagnostic::error(self.error.to_string())
            .origin(origin)
            .place(Place::at(l, c, Excerpt::whole(line)).len(n))
            .note(format!("in: {}", self.statement))
    }
}

impl ExecError {
    /// The name this error is about, as written in the statement.
    pub fn subject(&self) -> Option<&str> {
        match self {
            ExecError::Unknown { name, .. } => name.split(' ').next(),
            ExecError::Ambiguous { name, .. }
            | ExecError::WrongKind { name, .. }
            | ExecError::NotSeeded { name, .. } => Some(name),
            ExecError::WindowTooLong { .. } | ExecError::ReversedWindow { .. } => Some("WHEN"),
            _ => None,
        }
    }
}

/// Where `word` first stands as a whole word in `text`, which starts at `line`:`col`.
fn locate(text: &str, line: usize, col: usize, word: &str) -> Option<(usize, usize)> {
    let is_word = |c: char| c.is_alphanumeric() || c == '_';
    let at = text.match_indices(word).map(|(i, _)| i).find(|&i| {
        let before = text[..i].chars().next_back().is_none_or(|c| !is_word(c));
        let after = text[i + word.len()..].chars().next().is_none_or(|c| !is_word(c));
        before && after
    })?;
    let head = &text[..at];
    let newlines = head.matches('\n').count();
    let c = match head.rfind('\n') {
        Some(nl) => head[nl + 1..].chars().count() + 1,
        None => col + head.chars().count(),
    };
    Some((line + newlines, c))
}

/// Runs `statements` in order on `session`, recording each in `journal`. Stops at the first failure,
/// keeping what ran before it; `each` sees every statement that ran, as it runs.
pub fn run(
    session: &mut Session,
    journal: &mut Journal,
    statements: &[Located],
    mut each: impl FnMut(&Ran, &Session),
) -> Result<Vec<Ran>, Box<StatementError>> {
    let mut done = Vec::new();
    for s in statements {
        let text = s.statement.to_string();
        match journal.run(session, s.statement.clone()) {
            Ok(result) => {
                let ran = Ran { line: s.line, col: s.col, statement: text, result, notes: session.notes.clone() };
                each(&ran, session);
                done.push(ran);
            }
            Err(error) => {
                let part = error
                    .subject()
                    .and_then(|w| Some((locate(&s.text, s.line, s.col, w)?, w.chars().count())))
                    .map(|((l, c), n)| (l, c, n))
                    .unwrap_or((s.line, s.col, s.text.split_whitespace().next().map_or(1, |w| w.chars().count())));
                return Err(Box::new(StatementError { line: s.line, col: s.col, statement: text, part, error }));
            }
        }
    }
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::locate;

    #[test]
    fn a_part_is_found_as_a_whole_word_on_its_own_line() {
        assert_eq!(locate("EDIT sofa OF sofa_room", 3, 5, "sofa"), Some((3, 10)));
        assert_eq!(locate("EDIT sofa_x\n  OF sofa", 3, 5, "sofa"), Some((4, 6)));
        assert_eq!(locate("EDIT bed OF M", 1, 1, "sofa"), None);
    }
}

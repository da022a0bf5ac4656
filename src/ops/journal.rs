//! The statements a session ran, for undo (replay of all but the last), redo and replay from scratch.

use super::ast::Statement;
use super::session::{ExecError, Session, SharedStore};

#[derive(Debug, Clone, Default)]
pub struct Journal {
    /// What ran, in order.
    pub done: Vec<Statement>,
    /// What was undone, most recent last: redo takes from here.
    pub undone: Vec<Statement>,
}

impl Journal {
    /// Runs a statement and records it; a new statement forgets what was undone.
    pub fn run(&mut self, session: &mut Session, st: Statement) -> Result<String, ExecError> {
        let made = session.execute(&st)?;
        self.done.push(st);
        self.undone.clear();
        Ok(made)
    }

    /// The session that `statements` make from nothing.
    pub fn replay<'s>(store: SharedStore<'s>, statements: &[Statement]) -> Result<Session<'s>, ExecError> {
        let mut s = Session::new(store);
        for st in statements {
            s.execute(st)?;
        }
        Ok(s)
    }

    /// Takes back the last statement: the session becomes the replay of the others.
    pub fn undo<'s>(&mut self, store: SharedStore<'s>) -> Result<Option<Session<'s>>, ExecError> {
        let Some(last) = self.done.pop() else { return Ok(None) };
        match Self::replay(store, &self.done) {
            Ok(s) => {
                self.undone.push(last);
                Ok(Some(s))
            }
            Err(e) => {
                self.done.push(last);
                Err(e)
            }
        }
    }

    /// Runs again the last statement undone.
    pub fn redo(&mut self, session: &mut Session) -> Result<Option<String>, ExecError> {
        let Some(st) = self.undone.pop() else { return Ok(None) };
        match session.execute(&st) {
            Ok(made) => {
                self.done.push(st);
                Ok(Some(made))
            }
            Err(e) => {
                self.undone.push(st);
                Err(e)
            }
        }
    }
}

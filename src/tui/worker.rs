//! Previews off the key loop. A retarget solves inverse kinematics for every frame of a motion (tens of
//! milliseconds on Table 3's scene); run on each nudge in the key loop it would hold the next key back.
//! A thread of its own keeps a mirror of the session, made the one way a session is made, by running
//! the journal's statements on its own connection to the database, and previews there; the key loop
//! sends what to preview and draws the answer when it comes. Only the newest request is answered.
//!
//! The session itself cannot cross threads (its results are shared `Rc`s and it borrows the store);
//! statements and scenes can, so those are what go between.

use std::cell::RefCell;
use std::sync::mpsc::{self, Receiver, Sender};

use animdb::db::library::Library;
use animdb::ops::ast::Statement;
use animdb::ops::session::{Session, Value};
use animdb::scene::Scene;

/// What to preview: the statements the session has run, and the pending ones.
struct Request {
    id: u64,
    done: Vec<Statement>,
    pending: Vec<Statement>,
}

/// What pending statements would do.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// What the last makes, or where they fail.
    pub made: Result<String, String>,
    /// What the session would say of the result (a RETARGET's reach, measured on it).
    pub notes: Vec<String>,
    /// The scene they change, as it would be (none for a QUERY).
    pub scene: Option<(String, Scene)>,
}

/// An outcome, for the request `id`.
#[derive(Debug)]
pub struct Answer {
    pub id: u64,
    pub outcome: Outcome,
}

/// The statements run on a copy of `session`: what the key loop does itself where no thread is.
pub fn preview(session: &Session, pending: &[Statement]) -> Outcome {
    match session.preview_all(pending) {
        Ok((after, made)) => {
            let scene = after.current.clone().filter(|_| !matches!(pending.first(), Some(Statement::Query(_))));
            let scene = scene.and_then(|n| match after.get(&n) {
                Some(Value::Graph(g)) => Some((n, g.clone())),
                _ => None,
            });
            Outcome { made: Ok(made.last().cloned().unwrap_or_default()), notes: after.notes.clone(), scene }
        }
        Err((k, e)) if pending.len() > 1 => {
            Outcome { made: Err(format!("{}: {e}", pending[k])), notes: Vec::new(), scene: None }
        }
        Err((_, e)) => Outcome { made: Err(e.to_string()), notes: Vec::new(), scene: None },
    }
}

pub struct Worker {
    send: Sender<Request>,
    receive: Receiver<Answer>,
    next: u64,
    /// The newest request not answered yet.
    pub waiting: Option<u64>,
}

impl Worker {
    /// Starts the thread on the database at `db`.
    pub fn start(db: String) -> Worker {
        let (send, requests) = mpsc::channel::<Request>();
        let (answers, receive) = mpsc::channel::<Answer>();
        std::thread::spawn(move || serve(&db, requests, answers));
        Worker { send, receive, next: 0, waiting: None }
    }

    /// Asks for a preview; returns its id.
    pub fn ask(&mut self, done: &[Statement], pending: &[Statement]) -> u64 {
        self.next += 1;
        let id = self.next;
        let sent = self.send.send(Request { id, done: done.to_vec(), pending: pending.to_vec() });
        self.waiting = sent.is_ok().then_some(id);
        id
    }

    /// The answer to the newest request, if it has come (answers to older ones are dropped).
    pub fn answer(&mut self) -> Option<Answer> {
        let mut newest = None;
        while let Ok(a) = self.receive.try_recv() {
            if Some(a.id) == self.waiting {
                newest = Some(a);
            }
        }
        if newest.is_some() {
            self.waiting = None;
        }
        newest
    }
}

fn serve(db: &str, requests: Receiver<Request>, answers: Sender<Answer>) {
    let Ok(store) = Library::open(db, false) else { return };
    let store = RefCell::new(store);
    let mut session = Session::new(&store);
    let mut applied: Vec<Statement> = Vec::new();
    while let Ok(mut req) = requests.recv() {
        // Only the newest request matters: those behind it are stale.
        while let Ok(newer) = requests.try_recv() {
            req = newer;
        }
        // The mirror follows the journal: on from where it is, or made again after an undo.
        if !req.done.starts_with(&applied) {
            session = Session::new(&store);
            applied.clear();
        }
        let mut failed = None;
        for st in &req.done[applied.len()..] {
            if let Err(e) = session.execute(st) {
                failed = Some(format!("the session could not be followed at {st}: {e}"));
                break;
            }
            applied.push(st.clone());
        }
        let outcome = match failed {
            Some(e) => Outcome { made: Err(e), notes: Vec::new(), scene: None },
            None => preview(&session, &req.pending),
        };
        let answer = Answer { id: req.id, outcome };
        if answers.send(answer).is_err() {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use animdb::ops::parse_script;

    fn sts(text: &str) -> Vec<Statement> {
        parse_script(text).unwrap().into_iter().map(|s| s.statement).collect()
    }

    fn wait(w: &mut Worker) -> Answer {
        for _ in 0..2000 {
            if let Some(a) = w.answer() {
                return a;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        panic!("no answer");
    }

    #[test]
    fn the_mirror_follows_the_journal_and_only_the_newest_request_is_answered() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("w.db");
        let mut s = animdb::db::SqliteStore::open(&path, true).unwrap();
        animdb::sample::seed(&mut s).unwrap();
        drop(s);
        let mut w = Worker::start(path.display().to_string());
        let done = sts("OPEN Dog_kicking");
        w.ask(&done, &sts("EDIT dog POSITION (1, 0, 0) OF Dog_kicking"));
        let a = wait(&mut w);
        assert_eq!(a.outcome.made, Ok("Dog_kicking".to_string()));
        let (name, scene) = a.outcome.scene.expect("the scene as it would be");
        assert_eq!(name, "Dog_kicking");
        assert!(scene.find_def("dog").is_some());
        // Two asked at once: the first is stale and never answered.
        let first = w.ask(&done, &sts("DELETE nosuch FROM Dog_kicking"));
        let second = w.ask(&done, &sts("DELETE dog FROM Dog_kicking SAVE AS empty"));
        let a = wait(&mut w);
        assert_eq!(a.id, second);
        assert_ne!(a.id, first);
        assert_eq!(a.outcome.made, Ok("empty".to_string()));
        // The journal grows, then an undo shortens it: the mirror goes on, then is made again.
        let more = sts("OPEN Dog_kicking\nDELETE dog FROM Dog_kicking SAVE AS gone");
        let insert = sts("INSERT gone TO Dog_kicking PARENT ROOT");
        w.ask(&more, &insert);
        assert!(wait(&mut w).outcome.made.is_ok(), "gone is a result of the mirror");
        w.ask(&done, &insert);
        let e = wait(&mut w).outcome.made.unwrap_err();
        assert!(e.contains("gone"), "after the undo there is no gone: {e}");
    }
}

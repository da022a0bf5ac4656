//! The application's one state and its update function: keys become commands ([`super::commands`]),
//! commands change the state, and every change a user makes to a scene is a statement of the language,
//! shown pending in the command pane (with what it would do, from `Session::preview`) and applied by
//! the journal when accepted.

use std::cell::RefCell;
use std::path::PathBuf;

use crossterm::event::{KeyCode, KeyEvent};

use animdb::db::Store;
use animdb::db::library::Library;
use animdb::ops::ast::{Path, Statement};
use animdb::ops::journal::{Entry, Journal, Log};
use animdb::ops::parse_script;
use animdb::ops::session::{Session, Value};
use animdb::scene::Scene;

use super::commands::{self, Command};
use super::picker::{Picked, Picker};
use super::views::query::Target;
use super::views::{
    adjust::AdjustView, database::DbView, graph::GraphView, mapping::MappingView, metadata::MetadataView,
    query::QueryView, retarget::RetargetView, text::TextView, timeline::TimelineView,
};

/// How many of the library's names a Tab on the `:` line reads at most: past that many starting so,
/// it lists and counts them rather than completing.
const NAMES_READ: usize = 200;

/// The preview's turn about the vertical, as it opens and after a fit.
const YAW: f64 = 35.0 * std::f64::consts::PI / 180.0;

/// The views, in the order of their tabs: the paper's seven, then VRML text and the database.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Tab {
    Query,
    SceneGraph,
    Metadata,
    Adjust,
    Timeline,
    Retarget,
    Mapping,
    Vrml,
    Database,
}

impl Tab {
    pub const ALL: [Tab; 9] = [
        Tab::Query,
        Tab::SceneGraph,
        Tab::Metadata,
        Tab::Adjust,
        Tab::Timeline,
        Tab::Retarget,
        Tab::Mapping,
        Tab::Vrml,
        Tab::Database,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Tab::Query => "Query",
            Tab::SceneGraph => "Scene Graph",
            Tab::Metadata => "Metadata",
            Tab::Adjust => "Adjust",
            Tab::Timeline => "Timeline",
            Tab::Retarget => "Retarget",
            Tab::Mapping => "Mapping",
            Tab::Vrml => "VRML",
            Tab::Database => "Database",
        }
    }

    fn index(self) -> usize {
        Tab::ALL.iter().position(|t| *t == self).unwrap_or(0)
    }
}

/// A motion of the current scene, by the model it moves (`Scene.model`), when it plays and what
/// joints it moves: what tells two motions of one model fighting.
#[derive(Debug, Clone, PartialEq)]
struct OwnedMotion {
    owner: String,
    name: String,
    run: (f64, f64),
    moves: Vec<String>,
}

/// What a prompt's answer becomes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Asked {
    /// `SAVE current TO FILE 'answer'`.
    SaveFile,
    /// `EXTRACT node FROM current SAVE AS answer`.
    Extract,
    /// `GET motion FROM current.model SAVE AS answer`.
    Get,
    NewScene,
    Open,
    /// A value for the Query view's field `k`.
    QueryField(usize),
    /// A search of the VRML text.
    Search,
    /// A node of the Scene Graph, by name.
    Find,
    /// The pending statement's SAVE AS name.
    SaveAs,
    /// The scene to work on.
    Choose,
    /// A file to import into the database.
    Import,
    /// `attribute=weight` for the ranked query.
    Weight,
    /// `key=value` for the selected stored object.
    Attribute,
    /// A value for the focused editing view's field.
    FieldValue,
    /// The Timeline's window: two frame numbers.
    Window,
    /// The window of what the Query view uses.
    QueryWindow,
    /// A file for the session's statements.
    Script,
    /// The name the current scene is stored under, not its own (`SAVE … AS answer TO DATABASE`).
    SaveUnder,
}

impl Asked {
    pub fn label(self) -> &'static str {
        match self {
            Asked::SaveFile => "save to file",
            Asked::Extract => "extract as",
            Asked::Get => "get as",
            Asked::NewScene => "new scene",
            Asked::Open => "open scene",
            Asked::QueryField(_) => "value",
            Asked::Search => "search",
            Asked::Find => "find node",
            Asked::SaveAs => "save as",
            Asked::Choose => "work on scene",
            Asked::Import => "import file",
            Asked::Weight => "weight (attribute=w)",
            Asked::Attribute => "attribute (key=value; key= removes it)",
            Asked::FieldValue => "value",
            Asked::Window | Asked::QueryWindow => "window (from to, in frames)",
            Asked::Script => "write the statements to (.ops)",
            Asked::SaveUnder => "store it under the name",
        }
    }
}

/// What the keys go to.
#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    Normal,
    /// The `:` line: text, cursor (in characters), place in the history while browsing it.
    Line {
        text: String,
        history_at: Option<usize>,
    },
    /// A one-line question (a name for EXTRACT, a path for SAVE … TO FILE).
    Prompt {
        text: String,
        then: Asked,
    },
    /// The keys, scrolled down this many lines.
    Help(u16),
    /// A choice from a list (a scene, a parent, a model).
    Pick(super::picker::Picker),
    /// Quit although the session has changes not saved.
    ConfirmQuit,
    /// Restore a session that did not end (the first of [`App::offered`]).
    ConfirmRestore {
        path: PathBuf,
        steps: usize,
        when: Option<std::time::SystemTime>,
    },
    /// Store the current scene over a library scene of its name (a new version), or under a new name.
    ConfirmSave {
        name: String,
        version: u32,
        offered: String,
        /// The stored motions of the scene that it would store new versions of, as a message lists them.
        motions: String,
    },
    /// Remove every version of a stored object.
    ConfirmRemove {
        kind: animdb::db::Kind,
        name: String,
        /// The stored objects that contain it, as a message lists them (empty for none).
        users: String,
    },
}

/// The statements a view is building (one, or a GET and the USE of what it gets), and what they would
/// do.
#[derive(Debug, Clone, PartialEq)]
pub struct Pending {
    pub statements: Vec<Statement>,
    pub outcome: Result<String, String>,
    /// What the session would say of the result (a RETARGET's reach, measured on it).
    pub notes: Vec<String>,
    /// The preview is being worked out off the key loop; `outcome` is not known yet.
    pub previewing: bool,
}

impl Pending {
    /// As the command pane and the `:` line write them.
    pub fn text(&self) -> String {
        self.statements.iter().map(|s| s.to_string()).collect::<Vec<_>>().join("; ")
    }
}

/// A path drawn over the preview, in an ink.
pub type Trail = (Vec<animdb::scene::math::Vec3>, animdb::render::wire::Ink);

/// The Retarget view's end effector and its path over the motion before the RETARGET, at the
/// instants the trails are drawn at. Each nudge of the target draws the trails again; this part is
/// the same until the scene, the motion or the effector changes, and finding it poses the motion.
struct Ghost {
    scene: Scene,
    motion: String,
    effector: Option<String>,
    node: animdb::scene::NodeId,
    times: Vec<f64>,
    trail: Vec<animdb::scene::math::Vec3>,
}

/// An import of many files under way.
pub struct Imports {
    pub queue: std::collections::VecDeque<PathBuf>,
    pub total: usize,
    pub objects: usize,
    pub warnings: usize,
    /// Each failed file's error.
    pub failed: Vec<String>,
}

/// A statement the session accepted, with what it made and had to say.
#[derive(Debug, Clone, PartialEq)]
pub struct Accepted {
    pub text: String,
    pub made: String,
    pub notes: Vec<String>,
}

pub struct App<'s> {
    pub store: &'s RefCell<Library>,
    pub session: Session<'s>,
    pub journal: Journal,
    pub accepted: Vec<Accepted>,
    pub tab: Tab,
    pub mode: Mode,
    pub pending: Option<Pending>,
    /// The last thing to tell the user, and whether it is an error.
    pub message: Option<(String, bool)>,
    pub query: QueryView,
    pub graph: GraphView,
    pub text: TextView,
    pub db: DbView,
    pub metadata: MetadataView,
    pub adjust: AdjustView,
    pub timeline: TimelineView,
    pub retarget: RetargetView,
    pub mapping: MappingView,
    /// What the pending statements make, when it is a scene: the preview shows it before it is accepted.
    pub pending_scene: Option<(String, Scene)>,
    /// Retargeting: the end effector's path before (the ghost's ink) and after (the target's), and
    /// the point it is sent to, drawn over the preview.
    pub trails: Vec<Trail>,
    pub marker: Option<animdb::scene::math::Vec3>,
    ghost: std::cell::RefCell<Option<Ghost>>,
    pub history: Vec<String>,
    history_file: Option<PathBuf>,
    /// Statements accepted since the last SAVE.
    pub unsaved: bool,
    pub playing: bool,
    pub show_preview: bool,
    pub time: f64,
    pub yaw: f64,
    /// Closer than the fitted view by this factor.
    pub zoom: f64,
    pub quit: bool,
    /// A scene chosen to work on (`c`) that is not the session's current one: a stored scene, or an
    /// earlier result. Choosing is no statement (the statements the views build name their scene); the
    /// next accepted statement's scene takes over.
    pub shown: Option<(String, Scene)>,
    /// The Query view's selected result as a scene (a motion on its model), by its stored id.
    result: Option<(animdb::db::ObjectId, String, Scene)>,
    /// The statements a SAVE AS prompt is naming (the last one takes the name).
    staged_save_as: Option<Vec<Statement>>,
    /// Something changed since the last draw.
    pub dirty: bool,
    /// Files being imported, one a turn of the loop.
    pub imports: Option<Imports>,
    /// How the preview is drawn on this terminal.
    pub graphics: super::graphics::Graphics,
    pub keymap: super::keymap::Keymap,
    /// The preview's colours.
    pub theme: animdb::theme::Theme,
    /// The colours the terminal shows (`NO_COLOR`, `COLORTERM`).
    pub depth: animdb::render::cells::ColorDepth,
    /// The session's log on disk, appended to at every step.
    pub log: Option<Log>,
    /// Where the sessions on this library keep their logs.
    pub sessions: Option<animdb::ops::journal::Sessions>,
    /// Sessions that did not end, offered back one at a time (each held, so that no other session
    /// offers it meanwhile).
    pub offered: Vec<animdb::ops::journal::Ended>,
    /// The database's data version when the views last read it: another process's commit changes it.
    seen_version: Option<i64>,
    /// Where previews are worked out off the key loop (the application has one; tests preview in line).
    pub worker: Option<super::worker::Worker>,
}

impl<'s> App<'s> {
    pub fn new(store: &'s RefCell<Library>, history_file: Option<PathBuf>) -> App<'s> {
        let history = history_file
            .as_ref()
            .and_then(|p| std::fs::read_to_string(p).ok())
            .map(|t| t.lines().map(str::to_string).collect())
            .unwrap_or_default();
        let mut app = App {
            store,
            session: Session::new(store),
            journal: Journal::default(),
            accepted: Vec::new(),
            tab: Tab::Query,
            mode: Mode::Normal,
            pending: None,
            message: None,
            query: QueryView::default(),
            graph: GraphView::default(),
            text: TextView::default(),
            db: DbView::default(),
            metadata: MetadataView::default(),
            adjust: AdjustView::default(),
            timeline: TimelineView::default(),
            retarget: RetargetView::default(),
            mapping: MappingView::default(),
            pending_scene: None,
            trails: Vec::new(),
            marker: None,
            ghost: Default::default(),
            history,
            history_file,
            unsaved: false,
            playing: false,
            show_preview: true,
            time: 0.0,
            yaw: YAW,
            zoom: 1.0,
            quit: false,
            staged_save_as: None,
            result: None,
            shown: None,
            dirty: true,
            graphics: super::graphics::Graphics::Braille,
            keymap: Default::default(),
            theme: Default::default(),
            depth: animdb::render::cells::ColorDepth::TrueColor,
            worker: None,
            log: None,
            sessions: None,
            offered: Vec::new(),
            seen_version: None,
            imports: None,
        };
        app.refresh();
        app
    }

    /// The scene the session is working on, and its name.
    pub fn current(&self) -> Option<(&str, &Scene)> {
        if let Some((n, s)) = &self.shown {
            return Some((n, s));
        }
        let name = self.session.current.as_deref()?;
        match self.session.get(name) {
            Some(Value::Graph(g)) => Some((name, g)),
            _ => None,
        }
    }

    /// What the preview shows: in the Query view the selected result (a motion playing on its model),
    /// elsewhere the scene worked on.
    pub fn previewed(&self) -> Option<(&str, &Scene)> {
        match (&self.result, &self.pending_scene, self.tab) {
            (Some((_, n, s)), _, Tab::Query) if self.query.selected().is_some() => Some((n, s)),
            (_, Some((n, s)), _) => Some((n, s)),
            _ => self.current(),
        }
    }

    /// Reads the Query view's selected result from the database when the selection moved to another.
    fn load_result(&mut self) {
        let Some(hit) = self.query.selected() else { return };
        let (id, name) = (hit.object.id, hit.object.name.clone());
        if self.result.as_ref().is_some_and(|(had, _, _)| *had == id) {
            return;
        }
        let scene = animdb::db::export::assemble(&*self.store.borrow(), id).ok();
        self.result = scene.map(|s| (id, name, s));
        self.time = 0.0;
    }

    /// Everything the views show that the session or the database decide: worked out after each change.
    pub fn refresh(&mut self) {
        self.query.refresh(&*self.store.borrow());
        if self.tab == Tab::Database {
            self.db.refresh(&*self.store.borrow());
        } else {
            self.db.stale = true;
        }
        let current = self.current().map(|(n, s)| (n.to_string(), s.clone()));
        self.graph.refresh(current.as_ref().map(|(n, s)| (n.as_str(), s)));
        self.text.refresh(current.as_ref().map(|(_, s)| s));
        self.timeline.refresh(current.as_ref().map(|(n, s)| (n.as_str(), s)));
        // The editing views say what their target is now (a motion's length, a node's place), not what
        // it was when they opened on it.
        if let Some(m) = self.adjust.target.clone() {
            self.adjust_motion(&m);
        }
        self.metadata.refresh(current.as_ref().map(|(_, s)| s), &*self.store.borrow());
        // The database may have changed under the result shown.
        self.result = None;
        self.update_pending();
    }

    /// The statement the focused view builds now, run on a copy of the session.
    pub fn update_pending(&mut self) {
        if self.tab == Tab::Query {
            self.load_result();
        }
        let statements = match self.tab {
            Tab::Query => self.query.pending(&*self.store.borrow(), self.current().map(|(n, _)| n)),
            Tab::SceneGraph => self.graph.pending().into_iter().collect(),
            Tab::Metadata => self.metadata.pending().into_iter().collect(),
            Tab::Adjust => self.adjust.pending(),
            Tab::Timeline => self.timeline.pending().into_iter().collect(),
            Tab::Retarget => self.retarget.pending().into_iter().collect(),
            Tab::Mapping => {
                self.refresh_mapping();
                self.mapping.pending().into_iter().collect()
            }
            _ => Vec::new(),
        };
        if statements.is_empty() {
            self.pending = None;
            self.pending_scene = None;
            return;
        }
        // A query reads the database's index, which only this connection keeps up to date: it is
        // previewed here. The rest go to the worker where there is one, and the frame is drawn meanwhile.
        if let Some(w) = self.worker.as_mut().filter(|_| !matches!(statements[0], Statement::Query(_))) {
            w.ask(&self.journal.done, &statements);
            let outcome = Ok(String::new());
            self.pending = Some(Pending { statements, outcome, notes: Vec::new(), previewing: true });
            return;
        }
        let o = super::worker::preview(&self.session, &statements);
        self.show_preview_of(statements, o);
    }

    /// The pending statements with what they would do; the preview draws the scene they make.
    fn show_preview_of(&mut self, statements: Vec<Statement>, o: super::worker::Outcome) {
        self.pending_scene = o.scene;
        self.pending = Some(Pending { statements, outcome: o.made, notes: o.notes, previewing: false });
        (self.trails, self.marker) = self.retarget_overlay().unwrap_or_default();
    }

    /// In the Retarget view, where the end effector goes over the motion before and after the pending
    /// RETARGET, and the point asked for (the target's origin where it is at the contact, plus the
    /// offset, before it is brought onto the target's surface).
    fn retarget_overlay(&self) -> Option<(Vec<Trail>, Option<animdb::scene::math::Vec3>)> {
        use animdb::render::wire::Ink;
        if self.tab != Tab::Retarget {
            return None;
        }
        let (_, before) = self.current()?;
        let name = self.retarget.motion.as_deref()?.rsplit('.').next()?;
        let colors = self.theme.preview.clone();
        let mut ghost = self.ghost.borrow_mut();
        let kept = ghost
            .as_ref()
            .is_some_and(|g| g.motion == name && g.effector == self.retarget.effector && g.scene == *before);
        if !kept {
            let m = animdb::scene::motion::motions(before).into_iter().find(|m| m.name == name)?;
            let node = match &self.retarget.effector {
                Some(e) => before.find_def(e),
                None => animdb::ik::retarget::infer_end_effector(before, &m),
            }?;
            let end = animdb::render::playback::span(before, &Default::default()).map(|(_, e)| e).unwrap_or(m.duration);
            let times = animdb::render::playback::spread(0.0, end.min(60.0), 60);
            let trail = animdb::render::Preview::new(before, &colors).path_of(node, &times, &Default::default());
            *ghost = Some(Ghost {
                scene: before.clone(),
                motion: name.to_string(),
                effector: self.retarget.effector.clone(),
                node,
                times,
                trail,
            });
        }
        let Ghost { node: effector, times, trail, .. } = ghost.as_ref()?;
        let (effector, times) = (*effector, times.as_slice());
        let mut trails = vec![(trail.clone(), Ink::Ghost)];
        if let Some((_, after)) = &self.pending_scene
            && let Some(e) = before.node(effector).def.and_then(|d| after.find_def(d))
        {
            trails.push((
                animdb::render::Preview::new(after, &colors).path_of(e, times, &Default::default()),
                Ink::Target,
            ));
        }
        let marker = self.retarget.target.as_deref().filter(|t| *t != "nothing").and_then(|t| {
            let id = before.find_def(t)?;
            let at = self.retarget.contact.unwrap_or(self.time);
            let origin = animdb::render::Preview::new(before, &colors).path_of(id, &[at], &Default::default());
            let f = &self.retarget.fields;
            Some(origin[0] + animdb::scene::math::Vec3::new(f.value(0), f.value(1), f.value(2)))
        });
        Some((trails, marker))
    }

    fn say(&mut self, text: impl Into<String>, error: bool) {
        self.message = Some((text.into(), error));
    }

    /// Runs statements typed as text (the `:` line): each in turn through the journal; the first error
    /// stops them, located as `animdb run` locates it.
    pub fn run_text(&mut self, text: &str) {
        let stmts = match parse_script(text) {
            Ok(s) => s,
            Err(e) => {
                self.say(e.diagnostic("", text).render(animdb::diagnostic::Form::Line), true);
                return;
            }
        };
        for st in stmts {
            if !self.accept(st.statement) {
                return;
            }
        }
    }

    /// Runs statements for real, all or none: when one fails, those before it are undone.
    pub fn accept_all(&mut self, sts: Vec<Statement>) -> bool {
        for (k, st) in sts.into_iter().enumerate() {
            if !self.accept(st) {
                let message = self.message.take();
                for _ in 0..k {
                    self.undo();
                }
                // Half a batch is nothing to redo.
                let keep = self.journal.undone.len().saturating_sub(k);
                self.journal.undone.truncate(keep);
                self.message = message;
                return false;
            }
        }
        true
    }

    /// Runs one statement for real; true if it was accepted.
    pub fn accept(&mut self, st: Statement) -> bool {
        let text = st.to_string();
        // What changes nothing to keep leaves the session as saved (or not) as it was.
        let keeps = matches!(st, Statement::Open { .. } | Statement::OpenFile { .. } | Statement::Query(_));
        let saves = matches!(st, Statement::Save { .. });
        let logged = st.clone();
        match self.journal.run(&mut self.session, st) {
            Ok(made) => {
                // On the disk before it shows as accepted: a dropped connection loses nothing.
                self.persist(Entry::Run(logged));
                let notes = self.session.notes.clone();
                let said = if matches!(self.journal.done.last(), Some(Statement::Query(_))) {
                    format!("{} results", made.lines().count())
                } else {
                    format!("→ {}", made.lines().next().unwrap_or(""))
                };
                self.say(said, false);
                self.accepted.push(Accepted { text, made, notes });
                self.shown = None;
                // A picked target and window were for that statement; the next goes into its result.
                self.query.target = None;
                self.query.when = None;
                self.unsaved = if saves { false } else { self.unsaved || !keeps };
                self.refresh();
                true
            }
            Err(e) => {
                self.say(format!("{text}: {e}"), true);
                self.update_pending();
                false
            }
        }
    }

    fn undo(&mut self) {
        match self.journal.undo(self.store) {
            Ok(Some(s)) => {
                self.session = s;
                self.persist(Entry::Undo);
                if let Some(a) = self.accepted.pop() {
                    self.say(format!("undone: {}", a.text), false);
                }
                self.unsaved = !self.journal.done.is_empty();
                self.refresh();
            }
            Ok(None) => self.say("nothing to undo", false),
            Err(e) => self.say(format!("undo: {e}"), true),
        }
    }

    fn redo(&mut self) {
        match self.journal.redo(&mut self.session) {
            Ok(Some(made)) => {
                self.persist(Entry::Redo);
                let text = self.journal.done.last().map(|s| s.to_string()).unwrap_or_default();
                let notes = self.session.notes.clone();
                self.say(format!("redone: {text}"), false);
                self.accepted.push(Accepted { text, made, notes });
                self.unsaved = true;
                self.refresh();
            }
            Ok(None) => self.say("nothing to redo", false),
            Err(e) => self.say(format!("redo: {e}"), true),
        }
    }

    /// Appends a step to the session's log on disk; a log that cannot be written is said, once.
    fn persist(&mut self, e: Entry) {
        if let Some(log) = self.log.as_mut()
            && let Err(err) = log.append(&e)
        {
            let path = log.path.display().to_string();
            self.log = None;
            self.say(format!("the session can no longer be kept in {path}: {err}; a crash now would lose it"), true);
        }
    }

    /// Starts keeping the session in a log of its own among `sessions`, and offers back, one at a
    /// time, each session on the library that did not end.
    pub fn keep_sessions(&mut self, sessions: animdb::ops::journal::Sessions) {
        self.offered = sessions.ended();
        match sessions.start() {
            Ok(log) => self.log = Some(log),
            Err(e) => self.say(
                format!("the session cannot be kept in {}: {e}; a crash would lose it", sessions.dir.display()),
                true,
            ),
        }
        self.sessions = Some(sessions);
        self.offer_next();
    }

    /// Asks about the next session offered back, if any.
    fn offer_next(&mut self) {
        if let Some(e) = self.offered.first() {
            self.mode = Mode::ConfirmRestore { path: e.path.clone(), steps: e.steps.len(), when: e.when };
        }
    }

    /// The sessions set aside (n at the offer), offered back again (`:restore`).
    fn offer_set_aside(&mut self) {
        let aside = self.sessions.as_ref().map(|s| s.set_aside()).unwrap_or_default();
        if aside.is_empty() {
            return self.say("no session is set aside", false);
        }
        self.offered = aside;
        self.offer_next();
    }

    /// y restores the session offered, n sets it aside (`:restore` offers it again), Esc leaves it for
    /// the next start; any other key asks again. Then the next one is offered.
    fn answer_restore(&mut self, code: KeyCode) {
        let decided = match code {
            KeyCode::Char('y') | KeyCode::Char('Y') => Some(true),
            KeyCode::Char('n') | KeyCode::Char('N') => Some(false),
            KeyCode::Esc => None,
            _ => {
                self.say("y restores the session, n sets it aside (:restore brings it back), Esc decides later", false);
                return self.offer_next();
            }
        };
        if self.offered.is_empty() {
            return;
        }
        let ended = self.offered.remove(0);
        match decided {
            None => {
                self.say(
                    format!(
                        "the session is left as it was; it is offered again at the next start ({})",
                        ended.path.display()
                    ),
                    false,
                );
                drop(ended);
            }
            Some(false) => match ended.set_aside() {
                Ok(aside) => self.say(
                    format!("the earlier session is set aside in {} (:restore brings it back)", aside.display()),
                    false,
                ),
                Err(e) => self.say(format!("the earlier session could not be set aside: {e}"), true),
            },
            Some(true) => {
                self.restore(ended);
                // One session an application: the others wait, held by nobody, for the next start.
                let more = std::mem::take(&mut self.offered).len();
                if more > 0 {
                    self.say(
                        format!(
                            "restored {} statements; {more} more session{} did not end: start animdb again on this library to get {} back",
                            self.accepted.len(),
                            if more == 1 { "" } else { "s" },
                            if more == 1 { "it" } else { "them" }
                        ),
                        false,
                    );
                }
                return;
            }
        }
        if self.mode == Mode::Normal {
            self.offer_next();
        }
    }

    /// The session `ended` kept, restored into this one: its steps run again and written into this
    /// session's log before its own log goes.
    fn restore(&mut self, ended: animdb::ops::journal::Ended) {
        let mut all: Vec<Entry> = Vec::new();
        all.extend(ended.steps.iter().cloned());
        match Journal::restore(self.store, &all) {
            Ok((session, journal)) => {
                self.accepted = journal
                    .done
                    .iter()
                    .map(|st| Accepted { text: st.to_string(), made: String::new(), notes: Vec::new() })
                    .collect();
                self.session = session;
                self.journal = journal;
                self.unsaved =
                    self.journal.done.iter().any(|st| {
                        !matches!(st, Statement::Open { .. } | Statement::OpenFile { .. } | Statement::Query(_))
                    });
                self.say(format!("restored {} statements", self.accepted.len()), false);
                // In this session's log before the old one goes: a crash between loses nothing.
                let kept = self.log.as_mut().map(|l| l.append_all(&ended.steps));
                if matches!(kept, Some(Ok(()))) {
                    let _ = ended.remove();
                }
                self.refresh();
            }
            Err(e) => {
                // Nothing is lost: the log stays where it is for another try, or for reading.
                self.say(
                    format!("could not restore the session ({e}); its log is kept in {}", ended.path.display()),
                    true,
                );
            }
        }
    }

    /// Looks whether another process changed the database, and if so shows it: the views that read
    /// the database read it again. Returns whether they did.
    pub fn watch_database(&mut self) -> bool {
        let now = self.store.borrow().data_version().ok();
        let changed = self.seen_version.is_some() && now != self.seen_version;
        self.seen_version = now;
        if changed {
            self.refresh();
            self.say("the library changed (another animdb wrote to it): the views show it now", false);
            self.dirty = true;
        }
        changed
    }

    /// A clean end: the session's log is no longer needed.
    pub fn end_session(&mut self) {
        if let Some(log) = self.log.take() {
            let _ = std::fs::remove_file(&log.path);
        }
    }

    /// One key press.
    pub fn key(&mut self, ev: KeyEvent) {
        self.dirty = true;
        match std::mem::replace(&mut self.mode, Mode::Normal) {
            Mode::Normal => self.normal_key(ev),
            // The arrows and j / k scroll the help; any other key closes it.
            Mode::Help(at) => match ev.code {
                KeyCode::Down | KeyCode::Char('j') => self.mode = Mode::Help(at.saturating_add(1)),
                KeyCode::PageDown => self.mode = Mode::Help(at.saturating_add(10)),
                KeyCode::Up | KeyCode::Char('k') => self.mode = Mode::Help(at.saturating_sub(1)),
                KeyCode::PageUp => self.mode = Mode::Help(at.saturating_sub(10)),
                _ => {}
            },
            Mode::Pick(p) => match p.key(ev) {
                super::picker::Outcome::Open(p) => self.mode = Mode::Pick(p),
                super::picker::Outcome::Chosen(choice, then) => self.picked(choice, then),
                super::picker::Outcome::Cancelled => {}
            },
            Mode::ConfirmRestore { .. } => self.answer_restore(ev.code),
            Mode::ConfirmQuit => {
                if matches!(ev.code, KeyCode::Char('y') | KeyCode::Char('q')) {
                    self.quit = true;
                }
            }
            Mode::ConfirmSave { name, offered, .. } => match ev.code {
                KeyCode::Char('v') => {
                    self.accept(Statement::Save { scene: Path(vec![name]), file: None, stored_as: None });
                }
                KeyCode::Char('n') => self.mode = Mode::Prompt { text: offered, then: Asked::SaveUnder },
                _ => self.say("nothing stored", false),
            },
            Mode::ConfirmRemove { kind, name, .. } => {
                if ev.code == KeyCode::Char('y') {
                    self.remove(kind, &name);
                }
            }
            Mode::Line { text, history_at } => self.line_key(ev, text, history_at),
            Mode::Prompt { text, then } => self.prompt_key(ev, text, then),
        }
    }

    fn normal_key(&mut self, ev: KeyEvent) {
        let Some(cmd) = self.keymap.lookup(self.tab, &ev) else { return };
        self.message = None;
        self.command(cmd);
    }

    /// Runs a command of the list.
    pub fn command(&mut self, cmd: &Command) {
        let name = cmd.name;
        if let Some(n) = name.strip_prefix("view_").and_then(|n| n.parse::<usize>().ok()) {
            return self.switch(Tab::ALL[n - 1]);
        }
        match name {
            "quit" if self.unsaved => self.mode = Mode::ConfirmQuit,
            "quit" => self.quit = true,
            "help" => self.mode = Mode::Help(0),
            "command_line" => self.mode = Mode::Line { text: String::new(), history_at: None },
            "next_view" => self.switch(Tab::ALL[(self.tab.index() + 1) % Tab::ALL.len()]),
            "previous_view" => self.switch(Tab::ALL[(self.tab.index() + Tab::ALL.len() - 1) % Tab::ALL.len()]),
            "undo" => self.undo(),
            "restore" => self.offer_set_aside(),
            "redo" => self.redo(),
            "play" => self.playing = !self.playing,
            "preview" => self.show_preview = !self.show_preview,
            "step_back" => self.time = (self.time - 1.0 / 30.0).max(0.0),
            "step_forward" => self.time += 1.0 / 30.0,
            "orbit_left" => self.yaw -= 15f64.to_radians(),
            "orbit_right" => self.yaw += 15f64.to_radians(),
            "zoom_in" => self.zoom = (self.zoom * 1.25).min(50.0),
            "zoom_out" => self.zoom = (self.zoom / 1.25).max(0.1),
            "fit" => (self.yaw, self.zoom) = (YAW, 1.0),
            "scrub_back" => self.time = (self.time - 1.0).max(0.0),
            "scrub_forward" => self.time = (self.time + 1.0).min(self.end_time()),
            "to_start" => self.time = 0.0,
            // Esc stops an import; what is stored stays stored (a transaction a file).
            "back" if self.imports.is_some() => self.finish_imports(),
            "back" => {
                // The view forgets what it staged, and the pending statement goes with it.
                self.view_command("back");
                self.message = None;
            }
            "edit_field" if self.query.on_field() => {
                let k = self.query.cursor;
                self.mode = Mode::Prompt { text: self.query.field(k).1, then: Asked::QueryField(k) };
            }
            // The result just put in is not staged again by a second Enter.
            "edit_field" | "accept"
                if self.tab == Tab::Query
                    && self.query.selected().is_some_and(|h| self.query.accepted == Some(h.object.id)) =>
            {
                let name = self.query.selected().map(|h| h.object.name.clone()).unwrap_or_default();
                self.say(format!("{name} went in: move to the next result (or away and back to put in another)"), false)
            }
            // With no scene to go into yet, a result asks for one.
            "edit_field" if self.pending.is_none() && self.query.selected().is_some() => self.pick_target(),
            // Enter on a Scene Graph row with nothing staged opens the view that edits it.
            "accept" if self.pending.is_none() && self.tab == Tab::SceneGraph => match self.graph.selected() {
                Some(r) if r.what == super::views::graph::What::Motion => self.switch(Tab::Adjust),
                Some(r) if r.name.is_some() => self.switch(Tab::Metadata),
                _ => self.say("nothing pending to accept", false),
            },
            "accept" | "edit_field" => match self.pending.take() {
                Some(p) => {
                    let before = self.motions_by_owner();
                    if self.accept_all(p.statements) {
                        self.accepted_from_view();
                        self.offer_one_motion(&before);
                    }
                }
                None => self.say("nothing pending to accept", false),
            },
            "target" => self.pick_target(),
            "query_window" => {
                let text = self.query.when.map(|(a, b)| format!("{a} {b}")).unwrap_or_default();
                self.mode = Mode::Prompt { text, then: Asked::QueryWindow };
            }
            "type_window" => {
                let (a, b) = self.timeline.window;
                self.mode = Mode::Prompt { text: format!("{a} {b}"), then: Asked::Window };
            }
            "pick_session_motion" => {
                let motions = self.session_motions();
                if motions.is_empty() {
                    self.say("the session has no motion: GET one first (y on a ▶ row of the Scene Graph)", true);
                } else {
                    self.mode = Mode::Pick(Picker::new("a motion of the session", motions, Picked::TimelineMotion));
                }
            }
            "type_value" => {
                let text = match self.tab {
                    Tab::Metadata => self.metadata.fields.selected().map(|f| f.text()),
                    Tab::Retarget => self.retarget.fields.selected().map(|f| f.text()),
                    _ => self.adjust.fields.selected().map(|f| f.text()),
                };
                self.mode = Mode::Prompt { text: text.unwrap_or_default(), then: Asked::FieldValue };
            }
            "pick_node" => match self.current().map(|(n, s)| (n.to_string(), animdb::scene::summary::parents(s))) {
                Some((scene, mut nodes)) => {
                    nodes.retain(|n| n != "ROOT");
                    self.mode = Mode::Pick(Picker::new(format!("a node of {scene}"), nodes, Picked::Node { scene }));
                }
                None => self.say("no scene: OPEN one, or choose one (c) in the Scene Graph view", true),
            },
            "insert_into" => match self.graph.scene.clone() {
                Some(object) => {
                    let mut scenes = self.scene_names();
                    scenes.retain(|s| *s != object);
                    let title = format!("insert {object} into scene");
                    self.mode = Mode::Pick(Picker::new(title, scenes, Picked::InsertInto { object }));
                }
                None => self.say("no scene shown to insert", true),
            },
            "use_motion" => match self.graph.selected_node_path() {
                Some(node) => {
                    let motions = self.session_motions();
                    if motions.is_empty() {
                        self.say("the session has no motion to use: GET one first (y on a ▶ row)", true);
                    } else {
                        let title = format!("use on {node}");
                        self.mode = Mode::Pick(Picker::new(title, motions, Picked::UseOn { node: node.0 }));
                    }
                }
                None => self.say("USE puts a motion on a node: select a model or a node, not a ▶ motion", true),
            },
            "pick_retarget_motion" => {
                let motions = self.motion_names();
                self.mode = Mode::Pick(Picker::new("the motion to retarget", motions, Picked::RetargetMotion));
            }
            "pick_retarget_target" => {
                let mut nodes = self.current().map(|(_, s)| animdb::scene::summary::parents(s)).unwrap_or_default();
                nodes.retain(|n| n != "ROOT");
                nodes.insert(0, "nothing".into());
                self.mode =
                    Mode::Pick(Picker::new("what it reaches for (nothing: the origin)", nodes, Picked::RetargetTarget));
            }
            "pick_effector" | "pick_keep" => {
                let joints: Vec<String> = self
                    .current()
                    .map(|(_, s)| {
                        let mut j: Vec<String> = s
                            .def_index()
                            .into_iter()
                            .filter(|(_, id)| s.node(*id).hanim() == Some(animdb::scene::hanim::HAnim::Joint))
                            .map(|(n, _)| n.to_string())
                            .collect();
                        j.sort();
                        j
                    })
                    .unwrap_or_default();
                self.mode = Mode::Pick(if name == "pick_keep" {
                    let items = std::iter::once("none".to_string()).chain(joints).collect();
                    Picker::new("the joint KEEP holds (none: no KEEP)", items, Picked::KeepJoint)
                } else {
                    Picker::new("the end effector", joints, Picked::Effector)
                });
            }
            "pick_map_motion" => {
                let motions = self.session_motions();
                if motions.is_empty() {
                    self.say("the session has no motion: GET one first (y on a ▶ row of the Scene Graph)", true);
                } else {
                    self.mode = Mode::Pick(Picker::new("the motion to map", motions, Picked::MapMotion));
                }
            }
            "pick_map_model" => match self.current() {
                Some((name, scene)) => {
                    let models =
                        animdb::scene::summary::models(scene).into_iter().map(|m| format!("{name}.{}", m.name));
                    let mut items: Vec<String> = models.collect();
                    // What a motion moves is a model too (the dog inside the Group it was inserted as).
                    for m in animdb::scene::motion::motions(scene) {
                        if let Some(l) = animdb::scene::motion::owner(scene, &m).and_then(|o| scene.node(o).label()) {
                            items.insert(0, format!("{name}.{l}"));
                        }
                    }
                    let mut seen = std::collections::HashSet::new();
                    items.retain(|i| seen.insert(i.clone()));
                    self.mode = Mode::Pick(Picker::new("the model it goes on", items, Picked::MapModel));
                }
                None => self.say("no scene: OPEN one, or choose one (c) in the Scene Graph view", true),
            },
            "pair_joint" => match self.mapping.selected() {
                Some(r) => {
                    let title = format!("{} ({}) goes to", r.interpolator, r.source);
                    self.mode = Mode::Pick(Picker::new(title, self.mapping.joints.clone(), Picked::MapJoint));
                }
                None => self.say("choose the motion (o) and the model (t) first", true),
            },
            "pick_motion" => {
                let motions = self.motion_names();
                self.mode = Mode::Pick(Picker::new("a motion", motions, Picked::Motion));
            }
            "save_db" => match self.current().map(|(n, _)| n.to_string()) {
                // Over a library scene of the same name: asked first, a new version or a new name.
                Some(n) => match self.confirm_save(&n) {
                    Some(ask) => self.mode = ask,
                    None => {
                        self.accept(Statement::Save { scene: Path(vec![n]), file: None, stored_as: None });
                    }
                },
                None => self.say("no scene to save: OPEN or NEW SCENE one first", true),
            },
            "open_version" => match self.db.objects.get(self.db.cursor) {
                Some(o) if o.kind == animdb::db::Kind::Scene => {
                    let lines = self.db.version_lines();
                    let items = lines.iter().map(|(_, l)| l.clone()).collect();
                    let title = format!("open a version of {}", o.name);
                    self.mode = Mode::Pick(Picker::new(title, items, Picked::Version { scene: o.name.clone(), lines }));
                }
                Some(o) => self.say(format!("{} is a {}: only a scene opens", o.name, o.kind.as_str()), true),
                None => self.say("nothing to open", true),
            },
            "save_file" => self.ask(Asked::SaveFile),
            "write_script" => self.ask(Asked::Script),
            "extract" => self.ask(Asked::Extract),
            "get" => self.ask(Asked::Get),
            "new_scene" => self.ask(Asked::NewScene),
            "open" => self.ask(Asked::Open),
            "search" => self.ask(Asked::Search),
            "find" => self.ask(Asked::Find),
            "choose" => self.ask(Asked::Choose),
            "import" => self.ask(Asked::Import),
            "weight" => self.ask(Asked::Weight),
            "attribute" => self.ask(Asked::Attribute),
            "remove" => match self.db.objects.get(self.db.cursor) {
                Some(o) => {
                    let users = animdb::db::users(&*self.store.borrow(), o.kind, &o.name)
                        .map(|u| animdb::db::list_users(&u))
                        .unwrap_or_default();
                    self.mode = Mode::ConfirmRemove { kind: o.kind, name: o.name.clone(), users }
                }
                None => self.say("nothing to remove", true),
            },
            "save_as"
                if self
                    .pending
                    .as_ref()
                    .and_then(|p| p.statements.last())
                    .is_some_and(|st| st.clone().save_as_mut().is_some()) =>
            {
                // The pending statements wait for the name; the view keeps them.
                let keep = self.pending.clone();
                self.ask(Asked::SaveAs);
                self.staged_save_as = keep.map(|p| p.statements);
                return;
            }
            "save_as" => self.say("nothing pending takes SAVE AS", true),
            _ => self.view_command(name),
        }
        self.update_pending();
    }

    /// The question `W` asks before it stores the current scene `name` over the library scene of
    /// that name (none when the library has no such scene): its version, a free name, and the stored
    /// motions it would store new versions of.
    fn confirm_save(&self, name: &str) -> Option<Mode> {
        let store = self.store.borrow();
        let stored = |kind, n: &str| store.find(Some(kind), n).ok().flatten();
        let version = stored(animdb::db::Kind::Scene, name)?.version;
        let (_, scene) = self.current()?;
        let motions: Vec<String> = animdb::scene::motion::motions(scene)
            .into_iter()
            .map(|m| m.name)
            .filter(|m| stored(animdb::db::Kind::Motion, m).is_some())
            .collect();
        let offered = (2..)
            .map(|k| format!("{name}_{k}"))
            .find(|c| self.session.get(c).is_none() && stored(animdb::db::Kind::Scene, c).is_none())
            .unwrap_or_default();
        Some(Mode::ConfirmSave { name: name.to_string(), version, offered, motions: motions.join(", ") })
    }

    /// The current scene's motions as (`Scene.model`, motion) pairs, with when each plays (start,
    /// end; a loop ends never) and the nodes it moves, by name.
    fn motions_by_owner(&self) -> Vec<OwnedMotion> {
        let Some((name, scene)) = self.current() else { return Vec::new() };
        animdb::scene::motion::motions(scene)
            .into_iter()
            .filter_map(|m| {
                let owner = animdb::scene::motion::owner(scene, &m)?;
                let run = animdb::scene::clock::Run::of(scene, m.sensor, &Default::default())
                    .map_or((0.0, f64::INFINITY), |r| (r.start.max(0.0), r.end));
                let moves =
                    m.target_nodes().into_iter().filter_map(|n| super::views::graph::name_of(scene, n)).collect();
                let owner = format!("{name}.{}", super::views::graph::name_of(scene, owner)?);
                Some(OwnedMotion { owner, name: m.name, run, moves })
            })
            .collect()
    }

    /// A model that plays several motions at once after a statement (the dog put in kicks, runs and
    /// wags from 0 s; a walk used on the Barmaid fights her wiping) is offered to keep one, the others
    /// DISREGARDed (Esc keeps them all). Motions one after another are not offered.
    fn offer_one_motion(&mut self, before: &[OwnedMotion]) {
        let after = self.motions_by_owner();
        // Two motions fight where they play at the same time and move the same joint.
        let fight = |a: &OwnedMotion, b: &OwnedMotion| {
            a.name != b.name && a.run.0 < b.run.1 && b.run.0 < a.run.1 && a.moves.iter().any(|n| b.moves.contains(n))
        };
        let fighting = after.iter().filter(|m| !before.contains(m)).find_map(|m| {
            let same: Vec<&OwnedMotion> = after.iter().filter(|o| o.owner == m.owner).collect();
            let fights = same.iter().any(|o| fight(m, o));
            fights.then(|| (m.owner.clone(), same.iter().map(|o| o.name.clone()).collect::<Vec<String>>()))
        });
        let Some((owner, motions)) = fighting else { return };
        let title = format!("{owner} plays {} at once: Enter keeps only one, Esc all", motions.join(", "));
        let then = Picked::KeepOnly { owner, motions: motions.clone() };
        self.mode = Mode::Pick(Picker::new(title, motions, then));
    }

    fn ask(&mut self, then: Asked) {
        self.mode = Mode::Prompt { text: String::new(), then };
    }

    fn view_command(&mut self, name: &str) {
        match self.tab {
            Tab::Query => self.query.command(name),
            Tab::SceneGraph => {
                self.graph.command(name);
                // A key that stages nothing on this row says why, rather than doing nothing.
                let wants = match name {
                    "delete" => Some("DELETE takes a node: select a model or a node, not a ▶ motion"),
                    "disregard" => Some("DISREGARD takes a motion: select a ▶ row"),
                    _ => None,
                };
                if let Some(why) = wants.filter(|_| self.graph.pending().is_none()) {
                    self.say(why, true);
                }
            }
            Tab::Vrml => self.text.command(name),
            Tab::Mapping => self.mapping.command(name),
            Tab::Timeline => match self.timeline.command(name) {
                Err(e) => self.say(e, true),
                Ok(()) => {
                    if let Some(h) = self.timeline.hint.take() {
                        self.say(h, false);
                    }
                }
            },
            Tab::Retarget => {
                let before = self.retarget.fields.selected().cloned();
                if let Err(e) = self.retarget.command(name, self.time) {
                    self.say(e, true);
                }
                if let Some(f) =
                    before.filter(|f| name.starts_with("nudge") && self.retarget.fields.selected() == Some(f))
                {
                    self.say(format!("{} is as far as it goes ({})", f.label, f.shown()), true);
                } else if self.retarget.motion.is_some()
                    && self.retarget.target.is_none()
                    && matches!(name, "nudge_up" | "nudge_down" | "contact_here" | "hold")
                {
                    // The setting is kept, but no statement comes of it yet: say what it waits for.
                    self.say("set; choose what it reaches for (t) and the RETARGET is made", false);
                }
            }
            Tab::Metadata | Tab::Adjust => {
                let before = self.edited_fields().selected().cloned();
                if self.tab == Tab::Metadata {
                    self.metadata.command(name);
                } else {
                    self.adjust.command(name);
                }
                // A step that cannot go further says so, rather than doing nothing.
                if let Some(f) =
                    before.filter(|f| name.starts_with("nudge") && self.edited_fields().selected() == Some(f))
                {
                    self.say(format!("{} is as far as it goes ({})", f.label, f.shown()), true);
                }
            }
            Tab::Database => {
                let moves = self.db.moves(name);
                self.db.command(name);
                if moves {
                    self.db.select(&*self.store.borrow());
                } else {
                    self.db.refresh(&*self.store.borrow());
                }
            }
        }
        if self.tab == Tab::Query && matches!(name, "kind" | "clear_field") {
            self.query.refresh(&*self.store.borrow());
        }
    }

    fn switch(&mut self, tab: Tab) {
        self.tab = tab;
        if tab == Tab::Database {
            self.db.fresh(&*self.store.borrow());
        }
        // An editing view opens on the Scene Graph's selection, when it is something the view edits.
        match tab {
            Tab::Metadata => {
                if let (Some(scene), Some(node)) = (self.graph.scene.clone(), self.graph.selected_node()) {
                    let node = node.to_string();
                    self.metadata.open(&scene, &node);
                }
                let now = self.current().map(|(_, s)| s.clone());
                self.metadata.refresh(now.as_ref(), &*self.store.borrow());
            }
            Tab::Adjust => {
                if let Some(m) = self.graph.selected_motion() {
                    self.adjust_motion(&m);
                }
            }
            Tab::Retarget => {
                if let Some(m) = self.graph.selected_motion() {
                    self.retarget.open(&m);
                }
            }
            _ => {}
        }
        self.update_pending();
    }

    /// An editing view's change, accepted, is done: the view starts again from what it made (else its
    /// pending statement would be the same change made twice).
    fn accepted_from_view(&mut self) {
        match self.tab {
            Tab::Query => self.query.accepted = self.query.selected().map(|h| h.object.id),
            Tab::Metadata => self.metadata.fields.reset(),
            Tab::Adjust => self.adjust.fields.reset(),
            Tab::Timeline => {
                let _ = self.timeline.command("back");
            }
            Tab::Retarget => self.retarget.target = None,
            Tab::Mapping => {
                self.mapping.command("back");
                self.mapping.motion = None;
            }
            _ => {}
        }
        self.update_pending();
    }

    /// The fields of the editing view in focus (Model Metadata or Motion Adjustment).
    fn edited_fields(&self) -> &super::views::fields::Fields {
        if self.tab == Tab::Metadata { &self.metadata.fields } else { &self.adjust.fields }
    }

    /// The Motion Mapping view's channels paired anew with the model's joints.
    fn refresh_mapping(&mut self) {
        let motion = self.mapping.motion.as_deref().and_then(|m| match self.session.get(m) {
            Some(Value::Motion(mv)) => Some(mv.clone()),
            _ => None,
        });
        let joints = self
            .mapping
            .model
            .as_deref()
            .and_then(|path| {
                let (scene, node) = path.split_once('.')?;
                let s = self.scene_named(scene)?;
                let id = s.find_def(node)?;
                Some(animdb::scene::hanim::joints_under(&s, id).into_iter().map(|j| j.name).collect())
            })
            .unwrap_or_default();
        self.mapping.refresh(motion.as_ref(), joints);
    }

    /// The session's motions, newest first.
    fn session_motions(&self) -> Vec<String> {
        let motions = self.session.results.iter().rev().filter(|(_, v)| matches!(**v, Value::Motion(_)));
        motions.map(|(n, _)| n.clone()).collect()
    }

    /// The motions a statement may name here: the session's, then those playing in the current scene
    /// (`Scene.model.motion`).
    fn motion_names(&self) -> Vec<String> {
        let mut out = self.session_motions();
        if let Some((name, scene)) = self.current() {
            for m in animdb::scene::motion::motions(scene) {
                let owner =
                    animdb::scene::motion::owner(scene, &m).and_then(|r| scene.node(r).label().map(str::to_string));
                out.push(match owner {
                    Some(o) => format!("{name}.{o}.{}", m.name),
                    None => format!("{name}.{}", m.name),
                });
            }
        }
        out
    }

    /// Adjusts motion `path` in the Motion Adjustment view, knowing its duration.
    fn adjust_motion(&mut self, path: &str) {
        self.adjust.open(path);
        let last = path.rsplit('.').next().unwrap_or(path);
        self.adjust.duration = match self.session.get(path) {
            Some(Value::Motion(m)) => animdb::scene::motion::motions(&m.scene).first().map(|m| m.duration),
            _ => self.current().and_then(|(_, s)| {
                animdb::scene::motion::motions(s).into_iter().find(|m| m.name == last).map(|m| m.duration)
            }),
        };
    }

    fn line_key(&mut self, ev: KeyEvent, mut text: String, mut history_at: Option<usize>) {
        match ev.code {
            KeyCode::Esc => return,
            KeyCode::Enter => {
                if !text.trim().is_empty() {
                    self.remember(&text);
                    // A command's name (undo, redo, help, quit …) runs it; anything else is statements.
                    match commands::named(self.tab, text.trim()) {
                        Some(cmd) => self.command(cmd),
                        None => self.run_text(&text),
                    }
                }
                return;
            }
            KeyCode::Tab => text = self.complete(&text),
            KeyCode::Up if !self.history.is_empty() => {
                let k = history_at.map(|k| k.saturating_sub(1)).unwrap_or(self.history.len() - 1);
                history_at = Some(k);
                text = self.history[k].clone();
            }
            KeyCode::Down => {
                if let Some(k) = history_at {
                    history_at = (k + 1 < self.history.len()).then_some(k + 1);
                    text = history_at.map(|k| self.history[k].clone()).unwrap_or_default();
                }
            }
            _ => {
                super::edit::edit(&mut text, &ev);
            }
        }
        self.mode = Mode::Line { text, history_at };
    }

    fn prompt_key(&mut self, ev: KeyEvent, mut text: String, then: Asked) {
        match ev.code {
            KeyCode::Esc => return,
            KeyCode::Enter => {
                self.answer(then, text.trim());
                self.update_pending();
                return;
            }
            KeyCode::Tab if matches!(then, Asked::Import | Asked::SaveFile | Asked::Script) => {
                text = super::views::complete_path(&text)
            }
            KeyCode::Tab if matches!(then, Asked::Choose | Asked::Open) => text = self.complete(&text),
            _ => {
                super::edit::edit(&mut text, &ev);
            }
        }
        self.mode = Mode::Prompt { text, then };
    }

    fn answer(&mut self, asked: Asked, text: &str) {
        let name = |t: &str| Path(t.split('.').map(str::to_string).collect());
        let current = self.current().map(|(n, _)| Path(vec![n.to_string()]));
        let st = match asked {
            Asked::QueryField(k) => {
                self.query.set_field(k, text);
                self.query.refresh(&*self.store.borrow());
                return;
            }
            Asked::Search => return self.text.search(text),
            Asked::Find if self.tab == Tab::Timeline && !self.timeline.find(text) => {
                return self.say(format!("no motion or model named {text} in the timeline"), true);
            }
            Asked::Find if self.tab == Tab::SceneGraph && !self.graph.find(text) => {
                return self.say(format!("no node named like {text:?}"), true);
            }
            Asked::Find => return,
            Asked::Choose => return self.choose(text),
            Asked::Import => return self.import(text),
            Asked::Weight => return self.weight(text),
            Asked::Attribute => return self.set_attribute(text),
            Asked::Script if !text.is_empty() => {
                // What `animdb run` replays: the statements accepted, one a line, as the pane shows them.
                let script: String = self.accepted.iter().map(|a| format!("{}\n", a.text)).collect();
                match animdb::ops::journal::write_atomically(std::path::Path::new(text), script.as_bytes()) {
                    Ok(()) => self.say(format!("wrote {} statements to {text}", self.accepted.len()), false),
                    Err(e) => self.say(format!("cannot write {text}: {e}"), true),
                }
                return;
            }
            Asked::QueryWindow => {
                if let Err(e) = self.query.set_window(text) {
                    self.say(e, true);
                }
                return;
            }
            Asked::Window => {
                if let Err(e) = self.timeline.set_window(text) {
                    self.say(e, true);
                }
                return;
            }
            Asked::FieldValue => {
                let set = match self.tab {
                    Tab::Metadata => self.metadata.fields.set_selected(text),
                    Tab::Retarget => self.retarget.fields.set_selected(text),
                    Tab::Adjust => self.adjust.fields.set_selected(text),
                    _ => Ok(()),
                };
                if let Err(e) = set {
                    self.say(e, true);
                }
                return;
            }
            Asked::SaveAs if !text.is_empty() => {
                let mut sts = self.staged_save_as.take().unwrap_or_default();
                if let Some(slot) = sts.last_mut().and_then(Statement::save_as_mut) {
                    *slot = Some(name(text));
                }
                if self.accept_all(sts) {
                    self.accepted_from_view();
                }
                return;
            }
            _ if text.is_empty() => return self.say(format!("{}: give a name", asked.label()), true),
            Asked::SaveFile => {
                current.map(|scene| Statement::Save { scene, file: Some(text.to_string()), stored_as: None })
            }
            Asked::SaveUnder => {
                current.map(|scene| Statement::Save { scene, file: None, stored_as: Some(text.to_string()) })
            }
            Asked::Extract => self.graph.extract(text),
            Asked::Get => self.graph.get(text),
            Asked::NewScene => Some(Statement::NewScene { name: name(text) }),
            Asked::SaveAs | Asked::Script => None,
            Asked::Open => Some(Statement::Open { scene: name(text), version: None }),
        };
        match st {
            Some(st) => {
                self.accept(st);
            }
            None => self.say(format!("{}: select a node of a scene first", asked.label()), true),
        }
    }

    /// Imports a file, or every VRML97 and BVH file under a folder: one file a turn of the loop
    /// ([`App::step`]), each in a transaction of its own, so the keys keep working and Esc stops it.
    fn import(&mut self, path: &str) {
        let p = std::path::Path::new(path);
        let files = if p.is_dir() { animdb::load::scene_files(p) } else { vec![p.to_path_buf()] };
        if files.is_empty() {
            return self.say(format!("no VRML97 or BVH files under {path}"), true);
        }
        let total = files.len();
        self.imports = Some(Imports { queue: files.into(), total, objects: 0, warnings: 0, failed: Vec::new() });
        self.say(format!("importing {total} file{}", if total == 1 { "" } else { "s" }), false);
    }

    /// How long the loop may wait for a key before the next piece of work: none for an import's next
    /// file, a little while a preview is being worked out (its answer is looked for then).
    pub fn wait_for_work(&self) -> Option<std::time::Duration> {
        if self.imports.is_some() {
            Some(std::time::Duration::ZERO)
        } else if self.worker.as_ref().is_some_and(|w| w.waiting.is_some()) {
            Some(std::time::Duration::from_millis(4))
        } else {
            None
        }
    }

    /// One turn of the work waiting: a preview's answer taken in, the next file of an import.
    pub fn step(&mut self) {
        if let Some(a) = self.worker.as_mut().and_then(|w| w.answer())
            && let Some(p) = self.pending.take_if(|p| p.previewing)
        {
            self.show_preview_of(p.statements, a.outcome);
            self.dirty = true;
        }
        let Some(im) = self.imports.as_mut() else { return };
        let Some(file) = im.queue.pop_front() else {
            return self.finish_imports();
        };
        let result = animdb::db::import::import_file(&mut *self.store.borrow_mut(), &file, &Default::default());
        match result {
            Ok(done) => {
                im.objects += done.objects.len();
                im.warnings += done.warnings.len();
            }
            Err(e) => im.failed.push(e.diagnostic().render(animdb::diagnostic::Form::Line)),
        }
        let done = im.total - im.queue.len();
        if im.queue.is_empty() {
            self.finish_imports();
        } else {
            let name = file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let text = format!("importing {done}/{}: {name} (Esc stops)", im.total);
            self.say(text, false);
        }
        self.dirty = true;
    }

    fn finish_imports(&mut self) {
        let Some(im) = self.imports.take() else { return };
        let done = im.total - im.queue.len();
        let mut text = format!(
            "imported {} of {done} file{}: {} objects",
            done - im.failed.len(),
            if done == 1 { "" } else { "s" },
            im.objects
        );
        if im.warnings > 0 {
            text += &format!(", {} warnings", im.warnings);
        }
        if !im.queue.is_empty() {
            text += &format!("; stopped, {} not imported", im.queue.len());
        }
        if let Some(first) = im.failed.first() {
            text += &format!("; {} failed, the first: {first}", im.failed.len());
        }
        self.say(text, !im.failed.is_empty());
        self.refresh();
    }

    /// Sets or removes an attribute of the selected stored object.
    fn set_attribute(&mut self, text: &str) {
        let Some(o) = self.db.objects.get(self.db.cursor).cloned() else {
            return self.say("select a stored object first", true);
        };
        let Some((key, value)) = text.split_once('=').map(|(k, v)| (k.trim(), v.trim())) else {
            return self
                .say(format!("an attribute is key=value (mood=cosy), or key= to remove it, not {text:?}"), true);
        };
        let result = self.store.borrow_mut().set_attribute(o.id, key, (!value.is_empty()).then_some(value));
        match result {
            Ok(()) if value.is_empty() => self.say(format!("{key} removed from {} {}", o.kind, o.name), false),
            Ok(()) => self.say(format!("{} {} now has {key} = {value}", o.kind, o.name), false),
            Err(e) => return self.say(format!("{}: {e}", o.name), true),
        }
        self.refresh();
    }

    /// Sets the weight of a metadata attribute in the ranked query.
    fn weight(&mut self, text: &str) {
        let parsed = text.split_once('=').and_then(|(a, w)| Some((a.trim(), w.trim().parse::<f64>().ok()?)));
        let Some((attr, w)) = parsed.filter(|(a, w)| !a.is_empty() && w.is_finite() && *w >= 0.0) else {
            return self.say(format!("a weight is attribute=number (category=2), not {text:?}"), true);
        };
        let result = self.store.borrow_mut().set_weight(attr, w);
        match result {
            Ok(()) => {
                self.say(format!("{attr} now weighs {w} in the ranked query"), false);
                self.refresh();
            }
            Err(e) => self.say(format!("weight of {attr}: {e}"), true),
        }
    }

    fn remove(&mut self, kind: animdb::db::Kind, name: &str) {
        let result = self.store.borrow_mut().remove(Some(kind), name);
        match result {
            Ok(n) => {
                self.say(
                    format!("removed {} {name} ({n} version{})", kind.as_str(), if n == 1 { "" } else { "s" }),
                    false,
                );
                self.refresh();
            }
            Err(e) => self.say(format!("removing {name}: {e}"), true),
        }
    }

    /// Scene `name`: a result of the session, else a stored scene, else a stored model (with its
    /// motions), as statements read a first name.
    fn scene_named(&self, name: &str) -> Option<Scene> {
        match self.session.get(name) {
            Some(Value::Graph(g)) => Some(g.clone()),
            _ => {
                let store = self.store.borrow();
                if let Some(o) = store.find(Some(animdb::db::Kind::Scene), name).ok().flatten() {
                    return animdb::db::export::assemble(&*store, o.id).ok();
                }
                let model = store.find(Some(animdb::db::Kind::Model), name).ok().flatten()?;
                animdb::db::export::model_with_motions(&*store, model.id).ok()
            }
        }
    }

    /// The scenes a result can go into: the current one first, then the session's, then the stored.
    fn scene_names(&self) -> Vec<String> {
        let mut out: Vec<String> = self.current().map(|(n, _)| n.to_string()).into_iter().collect();
        let session = self.session.results.iter().rev().filter(|(_, v)| matches!(**v, Value::Graph(_)));
        out.extend(session.map(|(n, _)| n.clone()));
        let stored = self.store.borrow().list(Some(animdb::db::Kind::Scene)).unwrap_or_default();
        out.extend(stored.into_iter().map(|o| o.name));
        let mut seen = std::collections::HashSet::new();
        out.retain(|n| seen.insert(n.clone()));
        out
    }

    /// Asks where the selected Query result goes: a scene, then its parent (or, for a motion, the
    /// model it is used on).
    fn pick_target(&mut self) {
        let Some(hit) = self.query.selected() else {
            return self.say("select a result first (j or ↓ to the results)", true);
        };
        let title = format!("{} into scene", hit.object.name);
        self.mode = Mode::Pick(Picker::new(title, self.scene_names(), Picked::Scene));
    }

    fn picked(&mut self, choice: String, then: Picked) {
        match then {
            Picked::Scene => {
                let Some(scene) = self.scene_named(&choice) else {
                    return self.say(format!("no scene named {choice}"), true);
                };
                let motion = self.query.selected().is_some_and(|h| h.object.kind == animdb::db::Kind::Motion);
                self.mode = Mode::Pick(if motion {
                    let models = animdb::scene::summary::models(&scene).into_iter().map(|m| m.name).collect();
                    Picker::new(format!("use on a model of {choice}"), models, Picked::Model { scene: choice })
                } else {
                    let parents = animdb::scene::summary::parents(&scene);
                    Picker::new(format!("under a node of {choice}"), parents, Picked::Parent { scene: choice })
                });
            }
            Picked::Parent { scene } => {
                self.query.target = Some(Target { scene, parent: Some(choice), model: None });
                self.say("Enter accepts; a names the result", false);
            }
            Picked::Node { scene } => {
                self.metadata.open(&scene, &choice);
                let now = self.current().map(|(_, s)| s.clone());
                self.metadata.refresh(now.as_ref(), &*self.store.borrow());
            }
            Picked::Motion => self.adjust_motion(&choice),
            Picked::TimelineMotion => self.timeline.chosen = Some(choice),
            Picked::RetargetMotion => self.retarget.open(&choice),
            Picked::MapMotion => self.mapping.motion = Some(choice),
            Picked::MapModel => self.mapping.model = Some(choice),
            Picked::MapJoint => self.mapping.pair(&choice),
            Picked::RetargetTarget => self.retarget.target = Some(choice),
            Picked::Effector => self.retarget.effector = Some(choice),
            Picked::KeepJoint => self.retarget.keep = (choice != "none").then_some(choice),
            Picked::InsertInto { object } => match self.scene_named(&choice) {
                Some(scene) => {
                    let parents = animdb::scene::summary::parents(&scene);
                    let title = format!("under a node of {choice}");
                    self.mode = Mode::Pick(Picker::new(title, parents, Picked::InsertUnder { object, scene: choice }));
                }
                None => self.say(format!("no scene named {choice}"), true),
            },
            Picked::InsertUnder { object, scene } => {
                let one = |s: String| Path(vec![s]);
                self.graph.stage(Statement::Insert {
                    object: one(object),
                    scene: one(scene),
                    parent: Some(one(choice)),
                    when: None,
                    save_as: None,
                });
                self.say("Enter accepts; a names the result", false);
            }
            Picked::Version { scene, lines } => {
                let asked = lines.iter().find(|(_, line)| *line == choice).map(|(v, _)| *v);
                let newest = lines.first().map(|(v, _)| *v);
                // The newest is what a plain OPEN opens.
                let version = asked.filter(|v| Some(*v) != newest);
                self.accept(Statement::Open { scene: Path(vec![scene]), version });
            }
            Picked::KeepOnly { owner, motions } => {
                let from = Path(owner.split('.').map(str::to_string).collect());
                let others = motions.into_iter().filter(|m| *m != choice);
                let sts: Vec<Statement> = others
                    .map(|m| Statement::Disregard { motion: Path(vec![m]), from: from.clone(), save_as: None })
                    .collect();
                if self.accept_all(sts) {
                    self.say(format!("{owner} keeps {choice} (u undoes each DISREGARD)"), false);
                }
            }
            Picked::UseOn { node } => {
                let st = Statement::Use {
                    motion: Path(vec![choice]),
                    to: Path(node),
                    map: Vec::new(),
                    when: None,
                    save_as: None,
                };
                self.graph.stage(st);
                self.say("Enter accepts; a names the result", false);
            }
            Picked::Model { scene } => {
                self.query.target = Some(Target { scene, parent: None, model: Some(choice) });
                self.say("Enter accepts the GET and the USE; a names the result", false);
            }
        }
        self.update_pending();
    }

    /// Works on scene `name` (a result of the session, else a stored scene) without a statement.
    fn choose(&mut self, name: &str) {
        let scene = self.scene_named(name);
        match scene {
            Some(s) => {
                self.shown = Some((name.to_string(), s));
                self.refresh();
            }
            None => self.say(format!("no scene or model named {name} in the session or the database"), true),
        }
    }

    fn remember(&mut self, text: &str) {
        if self.history.last().map(String::as_str) != Some(text) {
            self.history.push(text.to_string());
        }
        if let Some(p) = &self.history_file {
            let keep = &self.history[self.history.len().saturating_sub(500)..];
            if let Some(dir) = p.parent() {
                let _ = std::fs::create_dir_all(dir);
            }
            let _ = animdb::ops::journal::write_atomically(p, (keep.join("\n") + "\n").as_bytes());
        }
    }

    /// The names a statement may use here: keywords, database objects, session results, the current
    /// scene's nodes and motions.
    /// Tab on a line: the word completed, and the names it could still be said where it is ambiguous.
    fn complete(&mut self, text: &str) -> String {
        let (names, unread) = self.names(super::views::completing(text));
        let (mut line, mut listed) = super::views::completion(text, &names);
        // More of the library's names start so than were read: the word stays as typed (what they all
        // share is not known), and they are counted.
        if unread > 0 {
            line = text.to_string();
            if listed.is_empty() {
                listed = names;
            }
        }
        if !listed.is_empty() {
            const SHOWN: usize = 12;
            let more = listed.len().saturating_sub(SHOWN) + unread;
            let mut said = listed.iter().take(SHOWN).cloned().collect::<Vec<_>>().join("  ");
            if more > 0 {
                said.push_str(&format!("  … and {more} more"));
            }
            self.say(said, false);
        }
        line
    }

    /// What a word of the `:` line starting with `start` may complete to, in the order an ambiguous
    /// word lists them: the session's results and the library's objects (what statements name most),
    /// the language's words and the commands, then the current scene's nodes and motions; and how many
    /// of the library's names starting so were not read (it reads the first [`NAMES_READ`]).
    pub fn names(&self, start: &str) -> (Vec<String>, usize) {
        let (library, all) = if start.is_empty() {
            (Vec::new(), 0)
        } else {
            self.store.borrow().names_starting(start, NAMES_READ).unwrap_or_default()
        };
        let unread = all.saturating_sub(library.len());
        let mut groups: Vec<Vec<String>> = vec![
            self.session.results.iter().map(|(n, _)| n.clone()).collect(),
            library,
            animdb::ops::keywords().chain(commands::COMMANDS.iter().map(|c| c.name)).map(str::to_string).collect(),
        ];
        if let Some((_, s)) = self.current() {
            let mut inside: Vec<String> = s.def_index().keys().map(|k| k.to_string()).collect();
            inside.extend(animdb::scene::motion::motions(s).into_iter().map(|m| m.name));
            groups.push(inside);
        }
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        for mut g in groups {
            g.sort();
            out.extend(g.into_iter().filter(|n| seen.insert(n.clone())));
        }
        (out, unread)
    }

    /// When the current scene's animation ends.
    fn end_time(&self) -> f64 {
        self.previewed()
            .and_then(|(_, s)| animdb::render::playback::span(s, &Default::default()))
            .map(|(_, end)| end)
            .unwrap_or(1.0)
    }

    /// A frame of playback: the clock moves on.
    pub fn tick(&mut self, dt: f64) {
        if self.playing {
            self.time += dt;
            let end = self.end_time();
            if self.time > end {
                self.time = 0.0;
            }
            self.dirty = true;
        }
    }
}

//! A session: the named results of the statements run so far, over the database they read from. Each
//! statement is applied whole or not at all: it works on copies and commits them at the end, so a failing
//! statement leaves the session as it was, and a dry run is a run on a clone.

use super::ast::{JoinWith, Path, Statement, Time, Window};
use super::timing;
use crate::db::{Kind, Store, export};
use crate::scene::attach::{Binding, attach_motion};
use crate::scene::edit;
use crate::scene::extract::subscene;
use crate::scene::motion::{self, Motion};
use crate::scene::{FieldValue, NodeId, NodeList, Scene, Statement as SceneStatement};

/// A motion as a value: its TimeSensor and interpolators, and what each interpolator drives, by name.
#[derive(Debug, Clone)]
pub struct MotionValue {
    pub scene: Scene,
    pub bindings: Vec<Binding>,
    /// The rigid object it moved where it came from (a ball's roll), if it moved one.
    pub body: Option<Body>,
}

/// The size of a rigid object and the height of its origin over its lowest point: what a motion of one
/// object is measured against when it is used on another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Its largest extent (metres).
    pub size: f64,
    /// How high its origin is over its lowest point (a ball's radius).
    pub base: f64,
}

impl Body {
    /// Node `id` of `scene` as the world shows it at time 0.
    pub fn of(scene: &Scene, id: NodeId) -> Option<Body> {
        let ev = crate::scene::eval::evaluate(scene, 0.0, &Default::default());
        let placements = ev.placements();
        let k = placements.iter().position(|p| p.node == id)?;
        let b = crate::scene::bounds::bounds(&ev, &placements, Some(k))?;
        let size = b.size().max();
        (size > 1e-9).then(|| Body { size, base: ev.position(&placements[k]).y - b.min.y })
    }
}

impl MotionValue {
    pub fn motion(&self) -> Option<Motion> {
        motion::motions(&self.scene).into_iter().next()
    }
}

/// What a motion path names: a motion value, or a motion playing in a scene.
enum MotionAt {
    Value(MotionValue),
    Scene { name: String, scene: Scene, motion: Motion },
}

#[derive(Debug, Clone)]
pub enum Value {
    /// A scene or a model: a scene graph.
    Graph(Scene),
    Motion(MotionValue),
}

#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ExecError {
    #[error("no {what} named {name}{}", suggestion.as_ref().map(|s| format!("; did you mean {s}?")).unwrap_or_default())]
    Unknown { what: &'static str, name: String, suggestion: Option<String> },
    #[error(
        "no {what} named {name} in this database; the sample library has one: `animdb sample-db --seed` stores the sample library in the database"
    )]
    NotSeeded { what: &'static str, name: String },
    #[error("{name} names {count} nodes in {scene}; name one of them by its path")]
    Ambiguous { name: String, scene: String, count: usize },
    #[error("{name} is a {found}, where a {expected} is wanted")]
    WrongKind { name: String, found: &'static str, expected: &'static str },
    #[error("{0}")]
    Timing(#[from] timing::TimingError),
    #[error("{0}")]
    Limit(#[from] super::limits::LimitError),
    #[error("the window ends ({end} s) before it starts ({start} s): write the earlier time first")]
    ReversedWindow { start: f64, end: f64 },
    #[error(
        "the window {start:.4e} s to {end:.4e} s reaches past the {max:e} s a story may last: give times within it"
    )]
    WindowTooLong { start: f64, end: f64, max: f64 },
    #[error("{0}")]
    Other(String),
}

/// The database a session reads from, and writes to on `SAVE … TO DATABASE`.
pub type SharedStore<'s> = &'s std::cell::RefCell<dyn Store + 's>;

/// The session's results and the database behind them.
#[derive(Clone)]
pub struct Session<'s> {
    pub store: SharedStore<'s>,
    /// A dry run (a preview) reads the database and writes no file and no object.
    pub dry: bool,
    /// Named results, in the order they were made; a name made again replaces the older value.
    /// Shared, so that the copy a statement works on (and a preview) costs a pointer per result.
    pub results: Vec<(String, std::rc::Rc<Value>)>,
    /// Frames per second of WHEN windows.
    pub fps: f64,
    /// The scene a name without one refers to: the last scene a statement made or changed.
    pub current: Option<String>,
    /// What the last statement has to say besides its result: which joint a RETARGET moved, targets out
    /// of reach.
    pub notes: Vec<String>,
    /// The version of each stored scene this session read, by name: a SAVE over a newer one (another
    /// user's) would lose it, and is refused.
    pub read_versions: std::cell::RefCell<std::collections::HashMap<String, u32>>,
    /// Where each object the session made came from.
    pub lineage: super::lineage::Lineages,
    /// Sources played to judge results against, shared by the copies previews run on: the next
    /// preview of a statement nudged in a view judges against the same source.
    pub plays: std::rc::Rc<crate::lint::Plays>,
    /// Retargets' plans, shared so: the next nudge of a RETARGET's target is planned already.
    pub plans: std::rc::Rc<crate::ik::retarget::Plans>,
}

impl<'s> Session<'s> {
    pub fn new(store: SharedStore<'s>) -> Self {
        Session {
            store,
            dry: false,
            results: Vec::new(),
            fps: 30.0,
            current: None,
            notes: Vec::new(),
            read_versions: Default::default(),
            lineage: Default::default(),
            plays: Default::default(),
            plans: Default::default(),
        }
    }

    /// What `st` would do, on a copy of the session that writes nothing: the preview of a pending
    /// statement.
    pub fn preview(&self, st: &Statement) -> Result<(Session<'s>, String), ExecError> {
        let mut copy = self.clone();
        copy.dry = true;
        copy.notes.clear();
        let made = copy.apply(st)?;
        copy.dry = self.dry;
        Ok((copy, made))
    }

    /// Statements in turn on one copy, each seeing what the ones before it made (a GET, then the USE of
    /// what it got). Fails with the index of the statement that failed.
    pub fn preview_all(&self, sts: &[Statement]) -> Result<(Session<'s>, Vec<String>), (usize, ExecError)> {
        let mut copy = self.clone();
        copy.dry = true;
        copy.notes.clear();
        let mut made = Vec::with_capacity(sts.len());
        for (k, st) in sts.iter().enumerate() {
            made.push(copy.apply(st).map_err(|e| (k, e))?);
        }
        copy.dry = self.dry;
        Ok((copy, made))
    }

    /// The names of the session's scenes, oldest first.
    pub fn scene_names(&self) -> impl Iterator<Item = &str> {
        self.results.iter().filter(|(_, v)| matches!(**v, Value::Graph(_))).map(|(n, _)| n.as_str())
    }

    pub fn get(&self, name: &str) -> Option<&Value> {
        self.results.iter().rev().find(|(n, _)| n == name).map(|(_, v)| &**v)
    }

    fn put(&mut self, name: String, value: Value) {
        if matches!(value, Value::Graph(_)) {
            self.current = Some(name.clone());
        }
        self.results.retain(|(n, _)| n != &name);
        self.results.push((name, std::rc::Rc::new(value)));
    }

    fn unknown(&self, what: &'static str, name: &str) -> ExecError {
        // A database made before the sample library had this object (or made empty) lacks what the
        // paper's scripts name: say where it is to be had.
        if crate::sample::names().iter().any(|n| n == name)
            && self.store.borrow().find(None, name).ok().flatten().is_none()
        {
            return ExecError::NotSeeded { what, name: name.into() };
        }
        let mut names: Vec<String> = self.results.iter().map(|(n, _)| n.clone()).collect();
        names.extend(self.store.borrow().list(None).unwrap_or_default().into_iter().map(|o| o.name));
        ExecError::Unknown {
            what,
            name: name.into(),
            suggestion: crate::vrml::error::suggest(name, names.iter().map(String::as_str)),
        }
    }

    /// The VRML97 text animdb writes for scene `name` (`scene`): playable in any browser, with what
    /// the library knows of its objects carried beside it.
    pub fn file_text(&self, name: &str, scene: &Scene) -> Result<String, ExecError> {
        let extra = self.lineage_of(name, scene);
        let extra = |k: Kind, n: &str| extra.get(&(k, n.to_string())).cloned();
        super::generate::file_text(&*self.store.borrow(), name, scene, &extra)
            .map_err(|e| ExecError::Other(e.to_string()))
    }

    /// What the session knows of where each object of scene `name` came from, as metadata to take
    /// along (by kind and the name the scene gives it).
    fn lineage_of(
        &self,
        name: &str,
        scene: &Scene,
    ) -> std::collections::HashMap<(Kind, String), Vec<crate::db::MetaEntry>> {
        let store = self.store.borrow();
        crate::db::export::objects_of(name, scene)
            .into_iter()
            .flat_map(|(outer, inner)| std::iter::once(outer).chain(inner))
            .filter_map(|(kind, found, _)| Some(((kind, found.clone()), self.lineage.meta(&*store, kind, &found)?)))
            .collect()
    }

    /// The scene graph a name stands for: a result of this session, else a stored scene or model.
    fn graph(&self, name: &str) -> Result<Scene, ExecError> {
        match self.get(name) {
            Some(Value::Graph(s)) => return Ok(s.clone()),
            Some(Value::Motion(_)) => {
                return Err(ExecError::WrongKind { name: name.into(), found: "motion", expected: "scene or model" });
            }
            None => {}
        }
        if let Ok(Some(o)) = self.store.borrow().find(Some(Kind::Scene), name) {
            self.read_versions.borrow_mut().entry(o.name.clone()).or_insert(o.version);
            return export::assemble(&*self.store.borrow(), o.id).map_err(|e| ExecError::Other(e.to_string()));
        }
        if let Ok(Some(o)) = self.store.borrow().find(Some(Kind::Model), name) {
            return export::model_with_motions(&*self.store.borrow(), o.id)
                .map_err(|e| ExecError::Other(e.to_string()));
        }
        Err(self.unknown("scene or model", name))
    }

    /// A path's scene and, for a longer path, the node it names inside (searching at any depth).
    fn locate(&self, path: &Path) -> Result<(Scene, Option<NodeId>), ExecError> {
        let scene = self.graph(&path.0[0])?;
        let mut node = None;
        for seg in &path.0[1..] {
            let found = edit::find_all(&scene, node, seg);
            match found.len() {
                0 => return Err(self.node_unknown(&scene, seg, &path.0[0])),
                1 => node = Some(found[0]),
                n => return Err(ExecError::Ambiguous { name: seg.clone(), scene: path.to_string(), count: n }),
            }
        }
        Ok((scene, node))
    }

    fn node_unknown(&self, scene: &Scene, name: &str, in_scene: &str) -> ExecError {
        // Sorted, so that of two names as close the same one is offered every time.
        let mut names: Vec<String> = scene.def_index().keys().map(|k| k.to_string()).collect();
        names.sort();
        ExecError::Unknown {
            what: "node",
            name: format!("{name} in {in_scene}"),
            suggestion: crate::vrml::error::suggest(name, names.iter().map(String::as_str)),
        }
    }

    /// The node named `name` in `scene` (ROOT: none, the top level).
    fn node_in(&self, scene: &Scene, name: &Path, scene_name: &str) -> Result<Option<NodeId>, ExecError> {
        if name.0.len() == 1 && name.0[0].eq_ignore_ascii_case("ROOT") {
            return Ok(None);
        }
        let mut node = None;
        for seg in &name.0 {
            let found = edit::find_all(scene, node, seg);
            match found.len() {
                0 => return Err(self.node_unknown(scene, seg, scene_name)),
                1 => node = Some(found[0]),
                n => return Err(ExecError::Ambiguous { name: seg.clone(), scene: scene_name.into(), count: n }),
            }
        }
        Ok(node)
    }

    fn seconds(&self, t: Time) -> f64 {
        match t {
            Time::Frames(f) => f / self.fps,
            Time::Seconds(s) => s,
        }
    }

    pub fn window_seconds(&self, w: &Window) -> (f64, f64) {
        (self.seconds(w.start), self.seconds(w.end))
    }

    fn motion_value(&self, path: &Path) -> Result<MotionValue, ExecError> {
        match self.get(&path.0[0]) {
            Some(Value::Motion(m)) if path.0.len() == 1 => Ok(m.clone()),
            _ => Err(self.motion_missing(path, None)),
        }
    }

    /// The error for a motion path that names nothing: a motion of the database is to be got first
    /// (GET … FROM its model); else the closest name.
    fn motion_missing(&self, path: &Path, in_scene: Option<(&Scene, &str)>) -> ExecError {
        let stored = self.store.borrow().find(Some(Kind::Motion), path.last()).ok().flatten();
        if let Some(o) = stored {
            // Named as the paper's scripts do (GET kicking FROM Dog_kicking.dog): the model, in the
            // scene the motion came in where there is one.
            let store = self.store.borrow();
            let on = store.outline(o.id, crate::db::Held::First(0)).map(|o| o.parents).unwrap_or_default();
            let scene = on.iter().find(|p| p.kind == Kind::Scene && p.latest);
            let from = on.iter().find(|p| p.kind == Kind::Model).map(|model| match scene {
                Some(scene) => format!("{}.{}", scene.name, model.name),
                None => model.name.clone(),
            });
            let m = path.last();
            return ExecError::Other(format!(
                "{path} is a motion of the database, not yet of this session: GET {m} FROM {} first",
                from.unwrap_or_else(|| "its model".into())
            ));
        }
        match in_scene {
            Some((scene, name)) => match scene_motion(scene, name, path.last()) {
                Err(e) => e,
                Ok(_) => self.unknown("motion", &path.to_string()),
            },
            None => self.unknown("motion", &path.to_string()),
        }
    }

    /// `e` (a motion not found where a statement looked), or, where `path` names a motion of the
    /// database the session has not got yet, the statement that gets it.
    fn or_stored_motion(&self, e: ExecError, path: &Path) -> ExecError {
        match e {
            ExecError::Unknown { .. }
                if self.store.borrow().find(Some(Kind::Motion), path.last()).ok().flatten().is_some() =>
            {
                self.motion_missing(path, None)
            }
            e => e,
        }
    }

    /// What a motion path names, by one rule for every statement: a motion value of the session
    /// (`walking1`); or a motion in a scene or model, named first (`Scene.model.motion`, `Nancy.walking`,
    /// a result of the session or a stored object), else in the current scene (`model.motion`,
    /// `motion`). Nodes between the first name and the motion narrow the search to their subtree.
    fn resolve_motion(&self, path: &Path) -> Result<MotionAt, ExecError> {
        let head = &path.0[0];
        if path.0.len() == 1
            && let Some(Value::Motion(m)) = self.get(head)
        {
            return Ok(MotionAt::Value(m.clone()));
        }
        // A node of the current scene comes before a stored object of the same name (`Andy.walking1`
        // after Andy was inserted).
        let in_current = || {
            self.current.as_ref().and_then(|c| match self.get(c) {
                Some(Value::Graph(g)) => Some(!edit::find_all(g, None, head).is_empty()),
                _ => None,
            })
        };
        let names_graph = path.0.len() > 1
            && match self.get(head) {
                Some(Value::Graph(_)) => true,
                Some(Value::Motion(_)) => false,
                None if in_current() == Some(true) => false,
                None => {
                    let store = self.store.borrow();
                    [Kind::Scene, Kind::Model].iter().any(|k| store.find(Some(*k), head).ok().flatten().is_some())
                }
            };
        let (scene_name, nodes) = if names_graph {
            (head.clone(), &path.0[1..path.0.len() - 1])
        } else {
            match &self.current {
                Some(c) => (c.clone(), &path.0[..path.0.len() - 1]),
                None => return Err(self.motion_missing(path, None)),
            }
        };
        let scene = self.graph(&scene_name)?;
        let node = if nodes.is_empty() { None } else { self.node_in(&scene, &Path(nodes.to_vec()), &scene_name)? };
        let found = motion::motions(&scene).into_iter().find(|m| {
            (m.name == path.last() || scene.node(m.sensor).def == Some(path.last()))
                && node.is_none_or(|n| m.target_nodes().iter().any(|t| edit::subtree(&scene, n).contains(t)))
        });
        match found {
            Some(motion) => Ok(MotionAt::Scene { name: scene_name, scene, motion }),
            None => Err(self.motion_missing(path, Some((&scene, &scene_name)))),
        }
    }

    /// A motion path that must name a motion playing in a scene (RETARGET, JOIN … WITH translation).
    fn scene_motion_at(&self, path: &Path, statement: &str) -> Result<(String, Scene, Motion), ExecError> {
        match self.resolve_motion(path)? {
            MotionAt::Scene { name, scene, motion } => Ok((name, scene, motion)),
            MotionAt::Value(_) => Err(ExecError::Other(format!(
                "{statement} works on a motion playing on a model: USE {path} TO a model first, then name it as \
                 Scene.model.{}",
                path.last()
            ))),
        }
    }

    /// Runs one statement: the session changes only if it succeeds. Returns what it made or changed.
    pub fn execute(&mut self, st: &Statement) -> Result<String, ExecError> {
        let mut next = self.clone();
        next.notes.clear();
        let made = next.apply(st)?;
        *self = next;
        Ok(made)
    }

    fn save(&mut self, target: &Path, save_as: &Option<Path>, value: Value) -> String {
        let name = save_as.as_ref().unwrap_or(target).to_string();
        self.put(name.clone(), value);
        name
    }

    /// Runs a statement: its window checked first, its result after (see [`super::limits`]).
    fn apply(&mut self, st: &Statement) -> Result<String, ExecError> {
        let window = match st {
            Statement::Insert { when, .. } | Statement::Use { when, .. } | Statement::Join { when, .. } => *when,
            Statement::Project { when, .. } => Some(*when),
            _ => None,
        };
        if let Some(w) = window {
            let (start, end) = self.window_seconds(&w);
            if end < start {
                return Err(ExecError::ReversedWindow { start, end });
            }
            // A window past what a motion may last would be keyed over all of it (a 35 MB file).
            let max = super::limits::MAX_DURATION;
            if !(start.abs() <= max && end.abs() <= max) {
                return Err(ExecError::WindowTooLong { start, end, max });
            }
        }
        let made = self.apply_unchecked(st)?;
        self.lineage.after(&*self.store.borrow(), st, &made);
        // What is opened was built elsewhere (and read with the reader's own limits); the rest is
        // what a script builds.
        let builds = !matches!(
            st,
            Statement::Open { .. }
                | Statement::OpenFile { .. }
                | Statement::NewScene { .. }
                | Statement::Query(_)
                | Statement::Save { .. }
        );
        match self.get(&made) {
            Some(Value::Graph(s)) if builds => super::limits::check(s)?,
            Some(Value::Motion(m)) if builds => super::limits::check(&m.scene)?,
            _ => {}
        }
        Ok(made)
    }

    fn apply_unchecked(&mut self, st: &Statement) -> Result<String, ExecError> {
        match st {
            Statement::Delete { object, scene, save_as } => {
                let mut s = self.graph(&scene.to_string())?;
                let id = self
                    .node_in(&s, object, &scene.to_string())?
                    .ok_or_else(|| ExecError::Other("DELETE needs a node, not ROOT".into()))?;
                // The motions of what went (its clocks and interpolators) go with it.
                let idle = edit::idle_clocks(&s);
                edit::remove(&mut s, id);
                edit::remove_new_idle(&mut s, &idle);
                Ok(self.save(scene, save_as, Value::Graph(s)))
            }
            Statement::Extract { object, scene, save_as } => {
                let (s, _) = self.locate(scene)?;
                let id = self
                    .node_in(&s, object, &scene.to_string())?
                    .ok_or_else(|| ExecError::Other("EXTRACT needs a node, not ROOT".into()))?;
                let name = save_as.as_ref().unwrap_or(object).last().to_string();
                Ok(self.save(object, save_as, Value::Graph(extract_placed(&s, id, &name))))
            }
            Statement::Insert { object, scene, parent, when, save_as } => {
                let mut target = self.graph(&scene.to_string())?;
                let (mut part, node) = self.locate(object)?;
                if let Some(n) = node {
                    part = subscene(&part, &[n]);
                }
                super::limits::check_sum(&target, &part)?;
                // A scene goes in as one group named after it; a model keeps its root.
                let is_scene = self.get(&object.0[0]).is_none()
                    && self.store.borrow().find(Some(Kind::Scene), &object.0[0]).ok().flatten().is_some();
                let parent_id = match parent {
                    Some(p) => self.node_in(&target, p, &scene.to_string())?,
                    None => None,
                };
                let roots = if is_scene {
                    wrap_scene(&mut target, &part, object.last(), parent_id)
                } else {
                    edit::insert(&mut target, &part, parent_id)
                };
                if let (Some(w), Some(r)) = (when, roots.first()) {
                    let (t0, t1) = self.window_seconds(w);
                    present_during(&mut target, *r, t0, t1);
                }
                Ok(self.save(scene, save_as, Value::Graph(target)))
            }
            Statement::Edit { object, position, size, orientation, scene, save_as } => {
                let mut s = self.graph(&scene.to_string())?;
                let id = self
                    .node_in(&s, object, &scene.to_string())?
                    .ok_or_else(|| ExecError::Other("EDIT needs a node, not ROOT".into()))?;
                if !edit::make_transformable(&mut s, id) {
                    return Err(ExecError::Other(format!(
                        "{object} is a {}, which has no position, size or orientation",
                        s.node(id).type_name()
                    )));
                }
                // The values move, scale and turn the object from where it is (see LANGUAGE.md).
                let now = |s: &Scene, name: &str| s.field_value(id, name).map(|v| v.into_owned());
                if let Some(p) = position {
                    let t = now(&s, "translation").and_then(|v| v.as_vec3()).unwrap_or([0.0; 3]);
                    let v = [0, 1, 2].map(|i| (t[i] as f64 + p[i]) as f32);
                    edit::set_field(&mut s, id, "translation", FieldValue::Vec3f(v));
                }
                if let Some(z) = size {
                    let c = now(&s, "scale").and_then(|v| v.as_vec3()).unwrap_or([1.0; 3]);
                    let v = [0, 1, 2].map(|i| (c[i] as f64 * z[i]) as f32);
                    edit::set_field(&mut s, id, "scale", FieldValue::Vec3f(v));
                }
                // A zero angle is no turn, whatever its axis: the Model Metadata view's "no change" is
                // `ORIENTATION (0, 0, 0, 0)` (section 3.3.3).
                if let Some(r) = orientation.filter(|r| r[3] != 0.0) {
                    let axis = nalgebra::Vector3::new(r[0], r[1], r[2]);
                    let Some(axis) = nalgebra::Unit::try_new(axis, 1e-12) else {
                        return Err(ExecError::Other(format!(
                            "ORIENTATION ({}, {}, {}, {}) has no axis: give a direction that is not (0, 0, 0)",
                            r[0], r[1], r[2], r[3]
                        )));
                    };
                    let turn = nalgebra::UnitQuaternion::from_axis_angle(&axis, r[3].to_radians());
                    let c = now(&s, "rotation").and_then(|v| v.as_rotation()).unwrap_or([0.0, 0.0, 1.0, 0.0]);
                    let q = turn * crate::scene::math::quat(c);
                    edit::set_field(&mut s, id, "rotation", FieldValue::Rotation(crate::scene::math::rotation(&q)));
                }
                Ok(self.save(scene, save_as, Value::Graph(s)))
            }
            Statement::Get { motion, from, save_as } => {
                let (s, node) = self.locate(from)?;
                let ms = motion::motions(&s);
                let m = ms
                    .iter()
                    .filter(|m| m.name == motion.last() || s.node(m.sensor).def == Some(motion.last()))
                    .find(|m| node.is_none_or(|n| m.target_nodes().iter().any(|t| edit::subtree(&s, n).contains(t))))
                    .ok_or_else(|| {
                        let names: Vec<&str> = ms.iter().map(|m| m.name.as_str()).collect();
                        ExecError::Unknown {
                            what: "motion",
                            name: format!("{motion} in {from}"),
                            suggestion: crate::vrml::error::suggest(motion.last(), names.iter().copied()),
                        }
                    })?;
                let moved = m.target_nodes();
                let value = MotionValue {
                    scene: crate::db::import::motion_scene(&s, m),
                    bindings: export::bindings(&crate::db::import::channels(&s, m)),
                    body: match moved.as_slice() {
                        [one] if s.node(*one).hanim().is_none() => Body::of(&s, *one),
                        _ => None,
                    },
                };
                Ok(self.save(motion, save_as, Value::Motion(value)))
            }
            Statement::Crop { motion, percent, save_as } => {
                self.adjust(motion, save_as, true, |s, m| timing::crop(s, m, *percent))
            }
            Statement::Duplicate { motion, times, save_as } => {
                self.adjust(motion, save_as, true, |s, m| timing::duplicate(s, m, *times))
            }
            Statement::ChangeSpeed { motion, factor, save_as } => {
                self.adjust(motion, save_as, false, |s, m| timing::change_speed(s, m, *factor))
            }
            Statement::Project { motion, when, save_as } => {
                let (t0, t1) = self.window_seconds(when);
                self.adjust(motion, save_as, true, |s, m| timing::project(s, m, t0, t1))
            }
            Statement::Use { motion, to, map, when, save_as } => {
                let mut mv = self.motion_value(motion)?;
                // How long the window a motion is cut to is, when it is.
                let mut cut = None;
                // A window shorter than a motion that plays once cuts it: what plays is its first
                // t1 − t0 seconds, and the statements after act on that (see LANGUAGE.md).
                if let (Some(w), Some(m)) = (when, mv.motion()) {
                    let (t0, t1) = self.window_seconds(w);
                    if t1 <= t0 {
                        return Err(ExecError::Other(format!(
                            "the window ({}, {}) ends before it starts: give it as (from, to)",
                            w.start, w.end
                        )));
                    }
                    if !m.looping && m.duration > t1 - t0 + 1e-9 {
                        timing::project(&mut mv.scene, &m, 0.0, t1 - t0)?;
                        cut = Some(t1 - t0);
                    }
                }
                let mut target = self.graph(&to.0[0])?;
                let model =
                    if to.0.len() > 1 { self.node_in(&target, &Path(to.0[1..].to_vec()), &to.0[0])? } else { None };
                let mut bindings = mv.bindings.clone();
                // MAP a.X.Interp TO b.X.Interp pairs name the interpolators of the two models; the joint
                // driven keeps its name unless the pair says otherwise.
                for (a, b) in map {
                    let (ai, bj) = (a.0.get(1).cloned().unwrap_or_default(), b.0.get(1).cloned().unwrap_or_default());
                    for bd in bindings.iter_mut().filter(|bd| bd.interpolator == ai) {
                        if bj != ai {
                            bd.target = bj.trim_end_matches("XOI").to_string();
                        }
                    }
                }
                // A motion of one rigid object (a ball's) moves the node it is used on, whatever its name.
                if let Some(m) = model {
                    let single =
                        bindings.first().map(|b| b.target.clone()).filter(|t| bindings.iter().all(|b| &b.target == t));
                    if let Some(t) = single
                        && crate::scene::attach::find_target(&target, Some(m), &t).is_none()
                        && let Some(def) = target.node(m).def.map(str::to_string)
                    {
                        for b in &mut bindings {
                            b.target = def.clone();
                        }
                    }
                }
                // A window that opens as a limb meets the object (the kick reaching the ball) opens at
                // that touch: the object's motion starts when it is struck, not a few frames off it.
                let mut window = when.map(|w| self.window_seconds(&w));
                if let (Some((t0, t1)), Some(object)) = (window, model)
                    && let Some(touch) = crate::scene::touch::first_touch(&target, object, t0, TOUCH_WITHIN)
                    && (touch.time - t0).abs() > 0.5 / 120.0
                {
                    self.notes.push(format!(
                        "{motion} starts at {:.3} s, when {} touches {} (WHEN said {t0:.3} s)",
                        touch.time,
                        touch.joint,
                        to.last()
                    ));
                    window = Some((touch.time, touch.time + t1 - t0));
                }
                let t0 = window.map(|w| w.0).unwrap_or(0.0);
                let before = target.clone();
                let idle = edit::idle_clocks(&target);
                let attached = attach_motion(&mut target, &mv.scene, &bindings, model);
                if !bindings.is_empty() && attached.unmatched.len() == bindings.len() {
                    let wanted: Vec<&str> = bindings.iter().map(|b| b.target.as_str()).collect();
                    return Err(ExecError::Other(format!(
                        "{motion} moves nothing on {to}: it drives {}, which {to} does not have; pair them with MAP",
                        wanted.join(", ")
                    )));
                }
                if let Some(&sensor) = attached.nodes.first() {
                    from_where_it_is(&before, &mut target, sensor, t0, mv.body);
                    // What the window cuts while it travels (a roll) comes to rest, not to a dead stop.
                    if let Some(length) = cut
                        && let Some(used) = motion::motions(&target).into_iter().find(|c| c.sensor == sensor)
                        && super::seam::end_speed(&target, &used) > super::seam::MOVING
                    {
                        let rest = super::seam::REST.min(length * super::seam::REST_SHARE);
                        super::seam::come_to_rest(&mut target, &used, rest / length);
                        self.notes.push(format!(
                            "{motion} comes to rest over the last {rest:.2} s of the window, which cuts it moving \
                             (PROJECT would cut it dead)"
                        ));
                    }
                    // The motion is known in the scene by the name it was used under.
                    let mut taken = crate::scene::attach::def_names(&target);
                    taken.remove(target.node(sensor).def.unwrap_or(""));
                    target.node_mut(sensor).def =
                        Some(crate::scene::attach::unique_name(&format!("{}_Time", motion.last()), &mut taken).into());
                    if let Some((t0, t1)) = window {
                        edit::set_field(&mut target, sensor, "startTime", FieldValue::Time(t0));
                        edit::set_field(&mut target, sensor, "stopTime", FieldValue::Time(t1));
                        self.strike(&mut target, sensor);
                    }
                }
                // The interpolators of joints the model lacks drive nothing: they do not come along.
                edit::remove_new_idle(&mut target, &idle);
                Ok(self.save(&Path(vec![to.0[0].clone()]), save_as, Value::Graph(target)))
            }
            Statement::Disregard { motion, from, save_as } => {
                let mut scene = self.graph(&from.0[0])?;
                let model = if from.0.len() > 1 {
                    self.node_in(&scene, &Path(from.0[1..].to_vec()), &from.0[0])?
                } else {
                    None
                };
                let ms = motion::motions(&scene);
                let inside = |m: &Motion| {
                    model.is_none_or(|n| m.target_nodes().iter().any(|t| edit::subtree(&scene, n).contains(t)))
                };
                let gone: Vec<&Motion> = ms.iter().filter(|m| m.name == motion.last() && inside(m)).collect();
                if gone.is_empty() {
                    let names: Vec<&str> = ms.iter().map(|m| m.name.as_str()).collect();
                    return Err(ExecError::Unknown {
                        what: "motion",
                        name: format!("{motion} on {from}"),
                        suggestion: crate::vrml::error::suggest(motion.last(), names.iter().copied()),
                    });
                }
                let ids: Vec<NodeId> = gone
                    .iter()
                    .flat_map(|m| std::iter::once(m.sensor).chain(m.channels.iter().map(|c| c.interpolator)))
                    .collect();
                for id in ids {
                    edit::remove(&mut scene, id);
                }
                Ok(self.save(&Path(vec![from.0[0].clone()]), save_as, Value::Graph(scene)))
            }
            Statement::Retarget { motion, target, point, effector, keep, contact, chain, hold, save_as } => {
                use crate::ik::retarget as rt;
                let (scene_name, scene, m) = self.scene_motion_at(motion, "RETARGET")?;
                let m = &m;
                // The motion is retargeted in the posture the model's other motions leave it in.
                let context = settled(&scene, m);
                let mut opts = rt::RetargetOptions {
                    end_effector: effector.clone(),
                    keep: keep
                        .iter()
                        .map(|k| rt::Keep { joint: k.joint.clone(), below: k.below, height: k.height })
                        .collect(),
                    contact: contact.map(|c| (self.seconds(c) / m.duration).clamp(1e-6, 1.0)),
                    chain_joints: chain.unwrap_or(2),
                    hold: *hold,
                    context,
                    ..Default::default()
                };
                // Every chain tried below is planned on the model posed once at each frame, or was
                // planned so by the statement before on the same scene (a nudge of the target).
                let planner = self.plans.planner(&scene, m, opts.fps, opts.context);
                let plan = planner.plan(&opts).map_err(|e| ExecError::Other(e.to_string()))?;
                let found = edit::find_all(&scene, None, target.last());
                let object = match (found.as_slice(), point) {
                    ([id], _) => Some(*id),
                    ([], Some(_)) => None,
                    ([], None) => return Err(self.node_unknown(&scene, target.last(), &scene_name)),
                    (many, _) => {
                        return Err(ExecError::Ambiguous {
                            name: target.to_string(),
                            scene: scene_name,
                            count: many.len(),
                        });
                    }
                };
                let offset =
                    point.map(|p| nalgebra::Vector3::new(p[0], p[1], p[2])).unwrap_or_else(nalgebra::Vector3::zeros);
                // The point is read on the target object where it is at the contact; the contact of a loop
                // depends on the point (the frame closest to it), so it is found once more from there.
                let start = scene.field_value(m.sensor, "startTime").and_then(|v| v.as_f64()).unwrap_or(0.0);
                let point_at = |fraction: f64| {
                    let at = (start + fraction * m.duration).max(context.unwrap_or(0.0));
                    match object {
                        Some(id) => crate::scene::surface::touching(&scene, id, offset, at),
                        None => offset,
                    }
                };
                // An object that another motion moves (a ball that falls, then rolls) is met at the swing:
                // the effector arrives moving, as a kick sends a ball off, not at its rest.
                let causes = !m.looping
                    && opts.contact.is_none()
                    && object.is_some_and(|id| {
                        let inside = edit::subtree(&scene, id);
                        motion::motions(&scene)
                            .iter()
                            .any(|o| o.sensor != m.sensor && o.target_nodes().iter().any(|t| inside.contains(t)))
                    });
                let mut fraction = match opts.contact {
                    Some(c) => c,
                    None if causes => plan.swing_contact(),
                    None => plan.inferred_contact(),
                };
                // Only a loop's contact depends on where the point is.
                let passes = if m.looping && opts.contact.is_none() { 2 } else { 0 };
                for _ in 0..passes {
                    let k = plan.contact_frame(opts.contact, m.looping, point_at(fraction));
                    fraction = plan.fraction(k);
                }
                opts.target = point_at(fraction);
                // A struck object is met where the swing comes in along the ground: the point of its
                // surface that the swing's way, level, meets first through its middle (a ball on a floor
                // is kicked from behind, at the height of its middle), so that the limb hits it moving
                // toward it rather than passing through it to the offset's point.
                let aimed = opts.target;
                let swing = plan.velocity(fraction, m.duration);
                if causes && let Some(id) = object {
                    let at = (start + fraction * m.duration).max(context.unwrap_or(0.0));
                    let level = nalgebra::Vector3::new(swing.x, 0.0, swing.z);
                    if let Some(p) = crate::scene::surface::struck(&scene, id, level, at) {
                        opts.target = p;
                    }
                }
                opts.contact = Some(fraction);
                // What the result does, measured on the result (evaluated as it plays, not taken from the
                // solver); `animdb retarget`, which writes a file, measures the file read back.
                let solve_on = |plan: &rt::Plan, opts: &rt::RetargetOptions| {
                    let r = rt::retarget_planned(&scene, m, plan, opts).map_err(|e| ExecError::Other(e.to_string()))?;
                    let measured = rt::measure(
                        &r.scene,
                        &m.name,
                        (&r.end_effector, r.tip),
                        opts.target,
                        fraction * m.duration,
                        &opts.keep,
                        opts.fps,
                        context,
                    )
                    .ok_or_else(|| ExecError::Other(format!("{} does not play in the retargeted scene", m.name)))?;
                    Ok::<_, ExecError>((r, measured))
                };
                let (mut r, mut measured) = solve_on(&plan, &opts)?;
                // How long a chain the options' own would need to be: asked by the lengthening below
                // and by the note when it does not reach, worked out once.
                let plain_longer = std::cell::OnceCell::new();
                let longer_plain =
                    || plain_longer.get_or_init(|| rt::longer_chain_reaching(&planner, &opts, fraction)).clone();
                // Without CHAIN, the chain is as long as it takes to reach (a seated woman leans to pet
                // the dog), from two joints above the end effector up to four more.
                let mut lengthened = None;
                let mut through_feet = None;
                // The result as played, where it was judged already.
                let mut played = None;
                if measured.miss > REACHED && chain.is_none() {
                    // Below the joints that carry the figure's feet first; through them only where the
                    // feet stay where they were, as played.
                    let over = rt::RetargetOptions { over_feet: true, ..opts.clone() };
                    let tries = [(&opts, longer_plain())]
                        .into_iter()
                        .chain(std::iter::once_with(|| (&over, rt::longer_chain_reaching(&planner, &over, fraction))));
                    for (base, found) in tries {
                        let Some((n, added)) = found else { continue };
                        let longer = rt::RetargetOptions { chain_joints: n, ..base.clone() };
                        let plan = planner.plan(&longer).map_err(|e| ExecError::Other(e.to_string()))?;
                        let (r2, m2) = solve_on(&plan, &longer)?;
                        if m2.miss >= measured.miss {
                            continue;
                        }
                        let mut judged = None;
                        if longer.over_feet {
                            judged = crate::lint::against_source(&scene, m, &r2.scene, context, &r2.chain, &self.plays);
                            let moved = judged.as_ref().and_then(|p| {
                                p.findings.iter().find(|f| {
                                    matches!(f.kind, crate::lint::FindingKind::Below | crate::lint::FindingKind::Lifted)
                                })
                            });
                            if let Some(f) = moved {
                                through_feet = Some(format!(
                                    "turning {} too would reach, but {f}: the chain stays below it",
                                    added.join(" and ")
                                ));
                                continue;
                            }
                        }
                        (r, measured, lengthened, played) = (r2, m2, Some((n, added)), judged);
                        break;
                    }
                }
                let t = opts.target;
                let how = if measured.miss <= REACHED {
                    "reaches".to_string()
                } else {
                    format!("comes within {:.3} m of", measured.miss)
                };
                let when = if !m.looping && fraction >= 1.0 - 1e-9 {
                    "the end"
                } else if causes {
                    "the swing"
                } else {
                    "the contact"
                };
                let effector = if r.tip == nalgebra::Vector3::zeros() {
                    r.end_effector.clone()
                } else {
                    format!("{}'s tip", r.end_effector)
                };
                self.notes.push(format!(
                    "{effector} (turning {}) {how} ({:.3}, {:.3}, {:.3}) at {when} ({:.3} s) of {}",
                    r.chain.join(", "),
                    t.x,
                    t.y,
                    t.z,
                    fraction * m.duration,
                    m.name
                ));
                if causes {
                    self.notes.push(format!(
                        "it strikes {target} moving at {:.2} m/s (its swing), where the swing meets it rather \
                         than at ({:.3}, {:.3}, {:.3}); a motion of {target} used WHEN near {:.3} s starts when it strikes",
                        measured.velocity.norm(),
                        aimed.x,
                        aimed.y,
                        aimed.z,
                        start + fraction * m.duration
                    ));
                }
                if let Some((n, added)) = &lengthened {
                    self.notes.push(format!(
                        "two joints do not reach: {} turn{} too (CHAIN {n}; CHAIN 2 keeps to two)",
                        added.join(" and "),
                        if added.len() == 1 { "s" } else { "" }
                    ));
                }
                self.notes.extend(through_feet);
                self.notes.extend(rt::shortfalls(&measured, 20));
                // What a browser shows between the keys, against the motion before.
                if let Some(played) =
                    played.or_else(|| crate::lint::against_source(&scene, m, &r.scene, context, &r.chain, &self.plays))
                {
                    self.notes.extend(played.notes(8));
                }
                if chain.is_some_and(|n| n + 1 > r.chain.len()) {
                    self.notes.push(format!(
                        "the chain stops at {}: the joint above it carries the other limbs too, and turning it \
                         would tip the figure off its feet",
                        r.chain[0]
                    ));
                }
                if measured.miss > REACHED && lengthened.is_none() {
                    self.notes.push(match longer_plain() {
                        Some((n, added)) => format!("with CHAIN {n} (adding {}) it reaches", added.join(", ")),
                        None => match rt::move_closer(&scene, m, &measured, t) {
                            Some(c) => {
                                let mm = |x: f64| (x * 1000.0).round() / 1000.0;
                                let edit = Statement::Edit {
                                    object: Path(vec![c.model.clone()]),
                                    position: Some([mm(c.local.x), mm(c.local.y), mm(c.local.z)]),
                                    size: None,
                                    orientation: None,
                                    scene: Path(vec![scene_name.clone()]),
                                    save_as: None,
                                };
                                format!(
                                    "no longer chain reaches it; {} would, moved {:.3} m toward it: {edit}",
                                    c.model,
                                    c.world.norm()
                                )
                            }
                            None => "no longer chain reaches it either".into(),
                        },
                    });
                }
                let mut out = r.scene;
                // SAVE AS S.m: the retargeted motion becomes motion m of scene S.
                let (result, mname) = match save_as {
                    Some(p) if p.0.len() > 1 => (p.0[0].clone(), p.last().to_string()),
                    Some(p) => (p.0[0].clone(), m.name.clone()),
                    None => (scene_name.clone(), m.name.clone()),
                };
                if mname != m.name {
                    let mut taken = crate::scene::attach::def_names(&out);
                    out.node_mut(m.sensor).def =
                        Some(crate::scene::attach::unique_name(&format!("{mname}_Time"), &mut taken).into());
                }
                self.put(result.clone(), Value::Graph(out));
                Ok(result)
            }
            Statement::Join { motion, with: JoinWith::Motion(other), when, save_as } => {
                // The motion joined with: a motion on a model in a scene, `Scene.model.motion`.
                let scene_name = other.0[0].clone();
                let mut scene = self.graph(&scene_name).map_err(|e| self.or_stored_motion(e, other))?;
                let model = if other.0.len() > 2 {
                    self.node_in(&scene, &Path(other.0[1..other.0.len() - 1].to_vec()), &scene_name)?
                } else {
                    None
                };
                let second =
                    scene_motion(&scene, &scene_name, other.last()).map_err(|e| self.or_stored_motion(e, other))?;
                // The first: a motion of the session, put on the same model, or one of the same scene.
                let first = match self.get(&motion.0[0]) {
                    Some(Value::Motion(mv)) if motion.0.len() == 1 => {
                        let attached = attach_motion(&mut scene, &mv.scene.clone(), &mv.bindings.clone(), model);
                        let sensor = attached
                            .nodes
                            .first()
                            .copied()
                            .ok_or_else(|| ExecError::Other(format!("{motion} has no TimeSensor")))?;
                        motion::motions(&scene)
                            .into_iter()
                            .find(|m| m.sensor == sensor)
                            .ok_or_else(|| ExecError::Other(format!("{motion} moves nothing on {other}")))?
                    }
                    _ => scene_motion(&scene, &scene_name, motion.last())
                        .map_err(|e| self.or_stored_motion(e, motion))?,
                };
                let (t0, t1) = when.map(|w| self.window_seconds(&w)).unwrap_or((second.duration, second.duration));
                let (result, name) = match save_as {
                    Some(p) if p.0.len() > 1 => (p.0[0].clone(), p.last().to_string()),
                    Some(p) => (p.0[0].clone(), format!("{}_{}", first.name, second.name)),
                    None => (scene_name.clone(), format!("{}_{}", first.name, second.name)),
                };
                timing::join(&mut scene, &first, &second, t0, t1, &name, self.fps);
                self.put(result.clone(), Value::Graph(scene));
                Ok(result)
            }
            Statement::Join { motion, with: JoinWith::Translation(d), when, save_as } => {
                let (scene_name, mut scene, m) = self.scene_motion_at(motion, "JOIN … WITH translation")?;
                let window = when.map(|w| self.window_seconds(&w));
                if let Some(up) = timing::add_translation(&mut scene, &m, [d[0], d[1], d[2]], window) {
                    self.notes.push(format!(
                        "{} keeps its object at one height (it rolls or slides on a floor): it goes on along the \
                         floor, without the vertical {} of the translation",
                        m.name, up
                    ));
                }
                self.note_travel(&scene, &m, motion.last());
                Ok(self.save(&Path(vec![scene_name]), save_as, Value::Graph(scene)))
            }
            Statement::Query(q) => {
                let hits = self.store.borrow().query(q).map_err(|e| ExecError::Other(e.to_string()))?;
                Ok(hits
                    .iter()
                    .map(|h| format!("{:.3} {} {}", h.score, h.object.kind, h.object.name))
                    .collect::<Vec<_>>()
                    .join("\n"))
            }
            Statement::NewScene { name } => {
                self.put(name.to_string(), Value::Graph(crate::scene::build::Builder::with_hanim().finish()));
                Ok(name.to_string())
            }
            Statement::Open { scene, version: None } => {
                let s = self.graph(&scene.to_string())?;
                self.put(scene.to_string(), Value::Graph(s));
                Ok(scene.to_string())
            }
            Statement::Open { scene, version: Some(v) } => {
                // An older version, to look at or to go on from: saved, it becomes the newest (it is
                // read as of the newest, so no lost update is said), made from the version opened.
                let name = scene.to_string();
                let history = self.store.borrow().history(Kind::Scene, &name).unwrap_or_default();
                let Some(newest) = history.iter().map(|h| h.version).max() else {
                    return Err(self.unknown("scene", &name));
                };
                let Some(o) = history.iter().find(|h| h.version == *v) else {
                    return Err(ExecError::Other(format!(
                        "{name} has no version {v}: it has {}",
                        if newest == 1 { "version 1".to_string() } else { format!("versions 1 to {newest}") }
                    )));
                };
                let s = export::assemble(&*self.store.borrow(), o.id).map_err(|e| ExecError::Other(e.to_string()))?;
                self.read_versions.borrow_mut().insert(name.clone(), newest);
                let from = super::lineage::Lineage { sources: vec![(name.clone(), *v)], made_by: Vec::new() };
                self.lineage.set(Kind::Scene, &name, from);
                self.put(name.clone(), Value::Graph(s));
                Ok(name)
            }
            Statement::OpenFile { file, save_as } => {
                let path = std::path::Path::new(file);
                // Read, not stored: the database changes only by SAVE … TO DATABASE.
                let mut loaded = crate::load::read_scene(path, &Default::default())
                    .map_err(|e| ExecError::Other(e.diagnostic().render(crate::diagnostic::Form::Line)))?;
                // A file animdb wrote gives its motions back on their own clocks, and says where what
                // it holds came from.
                let carried = crate::scene::carry::unpack(&mut loaded.parsed.scene);
                let name = save_as.as_ref().map(|p| p.to_string()).unwrap_or_else(|| crate::load::stem(path));
                for d in carried.map(|(c, _)| c.objects).unwrap_or_default() {
                    let Some(kind) = Kind::parse(&d.kind) else { continue };
                    if !d.sources.is_empty() || !d.made_by.is_empty() {
                        let lineage = super::lineage::Lineage { sources: d.sources, made_by: d.made_by };
                        self.lineage.set(kind, &d.name, lineage);
                    }
                }
                self.put(name.clone(), Value::Graph(loaded.parsed.scene));
                Ok(name)
            }
            Statement::Save { scene, file: Some(f), .. } => {
                let name = scene.to_string();
                let s = self.graph(&name)?;
                if !self.dry {
                    let text = self.file_text(&name, &s)?;
                    super::journal::write_atomically(std::path::Path::new(f), text.as_bytes())
                        .map_err(|e| ExecError::Other(format!("cannot write {f}: {e}")))?;
                }
                Ok(f.clone())
            }
            Statement::Save { scene, file: None, stored_as } => {
                // The scene becomes the next version of the stored scene of its name, with its models and
                // motions, in one transaction.
                let s = self.graph(&scene.to_string())?;
                let name = stored_as.clone().unwrap_or_else(|| scene.to_string());
                // Stored under another name, it goes on in the session under that name, made from the
                // scene it was (its provenance says so).
                if stored_as.is_some() {
                    self.lineage.after(&*self.store.borrow(), st, &name);
                    self.put(name.clone(), Value::Graph(s.clone()));
                }
                // No lost update: the stored scene must still be the version this session read.
                // Checked here for the preview, and again by the store inside the save's transaction,
                // where no other writer can come between.
                let read = self.read_versions.borrow().get(&name).copied();
                let latest = self.store.borrow().find(Some(Kind::Scene), &name).ok().flatten();
                if let (Some(read), Some(latest)) = (read, &latest)
                    && latest.version > read
                {
                    return Err(lost_update(&name, read, latest.version, latest.created, ""));
                }
                if !self.dry {
                    let extra = self.lineage_of(&name, &s);
                    let mut store = self.store.borrow_mut();
                    let extra = |k: Kind, n: &str| extra.get(&(k, n.to_string())).cloned();
                    crate::db::import::save_scene_with(&mut *store, &name, &s, Some("animdb session"), read, &extra)
                        .map_err(|e| match e {
                            crate::db::DbError::Conflict { read, version, created, by, .. } => {
                                lost_update(&name, read, version, created, &by)
                            }
                            e => ExecError::Other(e.to_string()),
                        })?;
                    if let Ok(Some(now)) = store.find(Some(Kind::Scene), &name) {
                        self.read_versions.borrow_mut().insert(name.clone(), now.version);
                    }
                }
                Ok(name)
            }
        }
    }

    fn adjust(
        &mut self,
        motion: &Path,
        save_as: &Option<Path>,
        judged: bool,
        f: impl FnOnce(&mut Scene, &Motion) -> Result<(), timing::TimingError>,
    ) -> Result<String, ExecError> {
        match self.resolve_motion(motion)? {
            MotionAt::Value(mut mv) => {
                let m = mv.motion().ok_or_else(|| ExecError::Other(format!("{motion} has no TimeSensor")))?;
                f(&mut mv.scene, &m)?;
                self.note_travel(&mv.scene, &m, motion.last());
                Ok(self.save(motion, save_as, Value::Motion(mv)))
            }
            MotionAt::Scene { name, mut scene, motion: m } => {
                let before = scene.clone();
                f(&mut scene, &m)?;
                self.note_travel(&scene, &m, motion.last());
                self.strike(&mut scene, m.sensor);
                // What a browser shows between the keys, against the motion before: a seam that jumps, a
                // foot through the floor. (A change of speed only plays the same keys faster: it is not
                // sampled.)
                let judged = judged
                    && motion::motions(&scene)
                        .iter()
                        .find(|n| n.sensor == m.sensor)
                        .is_some_and(|n| n.duration <= crate::lint::LONGEST);
                if judged && let Some(played) = crate::lint::against_source(&before, &m, &scene, None, &[], &self.plays)
                {
                    self.notes.extend(played.notes(8));
                }
                Ok(self.save(&Path(vec![name]), save_as, Value::Graph(scene)))
            }
        }
    }
}

impl Session<'_> {
    /// What an adjusted motion (`m`, by its TimeSensor; `name` as the statement calls it) now does in
    /// `scene`, measured on it: how long a play lasts and how far it takes its model, so that a travel
    /// repeated is seen in full.
    /// Where a limb starts the motion clocked by `sensor` by striking its object, makes it strike hard
    /// enough ([`super::strike`]), saying so and how the quickened swing now plays.
    fn strike(&mut self, scene: &mut Scene, sensor: NodeId) {
        let before = scene.clone();
        let Some(q) = super::strike::strike_hard_enough(scene, sensor) else { return };
        self.notes.push(q.note);
        for m in &q.limb {
            if let Some(played) = crate::lint::against_source(&before, m, scene, None, &[], &self.plays) {
                self.notes.extend(played.notes(4));
            }
        }
    }

    fn note_travel(&mut self, scene: &Scene, m: &Motion, name: &str) {
        // A result the limits refuse (a translation to infinity) is not played: the statement fails.
        if super::limits::check(scene).is_err() {
            return;
        }
        let Some(now) = motion::motions(scene).into_iter().find(|n| n.sensor == m.sensor) else { return };
        let note = match crate::lint::travel(scene, &now) {
            Some(t) if t.metres >= 0.01 => {
                format!("{name} now plays {:.2} s and travels {:.2} m ({:.2} m/s)", t.seconds, t.metres, t.speed())
            }
            _ => format!("{name} now plays {:.2} s", now.duration),
        };
        self.notes.push(note);
    }
}

/// The motion called `name` (or whose TimeSensor is DEFed so) in `scene`, with a suggestion if none is.
fn scene_motion(scene: &Scene, scene_name: &str, name: &str) -> Result<Motion, ExecError> {
    let ms = motion::motions(scene);
    ms.iter().find(|m| m.name == name || scene.node(m.sensor).def == Some(name)).cloned().ok_or_else(|| {
        let names: Vec<&str> = ms.iter().map(|m| m.name.as_str()).collect();
        ExecError::Unknown {
            what: "motion",
            name: format!("{name} in {scene_name}"),
            suggestion: crate::vrml::error::suggest(name, names.iter().copied()),
        }
    })
}

/// A motion used on an object moves it from where it stands when the motion starts: each position
/// channel's path over the ground is shifted to begin at the object's place then (in `before`, the
/// scene without the motion), and its heights are kept, as heights over the same floor. A motion of one
/// rigid object (`from`) used on another is measured against their bodies: heights are those of the
/// object's lowest point (a small ball rolls on the floor where a big one did, and lands where it
/// landed), and the path over the ground is scaled by their sizes, so that a ball half the size rolls
/// as many turns, half as far.
fn from_where_it_is(before: &Scene, scene: &mut Scene, sensor: NodeId, t0: f64, from: Option<Body>) {
    let Some(m) = motion::motions(scene).into_iter().find(|m| m.sensor == sensor) else { return };
    let ev = crate::scene::eval::evaluate(before, t0, &Default::default());
    let moved = m.target_nodes();
    let bodies = match (from, moved.as_slice()) {
        (Some(a), [one]) => Body::of(before, *one).map(|b| (a, b)),
        _ => None,
    };
    for c in m.channels.iter().filter(|c| c.kind == crate::scene::Builtin::PositionInterpolator) {
        let Some(t) = c.targets.iter().find(|t| t.field == "translation") else { continue };
        let Some(at) = ev.value(t.node, "translation").and_then(|v| v.as_vec3()) else { continue };
        let mut node = scene.node_mut(c.interpolator);
        if let Some(FieldValue::MVec3f(vals)) =
            node.fields.iter_mut().find(|f| f.name == "keyValue").map(|f| &mut f.value)
            && let Some(first) = vals.first().copied()
        {
            let (scale, lift) = match bodies {
                Some((a, b)) => ((b.size / a.size) as f32, (b.base - a.base) as f32),
                None => (1.0, 0.0),
            };
            for v in vals.iter_mut() {
                v[0] = at[0] + (v[0] - first[0]) * scale;
                v[2] = at[2] + (v[2] - first[2]) * scale;
                v[1] += lift;
            }
        }
    }
}

/// How far from a window's start a touch that opens it is looked for (seconds): a few frames either
/// way, as a kick and the window typed for it are apart; not so far that another touch is taken.
const TOUCH_WITHIN: f64 = 0.3;

/// An end effector this close to its target at the contact has reached it (metres).
const REACHED: f64 = 1e-3;

/// When the other motions of the model `m` moves have all ended (`None` when it has no other that
/// ends): the time whose posture `m` is retargeted in.
fn settled(scene: &Scene, m: &Motion) -> Option<f64> {
    let model: Vec<NodeId> = scene
        .roots()
        .into_iter()
        .map(|r| edit::subtree(scene, r))
        .find(|nodes| m.target_nodes().iter().any(|t| nodes.contains(t)))?;
    motion::motions(scene)
        .iter()
        .filter(|o| o.sensor != m.sensor && o.target_nodes().iter().any(|t| model.contains(t)))
        .filter_map(|o| crate::scene::clock::Run::of(scene, o.sensor, &Default::default()))
        .map(|r| r.end)
        .filter(|e| e.is_finite())
        .reduce(f64::max)
}

/// Node `id` of `scene` as a scene of its own, named `name`, where it stands in the world and with the
/// motions that move it: a node placed by its parents goes in a Transform `<name>_place` that puts it
/// there (the parents' transform at time 0), and each motion driving a node of it comes along.
fn extract_placed(scene: &Scene, id: NodeId, name: &str) -> Scene {
    let inside: std::collections::HashSet<NodeId> = edit::subtree(scene, id).into_iter().collect();
    let mut roots = vec![id];
    for m in motion::motions(scene).iter().filter(|m| m.target_nodes().iter().any(|t| inside.contains(t))) {
        roots.push(m.sensor);
        roots.extend(m.channels.iter().map(|c| c.interpolator));
    }
    // Each once, and not those inside the node already (a clock among a model's own children).
    let mut seen = std::collections::HashSet::new();
    roots.retain(|r| seen.insert(*r) && (*r == id || !inside.contains(r)));
    let mut part = subscene(scene, &roots);
    let Some(root) = part.roots().first().copied() else { return part };
    part.node_mut(root).def = Some((name.to_string()).into());
    let ev = crate::scene::eval::evaluate(scene, 0.0, &Default::default());
    let placements = ev.placements();
    let parent_world = placements
        .iter()
        .find(|p| p.node == id)
        .and_then(|p| p.parent)
        .map(|q| placements[q].world)
        .unwrap_or_else(nalgebra::Matrix4::identity);
    if (parent_world - nalgebra::Matrix4::identity()).norm() < 1e-9 {
        return part;
    }
    let Some((t, r, z, so)) = crate::scene::math::decompose(&parent_world) else { return part };
    use crate::scene::{Builtin, Field, Node, NodeKind};
    let mut place = Node::new("Transform", NodeKind::Builtin(Builtin::Transform));
    let mut taken = crate::scene::attach::def_names(&part);
    place.def = Some((crate::scene::attach::unique_name(&format!("{name}_place"), &mut taken)).into());
    place.fields = vec![
        Field { name: "translation".into(), value: FieldValue::Vec3f(t) },
        Field { name: "rotation".into(), value: FieldValue::Rotation(r) },
        Field { name: "scale".into(), value: FieldValue::Vec3f(z) },
        Field { name: "scaleOrientation".into(), value: FieldValue::Rotation(so) },
        Field { name: "children".into(), value: FieldValue::MNode(NodeList::One(root)) },
    ]
    .into();
    let place = part.add_node(place);
    for st in &mut part.statements {
        if matches!(st, SceneStatement::Node(n) if *n == root) {
            *st = SceneStatement::Node(place);
        }
    }
    part
}

/// A whole scene inserted as a Group DEF `name` holding its contents (bindable nodes left out).
fn wrap_scene(target: &mut Scene, part: &Scene, name: &str, parent: Option<NodeId>) -> Vec<NodeId> {
    use crate::scene::Builtin;
    let mut inner = part.clone();
    inner.statements.retain(|s| match s {
        SceneStatement::Node(id) => !matches!(
            part.node(*id).builtin(),
            Some(
                Builtin::Viewpoint | Builtin::NavigationInfo | Builtin::Background | Builtin::WorldInfo | Builtin::Fog
            )
        ),
        _ => true,
    });
    let roots = inner.roots();
    let mut group = crate::scene::Node::new("Group", crate::scene::NodeKind::Builtin(Builtin::Group));
    group.def = Some((name.to_string()).into());
    group.push_field(crate::scene::Field { name: "children".into(), value: FieldValue::MNode(roots.into()) });
    let g = inner.add_node(group);
    inner.statements.retain(|s| !matches!(s, SceneStatement::Node(_)));
    inner.statements.insert(0, SceneStatement::Node(g));
    edit::insert(target, &inner, parent)
}

/// Shows node `id` only from `t0` to `t1` seconds: its scale steps from 0 to its own and back, driven by
/// a clock of its own (VRML97 has no Script-free way to switch a node, but a scale of 0 hides it).
fn present_during(scene: &mut Scene, id: NodeId, t0: f64, t1: f64) {
    use crate::scene::{Builtin, Field, Node, NodeKind, Route};
    if t1 <= t0 || !edit::make_transformable(scene, id) {
        return;
    }
    let shown = scene.field_value(id, "scale").and_then(|v| v.as_vec3()).unwrap_or([1.0; 3]);
    let total = t1 + 1e-3;
    let (f0, f1) = ((t0 / total) as f32, (t1 / total) as f32);
    let eps = 1e-4f32;
    let mut keys = vec![0.0f32];
    let mut vals = vec![[0.0f32; 3]];
    if f0 > eps {
        keys.push(f0 - eps);
        vals.push([0.0; 3]);
    }
    keys.extend([f0.max(0.0), f1, f1 + eps, 1.0]);
    vals.extend([shown, shown, [0.0; 3], [0.0; 3]]);
    let mut taken = crate::scene::attach::def_names(scene);
    let base = scene.node(id).def.map(str::to_string).unwrap_or_else(|| "node".into());
    let mut clock = Node::new("TimeSensor", NodeKind::Builtin(Builtin::TimeSensor));
    clock.def = Some((crate::scene::attach::unique_name(&format!("{base}_Presence"), &mut taken)).into());
    clock.push_field(Field { name: "cycleInterval".into(), value: FieldValue::Time(total) });
    let clock = scene.add_node(clock);
    let mut pi = Node::new("PositionInterpolator", NodeKind::Builtin(Builtin::PositionInterpolator));
    pi.def = Some((crate::scene::attach::unique_name(&format!("{base}_PresenceXPI"), &mut taken)).into());
    pi.push_field(Field { name: "key".into(), value: FieldValue::MFloat(keys) });
    pi.push_field(Field { name: "keyValue".into(), value: FieldValue::MVec3f(vals) });
    let pi = scene.add_node(pi);
    scene.statements.push(SceneStatement::Node(clock));
    scene.statements.push(SceneStatement::Node(pi));
    let route = |from, ff: &str, to, tf: &str| Route { from, from_field: ff.into(), to, to_field: tf.into() };
    scene.statements.push(SceneStatement::Route(Box::new(route(clock, "fraction_changed", pi, "set_fraction"))));
    scene.statements.push(SceneStatement::Route(Box::new(route(pi, "value_changed", id, "set_scale"))));
}

/// What a SAVE over a version stored after this session read its own says, and how to go on.
fn lost_update(name: &str, read: u32, version: u32, created: f64, by: &str) -> ExecError {
    let ago = crate::db::age(created);
    let by = if by.is_empty() { String::new() } else { format!(" by {by}") };
    ExecError::Other(format!(
        "{name} was stored again since this session read it (version {version}{by}, {ago}, over the version {read} read here): saving would lose that change. Keep yours under another name (a statement … SAVE AS {name}_2, then SAVE {name}_2 TO DATABASE), or OPEN {name} again and redo the change on it"
    ))
}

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
use crate::scene::{FieldValue, NodeId, Scene, Statement as SceneStatement};

/// A motion as a value: its TimeSensor and interpolators, and what each interpolator drives, by name.
#[derive(Debug, Clone)]
pub struct MotionValue {
    pub scene: Scene,
    pub bindings: Vec<Binding>,
}

impl MotionValue {
    pub fn motion(&self) -> Option<Motion> {
        motion::motions(&self.scene).into_iter().next()
    }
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
}

impl<'s> Session<'s> {
    pub fn new(store: SharedStore<'s>) -> Self {
        Session { store, dry: false, results: Vec::new(), fps: 30.0, current: None, notes: Vec::new() }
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
        if crate::sample::names().iter().any(|n| n == name) {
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
            _ => {
                let stored = self.store.borrow().find(Some(Kind::Motion), &path.to_string()).ok().flatten();
                if let Some(o) = stored {
                    let on = self.store.borrow().source(o.id).map(|o| o.parents).unwrap_or_default();
                    let from = on.iter().find(|p| p.kind == Kind::Model).map(|p| p.name.clone());
                    return Err(ExecError::Other(format!(
                        "{path} is a motion of the database, not yet of this session: GET {path} FROM {} first",
                        from.unwrap_or_else(|| "its model".into())
                    )));
                }
                Err(self.unknown("motion", &path.to_string()))
            }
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

    fn apply(&mut self, st: &Statement) -> Result<String, ExecError> {
        match st {
            Statement::Delete { object, scene, save_as } => {
                let mut s = self.graph(&scene.to_string())?;
                let id = self
                    .node_in(&s, object, &scene.to_string())?
                    .ok_or_else(|| ExecError::Other("DELETE needs a node, not ROOT".into()))?;
                edit::remove(&mut s, id);
                Ok(self.save(scene, save_as, Value::Graph(s)))
            }
            Statement::Extract { object, scene, save_as } => {
                let (s, _) = self.locate(scene)?;
                let id = self
                    .node_in(&s, object, &scene.to_string())?
                    .ok_or_else(|| ExecError::Other("EXTRACT needs a node, not ROOT".into()))?;
                let mut part = subscene(&s, &[id]);
                let name = save_as.as_ref().unwrap_or(object).last().to_string();
                if let Some(root) = part.roots().first().copied() {
                    part.node_mut(root).def = Some(name);
                }
                Ok(self.save(object, save_as, Value::Graph(part)))
            }
            Statement::Insert { object, scene, parent, when, save_as } => {
                let mut target = self.graph(&scene.to_string())?;
                let (mut part, node) = self.locate(object)?;
                if let Some(n) = node {
                    part = subscene(&part, &[n]);
                }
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
                        s.node(id).type_name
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
                if let Some(r) = orientation {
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
                    .filter(|m| m.name == motion.last() || s.node(m.sensor).def.as_deref() == Some(motion.last()))
                    .find(|m| node.is_none_or(|n| m.target_nodes().iter().any(|t| edit::subtree(&s, n).contains(t))))
                    .ok_or_else(|| {
                        let names: Vec<&str> = ms.iter().map(|m| m.name.as_str()).collect();
                        ExecError::Unknown {
                            what: "motion",
                            name: format!("{motion} in {from}"),
                            suggestion: crate::vrml::error::suggest(motion.last(), names.iter().copied()),
                        }
                    })?;
                let value = MotionValue {
                    scene: crate::db::import::motion_scene(&s, m),
                    bindings: export::bindings(&crate::db::import::channels(&s, m)),
                };
                Ok(self.save(motion, save_as, Value::Motion(value)))
            }
            Statement::Crop { motion, percent, save_as } => {
                self.adjust(motion, save_as, |s, m| timing::crop(s, m, *percent))
            }
            Statement::Duplicate { motion, times, save_as } => {
                self.adjust(motion, save_as, |s, m| timing::duplicate(s, m, *times))
            }
            Statement::ChangeSpeed { motion, factor, save_as } => {
                self.adjust(motion, save_as, |s, m| timing::change_speed(s, m, *factor))
            }
            Statement::Project { motion, when, save_as } => {
                let (t0, t1) = self.window_seconds(when);
                self.adjust(motion, save_as, |s, m| timing::project(s, m, t0, t1))
            }
            Statement::Use { motion, to, map, when, save_as } => {
                let mv = self.motion_value(motion)?;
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
                        && let Some(def) = target.node(m).def.clone()
                    {
                        for b in &mut bindings {
                            b.target = def.clone();
                        }
                    }
                }
                let t0 = when.map(|w| self.window_seconds(&w).0).unwrap_or(0.0);
                let before = target.clone();
                let attached = attach_motion(&mut target, &mv.scene, &bindings, model);
                if let Some(&sensor) = attached.nodes.first() {
                    from_where_it_is(&before, &mut target, sensor, t0);
                    // The motion is known in the scene by the name it was used under.
                    let mut taken = crate::scene::attach::def_names(&target);
                    taken.remove(target.node(sensor).def.as_deref().unwrap_or(""));
                    target.node_mut(sensor).def =
                        Some(crate::scene::attach::unique_name(&format!("{}_Time", motion.last()), &mut taken));
                    if let Some(w) = when {
                        let (t0, t1) = self.window_seconds(w);
                        edit::set_field(&mut target, sensor, "startTime", FieldValue::Time(t0));
                        edit::set_field(&mut target, sensor, "stopTime", FieldValue::Time(t1));
                    }
                }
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
            Statement::Retarget { motion, target, point, effector, keep, contact, save_as } => {
                let scene_name = motion.0[0].clone();
                let scene = self.graph(&scene_name)?;
                let m = &scene_motion(&scene, &scene_name, motion.last())?;
                // The motion is retargeted in the posture the model's other motions leave it in.
                let context = settled(&scene, m);
                let mut opts = crate::ik::retarget::RetargetOptions {
                    end_effector: effector.clone(),
                    keep: keep
                        .iter()
                        .map(|k| crate::ik::retarget::Keep { joint: k.joint.clone(), below: k.below, height: k.height })
                        .collect(),
                    contact: contact.map(|c| (self.seconds(c) / m.duration).clamp(1e-6, 1.0)),
                    context,
                    ..Default::default()
                };
                let plan =
                    crate::ik::retarget::Plan::new(&scene, m, &opts).map_err(|e| ExecError::Other(e.to_string()))?;
                let contact = opts.contact.unwrap_or_else(|| plan.inferred_contact());
                opts.contact = Some(contact);
                // The point is given from the target object where it is at the contact, when the scene has
                // an object of that name.
                let start = scene.field_value(m.sensor, "startTime").and_then(|v| v.as_f64()).unwrap_or(0.0);
                let at = (start + contact * m.duration).max(context.unwrap_or(0.0));
                let found = edit::find_all(&scene, None, target.last());
                let base = match (found.as_slice(), point) {
                    ([id], _) => world_position(&scene, *id, at),
                    ([], Some(_)) => nalgebra::Vector3::zeros(),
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
                opts.target = base + offset;
                let (r, miss) = retarget_and_miss(&scene, m, &plan, &opts, contact)?;
                let t = opts.target;
                let how = if miss <= REACHED { "reaches".to_string() } else { format!("comes within {miss:.3} m of") };
                self.notes.push(format!(
                    "{} (turning {}) {how} ({:.3}, {:.3}, {:.3}) at {:.3} s of {}",
                    r.end_effector,
                    r.chain.join(", "),
                    t.x,
                    t.y,
                    t.z,
                    contact * m.duration,
                    m.name
                ));
                self.notes.extend(r.warnings.iter().cloned());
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
                        Some(crate::scene::attach::unique_name(&format!("{mname}_Time"), &mut taken));
                }
                self.put(result.clone(), Value::Graph(out));
                Ok(result)
            }
            Statement::Join { motion, with: JoinWith::Motion(other), when, save_as } => {
                // The motion joined with: a motion on a model in a scene, `Scene.model.motion`.
                let scene_name = other.0[0].clone();
                let mut scene = self.graph(&scene_name)?;
                let model = if other.0.len() > 2 {
                    self.node_in(&scene, &Path(other.0[1..other.0.len() - 1].to_vec()), &scene_name)?
                } else {
                    None
                };
                let second = scene_motion(&scene, &scene_name, other.last())?;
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
                    _ => scene_motion(&scene, &scene_name, motion.last())?,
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
                let scene_name = motion.0[0].clone();
                let mut scene = self.graph(&scene_name)?;
                let m = scene_motion(&scene, &scene_name, motion.last())?;
                let window = when.map(|w| self.window_seconds(&w));
                timing::add_translation(&mut scene, &m, [d[0], d[1], d[2]], window);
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
            Statement::Open { scene } => {
                let s = self.graph(&scene.to_string())?;
                self.put(scene.to_string(), Value::Graph(s));
                Ok(scene.to_string())
            }
            Statement::Save { scene, file: Some(f) } => {
                let s = self.graph(&scene.to_string())?;
                if !self.dry {
                    std::fs::write(f, super::generate::vrml(&s))
                        .map_err(|e| ExecError::Other(format!("cannot write {f}: {e}")))?;
                }
                Ok(f.clone())
            }
            Statement::Save { scene, file: None } => {
                // The scene becomes the next version of the stored scene of its name, with its models and
                // motions, in one transaction.
                let s = self.graph(&scene.to_string())?;
                if !self.dry {
                    let mut store = self.store.borrow_mut();
                    crate::db::import::import_scene(&mut *store, &scene.to_string(), &s, Some("animdb session"), &[])
                        .map_err(|e| ExecError::Other(e.to_string()))?;
                }
                Ok(scene.to_string())
            }
        }
    }

    fn adjust(
        &mut self,
        motion: &Path,
        save_as: &Option<Path>,
        f: impl FnOnce(&mut Scene, &Motion) -> Result<(), timing::TimingError>,
    ) -> Result<String, ExecError> {
        // A motion value of the session…
        if let Some(Value::Motion(_)) = self.get(&motion.0[0])
            && motion.0.len() == 1
        {
            let mut mv = self.motion_value(motion)?;
            let m = mv.motion().ok_or_else(|| ExecError::Other(format!("{motion} has no TimeSensor")))?;
            f(&mut mv.scene, &m)?;
            return Ok(self.save(motion, save_as, Value::Motion(mv)));
        }
        // …or a motion in a scene: `Scene.model.motion`, or `model.motion` in the current scene.
        let scene_name = match self.get(&motion.0[0]) {
            Some(Value::Graph(_)) => motion.0[0].clone(),
            _ if motion.0.len() > 1
                && self.store.borrow().find(Some(Kind::Scene), &motion.0[0]).ok().flatten().is_some() =>
            {
                motion.0[0].clone()
            }
            _ => self.current.clone().ok_or_else(|| self.unknown("motion", &motion.to_string()))?,
        };
        let mut scene = self.graph(&scene_name)?;
        let m = scene_motion(&scene, &scene_name, motion.last())?;
        f(&mut scene, &m)?;
        Ok(self.save(&Path(vec![scene_name]), save_as, Value::Graph(scene)))
    }
}

/// The motion called `name` (or whose TimeSensor is DEFed so) in `scene`, with a suggestion if none is.
fn scene_motion(scene: &Scene, scene_name: &str, name: &str) -> Result<Motion, ExecError> {
    let ms = motion::motions(scene);
    ms.iter().find(|m| m.name == name || scene.node(m.sensor).def.as_deref() == Some(name)).cloned().ok_or_else(|| {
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
/// scene without the motion), and its heights are kept, as heights over the same floor.
fn from_where_it_is(before: &Scene, scene: &mut Scene, sensor: NodeId, t0: f64) {
    let Some(m) = motion::motions(scene).into_iter().find(|m| m.sensor == sensor) else { return };
    let ev = crate::scene::eval::evaluate(before, t0, &Default::default());
    for c in m.channels.iter().filter(|c| c.kind == crate::scene::Builtin::PositionInterpolator) {
        let Some(t) = c.targets.iter().find(|t| t.field == "translation") else { continue };
        let Some(at) = ev.value(t.node, "translation").and_then(|v| v.as_vec3()) else { continue };
        let node = scene.node_mut(c.interpolator);
        if let Some(FieldValue::MVec3f(vals)) =
            node.fields.iter_mut().find(|f| f.name == "keyValue").map(|f| &mut f.value)
            && let Some(first) = vals.first().copied()
        {
            let (dx, dz) = (at[0] - first[0], at[2] - first[2]);
            for v in vals.iter_mut() {
                v[0] += dx;
                v[2] += dz;
            }
        }
    }
}

/// Where a node's own coordinate system has its origin in the world at time `t`, all motions playing.
fn world_position(scene: &Scene, id: NodeId, t: f64) -> nalgebra::Vector3<f64> {
    let ev = crate::scene::eval::evaluate(scene, t, &Default::default());
    ev.placements().iter().find(|p| p.node == id).map(|p| ev.position(p)).unwrap_or_else(nalgebra::Vector3::zeros)
}

/// An end effector this close to its target at the contact has reached it (metres).
const REACHED: f64 = 1e-3;

/// Retargets `m` on `plan`'s chain: the result, and by how much the end effector misses the target at
/// the contact.
fn retarget_and_miss(
    scene: &Scene,
    m: &Motion,
    plan: &crate::ik::retarget::Plan,
    opts: &crate::ik::retarget::RetargetOptions,
    contact: f64,
) -> Result<(crate::ik::retarget::Retargeted, f64), ExecError> {
    let r = crate::ik::retarget::retarget_planned(scene, m, plan, opts).map_err(|e| ExecError::Other(e.to_string()))?;
    let at_contact =
        r.frames.iter().min_by(|a, b| (a.fraction - contact).abs().total_cmp(&(b.fraction - contact).abs()));
    let miss = at_contact.map(|f| f.error).unwrap_or(0.0);
    Ok((r, miss))
}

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
    group.def = Some(name.to_string());
    group.fields.push(crate::scene::Field { name: "children".into(), value: FieldValue::MNode(roots) });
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
    let base = scene.node(id).def.clone().unwrap_or_else(|| "node".into());
    let mut clock = Node::new("TimeSensor", NodeKind::Builtin(Builtin::TimeSensor));
    clock.def = Some(crate::scene::attach::unique_name(&format!("{base}_Presence"), &mut taken));
    clock.fields.push(Field { name: "cycleInterval".into(), value: FieldValue::Time(total) });
    let clock = scene.add_node(clock);
    let mut pi = Node::new("PositionInterpolator", NodeKind::Builtin(Builtin::PositionInterpolator));
    pi.def = Some(crate::scene::attach::unique_name(&format!("{base}_PresenceXPI"), &mut taken));
    pi.fields.push(Field { name: "key".into(), value: FieldValue::MFloat(keys) });
    pi.fields.push(Field { name: "keyValue".into(), value: FieldValue::MVec3f(vals) });
    let pi = scene.add_node(pi);
    scene.statements.push(SceneStatement::Node(clock));
    scene.statements.push(SceneStatement::Node(pi));
    let route = |from, ff: &str, to, tf: &str| Route { from, from_field: ff.into(), to, to_field: tf.into() };
    scene.statements.push(SceneStatement::Route(route(clock, "fraction_changed", pi, "set_fraction")));
    scene.statements.push(SceneStatement::Route(route(pi, "value_changed", id, "set_scale")));
}

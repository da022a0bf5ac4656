//! Evaluation of a scene at a time t: TimeSensors, interpolators, ROUTE propagation, and the world
//! transform of every node. The preview, IK, `pose` and the writer's baking all go through here.
//!
//! The scene clock starts at 0 when the world loads, as in a VRML browser that has just opened the file.

use std::borrow::Cow;
use std::collections::VecDeque;

// Keyed by node ids and small tuples, looked up for every field of every node each frame: a fast
// hash, not SipHash's resistance to chosen keys, is what these maps need.
use foldhash::{HashMap, HashMapExt, HashSet, HashSetExt};

use super::clock::Run;
use super::hanim::HAnim;
use super::math::{self, Mat4};
use super::{Builtin, FieldValue, NodeId, NodeKind, ProtoBody, Scene, Statement};

/// The name of an event with VRML97's `set_` / `_changed` decorations taken off, so that an exposedField
/// and its events compare equal (`set_rotation`, `rotation_changed` → `rotation`).
pub fn event_base(name: &str) -> &str {
    let n = name.strip_prefix("set_").unwrap_or(name);
    n.strip_suffix("_changed").unwrap_or(n)
}

/// Which clocks run.
#[derive(Debug, Clone, Copy, Default)]
pub struct EvalOptions {
    /// Play only this TimeSensor, started at time 0 (a motion looked at by itself); all others stay idle,
    /// unless `context` is set.
    pub solo: Option<NodeId>,
    /// With `solo`: the other clocks show the scene as it is at this time (a motion looked at in the
    /// posture the rest of the scene gives its model then), and the solo motion wins where both drive a
    /// field.
    pub context: Option<f64>,
}

/// The fields that events changed at one time, over the values of the scene.
#[derive(Debug, Clone)]
pub struct Evaluation<'s> {
    pub scene: &'s Scene,
    pub time: f64,
    /// Per node, the fields events set (a node has few, so a short list beats a keyed map and needs no
    /// key built for a lookup).
    overrides: HashMap<NodeId, Vec<(&'s str, FieldValue)>>,
}

impl<'s> Evaluation<'s> {
    /// A field's value at this time: what an event set, else the scene's value or default.
    pub fn value(&self, id: NodeId, name: &str) -> Option<Cow<'_, FieldValue>> {
        if let Some(v) = self.overrides.get(&id).and_then(|fs| fs.iter().find(|(n, _)| *n == name)) {
            return Some(Cow::Borrowed(&v.1));
        }
        self.scene.field_value(id, name)
    }

    /// Whether events changed any field of node `id`.
    pub fn is_changed(&self, id: NodeId) -> bool {
        self.overrides.get(&id).is_some_and(|f| !f.is_empty())
    }

    /// The fields events changed, e.g. for showing what a motion drives.
    pub fn changed(&self) -> impl Iterator<Item = (NodeId, &str, &FieldValue)> {
        self.overrides.iter().flat_map(|(id, fs)| fs.iter().map(move |(n, v)| (*id, *n, v)))
    }
}

/// The state of a TimeSensor at time `t`: the fraction it last sent and whether it is still running.
/// `None` when it has sent nothing since the world started.
pub fn sensor_state(scene: &Scene, id: NodeId, t: f64, opts: &EvalOptions) -> Option<(f64, bool)> {
    Run::of(scene, id, opts)?.state(t)
}

/// Index of the segment for fraction `f` and the weight within it, over `n` keys.
fn segment(keys: &[f32], n: usize, f: f64) -> (usize, usize, f64) {
    let k = &keys[..n];
    let idx = k.partition_point(|&x| (x as f64) <= f);
    if idx == 0 {
        return (0, 0, 0.0);
    }
    if idx >= n {
        return (n - 1, n - 1, 0.0);
    }
    let (a, b) = (k[idx - 1] as f64, k[idx] as f64);
    let w = if b > a { (f - a) / (b - a) } else { 1.0 };
    (idx - 1, idx, w.clamp(0.0, 1.0))
}

fn lerp3(a: [f32; 3], b: [f32; 3], w: f64) -> [f32; 3] {
    let l = |x: f32, y: f32| (x as f64 + (y as f64 - x as f64) * w) as f32;
    [l(a[0], b[0]), l(a[1], b[1]), l(a[2], b[2])]
}

/// The value an interpolator of type `kind` with these `key` and `keyValue` sends for fraction `f`.
/// Keys beyond the shorter of the two lists are ignored, as browsers do.
pub fn interpolate(kind: Builtin, key: &FieldValue, key_value: &FieldValue, f: f64) -> Option<FieldValue> {
    let keys: &[f32] = match key {
        FieldValue::MFloat(k) => k,
        _ => return None,
    };
    match (kind, key_value) {
        (Builtin::OrientationInterpolator, FieldValue::MRotation(v)) => {
            let n = keys.len().min(v.len());
            if n == 0 {
                return None;
            }
            let (i, j, w) = segment(keys, n, f);
            let q = math::slerp(&math::quat(v[i]), &math::quat(v[j]), w);
            Some(FieldValue::Rotation(if i == j || w == 0.0 { v[i] } else { math::rotation(&q) }))
        }
        (Builtin::PositionInterpolator, FieldValue::MVec3f(v))
        | (Builtin::ColorInterpolator, FieldValue::MColor(v)) => {
            let n = keys.len().min(v.len());
            if n == 0 {
                return None;
            }
            let (i, j, w) = segment(keys, n, f);
            let out = lerp3(v[i], v[j], w);
            Some(if kind == Builtin::ColorInterpolator { FieldValue::Color(out) } else { FieldValue::Vec3f(out) })
        }
        (Builtin::ScalarInterpolator, FieldValue::MFloat(v)) => {
            let n = keys.len().min(v.len());
            if n == 0 {
                return None;
            }
            let (i, j, w) = segment(keys, n, f);
            Some(FieldValue::Float((v[i] as f64 + (v[j] as f64 - v[i] as f64) * w) as f32))
        }
        (Builtin::CoordinateInterpolator | Builtin::NormalInterpolator, FieldValue::MVec3f(v)) => {
            if keys.is_empty() {
                return None;
            }
            let per = v.len() / keys.len();
            let n = keys.len().min(v.len().checked_div(per).unwrap_or(0));
            if n == 0 || per == 0 {
                return None;
            }
            let (i, j, w) = segment(keys, n, f);
            let out = (0..per).map(|k| lerp3(v[i * per + k], v[j * per + k], w)).collect();
            Some(FieldValue::MVec3f(out))
        }
        _ => None,
    }
}

/// Runs the clocks to time `t` and propagates their events along the ROUTEs.
pub fn evaluate<'s>(scene: &'s Scene, t: f64, opts: &EvalOptions) -> Evaluation<'s> {
    Prepared::new(scene).evaluate(t, opts)
}

/// What evaluation needs of a scene whatever the time: its clocks and its ROUTEs by source. Made once
/// for a run of evaluations of one scene (the frames of a retarget, of a preview's playback).
pub struct Prepared<'s> {
    scene: &'s Scene,
    sensors: Vec<NodeId>,
    routes: Vec<&'s super::Route>,
    by_source: HashMap<(NodeId, &'s str), Vec<usize>>,
}

impl<'s> Prepared<'s> {
    pub fn new(scene: &'s Scene) -> Prepared<'s> {
        let routes = scene.routes();
        let mut by_source: HashMap<(NodeId, &str), Vec<usize>> = HashMap::new();
        for (k, r) in routes.iter().enumerate() {
            by_source.entry((r.from, event_base(&r.from_field))).or_default().push(k);
        }
        let sensors =
            scene.reachable().into_iter().filter(|id| scene.node(*id).builtin() == Some(Builtin::TimeSensor)).collect();
        Prepared { scene, sensors, routes, by_source }
    }

    pub fn evaluate(&self, t: f64, opts: &EvalOptions) -> Evaluation<'s> {
        let scene = self.scene;
        let (routes, by_source) = (&self.routes, &self.by_source);
        let mut ev = Evaluation { scene, time: t, overrides: HashMap::new() };
        run_events(&mut ev, &self.sensors, routes, by_source, t, opts);
        ev
    }
}

fn run_events<'s>(
    ev: &mut Evaluation<'s>,
    sensors: &[NodeId],
    routes: &[&'s super::Route],
    by_source: &HashMap<(NodeId, &'s str), Vec<usize>>,
    t: f64,
    opts: &EvalOptions,
) {
    let scene = ev.scene;
    let mut queue: VecDeque<(NodeId, &'s str, FieldValue)> = VecDeque::new();
    // Where two clocks drive one field, the one that sent last wins, as in a browser: a stopped clock's
    // last event is at its stop, a running one's now; of two running, the one started later.
    let mut running: Vec<(f64, f64, NodeId, f64, bool)> = Vec::new();
    for &id in sensors {
        let (run, at, solo) = match (opts.solo, opts.context) {
            (Some(s), Some(tc)) if s != id => (Run::of(scene, id, &EvalOptions::default()), tc, false),
            (Some(s), _) => (Run::of(scene, id, opts), t, s == id),
            (None, _) => (Run::of(scene, id, opts), t, false),
        };
        if let Some(run) = run
            && let Some((frac, active)) = run.state(at)
        {
            let rank = if solo { (f64::INFINITY, f64::INFINITY) } else { (run.last_event(at), run.start) };
            running.push((rank.0, rank.1, id, frac, active));
        }
    }
    running.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    for (_, _, id, frac, active) in running {
        queue.push_back((id, "fraction", FieldValue::Float(frac as f32)));
        queue.push_back((id, "isActive", FieldValue::Bool(active)));
        queue.push_back((id, "time", FieldValue::Time(t)));
    }
    // Each ROUTE carries at most one event per timestamp (VRML97 4.10.5), which also ends any loop.
    let mut fired: HashSet<usize> = HashSet::new();
    while let Some((node, event, value)) = queue.pop_front() {
        let Some(targets) = by_source.get(&(node, event)) else { continue };
        for &k in targets {
            if !fired.insert(k) {
                continue;
            }
            let r = routes[k];
            let field = event_base(&r.to_field);
            let to_kind = scene.node(r.to).builtin();
            if let Some(b) = to_kind.filter(|b| b.is_interpolator())
                && field == "fraction"
            {
                let f = value.as_f64().unwrap_or(0.0);
                let out = match (ev.value(r.to, "key"), ev.value(r.to, "keyValue")) {
                    (Some(k), Some(kv)) => interpolate(b, &k, &kv, f),
                    _ => None,
                };
                if let Some(out) = out {
                    queue.push_back((r.to, "value", out));
                }
                continue;
            }
            let value = coerce(scene, r.to, field, value.clone());
            let fields = ev.overrides.entry(r.to).or_default();
            match fields.iter_mut().find(|(n, _)| *n == field) {
                Some(slot) => slot.1 = value.clone(),
                None => fields.push((field, value.clone())),
            }
            queue.push_back((r.to, field, value));
        }
    }
}

/// Events carry the sender's type; a receiver declared with a compatible type gets it in its own.
fn coerce(scene: &Scene, id: NodeId, field: &str, v: FieldValue) -> FieldValue {
    use super::FieldType as T;
    let want = scene.decl_of(id, field).map(|d| d.field_type);
    match (want, v) {
        (Some(T::SFTime), FieldValue::Float(x)) => FieldValue::Time(x as f64),
        (Some(T::SFFloat), FieldValue::Time(x)) => FieldValue::Float(x as f32),
        (Some(T::SFColor), FieldValue::Vec3f(a)) => FieldValue::Color(a),
        (Some(T::SFVec3f), FieldValue::Color(a)) => FieldValue::Vec3f(a),
        (_, v) => v,
    }
}

/// One node as placed in the world: a node reached twice through USE is placed twice.
#[derive(Debug, Clone)]
pub struct Placement {
    pub node: NodeId,
    /// Index of the placement of the enclosing node.
    pub parent: Option<usize>,
    /// From the node's own coordinate system to the world's (the node's transform included).
    pub world: Mat4,
    /// The PROTO instances this placement is inside, innermost last (shared by all the placements of
    /// one instance's body).
    pub instances: std::rc::Rc<[NodeId]>,
}

impl Evaluation<'_> {
    /// A field's value as seen from inside PROTO instances: `IS` is followed out to the instance.
    pub fn resolved(&self, id: NodeId, name: &str, instances: &[NodeId]) -> Option<Cow<'_, FieldValue>> {
        let mut v = self.value(id, name)?;
        let mut depth = instances.len();
        while let FieldValue::Is(outer) = v.as_ref() {
            if depth == 0 {
                return None;
            }
            depth -= 1;
            let outer = outer.clone();
            v = self.value(instances[depth], &outer)?;
        }
        Some(v)
    }

    /// Where a placed node is in the world: a joint's centre (the point it turns about), any other
    /// node's origin.
    pub fn position(&self, p: &Placement) -> math::Vec3 {
        let local = match self.scene.node(p.node).hanim() {
            Some(HAnim::Joint) => {
                self.resolved(p.node, "center", &p.instances).and_then(|v| v.as_vec3()).unwrap_or([0.0; 3])
            }
            _ => [0.0; 3],
        };
        math::apply(&p.world, math::vec3(local))
    }

    /// Field `name` of node `id` (its fields `fields`, as the scene holds them) as seen from inside the
    /// instances `inst`. The hot path of placing a node: the node is looked up once for all its fields,
    /// and only a field it leaves to its type's default or takes from an instance (`IS`) goes the
    /// long way, through [`Evaluation::resolved`].
    fn field_of<'a>(
        &'a self,
        id: NodeId,
        fields: &'a [super::Field],
        builtin: bool,
        name: &str,
        inst: &[NodeId],
    ) -> Option<Cow<'a, FieldValue>> {
        self.seen(id, name, fields.iter().find(|f| f.name == name).map(|f| &f.value), builtin, inst)
    }

    /// What field `name` of node `id`, holding `held` in the scene (if it is written there), shows now
    /// from inside the instances `inst`: what an event set over it, an instance's value through IS.
    fn seen<'a>(
        &'a self,
        id: NodeId,
        name: &str,
        held: Option<&'a FieldValue>,
        builtin: bool,
        inst: &[NodeId],
    ) -> Option<Cow<'a, FieldValue>> {
        let over = self.overrides.get(&id).and_then(|fs| fs.iter().find(|(n, _)| *n == name)).map(|f| &f.1);
        match over.or(held) {
            Some(FieldValue::Is(_)) => self.resolved(id, name, inst),
            Some(v) => Some(Cow::Borrowed(v)),
            // A built-in type's defaults are the ones the callers fall back to.
            None if builtin => None,
            None => self.scene.decl_of(id, name).and_then(|d| d.value.as_ref()).map(Cow::Borrowed),
        }
    }

    fn transform_fields(&self, id: NodeId, inst: &[NodeId]) -> Mat4 {
        let node = self.scene.node(id);
        let builtin = node.builtin().is_some();
        let get = |n: &str| self.field_of(id, node.fields, builtin, n, inst);
        let v3 = |n: &str, d: [f32; 3]| get(n).and_then(|v| v.as_vec3()).unwrap_or(d);
        let rot = |n: &str| get(n).and_then(|v| v.as_rotation()).unwrap_or([0.0, 0.0, 1.0, 0.0]);
        math::transform_matrix(
            v3("translation", [0.0; 3]),
            v3("center", [0.0; 3]),
            rot("rotation"),
            v3("scale", [1.0; 3]),
            rot("scaleOrientation"),
        )
    }

    /// The placement of the last node of `chain` (nodes each inside the one before, from a top-level
    /// node down, as a placement's parents give them) from the transforms along it alone, as
    /// [`Evaluation::place`] makes them (what is inside a PROTO instance seen through it); `None`
    /// where the chain passes a Switch or an LOD, which choose what they place as time goes.
    pub fn placed_along(&self, chain: &[NodeId]) -> Option<Placement> {
        let mut world = Mat4::identity();
        let mut inst: Vec<NodeId> = Vec::new();
        for &id in chain {
            let node = self.scene.node(id);
            match (node.hanim(), node.kind) {
                (_, NodeKind::Builtin(Builtin::Switch | Builtin::LOD)) => return None,
                (Some(HAnim::Joint | HAnim::Humanoid | HAnim::Site), _)
                | (_, NodeKind::Builtin(Builtin::Transform)) => {
                    world *= self.transform_fields(id, &inst);
                }
                _ => {}
            }
            if let NodeKind::Proto(_) = node.kind {
                inst.push(id);
            }
        }
        let node = *chain.last()?;
        // A PROTO instance itself is placed outside its own body.
        if matches!(self.scene.node(node).kind, NodeKind::Proto(_)) {
            inst.pop();
        }
        Some(Placement { node, parent: None, world, instances: inst.into() })
    }

    fn nodes_of(&self, id: NodeId, field: &str, inst: &[NodeId]) -> Vec<NodeId> {
        self.resolved(id, field, inst).map(|v| v.child_nodes()).unwrap_or_default()
    }

    /// Every node in the world with its world transform, depth first in file order.
    pub fn placements(&self) -> Vec<Placement> {
        self.placements_from(&self.scene.roots())
    }

    /// The placements under some top-level nodes only: a model looked at without the rest of its scene.
    pub fn placements_from(&self, roots: &[NodeId]) -> Vec<Placement> {
        let mut out = Vec::new();
        let mut path = Vec::new();
        let outside: std::rc::Rc<[NodeId]> = std::rc::Rc::new([]);
        for &id in roots {
            self.place(id, Mat4::identity(), None, &outside, &mut out, &mut path);
        }
        out
    }

    fn place(
        &self,
        id: NodeId,
        parent_world: Mat4,
        parent: Option<usize>,
        inst: &std::rc::Rc<[NodeId]>,
        out: &mut Vec<Placement>,
        path: &mut Vec<NodeId>,
    ) {
        // A node inside itself (possible only through edits) is placed once.
        if path.contains(&id) {
            return;
        }
        path.push(id);
        let node = self.scene.node(id);
        let hanim = node.hanim();
        let local = match (hanim, node.kind) {
            (Some(HAnim::Joint | HAnim::Humanoid | HAnim::Site), _) | (_, NodeKind::Builtin(Builtin::Transform)) => {
                self.transform_fields(id, inst)
            }
            _ => Mat4::identity(),
        };
        let world = parent_world * local;
        out.push(Placement { node: id, parent, world, instances: inst.clone() });
        let me = out.len() - 1;
        let kids: Vec<NodeId> = match (hanim, node.kind) {
            (Some(HAnim::Humanoid), _) => {
                let mut k = self.nodes_of(id, "viewpoints", inst);
                k.extend(self.nodes_of(id, "humanoidBody", inst));
                k.extend(self.nodes_of(id, "skeleton", inst));
                k
            }
            (Some(HAnim::Joint | HAnim::Segment | HAnim::Site), _) => self.nodes_of(id, "children", inst),
            (_, NodeKind::Proto(p)) => {
                // A PROTO instance is its body's first node, seen with this instance's field values.
                let first = match &self.scene.proto(p).body {
                    ProtoBody::Inline(stmts) => stmts.iter().find_map(|s| match s {
                        Statement::Node(n) => Some(*n),
                        _ => None,
                    }),
                    ProtoBody::Extern(_) => None,
                };
                if let Some(first) = first {
                    let inner: std::rc::Rc<[NodeId]> = inst.iter().copied().chain([id]).collect();
                    self.place(first, world, Some(me), &inner, out, path);
                }
                path.pop();
                return;
            }
            (_, NodeKind::Builtin(Builtin::Switch)) => {
                let which = self.resolved(id, "whichChoice", inst).and_then(|v| v.as_i32()).unwrap_or(-1);
                let choice = self.nodes_of(id, "choice", inst);
                usize::try_from(which).ok().and_then(|w| choice.get(w).copied()).into_iter().collect()
            }
            (_, NodeKind::Builtin(Builtin::LOD)) => self.nodes_of(id, "level", inst).into_iter().take(1).collect(),
            _ => {
                let mut k = Vec::new();
                let builtin = node.builtin().is_some();
                for f in node.fields.iter() {
                    if let Some(v) = self.seen(id, &f.name, Some(&f.value), builtin, inst) {
                        v.for_each_node(|c| k.push(c))
                    }
                }
                k
            }
        };
        for k in kids {
            self.place(k, world, Some(me), inst, out, path);
        }
        path.pop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vrml::read_str;

    #[test]
    fn looping_sensor_drives_position() {
        let p = read_str(
            "#VRML V2.0 utf8\nDEF T TimeSensor { loop TRUE cycleInterval 4 }\n\
             DEF I PositionInterpolator { key [0 1] keyValue [0 0 0, 8 0 0] }\n\
             DEF X Transform { }\nROUTE T.fraction_changed TO I.set_fraction\nROUTE I.value_changed TO X.set_translation",
        )
        .unwrap();
        let s = &p.scene;
        let x = s.find_def("X").unwrap();
        let at =
            |t: f64| evaluate(s, t, &EvalOptions::default()).value(x, "translation").unwrap().as_vec3().unwrap()[0];
        assert_eq!(at(0.0), 0.0);
        assert_eq!(at(1.0), 2.0);
        assert_eq!(at(5.0), 2.0); // second cycle
        assert_eq!(at(4.0), 8.0); // the end of a cycle sends fraction 1
    }

    #[test]
    fn finished_sensor_holds_last_value_and_idle_sensor_sends_nothing() {
        let p = read_str(
            "#VRML V2.0 utf8\nDEF T TimeSensor { cycleInterval 2 }\nDEF U TimeSensor { startTime -1 stopTime 0 loop TRUE }\n\
             DEF I ScalarInterpolator { key [0 1] keyValue [0 10] }\n",
        )
        .unwrap();
        let s = &p.scene;
        let t = s.find_def("T").unwrap();
        let u = s.find_def("U").unwrap();
        assert_eq!(sensor_state(s, t, 5.0, &EvalOptions::default()), Some((1.0, false)));
        assert_eq!(sensor_state(s, u, 5.0, &EvalOptions::default()), None);
        assert_eq!(sensor_state(s, u, 0.5, &EvalOptions { solo: Some(u), ..Default::default() }), Some((0.5, true)));
        let i = s.find_def("I").unwrap();
        let v = interpolate(
            Builtin::ScalarInterpolator,
            &s.field_value(i, "key").unwrap(),
            &s.field_value(i, "keyValue").unwrap(),
            0.25,
        );
        assert_eq!(v, Some(FieldValue::Float(2.5)));
    }
}

//! What animdb knows of a scene that VRML has no field for, carried in the files it writes and read
//! back on import: each motion's own clock (the file plays every motion on the story's common period,
//! see [`super::clock`]) and what the library knows of each object in it (its own metadata, where it
//! came from). One `WorldInfo` DEF `animdb` holds it, each `info` string after the first one JSON
//! record: VRML97 browsers show nothing of a WorldInfo, and a file without one is read as any other.
//! docs/FILES.md describes the records.

use std::collections::HashSet;

use serde::{Deserialize, Serialize};

use super::attach::{def_names, unique_name};
use super::clock::{TimedChannel, Timing};
use super::{Builtin, Field, FieldValue, Node, NodeId, NodeKind, Scene, Statement};

/// The first `info` string: which convention the records follow.
pub const HEADER: &str = "animdb 1: each motion's own clock and the library's metadata, one JSON record a line";

/// The DEF name of the WorldInfo.
pub const DEF: &str = "animdb";

/// What the library knows of one object of the scene.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Described {
    /// `scene`, `model` or `motion`.
    pub kind: String,
    /// The name the scene gives it (a model's DEF, a motion's clock name without its suffix).
    pub name: String,
    /// The name the library gives it, where that is another.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stored_as: Option<String>,
    /// Its own metadata (key, text), as the library holds it: what is derived from the scene graph
    /// is worked out again on import.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub meta: Vec<(String, String)>,
    /// The objects it was made from (name, version) and the statements that made it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<(String, u32)>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub made_by: Vec<String>,
}

/// Everything a file carries.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Carried {
    pub timings: Vec<Timing>,
    pub objects: Vec<Described>,
    /// The library's weight of each attribute in a ranking.
    pub weights: Vec<(String, f64)>,
}

#[derive(Serialize, Deserialize)]
struct ChannelRecord {
    own: String,
    written: String,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    shared: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    key: Option<Vec<f32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    value: Option<Vec<f32>>,
}

#[derive(Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Record {
    Motion { clock: String, cycle: f64, start: f64, stop: f64, looping: bool, channels: Vec<ChannelRecord> },
    Object(Described),
    Weights(Vec<(String, f64)>),
}

fn records(c: &Carried) -> Vec<Record> {
    let mut out: Vec<Record> = c
        .timings
        .iter()
        .map(|t| Record::Motion {
            clock: t.clock.clone(),
            cycle: t.cycle,
            start: t.start,
            stop: t.stop,
            looping: t.looping,
            channels: t
                .channels
                .iter()
                .map(|ch| ChannelRecord {
                    own: ch.own.clone(),
                    written: ch.written.clone(),
                    shared: ch.shared,
                    key: ch.keys.as_ref().map(|k| k.0.clone()),
                    value: ch.keys.as_ref().map(|k| k.1.clone()),
                })
                .collect(),
        })
        .collect();
    out.extend(c.objects.iter().cloned().map(Record::Object));
    if !c.weights.is_empty() {
        out.push(Record::Weights(c.weights.clone()));
    }
    out
}

/// Adds the WorldInfo that carries `c` at the end of the scene, after what a reader of the file comes
/// for (nothing for nothing to carry).
pub fn embed(scene: &mut Scene, c: &Carried) {
    let lines: Vec<String> = records(c).iter().filter_map(|r| serde_json::to_string(r).ok()).collect();
    if lines.is_empty() {
        return;
    }
    let mut info = vec![HEADER.to_string()];
    info.extend(lines);
    let mut taken = def_names(scene);
    let mut node = Node::new("WorldInfo", NodeKind::Builtin(Builtin::WorldInfo));
    node.def = Some(unique_name(DEF, &mut taken).into());
    node.push_field(Field { name: "info".into(), value: FieldValue::MString(info) });
    let id = scene.add_node(node);
    scene.statements.push(Statement::Node(id));
}

/// A record that could not be read, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct BadRecord {
    /// Its place among the info strings (the header is 1).
    pub line: usize,
    pub message: String,
}

/// Takes the WorldInfo animdb wrote out of the scene and reads what it carries: `None` for a scene
/// without one. A record this build cannot read is skipped and said.
pub fn take(scene: &mut Scene) -> Option<(Carried, Vec<BadRecord>)> {
    let id = scene.roots().into_iter().find(|id| {
        let n = scene.node(*id);
        n.builtin() == Some(Builtin::WorldInfo)
            && matches!(n.field("info"), Some(FieldValue::MString(v)) if v.first().is_some_and(|h| h.starts_with("animdb ")))
    })?;
    let info = match scene.node(id).field("info") {
        Some(FieldValue::MString(v)) => v.clone(),
        _ => Vec::new(),
    };
    scene.statements.retain(|s| !matches!(s, Statement::Node(n) if *n == id));
    let mut c = Carried::default();
    let mut bad = Vec::new();
    for (k, line) in info.iter().enumerate().skip(1) {
        match serde_json::from_str::<Record>(line) {
            Ok(Record::Motion { clock, cycle, start, stop, looping, channels }) => c.timings.push(Timing {
                clock,
                cycle,
                start,
                stop,
                looping,
                channels: channels
                    .into_iter()
                    .map(|r| TimedChannel {
                        own: r.own,
                        written: r.written,
                        shared: r.shared,
                        keys: r.key.zip(r.value),
                    })
                    .collect(),
            }),
            Ok(Record::Object(d)) => c.objects.push(d),
            Ok(Record::Weights(w)) => c.weights = w,
            Err(e) => bad.push(BadRecord { line: k + 1, message: e.to_string() }),
        }
    }
    Some((c, bad))
}

/// Takes what a file animdb wrote carries out of its scene and gives the motions their own clocks
/// back ([`take`], then [`restore`]).
pub fn unpack(scene: &mut Scene) -> Option<(Carried, Vec<BadRecord>)> {
    let (c, bad) = take(scene)?;
    restore(scene, &c.timings);
    Some((c, bad))
}

/// Gives each motion of a file animdb wrote its own clock back: the TimeSensor its own cycle, start,
/// stop and loop, and each interpolator its own keys and its own name. An interpolator the file
/// shared between motions is split into theirs. What a record names that the scene lacks is left as
/// the file has it.
pub fn restore(scene: &mut Scene, timings: &[Timing]) {
    // The names as the file gave them: a node renamed on the way is still found by its written name.
    let defs: std::collections::HashMap<String, NodeId> =
        scene.def_index().into_iter().map(|(d, id)| (d.to_string(), id)).collect();
    let find = |name: &str| defs.get(name).copied();
    let mut taken: HashSet<String> = def_names(scene);
    let mut retired: HashSet<NodeId> = HashSet::new();
    for t in timings {
        let Some(clock) = find(&t.clock) else { continue };
        if scene.node(clock).builtin() != Some(Builtin::TimeSensor) {
            continue;
        }
        if !(t.cycle > 0.0 && t.cycle.is_finite()) {
            continue;
        }
        for ch in &t.channels {
            let Some(written) = find(&ch.written) else { continue };
            let Some(kind) = scene.node(written).builtin().filter(|b| b.is_interpolator()) else { continue };
            let own = match &ch.keys {
                Some((k, v)) => match unflatten(kind, k.len(), v) {
                    Some(v) => Some((k.clone(), v)),
                    None => continue,
                },
                None => None,
            };
            match (ch.shared, own) {
                (true, Some((key, value))) => {
                    // An interpolator of the motion's own, fed by its clock, driving what the shared
                    // one drove.
                    let mut node = Node::new(format!("{kind:?}"), NodeKind::Builtin(kind));
                    node.def = Some(unique_name(&ch.own, &mut taken).into());
                    node.push_field(Field { name: "key".into(), value: FieldValue::MFloat(key) });
                    node.push_field(Field { name: "keyValue".into(), value });
                    let id = scene.add_node(node);
                    scene.statements.push(Statement::Node(id));
                    let targets: Vec<(NodeId, String)> = scene
                        .routes()
                        .iter()
                        .filter(|r| r.from == written && super::eval::event_base(&r.from_field) == "value")
                        .map(|r| (r.to, r.to_field.clone()))
                        .collect();
                    for (to, field) in targets {
                        scene.route_channel(clock, id, to, &field);
                    }
                    retired.insert(written);
                }
                (true, None) => {}
                (false, own) => {
                    if let Some((key, value)) = own {
                        let mut n = scene.node_mut(written);
                        n.set_field("key", FieldValue::MFloat(key));
                        n.set_field("keyValue", value);
                    }
                    if ch.own != ch.written && !ch.own.is_empty() {
                        taken.remove(&ch.written);
                        let name = unique_name(&ch.own, &mut taken);
                        scene.node_mut(written).def = Some(name.into());
                    }
                }
            }
        }
        let mut n = scene.node_mut(clock);
        n.set_field("cycleInterval", FieldValue::Time(t.cycle));
        n.set_field("loop", FieldValue::Bool(t.looping));
        if t.start != 0.0 {
            n.set_field("startTime", FieldValue::Time(t.start));
        }
        if t.stop != 0.0 {
            n.set_field("stopTime", FieldValue::Time(t.stop));
        }
    }
    if !retired.is_empty() {
        let retired: Vec<NodeId> = retired.into_iter().collect();
        super::edit::remove_all(scene, &retired);
    }
}

/// Values of an interpolator of `kind` from plain numbers, `keys` of them.
fn unflatten(kind: Builtin, keys: usize, v: &[f32]) -> Option<FieldValue> {
    let three = || v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect::<Vec<_>>();
    Some(match kind {
        Builtin::OrientationInterpolator => {
            FieldValue::MRotation(v.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
        }
        Builtin::ColorInterpolator => FieldValue::MColor(three()),
        Builtin::ScalarInterpolator => FieldValue::MFloat(v.to_vec()),
        Builtin::PositionInterpolator | Builtin::CoordinateInterpolator | Builtin::NormalInterpolator => {
            if keys == 0 {
                return None;
            }
            FieldValue::MVec3f(three())
        }
        _ => return None,
    })
}

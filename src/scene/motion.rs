//! Motions as first-class values: a TimeSensor, the interpolators it drives, and what they drive.

use std::collections::HashSet;

use super::eval::event_base;
use super::{Builtin, FieldValue, NodeId, Scene};

/// Where an interpolator's output goes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Target {
    pub node: NodeId,
    /// The receiving field, without `set_` (`rotation`, `translation`).
    pub field: String,
}

/// One interpolator of a motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub interpolator: NodeId,
    pub kind: Builtin,
    pub keys: usize,
    pub targets: Vec<Target>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// The sensor's DEF name without a clock suffix (`Walk_Time` → `Walk`).
    pub name: String,
    pub sensor: NodeId,
    /// The TimeSensor's cycleInterval, in seconds.
    pub duration: f64,
    pub looping: bool,
    pub channels: Vec<Channel>,
}

impl Motion {
    /// The distinct key fractions of all channels, sorted: the motion's key frames.
    pub fn key_fractions(&self, scene: &Scene) -> Vec<f32> {
        let mut all: Vec<f32> = Vec::new();
        for c in &self.channels {
            if let Some(FieldValue::MFloat(k)) = scene.field_value(c.interpolator, "key").as_deref() {
                all.extend(k.iter().copied().filter(|x| x.is_finite()));
            }
        }
        all.sort_by(f32::total_cmp);
        all.dedup();
        all
    }

    /// Every node the motion moves, each once.
    pub fn target_nodes(&self) -> Vec<NodeId> {
        let mut seen = HashSet::new();
        self.channels.iter().flat_map(|c| c.targets.iter().map(|t| t.node)).filter(|n| seen.insert(*n)).collect()
    }
}

const CLOCK_SUFFIXES: [&str; 11] = [
    "_TimeSensor",
    "TimeSensor",
    "_TimeSource",
    "TimeSource",
    "_Timer",
    "_Time",
    "_Clock",
    "Timer",
    "Time",
    "Clock",
    "_TS",
];

/// The motion name a TimeSensor's DEF name suggests.
pub fn motion_name(def: &str) -> String {
    for s in CLOCK_SUFFIXES {
        if let Some(base) = def.strip_suffix(s)
            && !base.is_empty()
        {
            return base.to_string();
        }
    }
    def.to_string()
}

/// The motions of a scene: each TimeSensor whose fraction reaches at least one interpolator.
pub fn motions(scene: &Scene) -> Vec<Motion> {
    let routes = scene.routes();
    // Routes by the node they leave, once: looking each interpolator's up in all of them made a
    // skeleton of 20,000 joints take seconds.
    let mut from: std::collections::HashMap<NodeId, Vec<usize>> = std::collections::HashMap::new();
    for (k, r) in routes.iter().enumerate() {
        from.entry(r.from).or_default().push(k);
    }
    let leaving = |id: NodeId| from.get(&id).into_iter().flatten().map(|&k| &routes[k]);
    let mut sensors = Vec::new();
    scene.for_each_reachable(|id| {
        if scene.node(id).builtin() == Some(Builtin::TimeSensor) {
            sensors.push(id);
        }
    });
    let mut out = Vec::new();
    for id in sensors {
        let node = scene.node(id);
        let mut channels = Vec::new();
        let mut seen = HashSet::new();
        for r in leaving(id).filter(|r| event_base(&r.from_field) == "fraction") {
            let Some(kind) = scene.node(r.to).builtin().filter(|b| b.is_interpolator()) else { continue };
            if !seen.insert(r.to) {
                continue;
            }
            let targets = leaving(r.to)
                .filter(|o| event_base(&o.from_field) == "value")
                .map(|o| Target { node: o.to, field: event_base(&o.to_field).to_string() })
                .collect();
            let keys = scene.field_value(r.to, "key").map(|v| v.len()).unwrap_or(0);
            channels.push(Channel { interpolator: r.to, kind, keys, targets });
        }
        if channels.is_empty() {
            continue;
        }
        let name = node.def.map(motion_name).unwrap_or_else(|| format!("motion{}", out.len() + 1));
        out.push(Motion {
            name,
            sensor: id,
            duration: scene.field_value(id, "cycleInterval").and_then(|v| v.as_f64()).unwrap_or(1.0),
            looping: scene.field_value(id, "loop").and_then(|v| v.as_bool()).unwrap_or(false),
            channels,
        });
    }
    out
}

/// The motion called `name` (its derived name, or its TimeSensor's DEF name), ignoring case.
pub fn find_motion<'m>(motions: &'m [Motion], scene: &Scene, name: &str) -> Option<&'m Motion> {
    motions.iter().find(|m| {
        m.name.eq_ignore_ascii_case(name) || scene.node(m.sensor).def.is_some_and(|d| d.eq_ignore_ascii_case(name))
    })
}

/// The model a motion moves, as a path names it (`Scene.model.motion`): for a motion of joints, the
/// named node its skeleton hangs from (a Humanoid, or the Transform the root joint sits in: the dog,
/// not the Group the dog was inserted in); for a motion of one rigid object, that object (or the
/// nearest named node above it).
pub fn owner(scene: &Scene, m: &Motion) -> Option<NodeId> {
    use super::hanim::HAnim;
    let first = *m.target_nodes().first()?;
    let mut parent = std::collections::HashMap::new();
    let mut stack = scene.roots();
    let mut seen = HashSet::new();
    while let Some(id) = stack.pop() {
        if seen.insert(id) {
            for c in scene.children_of(id) {
                parent.entry(c).or_insert(id);
                stack.push(c);
            }
        }
    }
    let is_joint = |id: NodeId| matches!(scene.node(id).hanim(), Some(HAnim::Joint | HAnim::Segment | HAnim::Site));
    let mut at = first;
    if is_joint(at) {
        // Up to the skeleton's root, then to the first named node that is no part of a skeleton.
        while is_joint(at) {
            at = *parent.get(&at)?;
        }
    }
    loop {
        if scene.node(at).label().is_some() {
            return Some(at);
        }
        at = *parent.get(&at)?;
    }
}

#[cfg(test)]
mod owner_tests {
    use super::*;

    #[test]
    fn a_motion_is_owned_by_the_model_it_moves() {
        let name = |s: &Scene, m: &Motion| owner(s, m).and_then(|id| s.node(id).label().map(str::to_string));
        let (_, maggie) = crate::sample::scenes::maggie_on_sofa();
        let sitting = motions(&maggie).into_iter().find(|m| m.name == "sitting").unwrap();
        assert_eq!(name(&maggie, &sitting).as_deref(), Some("Maggie"), "a humanoid");
        let (_, dog) = crate::sample::scenes::dog_wagging();
        let wagging = motions(&dog).into_iter().find(|m| m.name == "wagging").unwrap();
        assert_eq!(name(&dog, &wagging).as_deref(), Some("dog"), "the Transform the dog's skeleton hangs from");
        let (_, tennis) = crate::sample::scenes::tennis();
        let falling = motions(&tennis).into_iter().find(|m| m.name == "falling").unwrap();
        assert_eq!(name(&tennis, &falling).as_deref(), Some("ball"), "a rigid object itself");
    }
}

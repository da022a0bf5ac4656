//! What a scene holds, as plain data for `animdb info` and `animdb pose` (and their `--json`).

use serde::Serialize;

use super::eval::{EvalOptions, evaluate};
use super::hanim::{self, HAnim};
use super::motion::{self, Motion};
use super::{Builtin, NodeId, Scene};

#[derive(Debug, Clone, Serialize)]
pub struct Info {
    pub nodes: usize,
    pub routes: usize,
    pub protos: Vec<String>,
    pub models: Vec<ModelInfo>,
    pub humanoids: Vec<HumanoidInfo>,
    pub motions: Vec<MotionInfo>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ModelInfo {
    pub name: String,
    pub node_type: String,
    pub shapes: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct HumanoidInfo {
    pub name: String,
    pub def: Option<String>,
    pub joints: Vec<JointInfo>,
}

#[derive(Debug, Clone, Serialize)]
pub struct JointInfo {
    pub name: String,
    pub def: Option<String>,
    pub parent: Option<String>,
    pub depth: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct MotionInfo {
    pub name: String,
    pub sensor: Option<String>,
    pub duration: f64,
    #[serde(rename = "loop")]
    pub looping: bool,
    /// Distinct key frames over all interpolators.
    pub keys: usize,
    pub interpolators: usize,
    pub targets: Vec<String>,
    /// When it starts on the scene clock (`None`: it waits for something to start it, a TouchSensor).
    pub starts: Option<f64>,
    /// When it stops (`None`: it loops on, or never starts).
    pub ends: Option<f64>,
}

fn label(scene: &Scene, id: NodeId) -> String {
    let n = scene.node(id);
    n.def
        .map(str::to_string)
        .or_else(|| n.field("name").and_then(|v| v.as_str()).map(str::to_string))
        .unwrap_or_else(|| n.type_name().to_string())
}

/// Nodes that hold nothing to look at: bindables, sensors, interpolators, scripts, info.
fn is_scaffolding(scene: &Scene, id: NodeId) -> bool {
    matches!(
        scene.node(id).builtin(),
        Some(
            Builtin::Viewpoint
                | Builtin::NavigationInfo
                | Builtin::WorldInfo
                | Builtin::Background
                | Builtin::Fog
                | Builtin::TimeSensor
                | Builtin::Script
                | Builtin::DirectionalLight
                | Builtin::PointLight
                | Builtin::SpotLight
        )
    ) || scene.node(id).builtin().is_some_and(|b| b.is_interpolator())
}

fn subtree(scene: &Scene, root: NodeId) -> Vec<NodeId> {
    // Called once a top-level node: a table the size of the scene each time would cost its square.
    let mut seen = <foldhash::HashSet<NodeId> as foldhash::HashSetExt>::new();
    let mut stack = vec![root];
    let mut out = Vec::new();
    while let Some(id) = stack.pop() {
        if seen.insert(id) {
            out.push(id);
            stack.extend(scene.children_of(id));
        }
    }
    out
}

/// Which top-level nodes of the scene are models as [`models`] lists them (not scaffolding; a shape
/// inside, or a humanoid), one flag a node of `roots`. Each is walked only until its first shape,
/// with one table of marks for all: a file of two million Transforms is two million walks.
pub fn model_flags(scene: &Scene, roots: &[NodeId]) -> Vec<bool> {
    let mut marks = vec![u32::MAX; scene.nodes.len()];
    let mut stack = Vec::new();
    roots
        .iter()
        .enumerate()
        .map(|(k, &id)| {
            if is_scaffolding(scene, id) {
                return false;
            }
            if scene.node(id).hanim() == Some(HAnim::Humanoid) {
                return true;
            }
            stack.clear();
            stack.push(id);
            while let Some(n) = stack.pop() {
                let seen = &mut marks[n.0 as usize];
                if *seen == k as u32 {
                    continue;
                }
                *seen = k as u32;
                if scene.node(n).builtin() == Some(Builtin::Shape) {
                    return true;
                }
                scene.for_each_child(n, |c| stack.push(c));
            }
            false
        })
        .collect()
}

/// The models of a scene: top-level nodes that hold shapes, and humanoids.
pub fn models(scene: &Scene) -> Vec<ModelInfo> {
    scene
        .roots()
        .into_iter()
        .filter(|id| !is_scaffolding(scene, *id))
        .filter_map(|id| {
            let nodes = subtree(scene, id);
            let shapes = nodes.iter().filter(|n| scene.node(**n).builtin() == Some(Builtin::Shape)).count();
            let humanoid = scene.node(id).hanim() == Some(HAnim::Humanoid);
            (shapes > 0 || humanoid).then(|| ModelInfo {
                name: label(scene, id),
                node_type: scene.node(id).type_name().to_string(),
                shapes,
            })
        })
        .collect()
}

/// The nodes of a scene something can be inserted under, as INSERT … PARENT names them: `ROOT`, then
/// every named grouping node and H-Anim joint (a ball put in a hand), in the order of the file.
pub fn parents(scene: &Scene) -> Vec<String> {
    let mut named: Vec<(NodeId, &str)> = scene
        .def_index()
        .into_iter()
        .filter(|(_, id)| {
            let n = scene.node(*id);
            n.builtin().is_some_and(Builtin::is_grouping) || n.hanim() == Some(HAnim::Joint)
        })
        .map(|(name, id)| (id, name))
        .collect();
    named.sort();
    std::iter::once("ROOT".to_string()).chain(named.into_iter().map(|(_, n)| n.to_string())).collect()
}

pub fn motion_info(scene: &Scene, m: &Motion) -> MotionInfo {
    // A clock that is never started (startTime after stopTime, the usual wait for a TouchSensor) sends
    // nothing once the world has begun.
    let run = super::clock::Run::of(scene, m.sensor, &Default::default()).filter(|r| r.end > r.start.max(0.0));
    let mut targets: Vec<String> = Vec::new();
    for c in &m.channels {
        for t in &c.targets {
            let s = format!("{}.{}", label(scene, t.node), t.field);
            if !targets.contains(&s) {
                targets.push(s);
            }
        }
    }
    MotionInfo {
        name: m.name.clone(),
        sensor: scene.node(m.sensor).def.map(str::to_string),
        duration: m.duration,
        looping: m.looping,
        keys: m.key_fractions(scene).len(),
        interpolators: m.channels.len(),
        targets,
        starts: run.map(|r| r.start),
        ends: run.map(|r| r.end).filter(|e| e.is_finite()),
    }
}

pub fn info(scene: &Scene) -> Info {
    let humanoids = hanim::humanoids(scene)
        .into_iter()
        .map(|h| {
            let joints = hanim::joints_under(scene, h);
            let depth = |mut k: Option<usize>| {
                let mut d = 0;
                while let Some(p) = k {
                    d += 1;
                    k = joints[p].parent;
                }
                d
            };
            HumanoidInfo {
                name: label(scene, h),
                def: scene.node(h).def.map(str::to_string),
                joints: joints
                    .iter()
                    .map(|j| JointInfo {
                        name: j.name.clone(),
                        def: j.def.as_deref().map(str::to_string),
                        parent: j.parent.map(|p| joints[p].name.clone()),
                        depth: depth(j.parent),
                    })
                    .collect(),
            }
        })
        .collect();
    Info {
        nodes: scene.reachable().len(),
        routes: scene.routes().len(),
        protos: scene.protos.iter().map(|p| p.name.clone()).collect(),
        models: models(scene),
        humanoids,
        motions: motion::motions(scene).iter().map(|m| motion_info(scene, m)).collect(),
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct PoseReport {
    pub time: f64,
    pub motion: Option<String>,
    pub joints: Vec<NodePosition>,
    pub nodes: Vec<NodePosition>,
}

#[derive(Debug, Clone, Serialize)]
pub struct NodePosition {
    pub name: String,
    pub def: Option<String>,
    pub node_type: String,
    pub position: [f64; 3],
}

/// World positions at time `t` of every joint (its center) and every DEF-named node (its origin).
/// With a motion, only that motion plays, started at 0.
pub fn pose(scene: &Scene, t: f64, motion: Option<&Motion>) -> PoseReport {
    let opts = EvalOptions { solo: motion.map(|m| m.sensor), ..Default::default() };
    let ev = evaluate(scene, t, &opts);
    let mut joints = Vec::new();
    let mut nodes = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for p in ev.placements() {
        if !seen.insert(p.node) {
            continue;
        }
        let node = scene.node(p.node);
        let is_joint = node.hanim() == Some(HAnim::Joint);
        // Named nodes with a place of their own: grouping nodes, shapes, segments, sites, PROTO instances.
        let placed = node.builtin().is_some_and(|b| b.is_grouping() || b == Builtin::Shape)
            || node.hanim().is_some()
            || matches!(node.kind, super::NodeKind::Proto(_));
        if !is_joint && (node.def.is_none() || !placed) {
            continue;
        }
        let w = ev.position(&p);
        let entry = NodePosition {
            name: label(scene, p.node),
            def: node.def.map(str::to_string),
            node_type: node.type_name().to_string(),
            position: crate::decimal::vec_of_f32([w.x, w.y, w.z]),
        };
        if is_joint {
            let name = node.field("name").and_then(|v| v.as_str()).map(str::to_string).unwrap_or(entry.name.clone());
            joints.push(NodePosition { name, ..entry });
        } else {
            nodes.push(entry);
        }
    }
    PoseReport { time: t, motion: motion.map(|m| m.name.clone()), joints, nodes }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_models_flagged_are_the_models_listed() {
        let mut flagged = 0;
        for (_, scene) in crate::sample::library() {
            let roots = scene.roots();
            let flags = model_flags(&scene, &roots);
            let listed: Vec<String> = models(&scene).into_iter().map(|m| m.name).collect();
            let found: Vec<String> =
                roots.iter().zip(&flags).filter(|(_, f)| **f).map(|(id, _)| label(&scene, *id)).collect();
            assert_eq!(found, listed);
            flagged += found.len();
            // A light or a clock at the top is no model, whatever it holds.
            assert!(roots.iter().zip(&flags).all(|(id, f)| !*f || !is_scaffolding(&scene, *id)));
        }
        assert!(flagged > 10, "the sample library has models: {flagged}");
    }

    #[test]
    fn parents_are_root_then_named_groups_and_joints_in_file_order() {
        let scene = crate::vrml::read_str(
            "#VRML V2.0 utf8\nDEF room Transform { children [ DEF table Transform { children Shape {} } DEF lamp Shape {} ] }\n\
             DEF hips Transform {}\nGroup {}",
        )
        .unwrap()
        .scene;
        assert_eq!(parents(&scene), vec!["ROOT", "room", "table", "hips"], "a named Shape holds nothing");
        let (_, maggie) = crate::sample::scenes::maggie_on_sofa();
        let p = parents(&maggie);
        assert!(p.iter().any(|n| n == "Maggie_r_wrist") && p.iter().any(|n| n == "sofa"), "{p:?}");
    }
}

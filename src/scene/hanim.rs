//! H-Anim 1.1 node types, recognised by their PROTO names (with or without an `hanim_` / `HAnim` prefix).

use super::{NodeId, Scene};

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum HAnim {
    Humanoid,
    Joint,
    Segment,
    Site,
    Displacer,
}

impl HAnim {
    pub fn from_type_name(name: &str) -> Option<HAnim> {
        let base = name
            .strip_prefix("hanim_")
            .or_else(|| name.strip_prefix("HAnim"))
            .or_else(|| name.strip_prefix("Hanim"))
            .unwrap_or(name);
        Some(match base {
            "Humanoid" => HAnim::Humanoid,
            "Joint" => HAnim::Joint,
            "Segment" => HAnim::Segment,
            "Site" => HAnim::Site,
            "Displacer" => HAnim::Displacer,
            _ => return None,
        })
    }
}

/// A joint of a skeleton and its place in the hierarchy.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointRef {
    pub node: NodeId,
    /// The H-Anim `name` field, else the DEF name.
    pub name: String,
    pub def: Option<String>,
    /// Index of the parent joint in the same list.
    pub parent: Option<usize>,
}

/// The joints under a node (a Humanoid's `humanoidBody` / `skeleton`, or any subtree), parents first.
pub fn joints_under(scene: &Scene, root: NodeId) -> Vec<JointRef> {
    let mut out = Vec::new();
    let mut seen = std::collections::HashSet::new();
    fn walk(
        scene: &Scene,
        id: NodeId,
        parent: Option<usize>,
        out: &mut Vec<JointRef>,
        seen: &mut std::collections::HashSet<NodeId>,
        skip_joint_lists: bool,
    ) {
        if !seen.insert(id) {
            return;
        }
        let node = scene.node(id);
        let mut here = parent;
        if node.hanim() == Some(HAnim::Joint) {
            let name = node
                .field("name")
                .and_then(|v| v.as_str())
                .map(str::to_string)
                .or_else(|| node.def.map(str::to_string))
                .unwrap_or_else(|| format!("joint{}", out.len()));
            out.push(JointRef { node: id, name, def: node.def.map(str::to_string), parent });
            here = Some(out.len() - 1);
        }
        for f in node.fields.iter() {
            // A Humanoid's `joints` / `segments` / `sites` lists only index the hierarchy; walking them
            // would make every joint a child of the Humanoid.
            if skip_joint_lists && matches!(&*f.name, "joints" | "segments" | "sites" | "viewpoints") {
                continue;
            }
            f.value.for_each_node(|c| walk(scene, c, here, out, seen, false));
        }
    }
    let is_humanoid = scene.node(root).hanim() == Some(HAnim::Humanoid);
    walk(scene, root, None, &mut out, &mut seen, is_humanoid);
    out
}

/// Every Humanoid node reachable in the scene.
pub fn humanoids(scene: &Scene) -> Vec<NodeId> {
    let mut out = Vec::new();
    scene.for_each_reachable(|id| {
        if scene.node(id).hanim() == Some(HAnim::Humanoid) {
            out.push(id);
        }
    });
    out
}

//! Structural edits of a scene graph: removing a node (and the ROUTEs that touch it), inserting copied
//! nodes under a parent, finding a node by name, turning a grouping node into a Transform.

use std::collections::HashSet;

use super::attach::{def_names, unique_name};
use super::extract::Copier;
use super::hanim::HAnim;
use super::{Builtin, Field, FieldValue, NodeId, NodeKind, Scene, Statement};

/// Nodes named `name` (DEF, or H-Anim `name`) anywhere under `root` (or in the whole scene).
pub fn find_all(scene: &Scene, root: Option<NodeId>, name: &str) -> Vec<NodeId> {
    let nodes: Vec<NodeId> = match root {
        Some(r) => subtree(scene, r),
        None => scene.reachable(),
    };
    let by_def: Vec<NodeId> = nodes.iter().copied().filter(|id| scene.node(*id).def == Some(name)).collect();
    if !by_def.is_empty() {
        return by_def;
    }
    nodes
        .into_iter()
        .filter(|id| {
            let n = scene.node(*id);
            n.hanim().is_some_and(|h| h != HAnim::Segment) && n.field("name").and_then(|v| v.as_str()) == Some(name)
        })
        .collect()
}

pub fn subtree(scene: &Scene, root: NodeId) -> Vec<NodeId> {
    let mut out = Vec::new();
    let mut seen = HashSet::new();
    let mut stack = vec![root];
    while let Some(id) = stack.pop() {
        if seen.insert(id) {
            out.push(id);
            let mut kids = scene.children_of(id);
            kids.reverse();
            stack.extend(kids);
        }
    }
    out
}

fn unlink(v: &mut FieldValue, gone: &HashSet<NodeId>) {
    match v {
        FieldValue::MNode(ids) => ids.retain(|x| !gone.contains(x)),
        FieldValue::Node(Some(x)) if gone.contains(x) => *v = FieldValue::Node(None),
        _ => {}
    }
}

/// Takes `id` out of the scene: from its parents' fields and the top level, with every ROUTE to or from
/// a node of its subtree that stays nowhere else.
pub fn remove(scene: &mut Scene, id: NodeId) {
    remove_all(scene, &[id]);
}

/// Takes several nodes out at once (one pass over the scene, where a loop of [`remove`] would make one
/// per node).
pub fn remove_all(scene: &mut Scene, ids: &[NodeId]) {
    let gone: HashSet<NodeId> = ids.iter().copied().collect();
    for k in 0..scene.nodes.len() {
        let id = NodeId(k as u32);
        let mut linked = false;
        for f in scene.node(id).fields {
            f.value.for_each_node(|n| linked |= gone.contains(&n));
        }
        if linked {
            for f in scene.node_mut(id).fields.iter_mut() {
                unlink(&mut f.value, &gone);
            }
        }
    }
    scene.statements.retain(|s| !matches!(s, Statement::Node(n) if gone.contains(n)));
    let alive: HashSet<NodeId> = scene.reachable().into_iter().collect();
    let keep = |s: &Statement| match s {
        Statement::Route(r) => alive.contains(&r.from) && alive.contains(&r.to),
        _ => true,
    };
    scene.statements.retain(keep);
    for k in 0..scene.nodes.len() {
        let id = NodeId(k as u32);
        if !scene.node(id).inner().is_empty() {
            let mut node = scene.node_mut(id);
            let (decls, mut inner) = node.take_body();
            inner.retain(keep);
            node.set_body(decls, inner);
        }
    }
}

/// Renames the nodes from `first` on whose DEF names are `taken` (a copy's that clash).
pub(crate) fn rename_clashes(scene: &mut Scene, first: usize, taken: &mut HashSet<String>) {
    for k in first..scene.nodes.len() {
        let id = NodeId(k as u32);
        if let Some(d) = scene.node(id).def.map(str::to_string) {
            scene.node_mut(id).def = Some(unique_name(&d, taken).into());
        }
    }
}

/// Copies the top-level nodes of `from` (and their ROUTEs) into `into`: at the top level, or into the
/// `children` of `parent`. DEF names that would clash are renamed. Returns the copies of the roots.
pub fn insert(into: &mut Scene, from: &Scene, parent: Option<NodeId>) -> Vec<NodeId> {
    let mut taken = def_names(into);
    let first_new = into.nodes.len();
    let mut c = Copier::new(from);
    let roots: Vec<NodeId> = from.roots().into_iter().map(|r| c.node(r, into)).collect();
    rename_clashes(into, first_new, &mut taken);
    for r in from.routes() {
        let r = c.route(r, into);
        into.statements.push(Statement::Route(Box::new(r)));
    }
    match parent {
        None => {
            let at =
                into.statements.iter().position(|s| matches!(s, Statement::Route(_))).unwrap_or(into.statements.len());
            for (k, r) in roots.iter().enumerate() {
                into.statements.insert(at + k, Statement::Node(*r));
            }
        }
        Some(p) => {
            let field = if into.node(p).hanim() == Some(HAnim::Humanoid) { "humanoidBody" } else { "children" };
            let mut node = into.node_mut(p);
            match node.fields.iter_mut().find(|f| f.name == field) {
                Some(Field { value: FieldValue::MNode(v), .. }) => v.extend(roots.iter().copied()),
                _ => node.push_field(Field {
                    name: field.into(),
                    value: FieldValue::MNode(roots.iter().copied().collect()),
                }),
            }
        }
    }
    roots
}

/// Makes `id` a node with translation, rotation and scale: a Transform, Humanoid or Joint stays as it is;
/// a Group (or Anchor, Collision, Billboard) becomes a Transform with the same children.
pub fn make_transformable(scene: &mut Scene, id: NodeId) -> bool {
    let node = scene.node(id);
    if node.builtin() == Some(Builtin::Transform) || matches!(node.hanim(), Some(HAnim::Humanoid | HAnim::Joint)) {
        return true;
    }
    if !matches!(node.builtin(), Some(Builtin::Group | Builtin::Anchor | Builtin::Collision | Builtin::Billboard)) {
        return false;
    }
    let mut node = scene.node_mut(id);
    node.set_kind("Transform", NodeKind::Builtin(Builtin::Transform));
    node.retain_fields(|f| matches!(&*f.name, "children" | "bboxCenter" | "bboxSize"));
    true
}

pub fn set_field(scene: &mut Scene, id: NodeId, name: &str, value: FieldValue) {
    let mut node = scene.node_mut(id);
    match node.fields.iter_mut().find(|f| f.name == name) {
        Some(f) => f.value = value,
        None => node.push_field(Field::new(name, value)),
    }
}

/// The clocks and interpolators that drive nothing: an interpolator none of whose events reaches a
/// node, and a TimeSensor whose events reach nothing but such interpolators.
pub fn idle_clocks(scene: &Scene) -> HashSet<NodeId> {
    let reachable: Vec<NodeId> = scene.reachable();
    let routes = scene.routes();
    let kind = |id: NodeId| scene.node(id).builtin();
    let interps: HashSet<NodeId> =
        reachable.iter().copied().filter(|&id| kind(id).is_some_and(|b| b.is_interpolator())).collect();
    let idle_interps: HashSet<NodeId> =
        interps.iter().copied().filter(|id| !routes.iter().any(|r| r.from == *id)).collect();
    let mut out = idle_interps.clone();
    for id in reachable.into_iter().filter(|&id| kind(id) == Some(Builtin::TimeSensor)) {
        let outs: Vec<NodeId> = routes.iter().filter(|r| r.from == id).map(|r| r.to).collect();
        if !outs.is_empty() && outs.iter().all(|to| idle_interps.contains(to)) {
            out.insert(id);
        }
    }
    out
}

/// Removes the clocks and interpolators that drive nothing now and did before (`idle_before`, from
/// [`idle_clocks`]): what a DELETE or a partly matched USE leaves behind, and nothing a file had idle of
/// its own.
pub fn remove_new_idle(scene: &mut Scene, idle_before: &HashSet<NodeId>) {
    let gone: Vec<NodeId> = idle_clocks(scene).into_iter().filter(|id| !idle_before.contains(id)).collect();
    if !gone.is_empty() {
        remove_all(scene, &gone);
    }
}

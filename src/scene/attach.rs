//! Putting a stored motion onto a model: its nodes copied in, and ROUTEs from its interpolators to the
//! model's joints found by name (the paper's Fig. 17(b)).

use std::collections::HashSet;

use super::extract::Copier;
use super::hanim::HAnim;
use super::{NodeId, Route, Scene, Statement};

/// What an interpolator of a motion drives, by name.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    /// DEF name of the interpolator in the motion's scene.
    pub interpolator: String,
    /// The joint's H-Anim name or the node's DEF name in the model.
    pub target: String,
    /// `rotation`, `translation`, …
    pub field: String,
}

/// DEF names used in a scene's top-level name space.
pub fn def_names(scene: &Scene) -> HashSet<String> {
    scene.def_index().keys().map(|k| k.to_string()).collect()
}

/// `base`, or `base_2`, `base_3`, … : the first not in `taken` (which it joins).
pub fn unique_name(base: &str, taken: &mut HashSet<String>) -> String {
    let mut name = base.to_string();
    let mut k = 2;
    while taken.contains(&name) {
        name = format!("{base}_{k}");
        k += 1;
    }
    taken.insert(name.clone());
    name
}

/// The node a binding names inside `root` (a joint's H-Anim `name`, else a DEF), searching the subtree.
pub fn find_target(scene: &Scene, root: Option<NodeId>, name: &str) -> Option<NodeId> {
    let nodes: Vec<NodeId> = match root {
        Some(r) => {
            let mut out = Vec::new();
            let mut seen = HashSet::new();
            let mut stack = vec![r];
            while let Some(id) = stack.pop() {
                if seen.insert(id) {
                    out.push(id);
                    stack.extend(scene.children_of(id));
                }
            }
            out
        }
        None => scene.reachable(),
    };
    let joint_named = nodes.iter().copied().find(|id| {
        let n = scene.node(*id);
        n.hanim() == Some(HAnim::Joint) && n.field("name").and_then(|v| v.as_str()) == Some(name)
    });
    joint_named.or_else(|| nodes.iter().copied().find(|id| scene.node(*id).def == Some(name)))
}

/// The result of attaching a motion.
#[derive(Debug, Clone, Default)]
pub struct Attached {
    /// The copied TimeSensor, interpolators and other nodes of the motion, by their original ids.
    pub nodes: Vec<NodeId>,
    pub routes: usize,
    /// Bindings whose target the model does not have.
    pub unmatched: Vec<Binding>,
}

/// Copies the motion `motion` (a scene of a TimeSensor and interpolators, routed to each other) into
/// `target` as top-level nodes, renaming DEFs that would clash, and routes each binding to the node it
/// names under `model` (or anywhere, when `model` is `None`).
pub fn attach_motion(target: &mut Scene, motion: &Scene, bindings: &[Binding], model: Option<NodeId>) -> Attached {
    let mut taken = def_names(target);
    let mut copier = Copier::new(motion);
    let mut out = Attached::default();
    let first_new = target.nodes.len();
    for root in motion.roots() {
        let id = copier.node(root, target);
        target.statements.push(Statement::Node(id));
        out.nodes.push(id);
    }
    super::edit::rename_clashes(target, first_new, &mut taken);
    for r in motion.routes() {
        let r = copier.route(r, target);
        target.statements.push(Statement::Route(Box::new(r)));
        out.routes += 1;
    }
    let motion_defs = motion.def_index();
    for b in bindings {
        let Some(interp) = motion_defs.get(b.interpolator.as_str()).and_then(|id| copier.mapped(*id)) else {
            out.unmatched.push(b.clone());
            continue;
        };
        match find_target(target, model, &b.target) {
            Some(node) => {
                target.statements.push(Statement::Route(Box::new(Route {
                    from: interp,
                    from_field: "value_changed".into(),
                    to: node,
                    to_field: format!("set_{}", b.field),
                })));
                out.routes += 1;
            }
            None => out.unmatched.push(b.clone()),
        }
    }
    out
}

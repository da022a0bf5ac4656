//! Retargeting a motion (the paper's Fig. 3): each frame's end effector is moved toward a new target by a
//! weight rising smoothly from 0 as the limb sets off to 1 at the contact frame, and solved by eq. (1) from that
//! frame's own posture, warm-started from the previous frame's correction. The solved rotations are
//! written back as interpolator keys, with keys added where the original had too few.

use std::collections::HashSet;

use nalgebra::{UnitQuaternion, Vector3};

use super::chain::Chain;
use super::solve::{Secondary, SolveOptions, solve};
use crate::scene::attach::{find_target, unique_name};
use crate::scene::eval::{EvalOptions, Evaluation, Placement, Prepared};
use crate::scene::hanim::{self, HAnim};
use crate::scene::math;
use crate::scene::motion::Motion;
use crate::scene::{Builtin, Field, FieldValue, Node, NodeId, NodeKind, Route, Scene, Statement};

/// Keep a joint below (or above) a height during the retargeted motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Keep {
    pub joint: String,
    pub below: bool,
    pub height: f64,
}

impl Keep {
    /// `JOINT:below:H` or `JOINT:above:H`.
    pub fn parse(s: &str) -> Option<Keep> {
        let mut parts = s.split(':');
        let joint = parts.next()?.trim().to_string();
        let below = match parts.next()?.trim() {
            "below" => true,
            "above" => false,
            _ => return None,
        };
        let height = parts.next()?.trim().parse().ok()?;
        (parts.next().is_none() && !joint.is_empty()).then_some(Keep { joint, below, height })
    }
}

#[derive(Debug, Clone)]
pub struct RetargetOptions {
    pub target: Vector3<f64>,
    /// The end-effector joint; by default the limb end that travels most during the motion.
    pub end_effector: Option<String>,
    /// How many joints above the end effector turn (2: elbow and shoulder for a wrist).
    pub chain_joints: usize,
    /// The fraction of the motion at which the target is reached; by default the frame where the end
    /// effector is furthest from where it starts (the height of a kick, the end of a reach).
    pub contact: Option<f64>,
    /// The time of the scene whose other motions give the posture the motion is retargeted in (by default
    /// the others stay idle: the motion is looked at by itself).
    pub context: Option<f64>,
    pub keep: Vec<Keep>,
    /// Frames per second at which keys are written (besides the original keys).
    pub fps: f64,
    /// How strongly each frame stays close to its original posture (a secondary task).
    pub posture_weight: f64,
}

impl Default for RetargetOptions {
    fn default() -> Self {
        RetargetOptions {
            target: Vector3::zeros(),
            end_effector: None,
            chain_joints: 2,
            contact: None,
            context: None,
            keep: Vec::new(),
            fps: 30.0,
            posture_weight: 0.2,
        }
    }
}

#[derive(Debug, Clone)]
pub struct FrameResult {
    pub fraction: f64,
    pub goal: Vector3<f64>,
    pub error: f64,
    pub iterations: usize,
}

#[derive(Debug, Clone)]
pub struct Retargeted {
    pub scene: Scene,
    pub end_effector: String,
    pub chain: Vec<String>,
    pub frames: Vec<FrameResult>,
    pub warnings: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RetargetError {
    #[error("no joint named {name}{}", suggestion.as_ref().map(|s| format!("; did you mean {s}?")).unwrap_or_default())]
    NoJoint { name: String, suggestion: Option<String> },
    #[error("the motion {motion} moves no joint whose limb could reach a target")]
    NoEffector { motion: String },
    #[error("{0}")]
    Chain(#[from] super::chain::ChainError),
    #[error("--keep names {joint}, which is not in the chain ({chain})")]
    KeepOutside { joint: String, chain: String },
}

fn joint_name(scene: &Scene, id: NodeId) -> String {
    let n = scene.node(id);
    n.field("name").and_then(|v| v.as_str()).map(str::to_string).or_else(|| n.def.clone()).unwrap_or_default()
}

/// The joint above each joint in the scene graph (through Segments and grouping nodes), from one walk
/// of each humanoid and top-level node.
fn joint_parents(scene: &Scene) -> std::collections::HashMap<NodeId, NodeId> {
    let mut out = std::collections::HashMap::new();
    for h in hanim::humanoids(scene).into_iter().chain(scene.roots()) {
        let joints = hanim::joints_under(scene, h);
        for j in &joints {
            if let Some(p) = j.parent {
                out.entry(j.node).or_insert(joints[p].node);
            }
        }
    }
    out
}

fn all_joints(scene: &Scene) -> Vec<NodeId> {
    scene.reachable().into_iter().filter(|id| scene.node(*id).hanim() == Some(HAnim::Joint)).collect()
}

/// The fractions at which the retargeted motion gets keys: the original keys and a regular grid.
fn fractions(scene: &Scene, m: &Motion, fps: f64) -> Vec<f64> {
    let n = ((m.duration * fps).ceil() as usize).clamp(2, 10_000);
    let mut f: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
    f.extend(m.key_fractions(scene).iter().map(|k| *k as f64).filter(|k| (0.0..=1.0).contains(k)));
    f.sort_by(f64::total_cmp);
    f.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    f
}

/// The top-level node whose subtree holds what the motion moves: the model, with everything a chain
/// of its joints needs to be placed.
fn model_root(scene: &Scene, m: &Motion) -> Vec<NodeId> {
    let targets = m.target_nodes();
    let roots = scene.roots();
    let found = roots.iter().copied().find(|r| {
        let nodes: HashSet<NodeId> = crate::scene::edit::subtree(scene, *r).into_iter().collect();
        targets.iter().any(|t| nodes.contains(t))
    });
    found.map(|r| vec![r]).unwrap_or(roots)
}

/// The model the motion moves, posed at each fraction `fr` of it: one evaluation per frame, of the model
/// only.
fn posed<'s>(scene: &'s Scene, m: &Motion, fr: &[f64], context: Option<f64>) -> Vec<(Evaluation<'s>, Vec<Placement>)> {
    let roots = model_root(scene, m);
    let prepared = Prepared::new(scene);
    fr.iter()
        .map(|f| {
            let ev = prepared.evaluate(f * m.duration, &EvalOptions { solo: Some(m.sensor), context });
            let pl = ev.placements_from(&roots);
            (ev, pl)
        })
        .collect()
}

/// Where a joint's center is in the world, as posed.
fn joint_at(ev: &Evaluation, pl: &[Placement], joint: NodeId) -> Option<Vector3<f64>> {
    pl.iter().find(|p| p.node == joint).map(|p| ev.position(p))
}

/// The limb ends (joints with no joint below them) of the model the motion moves.
fn limb_ends(scene: &Scene, m: &Motion) -> Vec<NodeId> {
    let model: HashSet<NodeId> =
        model_root(scene, m).into_iter().flat_map(|r| crate::scene::edit::subtree(scene, r)).collect();
    let joints: Vec<NodeId> = all_joints(scene).into_iter().filter(|j| model.contains(j)).collect();
    let parents = joint_parents(scene);
    let has_child: HashSet<NodeId> = joints.iter().filter_map(|j| parents.get(j).copied()).collect();
    joints.into_iter().filter(|j| !has_child.contains(j)).collect()
}

/// Of `ends`, the one that reaches furthest from where it starts over the posed frames: a kicking paw,
/// not a wagging tail, whose path is longer but stays close.
fn furthest_reaching(ends: &[NodeId], frames: &[(Evaluation, Vec<Placement>)]) -> Option<NodeId> {
    ends.iter()
        .map(|&j| {
            let mut path = frames.iter().filter_map(|(ev, pl)| joint_at(ev, pl, j));
            let reach = path.next().map(|a| path.map(|p| (p - a).norm()).fold(0.0, f64::max));
            (j, reach.unwrap_or(0.0))
        })
        .filter(|(_, d)| *d > 1e-6)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
}

/// The limb end of the model the motion moves that reaches furthest from where it starts during the
/// motion (see [`furthest_reaching`]).
pub fn infer_end_effector(scene: &Scene, m: &Motion) -> Option<NodeId> {
    furthest_reaching(&limb_ends(scene, m), &posed(scene, m, &fractions(scene, m, 15.0), None))
}

/// The frame where the path is furthest from its start (the last such frame, for a path that ends
/// where it goes furthest).
pub fn contact_frame(path: &[Vector3<f64>]) -> usize {
    let Some(first) = path.first() else { return 0 };
    let far = path.iter().map(|p| (p - first).norm()).fold(0.0, f64::max);
    path.iter().rposition(|p| (p - first).norm() >= far - 1e-9).unwrap_or(path.len().saturating_sub(1))
}

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The joint called `name`, or an error offering the closest joint name.
fn named_joint(scene: &Scene, name: &str) -> Result<NodeId, RetargetError> {
    find_target(scene, None, name).ok_or_else(|| {
        let names: Vec<String> = all_joints(scene).iter().map(|j| joint_name(scene, *j)).collect();
        RetargetError::NoJoint {
            name: name.to_string(),
            suggestion: crate::vrml::error::suggest(name, names.iter().map(String::as_str)),
        }
    })
}

/// What a retarget needs before it knows its target: the limb, and each frame's chain in the motion's
/// own posture, from one evaluation of the model per frame. Made once, it serves both the contact (which
/// decides where a target is measured) and the retarget.
pub struct Plan {
    end: NodeId,
    chain_nodes: Vec<NodeId>,
    chain_names: Vec<String>,
    fr: Vec<f64>,
    chains: Vec<Chain>,
    /// The end effector's path in the original motion.
    original: Vec<Vector3<f64>>,
}

impl Plan {
    /// The limb `opts.end_effector` names (or the one inferred) with `opts.chain_joints` joints above it.
    pub fn new(scene: &Scene, m: &Motion, opts: &RetargetOptions) -> Result<Plan, RetargetError> {
        let fr = fractions(scene, m, opts.fps);
        let frames = posed(scene, m, &fr, opts.context);
        // The posed frames serve the inference of the end effector as well as its chains.
        let end = match opts.end_effector.as_deref() {
            Some(name) => named_joint(scene, name)?,
            None => furthest_reaching(&limb_ends(scene, m), &frames)
                .ok_or_else(|| RetargetError::NoEffector { motion: m.name.clone() })?,
        };
        let mut root = end;
        let mut chain_nodes = vec![end];
        let parents = joint_parents(scene);
        for _ in 0..opts.chain_joints.max(1) {
            match parents.get(&root) {
                Some(&p) => {
                    root = p;
                    chain_nodes.insert(0, p);
                }
                None => break,
            }
        }
        let chain_names = chain_nodes.iter().map(|n| joint_name(scene, *n)).collect();
        let mut chains = Vec::with_capacity(fr.len());
        let mut original = Vec::with_capacity(fr.len());
        for (ev, pl) in &frames {
            let chain = Chain::between(ev, pl, root, end, Vector3::zeros())?;
            original.push(chain.forward().1);
            chains.push(chain);
        }
        Ok(Plan { end, chain_nodes, chain_names, fr, chains, original })
    }

    /// The fraction of the motion at which the end effector is furthest from where it starts: the
    /// contact [`retarget`] infers when none is given.
    pub fn inferred_contact(&self) -> f64 {
        self.fr[contact_frame(&self.original)]
    }
}

/// The contact [`retarget`] infers for these options.
pub fn inferred_contact(scene: &Scene, m: &Motion, opts: &RetargetOptions) -> Result<f64, RetargetError> {
    Ok(Plan::new(scene, m, opts)?.inferred_contact())
}

/// Retargets motion `m` of `scene` so that its end effector reaches `opts.target` at the contact frame.
pub fn retarget(scene: &Scene, m: &Motion, opts: &RetargetOptions) -> Result<Retargeted, RetargetError> {
    retarget_planned(scene, m, &Plan::new(scene, m, opts)?, opts)
}

/// [`retarget`] on a plan made for the same scene, motion and options (the target aside).
pub fn retarget_planned(
    scene: &Scene,
    m: &Motion,
    plan: &Plan,
    opts: &RetargetOptions,
) -> Result<Retargeted, RetargetError> {
    let Plan { end, chain_nodes, chain_names, fr, chains, original } = plan;
    let ck = match opts.contact {
        Some(c) => fr.iter().position(|f| *f >= c.clamp(1e-6, 1.0) - 1e-9).unwrap_or(fr.len() - 1),
        None => contact_frame(original),
    };
    let offset = opts.target - original[ck];
    // The correction grows while the limb sets off for the contact: from the last frame before it where
    // the end effector was still near where it started (a kick after a while of standing).
    let reach = (original[ck] - original[0]).norm();
    let rise = (0..ck).rev().find(|&k| (original[k] - original[0]).norm() <= 0.1 * reach).unwrap_or(0);

    let mut keep_tasks = Vec::new();
    for k in &opts.keep {
        let link = chain_names
            .iter()
            .position(|n| n == &k.joint)
            .ok_or_else(|| RetargetError::KeepOutside { joint: k.joint.clone(), chain: chain_names.join(", ") })?;
        keep_tasks.push(Secondary::Height { link, below: k.below, y: k.height, weight: 4.0 });
    }

    let mut warnings = Vec::new();
    let mut frames = Vec::new();
    let mut solved: Vec<Vec<UnitQuaternion<f64>>> = Vec::new();
    let mut correction: Option<Vec<UnitQuaternion<f64>>> = None;
    let solve_opts = SolveOptions::default();
    for (k, f) in fr.iter().enumerate() {
        let mut chain = chains[k].clone();
        let orig = chain.rotations();
        // Warm start: the correction the previous frame needed, applied to this frame's posture.
        if let Some(c) = &correction {
            let start: Vec<UnitQuaternion<f64>> = c.iter().zip(&orig).map(|(c, o)| c * o).collect();
            chain.set_rotations(&start);
        }
        // A loop is moved whole: a weight rising within each cycle would jump back at its end.
        let w = if k >= ck || m.looping { 1.0 } else { smoothstep((*f - fr[rise]) / (fr[ck] - fr[rise]).max(1e-9)) };
        let goal = original[k] + offset * w;
        let mut tasks = vec![Secondary::Posture { reference: orig.clone(), weight: opts.posture_weight }];
        tasks.extend(keep_tasks.iter().cloned());
        let sol = if w == 0.0 && keep_tasks.is_empty() {
            chain.set_rotations(&orig);
            super::solve::Solution { iterations: 0, error: 0.0, reached: true }
        } else {
            solve(&mut chain, goal, &tasks, &solve_opts)
        };
        if !sol.reached && warnings.len() < 5 {
            warnings.push(format!(
                "frame at {:.3} s: the target is out of reach; the closest pose leaves {:.3} m",
                f * m.duration,
                sol.error
            ));
        }
        for k in &opts.keep {
            if let Some(li) = chain_names.iter().position(|n| n == &k.joint) {
                let y = chain.pivot(li).y;
                let over = if k.below { y - k.height } else { k.height - y };
                if over > 1e-3 && warnings.len() < 10 {
                    warnings.push(format!(
                        "frame at {:.3} s: {} stays {:.0} mm {} its limit; reaching the goal leaves it no other way",
                        f * m.duration,
                        k.joint,
                        over * 1000.0,
                        if k.below { "above" } else { "below" }
                    ));
                }
            }
        }
        let rots = chain.rotations();
        correction = Some(rots.iter().zip(&orig).map(|(r, o)| r * o.inverse()).collect());
        frames.push(FrameResult { fraction: *f, goal, error: sol.error, iterations: sol.iterations });
        solved.push(rots);
    }
    let mut out = scene.clone();
    let keys: Vec<f32> = fr.iter().map(|f| *f as f32).collect();
    for (li, node) in chain_nodes.iter().enumerate() {
        let values: Vec<[f32; 4]> = solved.iter().map(|r| math::rotation(&r[li])).collect();
        write_rotation_keys(&mut out, m, *node, &keys, values);
    }
    Ok(Retargeted { scene: out, end_effector: joint_name(scene, *end), chain: chain_names.clone(), frames, warnings })
}

/// Sets the keys of the OrientationInterpolator of `m` that drives `node`'s rotation, making one if
/// there is none.
fn write_rotation_keys(scene: &mut Scene, m: &Motion, node: NodeId, keys: &[f32], values: Vec<[f32; 4]>) {
    let existing = m.channels.iter().find(|c| {
        c.kind == Builtin::OrientationInterpolator && c.targets.iter().any(|t| t.node == node && t.field == "rotation")
    });
    let set = |n: &mut Node, name: &str, v: FieldValue| match n.fields.iter_mut().find(|f| f.name == name) {
        Some(f) => f.value = v,
        None => n.fields.push(Field { name: name.into(), value: v }),
    };
    let interp = match existing {
        Some(c) => c.interpolator,
        None => {
            let mut taken = crate::scene::attach::def_names(scene);
            let base = format!("{}XOI", joint_name(scene, node));
            let mut n = Node::new("OrientationInterpolator", NodeKind::Builtin(Builtin::OrientationInterpolator));
            n.def = Some(unique_name(&base, &mut taken));
            let id = scene.add_node(n);
            scene.statements.push(Statement::Node(id));
            scene.statements.push(Statement::Route(Route {
                from: m.sensor,
                from_field: "fraction_changed".into(),
                to: id,
                to_field: "set_fraction".into(),
            }));
            scene.statements.push(Statement::Route(Route {
                from: id,
                from_field: "value_changed".into(),
                to: node,
                to_field: "set_rotation".into(),
            }));
            id
        }
    };
    let n = scene.node_mut(interp);
    set(n, "key", FieldValue::MFloat(keys.to_vec()));
    set(n, "keyValue", FieldValue::MRotation(values));
}

//! Retargeting a motion (the paper's Fig. 3): each frame's end effector is moved toward a new target by a
//! weight rising smoothly from 0 as the limb sets off to 1 at the contact frame, and solved by eq. (1) from that
//! frame's own posture, warm-started from the previous frame's correction. The solved rotations are
//! written back as interpolator keys, with keys added where the original had too few.

use std::collections::HashSet;

use nalgebra::{UnitQuaternion, Vector3};

use super::chain::Chain;
use super::solve::{Secondary, SolveOptions, solve};
use super::weight::Weight;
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
    /// Keep the correction after the contact (the hand stays on the target); by default it eases out
    /// as it eased in, and the limb goes back to its own path.
    pub hold: bool,
    /// Let the chain grow through a joint that carries one of the figure's feet (a dog's spine, which
    /// carries its other front leg); by default it stops below it. A result made so must be checked
    /// to keep its feet where they were.
    pub over_feet: bool,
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
            hold: false,
            over_feet: false,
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
    /// Where on the end joint the end effector is (from its centre, in its frame): the tip of the
    /// piece it carries, or nothing for a joint named.
    pub tip: Vector3<f64>,
    pub chain: Vec<String>,
    /// The solver's own account of each frame (what it aimed at and how close it came); what the result
    /// does is measured on it ([`measure`]).
    pub frames: Vec<FrameResult>,
    /// The fraction of the motion at which the target is reached.
    pub contact: f64,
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
    n.field("name")
        .and_then(|v| v.as_str())
        .map(str::to_string)
        .or_else(|| n.def.map(str::to_string))
        .unwrap_or_default()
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

/// The frame before the furthest reach of `path` (at fractions `fr`) where it moves fastest (its
/// speed taken across the frame). Without one that moves, the furthest reach.
pub fn swing_frame(path: &[Vector3<f64>], fr: &[f64]) -> usize {
    let far = contact_frame(path);
    (1..far.min(path.len().saturating_sub(1)))
        .filter(|&k| fr[k + 1] > fr[k - 1])
        .map(|k| (k, (path[k + 1] - path[k - 1]).norm() / (fr[k + 1] - fr[k - 1])))
        .filter(|(_, v)| *v > 1e-9)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
        .unwrap_or(far)
}

/// The shortest a correction rises or falls over (seconds): quicker, and the limb would be flung.
const SHORTEST_EASE: f64 = 0.25;

/// The speed of the chain's tip the secondary tasks may add from one frame to the next (m/s), and
/// the share of the motion's own move of it then: a little faster than the motion goes, so that what
/// a KEEP or the posture asks is taken up as the motion goes, never in a jump.
const TRUST_SPEED: f64 = 0.4;
const TRUST_SHARE: f64 = 0.5;

/// A frame whose secondary tasks turn a link more than this many trust regions (and at least
/// JUMP_LEAST) from where the reach alone takes it from the frame before has jumped.
const JUMP: f64 = 3.0;
const JUMP_LEAST: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// A loop whose end turns no link more than this from its start has no seam (radians).
const SEAM: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// A goal at the edge of the chain's reach or beyond it, pulled in along the line from its first
/// pivot, smoothly, to at most its full length: a chain stretched straight has a free turn about its
/// own line, where the solver, frame after frame, would wander; bent a little it keeps to one pose.
/// Within 99 % of its length a goal is left as it is; past it the distance saturates at REACH of it.
fn within_reach(chain: &Chain, goal: Vector3<f64>) -> Vector3<f64> {
    let root = chain.pivot(0);
    let (length, d) = (chain.length(), goal - root);
    let (knee, room) = (length * 0.99, length * (REACH - 0.99));
    let r = d.norm();
    if r <= knee || room <= 0.0 {
        return goal;
    }
    root + d * ((knee + room * ((r - knee) / room).tanh()) / r)
}

/// How far a chain is let stretch toward a target out of its reach: a share of its length.
const REACH: f64 = 0.997;

/// How far the last solved frame of a loop is from its first: the largest turn of any link.
fn seam(solved: &[Vec<UnitQuaternion<f64>>]) -> f64 {
    match (solved.first(), solved.last()) {
        (Some(a), Some(b)) => a.iter().zip(b).map(|(p, q)| p.angle_to(q)).fold(0.0, f64::max),
        _ => 0.0,
    }
}

/// Blends the correction of a loop's last frames toward its first frame's over the last stretch of
/// the cycle (SHORTEST_EASE or a quarter of it), each blended frame reaching its goal again from there.
fn close_loop(
    solved: &mut [Vec<UnitQuaternion<f64>>],
    chains: &[Chain],
    frames: &[FrameResult],
    fr: &[f64],
    duration: f64,
    opts: &SolveOptions,
) {
    let n = solved.len();
    let span = (SHORTEST_EASE / duration.max(1e-9)).min(0.25);
    let first_correction: Vec<UnitQuaternion<f64>> =
        solved[0].iter().zip(chains[0].rotations()).map(|(r, o)| r * o.inverse()).collect();
    for k in 0..n {
        let into = (fr[k] - (1.0 - span)) / span;
        if into <= 0.0 {
            continue;
        }
        let s = super::weight::smoothstep(into);
        let orig = chains[k].rotations();
        let wanted: Vec<UnitQuaternion<f64>> = first_correction.iter().zip(&orig).map(|(c, o)| c * o).collect();
        let blended: Vec<UnitQuaternion<f64>> =
            solved[k].iter().zip(&wanted).map(|(a, b)| math::slerp(a, b, s)).collect();
        let mut chain = chains[k].clone();
        chain.set_rotations(&blended);
        solve(&mut chain, frames[k].goal, &[], opts);
        solved[k] = chain.rotations();
    }
}

/// The tip of the piece a limb-end joint carries: the point of the geometry below it that lies furthest
/// along the bone from `parent` (the sole of a paw, the fingertips), from the joint's centre, in the
/// joint's own frame. Zero when it carries no geometry.
fn segment_tip(ev: &Evaluation, pl: &[Placement], end: NodeId, parent: Option<NodeId>) -> Vector3<f64> {
    let Some(k) = pl.iter().position(|p| p.node == end) else { return Vector3::zeros() };
    let Some(far) = crate::scene::touch::tip(ev, pl, end, parent) else { return Vector3::zeros() };
    let Some(inv) = pl[k].world.try_inverse() else { return Vector3::zeros() };
    let center = ev.resolved(end, "center", &pl[k].instances).and_then(|v| v.as_vec3()).unwrap_or([0.0; 3]);
    math::apply(&inv, far) - math::vec3(center)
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

/// Whether joint `p`, reached from its child `via`, carries the figure's support: a skeleton's root
/// that carries other limbs too (a humanoid's HumanoidRoot, a dog's pelvis), or a joint that carries
/// one of the figure's `feet` by another child (a dog's spine, its other front leg): turning it would
/// tip the figure off its feet or push a foot through the floor, so a chain stops below it. The root
/// of a lone arm (a robot's base) turns; a woman's spine, which carries her arms and head, turns.
fn carries_support(
    parents: &std::collections::HashMap<NodeId, NodeId>,
    feet: &HashSet<NodeId>,
    p: NodeId,
    via: NodeId,
) -> bool {
    let root = !parents.contains_key(&p) && parents.iter().any(|(child, parent)| *parent == p && *child != via);
    root || feet.iter().any(|&f| {
        // The child of `p` on the way up from the foot, if the foot hangs from `p`.
        let mut at = f;
        while let Some(&up) = parents.get(&at) {
            if up == p {
                return at != via;
            }
            at = up;
        }
        false
    })
}

/// The figure's feet over the posed frames: the limb ends of `ends` whose geometry comes, at some
/// frame, within 3 cm of the lowest any of them comes (as the lint finds them). All four paws of a
/// dog that lifts one to kick are feet; a standing woman's hands are not.
fn feet(ends: &[NodeId], frames: &[(Evaluation, Vec<Placement>)]) -> HashSet<NodeId> {
    let low = |j: NodeId| {
        frames
            .iter()
            .filter_map(|(ev, pl)| {
                let k = pl.iter().position(|p| p.node == j)?;
                crate::scene::bounds::world_points(ev, pl, Some(k)).iter().map(|p| p.y).reduce(f64::min)
            })
            .reduce(f64::min)
    };
    let lows: Vec<(NodeId, f64)> = ends.iter().filter_map(|&j| Some((j, low(j)?))).collect();
    let floor = lows.iter().map(|l| l.1).fold(f64::INFINITY, f64::min);
    lows.into_iter().filter(|(_, l)| *l <= floor + 0.03).map(|(j, _)| j).collect()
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
    /// Where the end effector is, from the end joint's centre, in its frame.
    tip: Vector3<f64>,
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
        // The figure's feet, found where a joint the chain would grow into carries another limb (the
        // limb that reaches is not a support while it does).
        let mut support: Option<HashSet<NodeId>> = opts.over_feet.then(HashSet::new);
        let branches = |p: NodeId| parents.values().filter(|q| **q == p).count() > 1;
        for _ in 0..opts.chain_joints.max(1) {
            match parents.get(&root) {
                Some(&p)
                    if !branches(p) || {
                        let feet = support.get_or_insert_with(|| {
                            let mut f = feet(&limb_ends(scene, m), &frames);
                            f.remove(&end);
                            f
                        });
                        !carries_support(&parents, feet, p, root)
                    } =>
                {
                    root = p;
                    chain_nodes.insert(0, p);
                }
                _ => break,
            }
        }
        let chain_names = chain_nodes.iter().map(|n| joint_name(scene, *n)).collect();
        // A limb end found by itself is the piece it carries (the paper's "a hand for an arm"): the tip
        // of its segment. A joint named is its centre.
        let tip = match (&opts.end_effector, frames.first()) {
            (None, Some((ev, pl))) => {
                segment_tip(ev, pl, end, chain_nodes.len().checked_sub(2).map(|k| chain_nodes[k]))
            }
            _ => Vector3::zeros(),
        };
        let mut chains = Vec::with_capacity(fr.len());
        let mut original = Vec::with_capacity(fr.len());
        for (ev, pl) in &frames {
            let chain = Chain::between(ev, pl, root, end, tip)?;
            original.push(chain.forward().1);
            chains.push(chain);
        }
        Ok(Plan { end, chain_nodes, chain_names, fr, chains, original, tip })
    }

    /// The fraction of the motion at which the end effector is furthest from where it starts: the
    /// contact [`retarget`] infers for a motion that does not loop.
    pub fn inferred_contact(&self) -> f64 {
        self.fr[contact_frame(&self.original)]
    }

    /// The fraction at which the end effector swings fastest on its way to its furthest reach: where a
    /// kick meets the ball it sends off, so that the paw arrives moving (at its rest it would only
    /// touch). A motion whose effector never moves keeps the furthest reach.
    pub fn swing_contact(&self) -> f64 {
        self.fr[swing_frame(&self.original, &self.fr)]
    }

    /// The end effector's velocity in the world at fraction `f` of the original motion (m/s, for a
    /// motion lasting `d` seconds), across the frames either side of it.
    pub fn velocity(&self, f: f64, d: f64) -> Vector3<f64> {
        let k = self.fr.partition_point(|x| *x < f).min(self.fr.len() - 1);
        let (a, b) = (k.saturating_sub(1), (k + 1).min(self.fr.len() - 1));
        let dt = (self.fr[b] - self.fr[a]) * d;
        if dt > 0.0 { (self.original[b] - self.original[a]) / dt } else { Vector3::zeros() }
    }

    /// The frame of the contact: the one `contact` names (a fraction), else for a loop the frame whose
    /// end effector comes closest to `target` (a loop has no end, and is moved whole: the least it
    /// moves, the more of it stays as it was), else the furthest reach ([`Plan::inferred_contact`]).
    pub fn contact_frame(&self, contact: Option<f64>, looping: bool, target: Vector3<f64>) -> usize {
        match contact {
            Some(c) => (0..self.fr.len())
                .min_by(|a, b| (self.fr[*a] - c).abs().total_cmp(&(self.fr[*b] - c).abs()))
                .unwrap_or(0),
            None if looping => (0..self.original.len())
                .min_by(|a, b| (self.original[*a] - target).norm().total_cmp(&(self.original[*b] - target).norm()))
                .unwrap_or(0),
            None => contact_frame(&self.original),
        }
    }

    /// The fraction of the motion at frame `k`.
    pub fn fraction(&self, k: usize) -> f64 {
        self.fr[k]
    }

    /// The end effector, and the joints that turn, root first.
    pub fn chain_names(&self) -> &[String] {
        &self.chain_names
    }

    /// Whether a chain of these joints, from frame `k`'s posture, reaches `target` (metres left over).
    pub fn reach(&self, k: usize, target: Vector3<f64>) -> f64 {
        let mut chain = self.chains[k].clone();
        solve(&mut chain, target, &[], &SolveOptions::default()).error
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
    let ck = plan.contact_frame(opts.contact, m.looping, opts.target);
    let Plan { end, chain_nodes, chain_names, fr, chains, original, tip } = plan;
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

    // A loop is moved whole: a weight rising within each cycle would jump back at its end. Else the
    // correction rises to the contact and falls back after it (or holds), on the motion's cycle.
    let shortest = (SHORTEST_EASE / m.duration.max(1e-9)).min(0.5);
    let weight = Weight::new(fr[ck], fr[rise], shortest, opts.hold, m.looping);
    // How far the secondary tasks may turn the chain from one frame to the next, as a move of a tip
    // at the chain's full length.
    let lever = chains[ck].length().max(0.05);
    let closes = original.len() > 1 && (original[0] - original[original.len() - 1]).norm() < 1e-6;
    let solve_opts = SolveOptions::default();
    let mut frames = Vec::new();
    let mut solved: Vec<Vec<UnitQuaternion<f64>>> = Vec::new();
    let mut correction: Option<Vec<UnitQuaternion<f64>>> = None;
    // A loop is solved round again from where its end left it, until its end meets its start.
    let passes = if m.looping && closes { 3 } else { 1 };
    for pass in 0..passes {
        frames.clear();
        solved.clear();
        for (k, f) in fr.iter().enumerate() {
            let mut chain = chains[k].clone();
            let orig = chain.rotations();
            // Each frame is solved from the one before: the correction it needed, applied to this
            // frame's own posture, so that every frame keeps to the branch the one before took.
            let start: Vec<UnitQuaternion<f64>> = match &correction {
                Some(c) => c.iter().zip(&orig).map(|(c, o)| c * o).collect(),
                None => orig.clone(),
            };
            chain.set_rotations(&start);
            // The secondary tasks may move the tip a little faster than the motion itself moves it.
            let dt = if k == 0 { 0.0 } else { (f - fr[k - 1]) * m.duration };
            let own = if k == 0 { 0.0 } else { (original[k] - original[k - 1]).norm() };
            let reach = TRUST_SPEED * dt.max(1.0 / (4.0 * opts.fps)) + TRUST_SHARE * own;
            let trust = correction.as_ref().map(|_| reach / lever);
            let w = weight.at(*f);
            // Up to the contact the path is moved by the offset (the limb arrives as it moved, a kick
            // at the speed of its swing); held after it, the end effector stays on the target itself.
            let held = opts.hold && !m.looping && *f > fr[ck];
            let aim = if held { original[k] + (opts.target - original[k]) * w } else { original[k] + offset * w };
            let goal = within_reach(&chains[k], aim);
            let mut tasks = vec![Secondary::Posture { reference: orig.clone(), weight: opts.posture_weight }];
            tasks.extend(keep_tasks.iter().cloned());
            let settled = trust.is_none_or(|t| super::solve::deviation(&chain, &orig) <= t);
            let sol = if w == 0.0 && keep_tasks.is_empty() && settled {
                chain.set_rotations(&orig);
                super::solve::Solution { iterations: 0, error: 0.0, reached: true }
            } else {
                let sol = solve(&mut chain, goal, &tasks, &SolveOptions { soft_trust: trust, ..solve_opts.clone() });
                match trust {
                    // A solution the secondary tasks carried far from what the reach alone needs from
                    // the frame before (a KEEP met on another branch of the arm) has jumped: it is
                    // solved again with them within the trust region, so the KEEP gives way, and the
                    // frames after take it up again.
                    Some(t) => {
                        let mut reach_only = chains[k].clone();
                        reach_only.set_rotations(&start);
                        solve(&mut reach_only, goal, &[], &solve_opts);
                        let own = super::solve::deviation(&reach_only, &start);
                        if super::solve::deviation(&chain, &start) > own + (JUMP * t).max(JUMP_LEAST) {
                            chain.set_rotations(&start);
                            solve(&mut chain, goal, &tasks, &SolveOptions { trust, ..solve_opts.clone() })
                        } else {
                            sol
                        }
                    }
                    None => sol,
                }
            };
            let rots = chain.rotations();
            correction = Some(rots.iter().zip(&orig).map(|(r, o)| r * o.inverse()).collect());
            frames.push(FrameResult { fraction: *f, goal, error: sol.error, iterations: sol.iterations });
            solved.push(rots);
        }
        if pass + 1 < passes && seam(&solved) < SEAM {
            break;
        }
    }
    // The end of a loop is the instant it starts again: where the original comes back to where it
    // began, the last frame must be the first. What is left between them is blended out over the end
    // of the cycle and the reach solved again, so the written loop has no seam.
    if m.looping && closes && seam(&solved) >= SEAM {
        close_loop(&mut solved, chains, &frames, fr, m.duration, &solve_opts);
    }
    if m.looping
        && closes
        && let Some(first) = solved.first().cloned()
        && let Some(last) = solved.last_mut()
    {
        *last = first;
    }
    let mut out = scene.clone();
    let keys: Vec<f32> = fr.iter().map(|f| *f as f32).collect();
    for (li, node) in chain_nodes.iter().enumerate() {
        let values: Vec<[f32; 4]> = solved.iter().map(|r| math::rotation(&r[li])).collect();
        write_rotation_keys(&mut out, m, *node, &keys, values);
    }
    Ok(Retargeted {
        scene: out,
        end_effector: joint_name(scene, *end),
        tip: *tip,
        chain: chain_names.clone(),
        frames,
        contact: fr[ck],
    })
}

/// Sets the keys of the OrientationInterpolator of `m` that drives `node`'s rotation, making one if
/// there is none.
fn write_rotation_keys(scene: &mut Scene, m: &Motion, node: NodeId, keys: &[f32], values: Vec<[f32; 4]>) {
    let existing = m.channels.iter().find(|c| {
        c.kind == Builtin::OrientationInterpolator && c.targets.iter().any(|t| t.node == node && t.field == "rotation")
    });
    let set = |n: &mut Node, name: &str, v: FieldValue| match n.fields.iter_mut().find(|f| f.name == name) {
        Some(f) => f.value = v,
        None => n.push_field(Field::new(name, v)),
    };
    let interp = match existing {
        Some(c) => c.interpolator,
        None => {
            let mut taken = crate::scene::attach::def_names(scene);
            let base = format!("{}XOI", joint_name(scene, node));
            let mut n = Node::new("OrientationInterpolator", NodeKind::Builtin(Builtin::OrientationInterpolator));
            n.def = Some((unique_name(&base, &mut taken)).into());
            let id = scene.add_node(n);
            scene.statements.push(Statement::Node(id));
            scene.statements.push(Statement::Route(Box::new(Route {
                from: m.sensor,
                from_field: "fraction_changed".into(),
                to: id,
                to_field: "set_fraction".into(),
            })));
            scene.statements.push(Statement::Route(Box::new(Route {
                from: id,
                from_field: "value_changed".into(),
                to: node,
                to_field: "set_rotation".into(),
            })));
            id
        }
    };
    let mut n = scene.node_mut(interp);
    set(&mut n, "key", FieldValue::MFloat(keys.to_vec()));
    set(&mut n, "keyValue", FieldValue::MRotation(values));
}

/// A frame at which a KEEP constraint does not hold.
#[derive(Debug, Clone, PartialEq)]
pub struct KeepMiss {
    /// Seconds into the motion.
    pub time: f64,
    pub joint: String,
    /// How far past its limit the joint is (metres).
    pub by: f64,
}

/// What a retargeted motion does, measured on a scene that holds it (the result as written and read
/// back), not taken from the solver.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// Seconds into the motion at which the target was to be reached.
    pub contact: f64,
    /// How far the end effector is from the target then (metres).
    pub miss: f64,
    /// Where the end effector is then, in the world.
    pub at: Vector3<f64>,
    /// How fast the end effector moves then (m/s), across the 1/120 s around the contact: a kick
    /// arrives moving.
    pub velocity: Vector3<f64>,
    /// Every frame at which a KEEP does not hold (by more than a millimetre), in time order.
    pub keep: Vec<KeepMiss>,
}

/// Measures motion `motion` (a name or TimeSensor DEF) of `scene` playing alone from 0 (in the posture
/// the scene's other motions leave at `context`, if given): the distance from the end effector (a
/// joint, and a tip from its centre in its frame) to `target` at `contact` seconds, and each KEEP at every frame (`fps`) and key of the motion.
#[allow(clippy::too_many_arguments)]
pub fn measure(
    scene: &Scene,
    motion: &str,
    effector: (&str, Vector3<f64>),
    target: Vector3<f64>,
    contact: f64,
    keep: &[Keep],
    fps: f64,
    context: Option<f64>,
) -> Option<Measured> {
    let motions = crate::scene::motion::motions(scene);
    let m = crate::scene::motion::find_motion(&motions, scene, motion)?;
    let prepared = Prepared::new(scene);
    let opts = EvalOptions { solo: Some(m.sensor), context };
    let end = find_target(scene, None, effector.0)?;
    let tip_at = |t: f64| {
        let ev = prepared.evaluate(t, &opts);
        let pl = ev.placements();
        let p = pl.iter().find(|p| p.node == end)?;
        let center = ev.resolved(end, "center", &p.instances).and_then(|v| v.as_vec3()).unwrap_or([0.0; 3]);
        Some(math::apply(&p.world, math::vec3(center) + effector.1))
    };
    let at = tip_at(contact)?;
    let miss = (at - target).norm();
    let (a, b) = ((contact - 1.0 / 240.0).max(0.0), (contact + 1.0 / 240.0).min(m.duration));
    let velocity = match (tip_at(a), tip_at(b)) {
        (Some(p), Some(q)) if b > a => (q - p) / (b - a),
        _ => Vector3::zeros(),
    };
    let mut misses = Vec::new();
    let kept: Vec<(NodeId, &Keep)> =
        keep.iter().filter_map(|k| Some((find_target(scene, None, &k.joint)?, k))).collect();
    if !kept.is_empty() {
        for f in fractions(scene, m, fps) {
            let t = f * m.duration;
            let ev = prepared.evaluate(t, &opts);
            let pl = ev.placements();
            for (node, k) in &kept {
                let Some(p) = joint_at(&ev, &pl, *node) else { continue };
                let over = if k.below { p.y - k.height } else { k.height - p.y };
                if over > 1e-3 {
                    misses.push(KeepMiss { time: t, joint: k.joint.clone(), by: over });
                }
            }
        }
    }
    Some(Measured { contact, miss, at, velocity, keep: misses })
}

/// How many joints above the end effector a chain needs to reach `target` at frame `contact` of the
/// motion, when the one of `opts` does not: up to four more, as long as the skeleton has them. The
/// joints it would add come with it, root first.
pub fn longer_chain_reaching(
    scene: &Scene,
    m: &Motion,
    opts: &RetargetOptions,
    contact: f64,
) -> Option<(usize, Vec<String>)> {
    let have = opts.chain_joints.max(1);
    let mut last_len = 0;
    for n in have + 1..=have + 4 {
        let plan = Plan::new(scene, m, &RetargetOptions { chain_joints: n, ..opts.clone() }).ok()?;
        let names = plan.chain_names();
        if names.len() == last_len {
            return None;
        }
        last_len = names.len();
        let k = plan.contact_frame(Some(contact), m.looping, opts.target);
        if plan.reach(k, opts.target) <= 1e-3 {
            return Some((n, names[..names.len().saturating_sub(have + 1)].to_vec()));
        }
    }
    None
}

/// How a figure whose chain falls short could be moved for it to reach: the model to EDIT and the
/// move, in its parent's frame (the world's, turned and scaled as the parent places it), over the
/// floor: the horizontal part of what the end effector falls short by at the contact.
#[derive(Debug, Clone, PartialEq)]
pub struct Closer {
    pub model: String,
    /// The move over the floor, in the world (metres).
    pub world: Vector3<f64>,
    /// The same move in the model's parent's frame: what `EDIT model POSITION (…)` adds.
    pub local: Vector3<f64>,
}

/// The move that brings the figure motion `m` moves close enough for its end effector, which at the
/// contact is at `measured.at`, to reach `target`: `None` when the end effector falls short upward
/// or downward only (moving over the floor would not help), or the figure has no name to EDIT.
pub fn move_closer(scene: &Scene, m: &Motion, measured: &Measured, target: Vector3<f64>) -> Option<Closer> {
    let short = target - measured.at;
    let world = Vector3::new(short.x, 0.0, short.z);
    if world.norm() < 1e-3 || world.norm() < 0.5 * short.y.abs() {
        return None;
    }
    let model = crate::scene::motion::owner(scene, m)?;
    let name = scene.node(model).label()?.to_string();
    let ev = crate::scene::eval::evaluate(scene, 0.0, &EvalOptions::default());
    let pl = ev.placements();
    let k = pl.iter().position(|p| p.node == model)?;
    let parent = pl[k].parent.map(|p| pl[p].world).unwrap_or_else(nalgebra::Matrix4::identity);
    let linear: nalgebra::Matrix3<f64> = parent.fixed_view::<3, 3>(0, 0).into_owned();
    let local = linear.try_inverse()? * world;
    Some(Closer { model: name, world, local })
}

/// Where KEEP does not hold: a line for each run of frames in which a joint is past its limit, from
/// when to when and by how much at the most (the first `most` runs, then how many more).
pub fn shortfalls(m: &Measured, most: usize) -> Vec<String> {
    // Runs of one joint's frames in a row (frames a tenth of a second apart or closer).
    let mut misses: Vec<&KeepMiss> = m.keep.iter().collect();
    misses.sort_by(|a, b| a.joint.cmp(&b.joint).then(a.time.total_cmp(&b.time)));
    let mut runs: Vec<(&KeepMiss, &KeepMiss, &KeepMiss, usize)> = Vec::new();
    for k in misses {
        match runs.last_mut() {
            Some((_, last, worst, n)) if last.joint == k.joint && k.time - last.time <= 0.1 => {
                *last = k;
                *n += 1;
                if k.by > worst.by {
                    *worst = k;
                }
            }
            _ => runs.push((k, k, k, 1)),
        }
    }
    let mm = |k: &KeepMiss| format!("{:.0} mm", k.by * 1000.0);
    let mut out: Vec<String> = runs
        .iter()
        .take(most)
        .map(|(first, last, worst, n)| match n {
            1 => format!("at {:.3} s {} is {} past its limit", first.time, first.joint, mm(first)),
            _ => format!(
                "from {:.3} s to {:.3} s {} is past its limit ({n} frames), by {} at the most (at {:.3} s)",
                first.time,
                last.time,
                first.joint,
                mm(worst),
                worst.time
            ),
        })
        .collect();
    if runs.len() > most {
        out.push(format!("and {} more stretches past a KEEP limit", runs.len() - most));
    }
    out
}

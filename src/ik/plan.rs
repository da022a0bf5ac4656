//! What a retarget knows before it knows its target: the model posed at each frame it keys, the limb
//! that reaches and the chain of joints that turns it, and how long a chain has to be to reach. All
//! of it depends on the scene, the motion and the options, not on the target, so a target nudged in
//! the Retarget view is solved on plans already made ([`Plans`]).

use std::collections::HashSet;
use std::rc::Rc;

use nalgebra::Vector3;

use super::chain::Chain;
use super::solve::{SolveOptions, solve};
use crate::scene::attach::find_target;
use crate::scene::eval::{EvalOptions, Evaluation, Placement, Prepared};
use crate::scene::hanim::{self, HAnim};
use crate::scene::math;
use crate::scene::motion::Motion;
use crate::scene::{NodeId, Scene};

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

pub(super) fn joint_name(scene: &Scene, id: NodeId) -> String {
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
pub(super) fn fractions(scene: &Scene, m: &Motion, fps: f64) -> Vec<f64> {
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
pub(super) fn joint_at(ev: &Evaluation, pl: &[Placement], joint: NodeId) -> Option<Vector3<f64>> {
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
                crate::scene::bounds::lowest(ev, pl, Some(k))
            })
            .reduce(f64::min)
    };
    let lows: Vec<(NodeId, f64)> = ends.iter().filter_map(|&j| Some((j, low(j)?))).collect();
    let floor = lows.iter().map(|l| l.1).fold(f64::INFINITY, f64::min);
    lows.into_iter().filter(|(_, l)| *l <= floor + 0.03).map(|(j, _)| j).collect()
}

/// The model a motion moves, posed at each frame a retarget keys (one evaluation of the model per
/// frame), with what the posed frames say of its skeleton. Made once for a scene, a motion, a key rate
/// and a context, it serves every plan made on them: a retarget tries chains of several lengths, and a
/// plan's chain is only a choice among joints already placed.
pub struct Posed<'s> {
    scene: &'s Scene,
    motion: &'s Motion,
    fps: f64,
    context: Option<f64>,
    fr: Vec<f64>,
    frames: Vec<(Evaluation<'s>, Vec<Placement>)>,
    parents: std::collections::HashMap<NodeId, NodeId>,
    ends: Vec<NodeId>,
    /// The figure's feet (see [`feet`]), found when a chain first asks.
    feet: std::cell::OnceCell<HashSet<NodeId>>,
}

impl<'s> Posed<'s> {
    pub fn new(scene: &'s Scene, m: &'s Motion, fps: f64, context: Option<f64>) -> Posed<'s> {
        let fr = fractions(scene, m, fps);
        let frames = posed(scene, m, &fr, context);
        Posed {
            scene,
            motion: m,
            fps,
            context,
            fr,
            frames,
            parents: joint_parents(scene),
            ends: limb_ends(scene, m),
            feet: std::cell::OnceCell::new(),
        }
    }

    /// Whether this posing is the one `opts` asks for.
    fn serves(&self, opts: &RetargetOptions) -> bool {
        self.fps == opts.fps && self.context == opts.context
    }
}

/// What a retarget needs before it knows its target: the limb, and each frame's chain in the motion's
/// own posture. Made once, it serves both the contact (which decides where a target is measured) and
/// the retarget.
pub struct Plan {
    pub(super) end: NodeId,
    pub(super) chain_nodes: Vec<NodeId>,
    pub(super) chain_names: Vec<String>,
    pub(super) fr: Vec<f64>,
    pub(super) chains: Vec<Chain>,
    /// The end effector's path in the original motion.
    pub(super) original: Vec<Vector3<f64>>,
    /// Where the end effector is, from the end joint's centre, in its frame.
    pub(super) tip: Vector3<f64>,
}

impl Plan {
    /// The limb `opts.end_effector` names (or the one inferred) with `opts.chain_joints` joints above it.
    pub fn new(scene: &Scene, m: &Motion, opts: &RetargetOptions) -> Result<Plan, RetargetError> {
        Plan::on(&Posed::new(scene, m, opts.fps, opts.context), opts)
    }

    /// [`Plan::new`] on the frames already posed for the same scene, motion, key rate and context.
    pub fn on(posed: &Posed, opts: &RetargetOptions) -> Result<Plan, RetargetError> {
        debug_assert!(posed.serves(opts), "a plan is made on frames posed as its options say");
        let Posed { scene, frames, parents, ends, .. } = posed;
        let end = match opts.end_effector.as_deref() {
            Some(name) => named_joint(scene, name)?,
            None => furthest_reaching(ends, frames)
                .ok_or_else(|| RetargetError::NoEffector { motion: posed.motion.name.clone() })?,
        };
        let mut root = end;
        let mut chain_nodes = vec![end];
        // The figure's feet, found where a joint the chain would grow into carries another limb (the
        // limb that reaches is not a support while it does); none where the chain may grow over them.
        let mut support: Option<HashSet<NodeId>> = None;
        let branches = |p: NodeId| parents.values().filter(|q| **q == p).count() > 1;
        for _ in 0..opts.chain_joints.max(1) {
            match parents.get(&root) {
                Some(&p)
                    if !branches(p) || {
                        let feet = support.get_or_insert_with(|| {
                            if opts.over_feet {
                                return HashSet::new();
                            }
                            let mut f = posed.feet.get_or_init(|| feet(ends, frames)).clone();
                            f.remove(&end);
                            f
                        });
                        !carries_support(parents, feet, p, root)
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
        let mut chains = Vec::with_capacity(frames.len());
        let mut original = Vec::with_capacity(frames.len());
        for (ev, pl) in frames {
            let chain = Chain::between(ev, pl, root, end, tip)?;
            original.push(chain.forward().1);
            chains.push(chain);
        }
        Ok(Plan { end, chain_nodes, chain_names, fr: posed.fr.clone(), chains, original, tip })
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

/// How many joints above the end effector a chain needs to reach `target` at frame `contact` of the
/// motion, when the one of `opts` does not: up to four more, as long as the skeleton has them. The
/// joints it would add come with it, root first.
pub fn longer_chain_reaching(planner: &Planner, opts: &RetargetOptions, contact: f64) -> Option<(usize, Vec<String>)> {
    let m = planner.motion;
    let have = opts.chain_joints.max(1);
    let mut last_len = 0;
    for n in have + 1..=have + 4 {
        let plan = planner.plan(&RetargetOptions { chain_joints: n, ..opts.clone() }).ok()?;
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

/// What distinguishes one plan of a scene's motion from another: the limb and how much of it turns.
#[derive(Debug, Clone, PartialEq)]
struct PlanKey {
    end_effector: Option<String>,
    chain_joints: usize,
    over_feet: bool,
}

impl PlanKey {
    fn of(opts: &RetargetOptions) -> PlanKey {
        PlanKey { end_effector: opts.end_effector.clone(), chain_joints: opts.chain_joints, over_feet: opts.over_feet }
    }
}

/// The plans of one scene's motion, kept for the next statement on it.
struct Kept {
    scene: Scene,
    sensor: NodeId,
    fps: f64,
    context: Option<f64>,
    plans: Vec<(PlanKey, Rc<Plan>)>,
}

/// Plans kept from one retarget to the next: the next nudge of a RETARGET in the view is the same
/// scene, motion and chains with another target, and its plans are these (the scene is compared
/// whole, a pass over its nodes, where posing it evaluates the model at every frame). Only the last
/// scene and motion planned are kept.
#[derive(Default)]
pub struct Plans {
    kept: std::cell::RefCell<Option<Kept>>,
}

impl std::fmt::Debug for Plans {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.kept.borrow().as_ref().map_or(0, |k| k.plans.len());
        f.debug_struct("Plans").field("kept", &n).finish()
    }
}

impl Plans {
    /// What plans motion `m` of `scene` at `fps` keys a second, in the posture of `context`.
    pub fn planner<'a>(&'a self, scene: &'a Scene, m: &'a Motion, fps: f64, context: Option<f64>) -> Planner<'a> {
        let mut kept = self.kept.borrow_mut();
        let same = kept
            .as_ref()
            .is_some_and(|k| k.sensor == m.sensor && k.fps == fps && k.context == context && k.scene == *scene);
        if !same {
            *kept = Some(Kept { scene: scene.clone(), sensor: m.sensor, fps, context, plans: Vec::new() });
        }
        Planner { plans: self, scene, motion: m, fps, context, posed: std::cell::OnceCell::new() }
    }
}

/// The plans of one scene's motion for one statement: those kept, else made on the frames posed once
/// here, when a plan first needs them.
pub struct Planner<'a> {
    plans: &'a Plans,
    scene: &'a Scene,
    motion: &'a Motion,
    fps: f64,
    context: Option<f64>,
    posed: std::cell::OnceCell<Posed<'a>>,
}

impl Planner<'_> {
    /// The plan for `opts` (whose key rate and context are the planner's).
    pub fn plan(&self, opts: &RetargetOptions) -> Result<Rc<Plan>, RetargetError> {
        debug_assert!(opts.fps == self.fps && opts.context == self.context);
        let key = PlanKey::of(opts);
        let found = self
            .plans
            .kept
            .borrow()
            .as_ref()
            .and_then(|k| k.plans.iter().find(|(k, _)| *k == key).map(|(_, p)| p.clone()));
        if let Some(p) = found {
            return Ok(p);
        }
        let posed = self.posed.get_or_init(|| Posed::new(self.scene, self.motion, self.fps, self.context));
        let plan = Rc::new(Plan::on(posed, opts)?);
        if let Some(k) = self.plans.kept.borrow_mut().as_mut() {
            k.plans.push((key, plan.clone()));
        }
        Ok(plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nudge_is_planned_on_the_plans_of_the_one_before() {
        let (_, scene) = crate::sample::scenes::dog_kicking();
        let m = crate::scene::motion::motions(&scene).remove(0);
        let plans = Plans::default();
        let opts = RetargetOptions { target: Vector3::new(0.05, 0.35, 0.45), ..Default::default() };
        let first = plans.planner(&scene, &m, opts.fps, None).plan(&opts).unwrap();
        // Another target, the same scene (a copy): the plan kept.
        let nudged = RetargetOptions { target: Vector3::new(0.06, 0.35, 0.45), ..opts.clone() };
        let copy = scene.clone();
        let again = plans.planner(&copy, &m, opts.fps, None).plan(&nudged).unwrap();
        assert!(Rc::ptr_eq(&first, &again));
        // A longer chain is another plan; the kept one is what a plan made afresh is.
        let longer = RetargetOptions { chain_joints: 3, ..opts.clone() };
        let planner = plans.planner(&scene, &m, opts.fps, None);
        assert!(!Rc::ptr_eq(&first, &planner.plan(&longer).unwrap()));
        let fresh = Plan::new(&scene, &m, &opts).unwrap();
        assert_eq!(
            (fresh.chain_names(), &fresh.fr, &fresh.original),
            (first.chain_names(), &first.fr, &first.original)
        );
        // Another scene is planned again.
        let mut moved = scene.clone();
        let dog = moved.find_def("dog").expect("the dog");
        crate::scene::edit::set_field(&mut moved, dog, "translation", crate::scene::FieldValue::Vec3f([1.0, 0.0, 0.0]));
        let elsewhere = plans.planner(&moved, &m, opts.fps, None).plan(&opts).unwrap();
        assert!(!Rc::ptr_eq(&first, &elsewhere));
        assert!((elsewhere.original[0] - first.original[0] - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-6);
    }
}

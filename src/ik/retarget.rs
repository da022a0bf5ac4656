//! Retargeting a motion (the paper's Fig. 3): each frame's end effector is moved toward a new target by a
//! weight rising smoothly from 0 as the limb sets off to 1 at the contact frame, and solved by eq. (1) from that
//! frame's own posture, warm-started from the previous frame's correction. The solved rotations are
//! written back as interpolator keys, with keys added where the original had too few.

use nalgebra::{UnitQuaternion, Vector3};

use super::chain::Chain;
pub use super::plan::{
    Keep, Plan, Planner, Plans, Posed, RetargetError, RetargetOptions, contact_frame, infer_end_effector,
    longer_chain_reaching, swing_frame,
};
use super::plan::{fractions, joint_at, joint_name};
use super::solve::{Secondary, SolveOptions, solve};
use super::weight::Weight;
use crate::scene::attach::{find_target, unique_name};
use crate::scene::eval::{EvalOptions, Prepared};
use crate::scene::math;
use crate::scene::motion::Motion;
use crate::scene::{Builtin, Field, FieldValue, Node, NodeId, NodeKind, Route, Scene, Statement};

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
    /// How it plays from key to key: the most any link turns between two keys (the last and the
    /// first included, where the file's clock starts it again), and how far from the motion's own
    /// pose the last key is where the correction should have eased out (radians).
    pub roughest: f64,
    pub left_over: f64,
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

/// A correction eased out leaves no link further than this from the motion's own pose (radians).
const EASED_OUT: f64 = 0.5 * std::f64::consts::PI / 180.0;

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

/// The contact [`retarget`] infers for these options.
pub fn inferred_contact(scene: &Scene, m: &Motion, opts: &RetargetOptions) -> Result<f64, RetargetError> {
    Ok(Plan::new(scene, m, opts)?.inferred_contact())
}

/// Retargets motion `m` of `scene` so that its end effector reaches `opts.target` at the contact frame.
pub fn retarget(scene: &Scene, m: &Motion, opts: &RetargetOptions) -> Result<Retargeted, RetargetError> {
    retarget_planned(scene, m, &Plan::new(scene, m, opts)?, opts)
}

/// [`retarget`] on a plan made for the same scene, motion and options (the target aside).
///
/// A tip (a paw's, a hand's) is reached first with the end joint turning as it did: the joints
/// above carry the piece there on their longer levers. Let turn too, the end joint would swing its
/// short one round the tip, turning the paw over twice as fast as the motion does (a kick sent 15 cm
/// higher turned it 10.8° a step against the source's 4.6°). Only where that cannot reach at the
/// contact is the end joint turned as well.
pub fn retarget_planned(
    scene: &Scene,
    m: &Motion,
    plan: &Plan,
    opts: &RetargetOptions,
) -> Result<Retargeted, RetargetError> {
    if plan.tip != Vector3::zeros() && plan.chains.first().is_some_and(|c| c.links.len() > 2) {
        let held = Plan {
            end: plan.end,
            chain_nodes: plan.chain_nodes.clone(),
            chain_names: plan.chain_names.clone(),
            fr: plan.fr.clone(),
            chains: plan
                .chains
                .iter()
                .map(|c| {
                    let mut c = c.clone();
                    if let Some(end) = c.links.last_mut() {
                        end.axes = [false; 3];
                    }
                    c
                })
                .collect(),
            original: plan.original.clone(),
            tip: plan.tip,
        };
        let accept = SolveOptions::default().accept;
        // Whether it can reach at all is seen at the contact alone, before the motion is solved.
        let ck = plan.contact_frame(opts.contact, m.looping, opts.target);
        let mut at_contact = held.chains[ck].clone();
        let goal = within_reach(&at_contact, opts.target);
        if solve(&mut at_contact, goal, &[], &SolveOptions::default()).error > accept {
            return solve_planned(scene, m, plan, opts);
        }
        let r = solve_planned(scene, m, &held, opts)?;
        let reaches =
            r.frames.iter().find(|f| (f.fraction - r.contact).abs() < 1e-12).is_some_and(|f| f.error <= accept);
        // Taken where it also plays as smoothly as the motion itself, give or take what a browser's
        // steps allow (5° a 1/120 s step), and eases all the way out.
        let own = plan
            .chains
            .windows(2)
            .map(|w| w[0].rotations().iter().zip(w[1].rotations()).map(|(p, q)| p.angle_to(&q)).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        let allowed = own + (5.0f64).to_radians() * 120.0 / opts.fps.max(1.0);
        if reaches && r.roughest <= allowed && r.left_over <= EASED_OUT {
            return Ok(r);
        }
    }
    solve_planned(scene, m, plan, opts)
}

fn solve_planned(scene: &Scene, m: &Motion, plan: &Plan, opts: &RetargetOptions) -> Result<Retargeted, RetargetError> {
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
    let turn = |a: &[UnitQuaternion<f64>], b: &[UnitQuaternion<f64>]| {
        a.iter().zip(b).map(|(p, q)| p.angle_to(q)).fold(0.0, f64::max)
    };
    let roughest = solved
        .windows(2)
        .map(|w| turn(&w[0], &w[1]))
        .chain(solved.first().zip(solved.last()).map(|(a, b)| turn(a, b)))
        .fold(0.0, f64::max);
    let left_over = match (solved.last(), chains.last()) {
        (Some(last), Some(c)) if weight.at(1.0) == 0.0 => turn(last, &c.rotations()),
        _ => 0.0,
    };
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
        roughest,
        left_over,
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

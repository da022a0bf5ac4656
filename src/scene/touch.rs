//! When a limb of a figure meets an object: the moment a kick reaches the ball, which is when the
//! ball's own motion must start. Read off the scene as it plays (the limbs' geometry against the
//! object's box), so that it holds for a scene read from a file as for one just made.

use std::collections::HashSet;

use super::bounds::{bounds, world_points};
use super::eval::{EvalOptions, Evaluation, Placement, Prepared};
use super::hanim;
use super::math::Vec3;
use super::{NodeId, Scene};

/// A limb's geometry this close to an object's box touches it (metres).
pub const TOUCH: f64 = 0.01;

/// How often the scene is looked at where a touch begins (per second): as a browser plays it; and,
/// to find where that is, how often it is looked at first.
const RATE: f64 = 120.0;
const COARSE: f64 = 30.0;

/// A limb end meeting an object.
#[derive(Debug, Clone, PartialEq)]
pub struct Touch {
    /// Seconds on the scene's clock.
    pub time: f64,
    /// The joint whose segment touches (its H-Anim name).
    pub joint: String,
    /// That joint, and the one above it (which gives its bone's direction).
    pub node: NodeId,
    pub parent: Option<NodeId>,
}

/// Where the far end of limb end `end`'s segment is in the world: its vertex furthest along the bone
/// from its parent joint (or, without one, downward), the point a hand or a paw meets things with. None
/// for a joint with no geometry beyond its centre.
pub fn tip(ev: &Evaluation, pl: &[Placement], end: NodeId, parent: Option<NodeId>) -> Option<Vec3> {
    let k = pl.iter().position(|p| p.node == end)?;
    let at = ev.position(&pl[k]);
    let from = parent.and_then(|p| pl.iter().find(|q| q.node == p)).map(|q| ev.position(q)).unwrap_or(at - Vec3::y());
    let bone = (at - from).try_normalize(1e-9)?;
    let far =
        world_points(ev, pl, Some(k)).into_iter().max_by(|a, b| (a - at).dot(&bone).total_cmp(&(b - at).dot(&bone)))?;
    ((far - at).dot(&bone) > 1e-6).then_some(far)
}

/// The joints no joint hangs from, of every skeleton in the scene (the hands, feet, paws, tail tips),
/// each with its name and the joint above it.
fn limb_ends(scene: &Scene) -> Vec<(NodeId, String, Option<NodeId>)> {
    let mut seen = HashSet::new();
    let mut ends = Vec::new();
    for h in hanim::humanoids(scene).into_iter().chain(scene.roots()) {
        let joints = hanim::joints_under(scene, h);
        let parents: HashSet<usize> = joints.iter().filter_map(|j| j.parent).collect();
        for (k, j) in joints.iter().enumerate() {
            if !parents.contains(&k) && seen.insert(j.node) {
                ends.push((j.node, j.name.clone(), j.parent.map(|p| joints[p].node)));
            }
        }
    }
    ends
}

fn to_box(p: &Vec3, lo: &Vec3, hi: &Vec3) -> f64 {
    (p - p.sup(lo).inf(hi)).norm()
}

/// The moment, within `within` seconds of `around`, that the tip of a limb of a figure (see [`tip`];
/// none inside `object`) comes to within [`TOUCH`] of `object`'s box: the start of a touch, the one nearest `around` when
/// there are several. A limb already touching when the search begins does not count: it did not
/// arrive.
pub fn first_touch(scene: &Scene, object: NodeId, around: f64, within: f64) -> Option<Touch> {
    let inside: HashSet<NodeId> = super::edit::subtree(scene, object).into_iter().collect();
    let ends: Vec<_> = limb_ends(scene).into_iter().filter(|(j, _, _)| !inside.contains(j)).collect();
    if ends.is_empty() {
        return None;
    }
    let prepared = Prepared::new(scene);
    // Each instant's nearest limb tip, if one touches; `None` when the object is not placed then.
    let nearest_at = |t: f64| -> Option<Option<usize>> {
        let ev = prepared.evaluate(t, &EvalOptions::default());
        let pl = ev.placements();
        let o = pl.iter().position(|p| p.node == object)?;
        let b = bounds(&ev, &pl, Some(o))?;
        Some(
            ends.iter()
                .enumerate()
                .filter_map(|(i, (j, _, parent))| Some((i, to_box(&tip(&ev, &pl, *j, *parent)?, &b.min, &b.max))))
                .filter(|(_, d)| *d <= TOUCH)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i),
        )
    };
    // Looked at coarsely first, then, where a touch begins, frame by frame at the display's rate.
    let steps = (within * COARSE).ceil() as i64;
    let mut coarse: Vec<(f64, Option<usize>)> = Vec::new();
    for k in -steps..=steps {
        let t = around + k as f64 / COARSE;
        if t >= 0.0 {
            coarse.push((t, nearest_at(t)?));
        }
    }
    let starts: Vec<(f64, usize)> = coarse
        .windows(2)
        .filter(|w| w[0].1.is_none())
        .filter_map(|w| {
            let (t0, (t1, n1)) = (w[0].0, (w[1].0, w[1].1?));
            // The first frame between the two looks that touches.
            let fine = ((t1 - t0) * RATE).round().max(1.0) as usize;
            (1..fine)
                .map(|i| t0 + i as f64 / RATE)
                .find_map(|t| nearest_at(t).flatten().map(|n| (t, n)))
                .or(Some((t1, n1)))
        })
        .collect();
    let (time, i) = starts.into_iter().min_by(|a, b| (a.0 - around).abs().total_cmp(&(b.0 - around).abs()))?;
    Some(Touch { time, joint: ends[i].1.clone(), node: ends[i].0, parent: ends[i].2 })
}

/// How a touch strikes: how fast the limb's tip moves toward the object's centre as it meets it, and
/// how fast the object goes off just after (m/s, each over the display's 1/120 s steps, as played).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strike {
    pub toward: f64,
    pub launch: f64,
}

/// The [`Strike`] of `touch` on `object`; None where the scene does not place them then.
pub fn strike(scene: &Scene, object: NodeId, touch: &Touch) -> Option<Strike> {
    let prepared = Prepared::new(scene);
    let step = 1.0 / RATE;
    let look = |t: f64| -> Option<(Vec3, Vec3)> {
        let ev = prepared.evaluate(t, &EvalOptions::default());
        let pl = ev.placements();
        let o = pl.iter().find(|p| p.node == object)?;
        Some((tip(&ev, &pl, touch.node, touch.parent)?, ev.position(o)))
    };
    let t = touch.time;
    let ((before, _), (now, centre), (after, gone), (_, further)) =
        (look(t - step)?, look(t)?, look(t + step)?, look(t + 2.0 * step)?);
    let toward = (centre - now).try_normalize(1e-9)?;
    Some(Strike { toward: ((after - before) / (2.0 * step)).dot(&toward), launch: (further - gone).norm() / step })
}

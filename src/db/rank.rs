//! What a ranked query returns, and in which order containers take carried-up metadata: the parts of
//! a store that are the same whatever holds the rows (SQLite, PostgreSQL). Each store gives the
//! metadata index and a way to ask what contains an object.

use std::collections::{BinaryHeap, HashMap};

use super::index::{KindIndex, MetaIndex};
use super::query::Filter;
use super::{Kind, ObjectId, Result};

/// A score in the ranking heap: higher first, then the older object (lower id), so the order is stable.
#[derive(PartialEq)]
struct Ranked(f64, std::cmp::Reverse<ObjectId>);

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
    }
}

/// The best `limit` objects of `kind` for `filter`, each with its score and, for a model or motion,
/// the matching scene it was found in. The paper's order: the scenes are searched first (they carry
/// their contents' metadata); objects inside matching scenes come first, then those found on their
/// own.
pub fn pick(
    ix: &MetaIndex,
    kind: Kind,
    filter: &Filter,
    weights: &HashMap<String, f64>,
    limit: usize,
    mut parents_of: impl FnMut(ObjectId) -> Result<Vec<ObjectId>>,
) -> Result<Vec<(ObjectId, f64, Option<ObjectId>)>> {
    let empty = KindIndex::default();
    let objects = ix.kinds.get(&kind).unwrap_or(&empty);
    let (scores, _) = objects.eval(filter, weights);
    // Best first without sorting everything: only the top of the heap is ever looked at.
    let mut ranked: BinaryHeap<Ranked> = scores
        .iter()
        .enumerate()
        .filter(|(_, s)| **s > 0.0)
        .map(|(k, s)| Ranked(*s as f64, std::cmp::Reverse(objects.ids[k])))
        .collect();
    if kind == Kind::Scene {
        let mut picked = Vec::new();
        while picked.len() < limit {
            let Some(Ranked(s, std::cmp::Reverse(id))) = ranked.pop() else { break };
            picked.push((id, s, None));
        }
        return Ok(picked);
    }
    let scenes = ix.kinds.get(&Kind::Scene).unwrap_or(&empty);
    let (scene_scores, _) = scenes.eval(filter, weights);
    let scene_score = |p: ObjectId| scenes.position(p).map(|k| scene_scores[k as usize]).filter(|s| *s > 0.0);
    let mut inside = Vec::new();
    let mut alone = Vec::new();
    while inside.len() < limit {
        let Some(Ranked(s, std::cmp::Reverse(id))) = ranked.pop() else { break };
        let mut best: Option<(ObjectId, f32)> = None;
        for p in parents_of(id)? {
            if let Some(ps) = scene_score(p)
                && best.is_none_or(|(_, bs)| ps > bs)
            {
                best = Some((p, ps));
            }
        }
        match best {
            Some((scene, _)) => inside.push((id, s, Some(scene))),
            None if alone.len() < limit => alone.push((id, s, None)),
            None => {}
        }
    }
    inside.extend(alone);
    inside.truncate(limit);
    Ok(inside)
}

/// Every object that contains `id`, directly or not, each after all of its own children among them:
/// the order in which containers take a changed value anew from what they hold.
pub fn containers_bottom_up(
    id: ObjectId,
    mut parents_of: impl FnMut(ObjectId) -> Result<Vec<ObjectId>>,
) -> Result<Vec<ObjectId>> {
    // The longest way up from `id` to each container orders them: a container comes after every
    // container below it.
    let mut depth: HashMap<ObjectId, usize> = HashMap::new();
    let mut frontier = vec![(id, 0usize)];
    while let Some((at, d)) = frontier.pop() {
        for p in parents_of(at)? {
            // Containment has no cycles (an object cannot hold itself); the bound keeps a damaged
            // library from looping.
            if p != id && depth.get(&p).is_none_or(|old| *old < d + 1) && d < 64 {
                depth.insert(p, d + 1);
                frontier.push((p, d + 1));
            }
        }
    }
    let mut out: Vec<(usize, ObjectId)> = depth.into_iter().map(|(p, d)| (d, p)).collect();
    out.sort();
    Ok(out.into_iter().map(|(_, p)| p).collect())
}

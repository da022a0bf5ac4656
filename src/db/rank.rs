//! The rules every store keeps alike, whatever holds the rows (SQLite, PostgreSQL): what a ranked
//! query returns and in which order, in which order containers take carried-up metadata, which
//! weights and attributes a user may set. Each store gives the rows: its metadata index, what
//! contains an object, who objects are.

use std::collections::{BinaryHeap, HashMap};

use super::index::{KindIndex, MetaIndex};
use super::meta::MetaEntry;
use super::query::{self, Filter, Query};
use super::{DbError, Hit, Kind, ObjectId, ObjectInfo, Result, Store};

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
fn pick(ix: &MetaIndex, kind: Kind, filter: &Filter, limit: usize) -> Vec<(ObjectId, f64, Option<ObjectId>)> {
    let empty = KindIndex::default();
    let objects = ix.kinds.get(&kind).unwrap_or(&empty);
    let (scores, _) = objects.eval(filter, &ix.weights);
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
        return picked;
    }
    let scenes = ix.kinds.get(&Kind::Scene).unwrap_or(&empty);
    let (scene_scores, _) = scenes.eval(filter, &ix.weights);
    let scene_score = |p: ObjectId| scenes.position(p).map(|k| scene_scores[k as usize]).filter(|s| *s > 0.0);
    let mut inside = Vec::new();
    let mut alone = Vec::new();
    while inside.len() < limit {
        let Some(Ranked(s, std::cmp::Reverse(id))) = ranked.pop() else { break };
        let mut best: Option<(ObjectId, f32)> = None;
        for &p in ix.scenes_holding.get(&id).map(Vec::as_slice).unwrap_or_default() {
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
    inside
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

/// A query's answer on `store`: with no condition, the newest objects of the kind; else the best
/// picks of the index `ix`, with who they are (`infos`, read in one go). What both stores answer
/// alike, whatever holds the rows.
pub fn answer(
    store: &dyn Store,
    q: &Query,
    ix: &MetaIndex,
    infos: impl FnOnce(&[ObjectId]) -> Result<HashMap<ObjectId, ObjectInfo>>,
) -> Result<Vec<Hit>> {
    query::check_attributes(q, &ix.attributes)?;
    let limit = q.limit.unwrap_or(usize::MAX);
    let Some(filter) = &q.filter else {
        let mut hits: Vec<Hit> =
            store.list(Some(q.kind))?.into_iter().map(|o| Hit { object: o, score: 1.0, scene: None }).collect();
        hits.truncate(limit);
        return Ok(hits);
    };
    let picked = pick(ix, q.kind, filter, limit);
    let mut ids: Vec<ObjectId> = picked.iter().map(|p| p.0).collect();
    ids.extend(picked.iter().filter_map(|p| p.2));
    let infos = infos(&ids)?;
    Ok(picked
        .into_iter()
        .filter_map(|(id, score, scene)| {
            Some(Hit {
                object: infos.get(&id)?.clone(),
                score,
                scene: scene.and_then(|s| infos.get(&s)).map(|i| i.name.clone()),
            })
        })
        .collect())
}

/// The attributes a query may name: the standard ones, then every key `stored`, in byte order.
pub fn attributes(stored: Vec<String>) -> Vec<String> {
    let mut out: Vec<String> = super::meta::ATTRIBUTES.iter().map(|(a, _)| a.to_string()).collect();
    let mut stored = stored;
    stored.sort_unstable();
    for k in stored {
        if !out.contains(&k) {
            out.push(k);
        }
    }
    out
}

/// Whether `weight` may be given to `attribute`, one of the `known` ones.
pub fn check_weight(known: Vec<String>, attribute: &str, weight: f64) -> Result<()> {
    if !(weight.is_finite() && weight >= 0.0) {
        return Err(DbError::Invalid(format!("a weight is a number from 0 up, not {weight}")));
    }
    if !known.iter().any(|k| k == attribute) {
        return Err(query::QueryError::UnknownAttribute {
            name: attribute.into(),
            suggestion: crate::vrml::error::suggest(attribute, known.iter().map(String::as_str)),
            known,
        }
        .into());
    }
    Ok(())
}

/// The attribute `key` (lowercased) and the value a user sets it to (`None`: removed), or why it is
/// not one a user sets.
pub fn attribute_change(key: &str, value: Option<&str>) -> Result<(String, Option<MetaEntry>)> {
    let entry = match value {
        Some(v) => Some(
            MetaEntry::parse_pair(&format!("{key}={v}"))
                .ok_or_else(|| DbError::Invalid(format!("{key:?} is not an attribute name (letters, digits, _)")))?,
        ),
        None => None,
    };
    let key = key.trim().to_lowercase();
    if key == "name" {
        return Err(DbError::Invalid(
            "the name is not an attribute to set: store the object under another name".into(),
        ));
    }
    Ok((key, entry))
}

/// Why a derived attribute is not set by hand.
pub fn derived(key: &str, name: &str) -> DbError {
    DbError::Invalid(format!("{key} of {name} is derived from its scene graph; it changes when the graph does"))
}

/// Whether the user-given values `stored` (key and text, the name aside) are exactly those of `meta`:
/// an object stored again with the same graph and these is the same object.
pub fn same_own(mut stored: Vec<(String, String)>, meta: &[MetaEntry]) -> bool {
    let mut given: Vec<(String, String)> = meta
        .iter()
        .filter(|m| m.origin == super::meta::Origin::Own && m.key != "name")
        .map(|m| (m.key.clone(), m.text.clone()))
        .collect();
    stored.sort();
    given.sort();
    stored == given
}

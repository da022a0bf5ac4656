//! The rules every store keeps alike, whatever holds the rows (SQLite, PostgreSQL): what a ranked
//! query returns and in which order, in which order containers take carried-up metadata, which
//! weights and attributes a user may set. Each store gives the rows: its metadata index, what
//! contains an object, who objects are.

use std::collections::{BinaryHeap, HashMap};

use super::meta::MetaEntry;
use super::query::{self, Cond, Filter, Query};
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

/// Each object that meets a condition, and how well (only those above 0): the best of its rows.
/// Keyed by a fast hash: a condition every object of a 100,000-object library meets fills one with
/// all of them, and SipHash's resistance to chosen keys buys nothing for object ids.
pub type Degrees = foldhash::HashMap<ObjectId, f32>;

/// What a ranked query reads of a store's rows, however the store finds them (SQLite by its indexes
/// of values and numbers, PostgreSQL from the rows it holds in memory).
pub trait Rows {
    /// For each of `kinds`, each newest object of it that meets `cond`, and how well: the best of its
    /// rows. (The kinds are asked at once: what a condition matches is found once for them all.)
    fn meeting(&self, kinds: &[Kind], cond: &Cond) -> Result<Vec<Degrees>>;
    /// The newest scenes holding each of `ids` directly, lowest id first (an id no scene holds may be
    /// left out).
    fn scenes_holding(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, Vec<ObjectId>>>;
    /// How much each attribute counts in a score.
    fn weights(&self) -> Result<HashMap<String, f64>>;
    /// The attributes a query may name.
    fn attributes(&self) -> Result<Vec<String>>;
}

/// Marks `id` as meeting a condition by `d`, where that is better than what it had.
pub fn mark(out: &mut Degrees, id: ObjectId, d: f64) {
    let d = d as f32;
    if d > 0.0 {
        let e = out.entry(id).or_insert(0.0);
        if d > *e {
            *e = d;
        }
    }
}

/// For each of `kinds`, each object's score for `f` (only those that meet it), and the filter's
/// weight: a weighted share of its conditions, each met by its degree; an AND is met only where every
/// part is.
pub fn eval(rows: &dyn Rows, kinds: &[Kind], f: &Filter, w: &HashMap<String, f64>) -> Result<(Vec<Degrees>, f64)> {
    match f {
        Filter::Cond(c) => Ok((rows.meeting(kinds, c)?, w.get(&c.attr).copied().unwrap_or(1.0))),
        Filter::And(parts) | Filter::Or(parts) => {
            let and = matches!(f, Filter::And(_));
            // Summed part by part in the parts' order, as every store must sum them alike.
            let mut acc: Vec<foldhash::HashMap<ObjectId, (f32, usize)>> = vec![Default::default(); kinds.len()];
            let mut total = 0.0;
            for p in parts {
                let (each, pw) = eval(rows, kinds, p, w)?;
                total += pw;
                for (acc, s) in acc.iter_mut().zip(each) {
                    acc.reserve(s.len());
                    for (id, v) in s {
                        let e = acc.entry(id).or_insert((0.0, 0));
                        e.0 += v * pw as f32;
                        e.1 += 1;
                    }
                }
            }
            let t = total.max(1e-12) as f32;
            let out = acc
                .into_iter()
                .map(|acc| {
                    acc.into_iter()
                        .filter(|(_, (_, met))| !and || *met == parts.len())
                        .map(|(id, (a, _))| (id, a / t))
                        .filter(|(_, s)| *s > 0.0)
                        .collect()
                })
                .collect();
            Ok((out, total))
        }
    }
}

/// The best `limit` objects of `kind` for `filter`, each with its score and, for a model or motion,
/// the matching scene it was found in. The paper's order: the scenes are searched first (they carry
/// their contents' metadata); objects inside matching scenes come first, then those found on their
/// own.
fn pick(
    rows: &dyn Rows,
    kind: Kind,
    filter: &Filter,
    limit: usize,
    w: &HashMap<String, f64>,
) -> Result<Vec<(ObjectId, f64, Option<ObjectId>)>> {
    // The scenes are scored with the objects, for where each was found.
    let kinds: &[Kind] = if kind == Kind::Scene { &[Kind::Scene] } else { &[kind, Kind::Scene] };
    let mut each = eval(rows, kinds, filter, w)?.0.into_iter();
    let scores = each.next().unwrap_or_default();
    let scene_scores = each.next().unwrap_or_default();
    // Best first without sorting everything: only the top of the heap is ever looked at.
    let mut ranked: BinaryHeap<Ranked> =
        scores.iter().map(|(id, s)| Ranked(*s as f64, std::cmp::Reverse(*id))).collect();
    // No scene meets the filter: nothing is found inside one, and who holds each need not be read.
    if scene_scores.is_empty() {
        let mut picked = Vec::new();
        while picked.len() < limit {
            let Some(Ranked(s, std::cmp::Reverse(id))) = ranked.pop() else { break };
            picked.push((id, s, None));
        }
        return Ok(picked);
    }
    let mut inside = Vec::new();
    let mut alone = Vec::new();
    // Who holds each is read for a run of the best at a time: most queries stop within the first.
    const RUN: usize = 256;
    'ranking: while inside.len() < limit {
        let run: Vec<(f64, ObjectId)> =
            std::iter::from_fn(|| ranked.pop().map(|Ranked(s, std::cmp::Reverse(id))| (s, id))).take(RUN).collect();
        if run.is_empty() {
            break;
        }
        let holding = rows.scenes_holding(&run.iter().map(|r| r.1).collect::<Vec<_>>())?;
        for (s, id) in run {
            if inside.len() >= limit {
                break 'ranking;
            }
            let mut best: Option<(ObjectId, f32)> = None;
            for &p in holding.get(&id).map(Vec::as_slice).unwrap_or_default() {
                if let Some(&ps) = scene_scores.get(&p)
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

/// A query's answer on `store`: with no condition, the newest objects of the kind; else the best
/// picks of `rows`, with who they are (`infos`, read in one go). What both stores answer
/// alike, whatever holds the rows.
pub fn answer(
    store: &dyn Store,
    q: &Query,
    rows: &dyn Rows,
    infos: impl FnOnce(&[ObjectId]) -> Result<HashMap<ObjectId, ObjectInfo>>,
) -> Result<Vec<Hit>> {
    query::check_attributes(q, &rows.attributes()?)?;
    let limit = q.limit.unwrap_or(usize::MAX);
    let Some(filter) = &q.filter else {
        let first = store.list_first(q.kind, limit)?;
        return Ok(first.into_iter().map(|o| Hit { object: o, score: 1.0, scene: None }).collect());
    };
    let picked = pick(rows, q.kind, filter, limit, &rows.weights()?)?;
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

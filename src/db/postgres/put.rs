//! How a batch's objects are stored on the server: a run of objects at a time, each step one
//! statement for the whole run. A statement an object (its newest version locked, its next version
//! read, the old one retired, the object, its nodes, channels and metadata written: nine round trips)
//! was most of what an import of 20,000 models cost.

use std::collections::HashSet;

use super::prepared::PreparedTx;
use super::values::Sql;
use super::{note_keys, now, same_own_meta};
use crate::db::meta::MetaEntry;
use crate::db::{ChannelRow, NewObject, ObjectId, Result};

/// An object of the batch, with its own rows (its name first) and their values.
pub struct Put<'b> {
    pub obj: &'b NewObject,
    pub own: &'b [MetaEntry],
    pub values: &'b [i64],
}

/// Objects a run at most, and bytes of VRML: a statement's arrays stay a size the server takes well.
const RUN: usize = 1000;
const RUN_BYTES: usize = 16 << 20;

/// Stores `puts` (in their order, each object's id after the one before's), each as a new version
/// unless its name's newest holds the same: for each, its id and whether it was made.
pub fn store(tx: &mut PreparedTx, puts: &[Put], by: &str) -> Result<Vec<(ObjectId, bool)>> {
    let mut out = Vec::with_capacity(puts.len());
    let mut start = 0;
    while start < puts.len() {
        let (mut end, mut bytes) = (start, 0);
        let mut names = HashSet::new();
        // A name twice in a run would be looked up before its first version is stored: it ends the run.
        while end < puts.len()
            && end - start < RUN
            && (end == start || bytes + puts[end].obj.vrml.len() <= RUN_BYTES)
            && names.insert((puts[end].obj.kind, puts[end].obj.name.as_str()))
        {
            bytes += puts[end].obj.vrml.len();
            end += 1;
        }
        out.extend(run(tx, &puts[start..end], by)?);
        start = end;
    }
    Ok(out)
}

/// One run, its names distinct.
fn run(tx: &mut PreparedTx, puts: &[Put], by: &str) -> Result<Vec<(ObjectId, bool)>> {
    let kinds: Vec<&str> = puts.iter().map(|p| p.obj.kind.as_str()).collect();
    let names: Vec<&str> = puts.iter().map(|p| p.obj.name.as_str()).collect();
    let vrml: Vec<&str> = puts.iter().map(|p| p.obj.vrml.as_str()).collect();
    // Each name's newest row is locked, so that a writer storing the same name waits for this one.
    // The name is matched as written and folded, as every lookup of a newest version is (see
    // NEWEST_NAMED).
    let newest = tx.query(
        "SELECT u.i, o.id, o.vrml = u.v FROM UNNEST($1::text[], $2::text[], $3::text[]) WITH ORDINALITY AS u(k, n, v, i) \
         JOIN object o ON o.kind = u.k AND o.name = u.n AND lower(o.name) = lower(u.n) AND o.latest \
         ORDER BY u.i FOR UPDATE OF o",
        &[&kinds, &names, &vrml],
    )?;
    let mut kept: Vec<Option<ObjectId>> = vec![None; puts.len()];
    for r in &newest {
        let (i, id, same): (i64, i64, bool) = (r.get(0), r.get(1), r.get(2));
        let p = &puts[i as usize - 1];
        if same && same_own_meta(tx, ObjectId(id), &p.obj.meta)? {
            kept[i as usize - 1] = Some(ObjectId(id));
        }
    }
    let new: Vec<usize> = (0..puts.len()).filter(|&k| kept[k].is_none()).collect();
    if new.is_empty() {
        return Ok(kept.into_iter().map(|id| (id.expect("kept"), false)).collect());
    }
    let kinds: Vec<&str> = new.iter().map(|&k| kinds[k]).collect();
    let names: Vec<&str> = new.iter().map(|&k| names[k]).collect();
    let versions: Vec<i32> = tx
        .query(
            "SELECT (SELECT COALESCE(MAX(o.version), 0) + 1 FROM object o WHERE o.kind = u.k AND o.name = u.n) \
             FROM UNNEST($1::text[], $2::text[]) WITH ORDINALITY AS u(k, n, i) ORDER BY u.i",
            &[&kinds, &names],
        )?
        .iter()
        .map(|r| r.get(0))
        .collect();
    // Always: a writer that waited for another's lock finds that one's newest row here, which its
    // first read could not see.
    tx.execute(
        "UPDATE meta SET live = FALSE WHERE object IN (SELECT o.id FROM UNNEST($1::text[], $2::text[]) AS u(k, n) \
         JOIN object o ON o.kind = u.k AND o.name = u.n AND lower(o.name) = lower(u.n) AND o.latest)",
        &[&kinds, &names],
    )?;
    tx.execute(
        "UPDATE object o SET latest = FALSE FROM UNNEST($1::text[], $2::text[]) AS u(k, n) \
         WHERE o.kind = u.k AND o.name = u.n AND lower(o.name) = lower(u.n) AND o.latest",
        &[&kinds, &names],
    )?;
    // The ids in the batch's order, as one object a statement gave them.
    let mut ids: Vec<i64> = tx
        .query(
            "SELECT nextval(pg_get_serial_sequence('object', 'id')) FROM generate_series(1, $1::int)",
            &[&(new.len() as i32)],
        )?
        .iter()
        .map(|r| r.get(0))
        .collect();
    ids.sort_unstable();
    let vrml: Vec<&str> = new.iter().map(|&k| vrml[k]).collect();
    let shown: Vec<String> = new.iter().map(|&k| crate::db::meta::Shown::of(puts[k].own).into_encoded()).collect();
    let (when, by) = (now(), by.to_string());
    tx.execute(
        "INSERT INTO object (id, kind, name, version, latest, vrml, created, stored_by, shown) \
         SELECT i, k, n, v, TRUE, t, $6, $7, s \
         FROM UNNEST($1::bigint[], $2::text[], $3::text[], $4::int[], $5::text[], $8::text[]) AS u(i, k, n, v, t, s)",
        &[&ids, &kinds, &names, &versions, &vrml, &when, &by, &shown],
    )?;
    let stored: Vec<(i64, &Put)> = ids.iter().copied().zip(new.iter().map(|&k| &puts[k])).collect();
    nodes(tx, &stored)?;
    channels(tx, &stored)?;
    meta(tx, &stored)?;
    note_keys(tx, stored.iter().flat_map(|(_, p)| p.own.iter().map(|m| m.key.as_str())))?;
    let mut made = ids.into_iter();
    Ok(kept
        .into_iter()
        .map(|k| match k {
            Some(id) => (id, false),
            None => (ObjectId(made.next().expect("an id each")), true),
        })
        .collect())
}

fn nodes(tx: &mut PreparedTx, stored: &[(i64, &Put)]) -> Result<()> {
    let each = || stored.iter().flat_map(|(id, p)| p.obj.nodes.iter().map(move |n| (*id, n)));
    if each().next().is_none() {
        return Ok(());
    }
    let object: Vec<i64> = each().map(|(id, _)| id).collect();
    let idx: Vec<i32> = each().map(|(_, n)| n.index as i32).collect();
    let parent: Vec<Option<i32>> = each().map(|(_, n)| n.parent.map(|p| p as i32)).collect();
    let types: Vec<&str> = each().map(|(_, n)| n.node_type).collect();
    let defs: Vec<Option<&str>> = each().map(|(_, n)| n.def).collect();
    let names: Vec<Option<&str>> = each().map(|(_, n)| n.name).collect();
    tx.execute(
        "INSERT INTO node (object, idx, parent, type, def, name) \
         SELECT * FROM UNNEST($1::bigint[], $2::int[], $3::int[], $4::text[], $5::text[], $6::text[])",
        &[&object, &idx, &parent, &types, &defs, &names],
    )?;
    Ok(())
}

fn channels(tx: &mut PreparedTx, stored: &[(i64, &Put)]) -> Result<()> {
    insert_channels(tx, stored.iter().flat_map(|(id, p)| p.obj.channels.iter().map(move |c| (*id, c))))
}

/// Each channel with its object's id, in their order: a channel's id is its place among its object's.
pub(crate) fn insert_channels<'c>(
    tx: &mut dyn Sql,
    each: impl Iterator<Item = (i64, &'c ChannelRow)> + Clone,
) -> Result<()> {
    let each = || each.clone();
    if each().next().is_none() {
        return Ok(());
    }
    let object: Vec<i64> = each().map(|(id, _)| id).collect();
    let interp: Vec<&str> = each().map(|(_, c)| c.interpolator.as_str()).collect();
    let kind: Vec<&str> = each().map(|(_, c)| c.kind.as_str()).collect();
    let target: Vec<&str> = each().map(|(_, c)| c.target.as_str()).collect();
    let field: Vec<&str> = each().map(|(_, c)| c.field.as_str()).collect();
    let keys: Vec<i32> = each().map(|(_, c)| c.keys as i32).collect();
    tx.run(
        "INSERT INTO channel (object, interpolator, kind, target, field, keys) \
         SELECT o, i, k, t, f, n FROM UNNEST($1::bigint[], $2::text[], $3::text[], $4::text[], $5::text[], $6::int[]) \
         WITH ORDINALITY AS u(o, i, k, t, f, n, at) ORDER BY at",
        &[&object, &interp, &kind, &target, &field, &keys],
    )?;
    Ok(())
}

fn meta(tx: &mut PreparedTx, stored: &[(i64, &Put)]) -> Result<()> {
    let each = || stored.iter().flat_map(|(id, p)| p.own.iter().zip(p.values).map(move |(m, v)| (*id, p, m, *v)));
    let object: Vec<i64> = each().map(|(id, ..)| id).collect();
    let kind: Vec<&str> = each().map(|(_, p, ..)| p.obj.kind.as_str()).collect();
    let key: Vec<&str> = each().map(|(_, _, m, _)| m.key.as_str()).collect();
    let text: Vec<&str> = each().map(|(_, _, m, _)| m.text.as_str()).collect();
    let num: Vec<Option<f64>> = each().map(|(_, _, m, _)| m.num).collect();
    let origin: Vec<i16> = each().map(|(_, _, m, _)| m.origin.code() as i16).collect();
    let value: Vec<i64> = each().map(|(.., v)| v).collect();
    // In their order: a row's id is its place among its object's (the order a listing takes).
    tx.execute(
        "INSERT INTO meta (object, kind, live, key, text, num, origin, value) \
         SELECT o, k, TRUE, y, t, n, g, v \
         FROM UNNEST($1::bigint[], $2::text[], $3::text[], $4::text[], $5::float8[], $6::int2[], $7::bigint[]) \
         WITH ORDINALITY AS u(o, k, y, t, n, g, v, at) ORDER BY at",
        &[&object, &kind, &key, &text, &num, &origin, &value],
    )?;
    Ok(())
}

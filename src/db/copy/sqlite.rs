//! [`Row`]s read from and written to an SQLite library.

use std::collections::HashMap;

use rusqlite::{Connection, params};

use super::{ObjectRow, Restore, Row, kind_of, not_empty, sorted};
use crate::db::meta::{MetaEntry, Origin};
use crate::db::{ChannelRow, NodeRow, ObjectId, ObjectInfo, Result};

/// Every row of the library on `conn`, in [`Row`]'s order, read in one snapshot.
pub(crate) fn dump_sqlite(conn: &Connection, sink: &mut dyn FnMut(Row) -> Result<()>) -> Result<()> {
    // A read transaction: a writer committing meanwhile is not half seen. Inside a restore's
    // transaction there is one already, and that one is read.
    let snapshot = if conn.is_autocommit() { Some(conn.unchecked_transaction()?) } else { None };
    // A library of schema 1 (read where it may not be migrated) has no stored_by.
    let has_by: bool =
        conn.query_row("SELECT COUNT(*) > 0 FROM pragma_table_info('object') WHERE name = 'stored_by'", [], |r| {
            r.get(0)
        })?;
    let by = if has_by { "stored_by" } else { "''" };
    let sql = format!("SELECT id, kind, name, version, latest, created, {by}, vrml FROM object ORDER BY id");
    each(conn, &sql, sink, |r| {
        Ok(Row::Object(ObjectRow {
            info: ObjectInfo {
                id: ObjectId(r.get(0)?),
                kind: kind_of(&r.get::<_, String>(1)?)?,
                name: r.get(2)?,
                version: r.get(3)?,
                latest: r.get::<_, i64>(4)? == 1,
                created: r.get(5)?,
            },
            stored_by: r.get(6)?,
            vrml: r.get(7)?,
        }))
    })?;
    each(conn, "SELECT object, idx, parent, type, def, name FROM node ORDER BY object, idx", sink, |r| {
        let node =
            NodeRow { index: r.get(1)?, parent: r.get(2)?, node_type: r.get(3)?, def: r.get(4)?, name: r.get(5)? };
        Ok(Row::Node(ObjectId(r.get(0)?), node))
    })?;
    let sql = "SELECT object, interpolator, kind, target, field, keys FROM channel ORDER BY object, rowid";
    each(conn, sql, sink, |r| {
        let channel = ChannelRow {
            interpolator: r.get(1)?,
            kind: r.get(2)?,
            target: r.get(3)?,
            field: r.get(4)?,
            keys: r.get(5)?,
        };
        Ok(Row::Channel(ObjectId(r.get(0)?), channel))
    })?;
    each(conn, "SELECT parent, child, node FROM contains ORDER BY parent, child", sink, |r| {
        Ok(Row::Contains { parent: ObjectId(r.get(0)?), child: ObjectId(r.get(1)?), node: r.get(2)? })
    })?;
    let sql = "SELECT object, key, text, num, origin, via FROM meta ORDER BY object, rowid";
    each(conn, sql, sink, |r| {
        let entry = MetaEntry { key: r.get(1)?, text: r.get(2)?, num: r.get(3)?, origin: Origin::from_code(r.get(4)?) };
        Ok(Row::Meta { object: ObjectId(r.get(0)?), entry, via: r.get::<_, Option<i64>>(5)?.map(ObjectId) })
    })?;
    for (k, _) in sorted(pairs::<Option<i64>>(conn, "SELECT key, NULL FROM meta_key")?) {
        sink(Row::Key(k))?;
    }
    for (attribute, weight) in sorted(pairs(conn, "SELECT attribute, weight FROM weight")?) {
        sink(Row::Weight { attribute, weight })?;
    }
    drop(snapshot);
    Ok(())
}

/// The rows of a small table, keyed by its first column.
fn pairs<T: rusqlite::types::FromSql>(conn: &Connection, sql: &str) -> Result<Vec<(String, T)>> {
    let mut st = conn.prepare(sql)?;
    let rows = st.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?;
    Ok(rows.collect::<rusqlite::Result<_>>()?)
}

/// Each row of `sql`, as `row` makes it, to `sink`: streamed, never the whole table in memory.
fn each(
    conn: &Connection,
    sql: &str,
    sink: &mut dyn FnMut(Row) -> Result<()>,
    row: impl Fn(&rusqlite::Row) -> Result<Row>,
) -> Result<()> {
    let mut st = conn.prepare(sql)?;
    let mut rows = st.query([])?;
    while let Some(r) = rows.next()? {
        sink(row(r)?)?;
    }
    Ok(())
}

/// A restore into an SQLite library: one row a statement, each prepared once (SQLite runs a
/// prepared insert in a microsecond or two; batching would not pay for itself).
pub(crate) struct SqliteRestore<'a> {
    tx: rusqlite::Transaction<'a>,
    /// Each object's kind and whether it is its name's newest, which its metadata rows repeat.
    kinds: HashMap<i64, (&'static str, bool)>,
    values: crate::db::sqlite::values::Values,
}

impl<'a> SqliteRestore<'a> {
    /// Begins on a write transaction of an empty library (or, with `replace`, of one emptied here):
    /// its keys and weights go, the copy's come.
    pub(crate) fn begin(tx: rusqlite::Transaction<'a>, replace: bool) -> Result<SqliteRestore<'a>> {
        let objects: i64 = tx.query_row("SELECT COUNT(*) FROM object", [], |r| r.get(0))?;
        if objects > 0 && !replace {
            return Err(not_empty(objects));
        }
        // What an object holds goes with it (ON DELETE CASCADE).
        tx.execute_batch(
            "DELETE FROM object; DELETE FROM meta_key; DELETE FROM weight; DELETE FROM meta_value; DELETE FROM meta_gram;",
        )?;
        Ok(SqliteRestore { tx, kinds: HashMap::new(), values: Default::default() })
    }
}

impl Restore for SqliteRestore<'_> {
    fn put(&mut self, row: Row) -> Result<()> {
        let tx = &self.tx;
        match row {
            Row::Object(o) => {
                let i = &o.info;
                tx.prepare_cached(
                    "INSERT INTO object (id, kind, name, version, latest, vrml, created, stored_by) \
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                )?
                .execute(params![
                    i.id.0,
                    i.kind.as_str(),
                    i.name,
                    i.version,
                    i.latest,
                    o.vrml,
                    i.created,
                    o.stored_by
                ])?;
                self.kinds.insert(i.id.0, (i.kind.as_str(), i.latest));
            }
            Row::Node(id, n) => {
                tx.prepare_cached(
                    "INSERT INTO node (object, idx, parent, type, def, name) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                )?
                .execute(params![id.0, n.index, n.parent, n.node_type, n.def, n.name])?;
            }
            Row::Channel(id, c) => {
                tx.prepare_cached(
                    "INSERT INTO channel (object, interpolator, kind, target, field, keys) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                )?
                .execute(params![id.0, c.interpolator, c.kind, c.target, c.field, c.keys])?;
            }
            Row::Contains { parent, child, node } => {
                tx.prepare_cached("INSERT INTO contains (parent, child, node) VALUES (?1, ?2, ?3)")?
                    .execute(params![parent.0, child.0, node])?;
            }
            Row::Meta { object, entry: e, via } => {
                let (kind, live) = *self.kinds.get(&object.0).ok_or_else(|| super::unknown(object))?;
                let value = self.values.id(tx, &e.key, &e.text)?;
                tx.prepare_cached(
                    "INSERT INTO meta (object, kind, live, key, text, num, origin, via, value) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
                )?
                .execute(params![
                    object.0,
                    kind,
                    live,
                    e.key,
                    e.text,
                    e.num,
                    e.origin.code(),
                    via.map(|v| v.0),
                    value
                ])?;
            }
            Row::Key(k) => {
                tx.prepare_cached("INSERT OR IGNORE INTO meta_key (key) VALUES (?1)")?.execute([k])?;
            }
            Row::Weight { attribute, weight } => {
                tx.prepare_cached("INSERT INTO weight (attribute, weight) VALUES (?1, ?2)")?
                    .execute(params![attribute, weight])?;
            }
        }
        Ok(())
    }

    fn dump(&mut self, sink: &mut dyn FnMut(Row) -> Result<()>) -> Result<()> {
        dump_sqlite(&self.tx, sink)
    }

    fn commit(self: Box<Self>) -> Result<()> {
        // What a listing shows of each object, from the metadata it came with.
        crate::db::sqlite::keep_shown(&self.tx, None)?;
        Ok(self.tx.commit()?)
    }
}

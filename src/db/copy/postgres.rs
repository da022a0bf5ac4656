//! [`Row`]s read from and written to a library on a PostgreSQL server.

use std::collections::HashMap;

use ::postgres::fallible_iterator::FallibleIterator;
use ::postgres::{GenericClient, Transaction};

use super::{ObjectRow, Restore, Row, kind_of, not_empty, sorted};
use crate::db::meta::{MetaEntry, Origin};
use crate::db::postgres::Values;
use crate::db::{ChannelRow, NodeRow, ObjectId, ObjectInfo, Result};

/// Every row of the library `c` reads, in [`Row`]'s order: streamed from the server, never a whole
/// table in memory. The caller gives the snapshot (a REPEATABLE READ transaction, or the restore's).
pub(crate) fn dump_pg(c: &mut impl GenericClient, sink: &mut dyn FnMut(Row) -> Result<()>) -> Result<()> {
    let sql = "SELECT id, kind, name, version, latest, created, stored_by, vrml FROM object ORDER BY id";
    each(c, sql, sink, |r| {
        Ok(Row::Object(ObjectRow {
            info: ObjectInfo {
                id: ObjectId(r.get(0)),
                kind: kind_of(r.get(1))?,
                name: r.get(2),
                version: r.get::<_, i32>(3) as u32,
                latest: r.get(4),
                created: r.get(5),
            },
            stored_by: r.get(6),
            vrml: r.get(7),
        }))
    })?;
    each(c, "SELECT object, idx, parent, type, def, name FROM node ORDER BY object, idx", sink, |r| {
        let node = NodeRow {
            index: r.get::<_, i32>(1) as u32,
            parent: r.get::<_, Option<i32>>(2).map(|p| p as u32),
            node_type: r.get(3),
            def: r.get(4),
            name: r.get(5),
        };
        Ok(Row::Node(ObjectId(r.get(0)), node))
    })?;
    let sql = "SELECT object, interpolator, kind, target, field, keys FROM channel ORDER BY object, id";
    each(c, sql, sink, |r| {
        let channel = ChannelRow {
            interpolator: r.get(1),
            kind: r.get(2),
            target: r.get(3),
            field: r.get(4),
            keys: r.get::<_, i32>(5) as u32,
        };
        Ok(Row::Channel(ObjectId(r.get(0)), channel))
    })?;
    each(c, "SELECT parent, child, node FROM contains ORDER BY parent, child", sink, |r| {
        Ok(Row::Contains { parent: ObjectId(r.get(0)), child: ObjectId(r.get(1)), node: r.get(2) })
    })?;
    each(c, "SELECT object, key, text, num, origin, via FROM meta ORDER BY object, id", sink, |r| {
        let origin = Origin::from_code(r.get::<_, i16>(4) as i64);
        let entry = MetaEntry { key: r.get(1), text: r.get(2), num: r.get(3), origin };
        Ok(Row::Meta { object: ObjectId(r.get(0)), entry, via: r.get::<_, Option<i64>>(5).map(ObjectId) })
    })?;
    let keys = c.query("SELECT key FROM meta_key", &[])?.iter().map(|r| (r.get(0), ())).collect();
    for (k, ()) in sorted(keys) {
        sink(Row::Key(k))?;
    }
    let weights = c.query("SELECT attribute, weight FROM weight", &[])?.iter().map(|r| (r.get(0), r.get(1))).collect();
    for (attribute, weight) in sorted(weights) {
        sink(Row::Weight { attribute, weight })?;
    }
    Ok(())
}

fn each(
    c: &mut impl GenericClient,
    sql: &str,
    sink: &mut dyn FnMut(Row) -> Result<()>,
    row: impl Fn(&::postgres::Row) -> Result<Row>,
) -> Result<()> {
    let mut rows = c.query_raw(sql, std::iter::empty::<i32>())?;
    while let Some(r) = rows.next()? {
        sink(row(&r)?)?;
    }
    Ok(())
}

/// Rows a statement: a round trip to the server is most of an insert's cost, so rows go in
/// arrays (UNNEST), a table's rows at a time.
const CHUNK: usize = 5000;
/// Objects carry their VRML: a statement's arrays stay under this many bytes of it.
const CHUNK_BYTES: usize = 16 << 20;

/// A restore into a library on a server, in one transaction, with the tables locked against other
/// writers (readers go on reading the library as it was).
pub(crate) struct PgRestore<'a> {
    tx: Transaction<'a>,
    kinds: HashMap<i64, (&'static str, bool)>,
    objects: Vec<ObjectRow>,
    bytes: usize,
    nodes: Vec<(ObjectId, NodeRow)>,
    channels: Vec<(ObjectId, ChannelRow)>,
    contains: Vec<(i64, i64, Option<String>)>,
    meta: Vec<(ObjectId, MetaEntry, Option<i64>)>,
    keys: Vec<String>,
    weights: Vec<(String, f64)>,
    values: Values,
}

impl<'a> PgRestore<'a> {
    pub(crate) fn begin(mut tx: Transaction<'a>, replace: bool) -> Result<PgRestore<'a>> {
        tx.batch_execute(
            "LOCK TABLE object, contains, node, channel, meta, meta_key, weight, meta_value, meta_gram IN EXCLUSIVE MODE",
        )?;
        let objects: i64 = tx.query_one("SELECT COUNT(*) FROM object", &[])?.get(0);
        if objects > 0 && !replace {
            return Err(not_empty(objects));
        }
        // What an object holds goes with it (ON DELETE CASCADE). Not TRUNCATE: that would stop
        // every reader until the copy is committed; these go on reading the library as it was.
        tx.batch_execute(
            "DELETE FROM object; DELETE FROM meta_key; DELETE FROM weight; DELETE FROM meta_value; DELETE FROM meta_gram;",
        )?;
        Ok(PgRestore {
            tx,
            kinds: HashMap::new(),
            objects: Vec::new(),
            bytes: 0,
            nodes: Vec::new(),
            channels: Vec::new(),
            contains: Vec::new(),
            meta: Vec::new(),
            keys: Vec::new(),
            weights: Vec::new(),
            values: Default::default(),
        })
    }

    /// Sends every row held, tables in [`Row`]'s order: the objects a row names reach the server
    /// before it.
    fn flush(&mut self) -> Result<()> {
        let tx = &mut self.tx;
        if !self.objects.is_empty() {
            let o = std::mem::take(&mut self.objects);
            self.bytes = 0;
            let id: Vec<i64> = o.iter().map(|o| o.info.id.0).collect();
            let kind: Vec<&str> = o.iter().map(|o| o.info.kind.as_str()).collect();
            let name: Vec<&str> = o.iter().map(|o| o.info.name.as_str()).collect();
            let version: Vec<i32> = o.iter().map(|o| o.info.version as i32).collect();
            let latest: Vec<bool> = o.iter().map(|o| o.info.latest).collect();
            let vrml: Vec<&str> = o.iter().map(|o| o.vrml.as_str()).collect();
            let created: Vec<f64> = o.iter().map(|o| o.info.created).collect();
            let by: Vec<&str> = o.iter().map(|o| o.stored_by.as_str()).collect();
            tx.execute(
                "INSERT INTO object (id, kind, name, version, latest, vrml, created, stored_by) \
                 SELECT * FROM UNNEST($1::bigint[], $2::text[], $3::text[], $4::int[], $5::bool[], $6::text[], $7::float8[], $8::text[])",
                &[&id, &kind, &name, &version, &latest, &vrml, &created, &by],
            )?;
        }
        if !self.nodes.is_empty() {
            let n = std::mem::take(&mut self.nodes);
            let object: Vec<i64> = n.iter().map(|(o, _)| o.0).collect();
            let idx: Vec<i32> = n.iter().map(|(_, n)| n.index as i32).collect();
            let parent: Vec<Option<i32>> = n.iter().map(|(_, n)| n.parent.map(|p| p as i32)).collect();
            let types: Vec<&str> = n.iter().map(|(_, n)| n.node_type.as_str()).collect();
            let defs: Vec<Option<&str>> = n.iter().map(|(_, n)| n.def.as_deref()).collect();
            let names: Vec<Option<&str>> = n.iter().map(|(_, n)| n.name.as_deref()).collect();
            tx.execute(
                "INSERT INTO node (object, idx, parent, type, def, name) \
                 SELECT * FROM UNNEST($1::bigint[], $2::int[], $3::int[], $4::text[], $5::text[], $6::text[])",
                &[&object, &idx, &parent, &types, &defs, &names],
            )?;
        }
        if !self.channels.is_empty() {
            let c = std::mem::take(&mut self.channels);
            crate::db::postgres::insert_channels(tx, c.iter().map(|(o, c)| (o.0, c)))?;
        }
        if !self.contains.is_empty() {
            let c = std::mem::take(&mut self.contains);
            let parent: Vec<i64> = c.iter().map(|c| c.0).collect();
            let child: Vec<i64> = c.iter().map(|c| c.1).collect();
            let node: Vec<Option<&str>> = c.iter().map(|c| c.2.as_deref()).collect();
            tx.execute(
                "INSERT INTO contains (parent, child, node) SELECT * FROM UNNEST($1::bigint[], $2::bigint[], $3::text[])",
                &[&parent, &child, &node],
            )?;
        }
        if !self.meta.is_empty() {
            let m = std::mem::take(&mut self.meta);
            let mut kind = Vec::with_capacity(m.len());
            let mut live = Vec::with_capacity(m.len());
            for (object, _, _) in &m {
                let (k, l) = *self.kinds.get(&object.0).ok_or_else(|| super::unknown(*object))?;
                kind.push(k);
                live.push(l);
            }
            let object: Vec<i64> = m.iter().map(|(o, _, _)| o.0).collect();
            let key: Vec<&str> = m.iter().map(|(_, e, _)| e.key.as_str()).collect();
            let text: Vec<&str> = m.iter().map(|(_, e, _)| e.text.as_str()).collect();
            let num: Vec<Option<f64>> = m.iter().map(|(_, e, _)| e.num).collect();
            let origin: Vec<i16> = m.iter().map(|(_, e, _)| e.origin.code() as i16).collect();
            let via: Vec<Option<i64>> = m.iter().map(|(_, _, v)| *v).collect();
            let pairs: Vec<(&str, &str)> = key.iter().copied().zip(text.iter().copied()).collect();
            let value = self.values.ids(tx, &pairs)?;
            tx.execute(
                "INSERT INTO meta (object, kind, live, key, text, num, origin, via, value) \
                 SELECT o, k, l, y, t, n, g, v, w FROM UNNEST($1::bigint[], $2::text[], $3::bool[], $4::text[], $5::text[], \
                 $6::float8[], $7::int2[], $8::bigint[], $9::bigint[]) WITH ORDINALITY AS u(o, k, l, y, t, n, g, v, w, at) ORDER BY at",
                &[&object, &kind, &live, &key, &text, &num, &origin, &via, &value],
            )?;
        }
        if !self.keys.is_empty() {
            let k = std::mem::take(&mut self.keys);
            tx.execute("INSERT INTO meta_key (key) SELECT * FROM UNNEST($1::text[]) ON CONFLICT DO NOTHING", &[&k])?;
        }
        if !self.weights.is_empty() {
            let w = std::mem::take(&mut self.weights);
            let attribute: Vec<&str> = w.iter().map(|w| w.0.as_str()).collect();
            let weight: Vec<f64> = w.iter().map(|w| w.1).collect();
            tx.execute(
                "INSERT INTO weight (attribute, weight) SELECT * FROM UNNEST($1::text[], $2::float8[])",
                &[&attribute, &weight],
            )?;
        }
        Ok(())
    }

    /// How many rows are held: a full chunk is sent.
    fn held(&self) -> usize {
        self.objects.len()
            + self.nodes.len()
            + self.channels.len()
            + self.contains.len()
            + self.meta.len()
            + self.keys.len()
            + self.weights.len()
    }
}

impl Restore for PgRestore<'_> {
    fn put(&mut self, row: Row) -> Result<()> {
        match row {
            Row::Object(o) => {
                self.kinds.insert(o.info.id.0, (o.info.kind.as_str(), o.info.latest));
                self.bytes += o.vrml.len();
                self.objects.push(o);
            }
            Row::Node(id, n) => self.nodes.push((id, n)),
            Row::Channel(id, c) => self.channels.push((id, c)),
            Row::Contains { parent, child, node } => self.contains.push((parent.0, child.0, node)),
            Row::Meta { object, entry, via } => self.meta.push((object, entry, via.map(|v| v.0))),
            Row::Key(k) => self.keys.push(k),
            Row::Weight { attribute, weight } => self.weights.push((attribute, weight)),
        }
        if self.held() >= CHUNK || self.bytes >= CHUNK_BYTES {
            self.flush()?;
        }
        Ok(())
    }

    fn dump(&mut self, sink: &mut dyn FnMut(Row) -> Result<()>) -> Result<()> {
        self.flush()?;
        dump_pg(&mut self.tx, sink)
    }

    fn commit(mut self: Box<Self>) -> Result<()> {
        self.flush()?;
        // The ids were given: the next object stored gets the one after the greatest.
        self.tx.execute(
            "SELECT setval(pg_get_serial_sequence('object', 'id'), (SELECT COALESCE(MAX(id), 0) + 1 FROM object), false)",
            &[],
        )?;
        // What a listing shows of each object, from the metadata it came with.
        crate::db::postgres::keep_shown(&mut self.tx, None)?;
        Ok(self.tx.commit()?)
    }
}

//! The [`Store`] on an SQLite file (rusqlite, bundled SQLite, WAL).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rusqlite::{Connection, OptionalExtension, params};

use super::meta::{MetaEntry, Origin};
use super::query::Query;
use super::{
    ChannelRow, ChildRef, DbError, Expect, Hit, Kind, NewObject, NodeRow, Object, ObjectId, ObjectInfo, Outline,
    Result, Source, Store,
};

mod rank;
pub mod values;

use values::Values;

pub struct SqliteStore {
    conn: Connection,
    path: PathBuf,
    read_only: bool,
}

/// Who an object is. Its time is read from an index: SQLite reads a row's columns in order, and
/// `created` comes after the VRML, which for a scene of 20,000 models is megabytes of overflow
/// pages to walk through for each scene listed or found.
const INFO_COLS: &str = "o.id, o.kind, o.name, o.version, o.latest, \
    (SELECT h.created FROM object h INDEXED BY object_created WHERE h.id = o.id)";

/// The newest object of a kind (?1) and name (?2), the name as written or regardless of case. The
/// index is named: on a library without statistics the planner took the covering index of folded
/// names for the name as written too, and read every object of the kind.
fn find_sql(folded: bool) -> String {
    let (index, collate) = if folded { ("object_by_folded_name", " COLLATE NOCASE") } else { ("object_by_name", "") };
    format!(
        "SELECT {INFO_COLS} FROM object o INDEXED BY {index} WHERE o.kind = ?1 AND o.latest = 1 AND o.name = ?2{collate}"
    )
}

/// The newest objects of a kind (?1), in a listing's order: who each is, from the index of that order
/// alone (it holds when each was stored).
fn list_sql() -> String {
    "SELECT o.id, o.kind, o.name, o.version, o.latest, o.created FROM object o \
     WHERE o.kind = ?1 AND o.latest = 1 ORDER BY o.name COLLATE NOCASE, o.name"
        .to_string()
}

/// The newest names of a kind (?1) from ?2 up to ?3 regardless of ASCII case (`Store::names_starting`),
/// in a listing's order, the first ?4: a range of the index of names regardless of case.
const NAMES_STARTING: &str = "SELECT o.name FROM object o INDEXED BY object_by_folded_name \
     WHERE o.kind = ?1 AND o.latest = 1 AND o.name >= ?2 COLLATE NOCASE AND o.name < ?3 COLLATE NOCASE \
     ORDER BY o.name COLLATE NOCASE, o.name LIMIT ?4";
const NAMES_COUNTED: &str = "SELECT COUNT(*) FROM object o INDEXED BY object_by_folded_name \
     WHERE o.kind = ?1 AND o.latest = 1 AND o.name >= ?2 COLLATE NOCASE AND o.name < ?3 COLLATE NOCASE";

/// [`list_sql`] with what a listing shows of each (`shown`, which the same index holds).
fn shown_list_sql() -> String {
    list_sql().replace("o.created FROM", "o.created, o.shown FROM")
}

/// What a listing shows of one object (?1), or of every object: rows meta_own holds.
fn listing_sql(one: bool) -> String {
    let keys = super::meta::listed_in_sql();
    let which = if one { "object = ?1 AND " } else { "" };
    // Named: without statistics the planner may take meta_own, which holds every own row.
    format!(
        "SELECT object, key, text, rowid FROM meta INDEXED BY meta_listed WHERE {which}origin <> 2 AND key IN ({keys})"
    )
}

/// An object's own and derived rows, as stored (meta_own).
const OWN_META: &str = "SELECT key, text, num, origin FROM meta WHERE object = ?1 AND origin <> 2 ORDER BY rowid";

/// What a listing shows of each of the objects `ids`, read from their own and derived rows.
fn shown_of(conn: &Connection, ids: &[i64]) -> Result<Vec<super::meta::Shown>> {
    // Each row with the order it was stored in (rowid), which the index does not keep.
    let mut shown = super::meta::Listings::new(ids.iter().copied());
    let mut take = |r: &rusqlite::Row| -> rusqlite::Result<()> {
        let text = |i| r.get_ref(i).map(|v| v.as_str().unwrap_or(""));
        shown.take(r.get(0)?, text(1)?, text(2)?, r.get(3)?);
        Ok(())
    };
    // By index (meta_listed) either way: a few objects each on their own, a whole library in one
    // pass.
    if ids.len() < 1000 {
        let mut st = conn.prepare_cached(&listing_sql(true))?;
        for id in ids {
            let mut found = st.query([id])?;
            while let Some(r) = found.next()? {
                take(r)?;
            }
        }
    } else {
        let mut st = conn.prepare_cached(&listing_sql(false))?;
        let mut found = st.query([])?;
        while let Some(r) = found.next()? {
            take(r)?;
        }
    }
    Ok(shown.shown().collect())
}

/// Writes into the rows of objects `ids` (every object's for None) what a listing shows of them, from
/// their metadata: after a write that adds or removes own rows of an object already stored.
pub(crate) fn keep_shown(conn: &Connection, ids: Option<&[i64]>) -> Result<()> {
    let ids: Vec<i64> = match ids {
        Some(ids) => ids.to_vec(),
        None => conn.prepare("SELECT id FROM object")?.query_map([], |r| r.get(0))?.collect::<rusqlite::Result<_>>()?,
    };
    let shown = shown_of(conn, &ids)?;
    let mut st = conn.prepare_cached("UPDATE object SET shown = ?2 WHERE id = ?1")?;
    for (id, s) in ids.iter().zip(shown) {
        st.execute(params![id, s.encode()])?;
    }
    Ok(())
}

fn info_row(r: &rusqlite::Row) -> rusqlite::Result<ObjectInfo> {
    // Read in place: a listing makes 100,000 of these.
    let kind = Kind::parse(r.get_ref(1)?.as_str().unwrap_or("")).unwrap_or(Kind::Model);
    Ok(ObjectInfo {
        id: ObjectId(r.get(0)?),
        kind,
        name: r.get(2)?,
        version: r.get(3)?,
        latest: r.get::<_, i64>(4)? == 1,
        created: r.get(5)?,
    })
}

fn now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

impl SqliteStore {
    /// Opens a database file; with `create`, a missing file is created (empty: seeding is the caller's).
    pub fn open(path: &Path, create: bool) -> Result<SqliteStore> {
        let conn = super::schema::open(path, create)?;
        // Every statement the store runs stays prepared: rusqlite keeps 16, fewer than a session uses.
        conn.set_prepared_statement_cache_capacity(64);
        let read_only = conn.is_readonly(rusqlite::MAIN_DB)?;
        Ok(SqliteStore { conn, path: path.to_path_buf(), read_only })
    }

    /// Whether the file was opened for reading only (its user may not write it or its directory):
    /// every write is then refused with [`DbError::ReadOnly`].
    pub fn read_only(&self) -> bool {
        self.read_only
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The connection, for checks (`PRAGMA integrity_check`) and tools.
    pub fn connection(&self) -> &Connection {
        &self.conn
    }

    /// Inserts metadata rows in bulk, in one transaction (the benchmark's and big imports' path).
    pub fn insert_meta(&mut self, rows: &[(ObjectId, MetaEntry)]) -> Result<()> {
        // Many rows to a statement: the per-statement work is most of an insert's cost.
        const CHUNK: usize = 64;
        let tx = self.write()?;
        {
            let mut kinds: HashMap<ObjectId, (&'static str, i64)> = HashMap::new();
            let mut look = tx.prepare_cached("SELECT kind, latest FROM object WHERE id = ?1")?;
            for (id, _) in rows {
                if !kinds.contains_key(id) {
                    let (k, live): (String, i64) = look.query_row([id.0], |r| Ok((r.get(0)?, r.get(1)?)))?;
                    kinds.insert(*id, (Kind::parse(&k).map(Kind::as_str).unwrap_or("model"), live));
                }
            }
            let sql = |n: usize| {
                let one = "(?, ?, ?, ?, ?, ?, ?, ?)";
                format!(
                    "INSERT INTO meta (object, kind, live, key, text, num, origin, value) VALUES {}",
                    vec![one; n].join(", ")
                )
            };
            let full = sql(CHUNK);
            let mut values = Values::default();
            for chunk in rows.chunks(CHUNK) {
                let ids: Vec<i64> =
                    chunk.iter().map(|(_, m)| values.id(&tx, &m.key, &m.text)).collect::<rusqlite::Result<_>>()?;
                let mut st = if chunk.len() == CHUNK {
                    tx.prepare_cached(&full)?
                } else {
                    tx.prepare_cached(&sql(chunk.len()))?
                };
                let mut k = 1;
                for ((id, m), value) in chunk.iter().zip(ids) {
                    let (kind, live) = kinds[id];
                    st.raw_bind_parameter(k, id.0)?;
                    st.raw_bind_parameter(k + 1, kind)?;
                    st.raw_bind_parameter(k + 2, live)?;
                    st.raw_bind_parameter(k + 3, &m.key)?;
                    st.raw_bind_parameter(k + 4, &m.text)?;
                    st.raw_bind_parameter(k + 5, m.num)?;
                    st.raw_bind_parameter(k + 6, m.origin.code())?;
                    st.raw_bind_parameter(k + 7, value)?;
                    k += 8;
                }
                st.raw_execute()?;
            }
            note_keys(&tx, rows.iter().map(|(_, m)| m.key.as_str()))?;
            let mut shown: Vec<i64> = rows
                .iter()
                .filter(|(_, m)| m.origin != Origin::Propagated && super::meta::LISTED.contains(&m.key.as_str()))
                .map(|(id, _)| id.0)
                .collect();
            shown.sort_unstable();
            shown.dedup();
            keep_shown(&tx, Some(&shown))?;
        }
        tx.commit()?;
        Ok(())
    }

    /// A number that changes when another connection (another process, another user) commits to the
    /// database (SQLite's `PRAGMA data_version`): what the application watches to show their changes.
    pub fn data_version(&self) -> Result<i64> {
        Ok(self.conn.query_row("PRAGMA data_version", [], |r| r.get(0))?)
    }

    fn infos(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, ObjectInfo>> {
        let mut out = HashMap::new();
        let mut st = self.conn.prepare_cached(&format!("SELECT {INFO_COLS} FROM object o WHERE o.id = ?1"))?;
        for id in ids {
            if let Some(i) = st.query_row([id.0], info_row).optional()? {
                out.insert(*id, i);
            }
        }
        Ok(out)
    }

    fn meta_of(&self, id: ObjectId) -> Result<Vec<MetaEntry>> {
        self.meta_by("SELECT key, text, num, origin FROM meta WHERE object = ?1 ORDER BY rowid", id)
    }

    /// The metadata rows `sql` reads of `id` (key, text, num, origin).
    fn meta_by(&self, sql: &str, id: ObjectId) -> Result<Vec<MetaEntry>> {
        let mut st = self.conn.prepare_cached(sql)?;
        let rows = st.query_map([id.0], |r| {
            Ok(MetaEntry { key: r.get(0)?, text: r.get(1)?, num: r.get(2)?, origin: Origin::from_code(r.get(3)?) })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn related(&self, sql: &str, id: ObjectId) -> Result<Vec<ObjectInfo>> {
        let mut st = self.conn.prepare_cached(sql)?;
        let rows = st.query_map([id.0], info_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }
}

/// Records the keys of new metadata rows, once each, for the query's attribute check.
fn note_keys<'k>(tx: &rusqlite::Transaction, keys: impl IntoIterator<Item = &'k str>) -> Result<()> {
    let mut st = tx.prepare_cached("INSERT OR IGNORE INTO meta_key (key) VALUES (?1)")?;
    let mut seen = std::collections::HashSet::new();
    for k in keys {
        if seen.insert(k) {
            st.execute([k])?;
        }
    }
    Ok(())
}

/// Whether a stored object has exactly these user-given values (its name aside).
fn same_own_meta(tx: &rusqlite::Transaction, id: ObjectId, meta: &[MetaEntry]) -> Result<bool> {
    let mut st = tx.prepare_cached("SELECT key, text FROM meta WHERE object = ?1 AND origin = 0 AND key <> 'name'")?;
    let stored = st.query_map([id.0], |r| Ok((r.get(0)?, r.get(1)?)))?.collect::<rusqlite::Result<_>>()?;
    Ok(super::rank::same_own(stored, meta))
}

/// Records what an object contains and carries the contents' metadata up to it, so a search finds it.
fn link_children(
    tx: &rusqlite::Transaction,
    id: ObjectId,
    children: &[(ChildRef, Option<String>)],
    batch_ids: &[ObjectId],
) -> Result<()> {
    let mut link = tx.prepare_cached("INSERT OR IGNORE INTO contains (parent, child, node) VALUES (?1, ?2, ?3)")?;
    let mut up = tx.prepare_cached(
        "INSERT INTO meta (object, kind, live, key, text, num, origin, via, value) \
         SELECT ?1, o.kind, o.latest, m.key, m.text, m.num, 2, ?2, m.value FROM meta m, object o WHERE m.object = ?2 AND o.id = ?1 \
         ORDER BY m.key, m.rowid",
    )?;
    for (child, node) in children {
        let cid = match child {
            ChildRef::Stored(c) => *c,
            ChildRef::Batch(k) if *k < batch_ids.len() => batch_ids[*k],
            ChildRef::Batch(k) => return Err(DbError::Invalid(format!("batch child {k} comes after its container"))),
        };
        if cid != id && link.execute(params![id.0, cid.0, node])? > 0 {
            up.execute(params![id.0, cid.0])?;
        }
    }
    Ok(())
}

/// How many rows of the `node` table one statement inserts: a scene of two million Transforms has
/// six million, and a statement a row spent more time binding and stepping than storing.
const NODES_A_STATEMENT: usize = 100;

/// Stores an object's scene graph rows.
fn insert_nodes(tx: &rusqlite::Transaction, id: ObjectId, nodes: &crate::db::rows::NodeRows) -> Result<()> {
    let sql = |n: usize| {
        let rows = vec!["(?, ?, ?, ?, ?, ?)"; n].join(", ");
        format!("INSERT INTO node (object, idx, parent, type, def, name) VALUES {rows}")
    };
    let full = sql(NODES_A_STATEMENT);
    let mut at = 0;
    while at < nodes.len() {
        let n = (nodes.len() - at).min(NODES_A_STATEMENT);
        let mut st = if n == NODES_A_STATEMENT { tx.prepare_cached(&full)? } else { tx.prepare_cached(&sql(n))? };
        for k in 0..n {
            let r = nodes.get(at + k);
            let p = 6 * k;
            st.raw_bind_parameter(p + 1, id.0)?;
            st.raw_bind_parameter(p + 2, r.index)?;
            st.raw_bind_parameter(p + 3, r.parent)?;
            st.raw_bind_parameter(p + 4, r.node_type)?;
            st.raw_bind_parameter(p + 5, r.def)?;
            st.raw_bind_parameter(p + 6, r.name)?;
        }
        st.raw_execute()?;
        at += n;
    }
    Ok(())
}

/// The objects that contain `id` directly.
fn parents_in(conn: &Connection, id: ObjectId) -> Result<Vec<ObjectId>> {
    let mut st = conn.prepare_cached("SELECT parent FROM contains WHERE child = ?1")?;
    let rows = st.query_map([id.0], |r| r.get(0).map(ObjectId))?;
    Ok(rows.collect::<rusqlite::Result<_>>()?)
}

impl SqliteStore {
    /// A write transaction, taken at once (BEGIN IMMEDIATE): writers queue for the lock behind the
    /// busy timeout instead of failing when a read inside a deferred transaction turns into a write.
    /// A lock still held when the timeout ends is said with the file and what to do.
    fn write(&mut self) -> Result<rusqlite::Transaction<'_>> {
        let path = self.path.display().to_string();
        if self.read_only {
            return Err(DbError::ReadOnly { path });
        }
        self.conn.transaction_with_behavior(rusqlite::TransactionBehavior::Immediate).map_err(|e| match e {
            rusqlite::Error::SqliteFailure(f, _) if f.code == rusqlite::ErrorCode::DatabaseBusy => DbError::Invalid(format!(
                "{path} is being written by another process and stayed locked for {} s: try again when it has finished",
                BUSY.as_secs()
            )),
            e => DbError::Sqlite(e),
        })
    }
}

/// How long a writer waits for another's lock.
pub const BUSY: std::time::Duration = std::time::Duration::from_secs(30);

impl Store for SqliteStore {
    fn put_batch_made(&mut self, batch: Vec<NewObject>, expect: Option<&Expect>) -> Result<Vec<(ObjectId, bool)>> {
        let tx = self.write()?;
        // Under the write lock (BEGIN IMMEDIATE), so no other writer can come between check and store.
        if let Some(e) = expect {
            let newest = tx
                .prepare_cached(
                    "SELECT version, created, stored_by FROM object WHERE kind = ?1 AND name = ?2 AND latest = 1",
                )?
                .query_row(params![e.kind.as_str(), e.name], |r| Ok((r.get::<_, u32>(0)?, r.get(1)?, r.get(2)?)))
                .optional()?;
            if let Some((version, created, by)) = newest.filter(|n| n.0 > e.version) {
                return Err(DbError::Conflict {
                    kind: e.kind,
                    name: e.name.clone(),
                    read: e.version,
                    version,
                    created,
                    by,
                });
            }
        }
        let by = super::writer();
        let mut values = Values::default();
        let mut ids: Vec<ObjectId> = Vec::with_capacity(batch.len());
        let mut made: Vec<bool> = Vec::with_capacity(batch.len());
        for obj in &batch {
            // The same model in another scene is the same object: an identical newest version is reused.
            let same: Option<i64> = tx
                .prepare_cached("SELECT id FROM object WHERE kind = ?1 AND name = ?2 AND latest = 1 AND vrml = ?3")?
                .query_row(params![obj.kind.as_str(), obj.name, obj.vrml], |r| r.get(0))
                .optional()?;
            if let Some(existing) = same.filter(|id| same_own_meta(&tx, ObjectId(*id), &obj.meta).unwrap_or(false)) {
                let id = ObjectId(existing);
                link_children(&tx, id, &obj.children, &ids)?;
                ids.push(id);
                made.push(false);
                continue;
            }
            let version: i64 = tx
                .prepare_cached("SELECT COALESCE(MAX(version), 0) + 1 FROM object WHERE kind = ?1 AND name = ?2")?
                .query_row(params![obj.kind.as_str(), obj.name], |r| r.get(0))?;
            // The name's earlier versions leave the queries (their rows stay, as history).
            if version > 1 {
                tx.prepare_cached(
                    "UPDATE meta SET live = 0 WHERE object IN (SELECT id FROM object WHERE kind = ?1 AND name = ?2 AND latest = 1)",
                )?
                .execute(params![obj.kind.as_str(), obj.name])?;
                tx.prepare_cached("UPDATE object SET latest = 0 WHERE kind = ?1 AND name = ?2 AND latest = 1")?
                    .execute(params![obj.kind.as_str(), obj.name])?;
            }
            let shown = super::meta::Shown::of(obj.meta.iter().filter(|m| m.key != "name"));
            let shown = shown.encode();
            tx.prepare_cached(
                "INSERT INTO object (kind, name, version, latest, vrml, created, stored_by, shown) \
                 VALUES (?1, ?2, ?3, 1, ?4, ?5, ?6, ?7)",
            )?
            .execute(params![obj.kind.as_str(), obj.name, version, obj.vrml, now(), by, shown])?;
            let id = ObjectId(tx.last_insert_rowid());
            {
                insert_nodes(&tx, id, &obj.nodes)?;
                let mut st = tx.prepare_cached(
                    "INSERT INTO channel (object, interpolator, kind, target, field, keys) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                )?;
                for c in &obj.channels {
                    st.execute(params![id.0, c.interpolator, c.kind, c.target, c.field, c.keys])?;
                }
                let mut st = tx.prepare_cached(
                    "INSERT INTO meta (object, kind, live, key, text, num, origin, value) VALUES (?1, ?2, 1, ?3, ?4, ?5, ?6, ?7)",
                )?;
                let kind = obj.kind.as_str();
                let name = values.id(&tx, "name", &obj.name)?;
                st.execute(params![id.0, kind, "name", obj.name, Option::<f64>::None, Origin::Own.code(), name])?;
                for m in obj.meta.iter().filter(|m| m.key != "name") {
                    let value = values.id(&tx, &m.key, &m.text)?;
                    st.execute(params![id.0, kind, m.key, m.text, m.num, m.origin.code(), value])?;
                }
                note_keys(&tx, std::iter::once("name").chain(obj.meta.iter().map(|m| m.key.as_str())))?;
            }
            link_children(&tx, id, &obj.children, &ids)?;
            ids.push(id);
            made.push(true);
        }
        tx.commit()?;
        Ok(ids.into_iter().zip(made).collect())
    }

    fn find(&self, kind: Option<Kind>, name: &str) -> Result<Option<ObjectInfo>> {
        let kinds: Vec<Kind> = kind.map(|k| vec![k]).unwrap_or(Kind::ALL.to_vec());
        // The name as written, then regardless of case: each by an index (object_by_name,
        // object_by_folded_name), whatever the library's size.
        for folded in [false, true] {
            let mut st = self.conn.prepare_cached(&find_sql(folded))?;
            for k in &kinds {
                if let Some(i) = st.query_row(params![k.as_str(), name], info_row).optional()? {
                    return Ok(Some(i));
                }
            }
        }
        Ok(None)
    }

    fn load(&self, id: ObjectId) -> Result<Object> {
        let Source { info, vrml, channels, children, parents, .. } = self.source(id)?;
        let mut st =
            self.conn.prepare_cached("SELECT idx, parent, type, def, name FROM node WHERE object = ?1 ORDER BY idx")?;
        let nodes = st
            .query_map([id.0], |r| {
                Ok(NodeRow {
                    index: r.get(0)?,
                    parent: r.get(1)?,
                    node_type: r.get(2)?,
                    def: r.get(3)?,
                    name: r.get(4)?,
                })
            })?
            .collect::<rusqlite::Result<_>>()?;
        Ok(Object { info, vrml, nodes, channels, meta: self.meta_of(id)?, children, parents })
    }

    fn source(&self, id: ObjectId) -> Result<Source> {
        let Outline { info, channels, children, parents, .. } = self.outline(id, super::Held::All)?;
        let vrml: String =
            self.conn.prepare_cached("SELECT vrml FROM object WHERE id = ?1")?.query_row([id.0], |r| r.get(0))?;
        let placed = self
            .conn
            .prepare_cached("SELECT child, node FROM contains WHERE parent = ?1")?
            .query_map([id.0], |r| Ok((ObjectId(r.get(0)?), r.get(1)?)))?
            .collect::<rusqlite::Result<_>>()?;
        Ok(Source { info, vrml, channels, children, parents, placed })
    }

    fn outline(&self, id: ObjectId, held: super::Held) -> Result<Outline> {
        let info = self
            .conn
            .prepare_cached(&format!("SELECT {INFO_COLS} FROM object o WHERE o.id = ?1"))?
            .query_row([id.0], info_row)
            .optional()?
            .ok_or_else(|| DbError::Invalid(format!("no object with id {}", id.0)))?;
        let mut st = self.conn.prepare_cached(
            "SELECT interpolator, kind, target, field, keys FROM channel WHERE object = ?1 ORDER BY rowid",
        )?;
        let channels = st
            .query_map([id.0], |r| {
                Ok(ChannelRow {
                    interpolator: r.get(0)?,
                    kind: r.get(1)?,
                    target: r.get(2)?,
                    field: r.get(3)?,
                    keys: r.get(4)?,
                })
            })?
            .collect::<rusqlite::Result<_>>()?;
        let (children, held) = held.read(
            || {
                self.related(
                    &format!("SELECT {INFO_COLS} FROM contains c JOIN object o ON o.id = c.child WHERE c.parent = ?1 ORDER BY o.kind, o.name"),
                    id,
                )
            },
            |most| {
                let mut st = self.conn.prepare_cached(&format!(
                    "SELECT {INFO_COLS} FROM contains c JOIN object o ON o.id = c.child WHERE c.parent = ?1 \
                     ORDER BY c.child LIMIT ?2"
                ))?;
                let first = st.query_map(params![id.0, most as i64], info_row)?.collect::<rusqlite::Result<_>>()?;
                let n: i64 = self
                    .conn
                    .prepare_cached("SELECT COUNT(*) FROM contains WHERE parent = ?1")?
                    .query_row([id.0], |r| r.get(0))?;
                Ok((first, n as usize))
            },
        )?;
        Ok(Outline {
            info,
            channels,
            children,
            held,
            parents: self.related(
                &format!("SELECT {INFO_COLS} FROM contains c JOIN object o ON o.id = c.parent WHERE c.child = ?1 ORDER BY o.kind, o.name"),
                id,
            )?,
        })
    }

    fn list(&self, kind: Option<Kind>) -> Result<Vec<ObjectInfo>> {
        // A kind at a time, each in its order by the index of names regardless of case
        // (object_by_folded_name): a sort of the whole library took longer than reading it.
        let mut st = self.conn.prepare_cached(&list_sql())?;
        let mut out = Vec::new();
        for k in Kind::ALL.into_iter().filter(|k| kind.is_none_or(|want| want == *k)) {
            for r in st.query_map([k.as_str()], info_row)? {
                out.push(r?);
            }
        }
        Ok(out)
    }

    fn meta(&self, id: ObjectId) -> Result<Vec<MetaEntry>> {
        self.meta_of(id)
    }

    fn own_meta(&self, id: ObjectId) -> Result<Vec<MetaEntry>> {
        self.meta_by(OWN_META, id)
    }

    fn names_starting(&self, prefix: &str, most: usize) -> Result<(Vec<String>, usize)> {
        let (from, to) = super::name_range(prefix);
        let (mut names, mut n) = (Vec::new(), 0);
        let mut first = self.conn.prepare_cached(NAMES_STARTING)?;
        let mut count = self.conn.prepare_cached(NAMES_COUNTED)?;
        for k in Kind::ALL {
            let found = first.query_map(params![k.as_str(), from, to, most as i64], |r| r.get::<_, String>(0))?;
            names.extend(found.collect::<rusqlite::Result<Vec<_>>>()?);
            n += count.query_row(params![k.as_str(), from, to], |r| r.get::<_, i64>(0))? as usize;
        }
        names.truncate(most);
        Ok((names, n))
    }

    fn list_first(&self, kind: Kind, limit: usize) -> Result<Vec<ObjectInfo>> {
        let mut st = self.conn.prepare_cached(&format!("{} LIMIT ?2", list_sql()))?;
        let rows = st.query_map(params![kind.as_str(), limit.min(i64::MAX as usize) as i64], info_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn listing(&self, kind: Option<Kind>) -> Result<Vec<(ObjectInfo, super::meta::Shown)>> {
        // What each shows is kept in its row and in the index of the listing's order: one pass over
        // that index a kind.
        let mut st = self.conn.prepare_cached(&shown_list_sql())?;
        let mut out = Vec::new();
        for k in Kind::ALL.into_iter().filter(|k| kind.is_none_or(|want| want == *k)) {
            let mut rows = st.query([k.as_str()])?;
            while let Some(r) = rows.next()? {
                let shown = super::meta::Shown::decode(r.get_ref(6)?.as_str().unwrap_or(""));
                out.push((info_row(r)?, shown));
            }
        }
        Ok(out)
    }

    fn info(&self, id: ObjectId) -> Result<ObjectInfo> {
        self.infos(&[id])?.remove(&id).ok_or_else(|| DbError::Invalid(format!("no object has the id {}", id.0)))
    }

    fn history(&self, kind: Kind, name: &str) -> Result<Vec<ObjectInfo>> {
        let mut st = self.conn.prepare_cached(&format!(
            "SELECT {INFO_COLS} FROM object o WHERE o.kind = ?1 AND o.name = ?2 ORDER BY o.version"
        ))?;
        let rows = st.query_map(params![kind.as_str(), name], info_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn remove(&mut self, kind: Option<Kind>, name: &str) -> Result<usize> {
        let tx = self.write()?;
        let n = tx.execute(
            "DELETE FROM object WHERE name = ?1 AND (?2 IS NULL OR kind = ?2)",
            params![name, kind.map(|k| k.as_str())],
        )?;
        tx.commit()?;
        Ok(n)
    }

    fn query(&self, q: &Query) -> Result<Vec<Hit>> {
        super::rank::answer(self, q, self, |ids| self.infos(ids))
    }

    fn weights(&self) -> Result<Vec<(String, f64)>> {
        let mut st = self.conn.prepare_cached("SELECT attribute, weight FROM weight ORDER BY attribute")?;
        let rows = st.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn set_attribute(&mut self, id: ObjectId, key: &str, value: Option<&str>) -> Result<()> {
        let (key, entry) = super::rank::attribute_change(key, value)?;
        let info =
            self.infos(&[id])?.remove(&id).ok_or_else(|| DbError::Invalid(format!("no object with id {}", id.0)))?;
        let derived: bool = self.conn.query_row(
            "SELECT EXISTS (SELECT 1 FROM meta WHERE object = ?1 AND key = ?2 AND origin = 1)",
            params![id.0, key],
            |r| r.get(0),
        )?;
        if derived {
            return Err(super::rank::derived(&key, &info.name));
        }
        let tx = self.write()?;
        tx.execute("DELETE FROM meta WHERE object = ?1 AND key = ?2 AND origin = 0", params![id.0, key])?;
        if let Some(e) = &entry {
            let value = Values::default().id(&tx, &key, &e.text)?;
            tx.execute(
                "INSERT INTO meta (object, kind, live, key, text, num, origin, value) \
                 SELECT id, kind, latest, ?2, ?3, ?4, 0, ?5 FROM object WHERE id = ?1",
                params![id.0, key, e.text, e.num, value],
            )?;
            note_keys(&tx, [key.as_str()])?;
        }
        keep_shown(&tx, Some(&[id.0]))?;
        // Up through the containers, each after everything it contains, so that each takes the key
        // anew from its children as linking them did.
        for parent in super::rank::containers_bottom_up(id, |at| parents_in(&tx, at))? {
            tx.execute("DELETE FROM meta WHERE object = ?1 AND key = ?2 AND origin = 2", params![parent.0, key])?;
            tx.execute(
                "INSERT INTO meta (object, kind, live, key, text, num, origin, via, value) \
                 SELECT c.parent, o.kind, o.latest, m.key, m.text, m.num, 2, c.child, m.value \
                 FROM contains c JOIN meta m ON m.object = c.child JOIN object o ON o.id = c.parent \
                 WHERE c.parent = ?1 AND m.key = ?2 ORDER BY c.child, m.rowid",
                params![parent.0, key],
            )?;
        }
        tx.commit()?;
        Ok(())
    }

    fn set_weight(&mut self, attribute: &str, weight: f64) -> Result<()> {
        super::rank::check_weight(self.attributes()?, attribute, weight)?;
        let tx = self.write()?;
        tx.execute(
            "INSERT INTO weight (attribute, weight) VALUES (?1, ?2) ON CONFLICT (attribute) DO UPDATE SET weight = ?2",
            params![attribute, weight],
        )?;
        tx.commit()?;
        Ok(())
    }

    fn attributes(&self) -> Result<Vec<String>> {
        let mut st = self.conn.prepare_cached("SELECT key FROM meta_key")?;
        let keys = st.query_map([], |r| r.get::<_, String>(0))?.collect::<rusqlite::Result<_>>()?;
        Ok(super::rank::attributes(keys))
    }

    fn dump(&self, sink: &mut dyn FnMut(super::copy::Row) -> Result<()>) -> Result<()> {
        super::copy::dump_sqlite(&self.conn, sink)
    }

    fn restore(&mut self, replace: bool) -> Result<Box<dyn super::copy::Restore + '_>> {
        let tx = self.write()?;
        Ok(Box::new(super::copy::SqliteRestore::begin(tx, replace)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What SQLite plans for `sql`: each step's detail.
    fn plan(store: &SqliteStore, sql: &str) -> Vec<String> {
        let mut st = store.conn.prepare(&format!("EXPLAIN QUERY PLAN {sql}")).unwrap();
        let mut rows = st.raw_query();
        let mut out = Vec::new();
        while let Some(r) = rows.next().unwrap() {
            out.push(r.get::<_, String>(3).unwrap());
        }
        out
    }

    #[test]
    fn a_name_is_found_by_an_index_as_written_and_regardless_of_case() {
        let dir = tempfile::tempdir().unwrap();
        let store = SqliteStore::open(&dir.path().join("p.db"), true).unwrap();
        for (folded, index) in [(false, "object_by_name"), (true, "object_by_folded_name")] {
            let steps = plan(&store, &find_sql(folded));
            assert!(steps.iter().any(|s| s.contains(index)), "folded {folded}: {steps:?}");
            assert!(!steps.iter().any(|s| s.starts_with("SCAN")), "a scan of every object: {steps:?}");
        }
    }

    /// Issue 29: a ranked query, a listing and who an object is read by an index, never every row of
    /// a table (the one pass a listing of the whole library makes is over its own index).
    #[test]
    fn every_read_of_a_query_or_a_listing_is_by_an_index() {
        let dir = tempfile::tempdir().unwrap();
        let mut store = SqliteStore::open(&dir.path().join("p.db"), true).unwrap();
        crate::sample::seed(&mut store).unwrap();
        let mut statements = rank::statements();
        statements.extend([
            list_sql(),
            format!("{} LIMIT ?2", list_sql()),
            listing_sql(true),
            NAMES_STARTING.to_string(),
            NAMES_COUNTED.to_string(),
            OWN_META.to_string(),
            format!("SELECT {INFO_COLS} FROM object o WHERE o.id = ?1"),
        ]);
        for sql in &statements {
            let steps = plan(&store, sql);
            // A scan of a subquery's few rows is no scan of a table.
            let scans: Vec<&String> =
                steps.iter().filter(|s| s.starts_with("SCAN") && !s.starts_with("SCAN (")).collect();
            assert!(scans.is_empty(), "{sql}: {steps:?}");
            assert!(steps.iter().any(|s| s.contains("INDEX") || s.contains("PRIMARY KEY")), "{sql}: {steps:?}");
        }
        let whole = plan(&store, &listing_sql(false));
        assert_eq!(whole, ["SCAN meta USING COVERING INDEX meta_listed"], "{whole:?}");
        for sql in [NAMES_STARTING, NAMES_COUNTED] {
            let range = plan(&store, sql);
            assert!(range.iter().any(|s| s.contains("name>? AND name<?")), "a range of names: {range:?}");
        }
        for sql in [list_sql(), shown_list_sql()] {
            let kind = plan(&store, &sql);
            assert_eq!(kind, ["SEARCH o USING COVERING INDEX object_by_folded_name (kind=? AND latest=?)"], "{kind:?}");
        }
    }

    /// A library of schema 5 gets what a listing shows of each object written into its row when it is
    /// first opened, the same as its metadata says.
    #[test]
    fn a_version_5_library_lists_as_its_metadata_says() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.db");
        let mut store = SqliteStore::open(&path, true).unwrap();
        crate::sample::seed(&mut store).unwrap();
        let before = store.listing(None).unwrap();
        assert!(before.iter().any(|(_, s)| s.iter().count() > 1));
        store
            .conn
            .execute_batch(
                "DROP INDEX object_by_folded_name;
                 CREATE INDEX object_by_folded_name ON object (kind, latest, name COLLATE NOCASE, name, version, created);
                 ALTER TABLE object DROP COLUMN shown;
                 PRAGMA user_version = 5;",
            )
            .unwrap();
        drop(store);
        let store = SqliteStore::open(&path, false).unwrap();
        let schema: i64 = store.conn.query_row("PRAGMA user_version", [], |r| r.get(0)).unwrap();
        assert_eq!(schema, 6);
        assert_eq!(store.listing(None).unwrap(), before);
        for (o, shown) in &before {
            assert_eq!(*shown, super::super::meta::Shown::of(&store.own_meta(o.id).unwrap()), "{}", o.name);
        }
    }
}

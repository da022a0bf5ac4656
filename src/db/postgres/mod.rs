//! The [`Store`] on a PostgreSQL server (the `postgres` crate): a studio's library, shared by users on
//! many machines. The same tables as the SQLite store's, in PostgreSQL's types, and the same indexes
//! serve ranked queries ([`crate::db::lookup`]); the `generation` counter says when another client
//! wrote.
//!
//! A write is one transaction; the newest version of a name is unique (a partial unique index), so
//! two clients storing the same name at once cannot both make "the newest": the second waits for the
//! first and then stores the next version, or fails whole.

use std::cell::RefCell;
use std::collections::HashMap;

use ::postgres::error::SqlState;
use ::postgres::{IsolationLevel, Row};

mod prepared;
mod put;
mod rank;
mod values;
use prepared::{Prepared, PreparedTx};
pub(crate) use put::insert_channels;
pub(crate) use values::Values;

use super::meta::{MetaEntry, Origin};
use super::query::Query;
use super::{
    ChannelRow, ChildRef, DbError, Expect, Hit, Kind, NewObject, NodeRow, Object, ObjectId, ObjectInfo, Outline,
    Result, Source, Store,
};

/// One version of the schema: what brings a database from the version before to this one, what
/// fills what it adds, and the indexes made after.
struct Migration {
    sql: &'static str,
    then: Option<fn(&mut ::postgres::Transaction) -> Result<()>>,
    indexes: &'static str,
}

impl Migration {
    const fn sql(sql: &'static str) -> Migration {
        Migration { sql, then: None, indexes: "" }
    }
}

/// The schema, one entry a version: what brings a database from the version before to this one.
const MIGRATIONS: &[Migration] = &[
    Migration::sql(
        r#"
CREATE TABLE object (
    id BIGSERIAL PRIMARY KEY,
    kind TEXT NOT NULL CHECK (kind IN ('scene', 'model', 'motion')),
    name TEXT NOT NULL,
    version INTEGER NOT NULL CHECK (version >= 1),
    latest BOOLEAN NOT NULL DEFAULT TRUE,
    vrml TEXT NOT NULL,
    created DOUBLE PRECISION NOT NULL,
    -- Who stored it (the server's user, and the client's user and host), for the conflict message.
    stored_by TEXT NOT NULL DEFAULT '',
    UNIQUE (kind, name, version)
);
CREATE INDEX object_by_name ON object (name, kind, latest);
CREATE INDEX object_latest ON object (kind, latest);
CREATE UNIQUE INDEX object_one_newest ON object (kind, name) WHERE latest;

CREATE TABLE contains (
    parent BIGINT NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    child BIGINT NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    node TEXT,
    PRIMARY KEY (parent, child)
);
CREATE INDEX contains_child ON contains (child);

CREATE TABLE node (
    object BIGINT NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    parent INTEGER,
    type TEXT NOT NULL,
    def TEXT,
    name TEXT,
    PRIMARY KEY (object, idx)
);

CREATE TABLE channel (
    id BIGSERIAL PRIMARY KEY,
    object BIGINT NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    interpolator TEXT NOT NULL,
    kind TEXT NOT NULL,
    target TEXT NOT NULL,
    field TEXT NOT NULL,
    keys INTEGER NOT NULL
);
CREATE INDEX channel_object ON channel (object);

CREATE TABLE meta (
    id BIGSERIAL PRIMARY KEY,
    object BIGINT NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    kind TEXT NOT NULL,
    live BOOLEAN NOT NULL,
    key TEXT NOT NULL,
    text TEXT NOT NULL,
    num DOUBLE PRECISION,
    origin SMALLINT NOT NULL CHECK (origin IN (0, 1, 2)),
    via BIGINT REFERENCES object (id) ON DELETE CASCADE
);
CREATE INDEX meta_object ON meta (object, key);
CREATE INDEX meta_via ON meta (via) WHERE via IS NOT NULL;
CREATE INDEX meta_live ON meta (kind) WHERE live;

CREATE TABLE meta_key (key TEXT PRIMARY KEY);

CREATE TABLE weight (
    attribute TEXT PRIMARY KEY,
    weight DOUBLE PRECISION NOT NULL CHECK (weight >= 0)
);
INSERT INTO weight (attribute, weight) VALUES
    ('name', 3), ('category', 2), ('keywords', 1.5), ('type', 1.5), ('color', 1), ('size', 1), ('duration', 1);

-- Every write transaction adds one: a client's in-memory index is stale when it differs.
CREATE TABLE generation (n BIGINT NOT NULL);
INSERT INTO generation (n) VALUES (0);
"#,
    ),
    // A name looked up regardless of case (`find`'s second try, what every name an import stores goes
    // through) by an index, not a scan of every object.
    Migration::sql("CREATE INDEX object_by_lower_name ON object (kind, lower(name)) WHERE latest;"),
    // A new library's first import into it took seven times the next one's, growing with the square
    // of its size: planned on tables the server had never measured, the lookups of one name's newest
    // version (its version, the rows it retires) went by this index of every newest object of a
    // kind, read whole for each name stored. Every lookup it served has a narrower index (by name,
    // or by kind and folded name for a listing).
    Migration::sql("DROP INDEX IF EXISTS object_latest;"),
    // An object's own and derived rows, without those carried up into it (a scene of 20,000 models
    // carries 280,000): what a listing and `show` read of it.
    Migration::sql("CREATE INDEX meta_own ON meta (object, id) INCLUDE (key, text, num) WHERE origin <> 2;"),
    // What a ranked query reads by an index instead of every metadata row, as SQLite's schema 4 (issue
    // 29: each client read every newest row into memory, seconds a query at 100,000 objects): each
    // attribute's distinct values in lower case, the trigrams of those with a letter, each row's
    // value; the newest rows by value, and by kind and attribute in order of number. A value is
    // unique by its hash: a text may be longer than an index entry may be. The indexes of rows are
    // made after the rows have their values (one sort each), and the index the in-memory read took
    // goes.
    Migration {
        sql: r#"
CREATE TABLE meta_value (
    id BIGSERIAL PRIMARY KEY,
    key TEXT NOT NULL,
    folded TEXT NOT NULL,
    grams BOOLEAN NOT NULL
);
CREATE UNIQUE INDEX meta_value_of ON meta_value (key, md5(folded));
CREATE INDEX meta_value_bare ON meta_value (key) WHERE NOT grams;
CREATE TABLE meta_gram (
    key TEXT NOT NULL,
    gram TEXT NOT NULL,
    value BIGINT NOT NULL,
    PRIMARY KEY (key, gram, value)
);
ALTER TABLE meta ADD COLUMN value BIGINT;
"#,
        then: Some(values::fill),
        indexes: r#"
CREATE INDEX meta_by_value ON meta (value, kind, object) WHERE live;
CREATE INDEX meta_by_key ON meta (kind, key, num, object) WHERE live;
DROP INDEX IF EXISTS meta_live;
"#,
    },
    // A listing in its order from an index (a sort of the whole library's names spilled to disk), and
    // the rows it shows from one of their own (300,000 of 1.4 million own rows at 100,000 objects).
    // Names in order of their bytes, as SQLite orders them, whatever the server's locale. No index
    // holds a row's text: an index entry holds a third of a page at most, and a value longer than
    // that (a description of a few kilobytes) could not be stored (meta_own held it, and is made
    // again without it).
    Migration::sql(
        r#"
CREATE INDEX object_listing ON object (kind, (lower(name) COLLATE "C"), (name COLLATE "C"))
    INCLUDE (id, version, created) WHERE latest;
CREATE INDEX meta_listed ON meta (object, id)
    WHERE origin <> 2 AND key IN ('category', 'type', 'size', 'duration', 'joints');
DROP INDEX meta_own;
CREATE INDEX meta_own ON meta (object, id) WHERE origin <> 2;
"#,
    ),
    // What a listing shows of each object kept in its row (`meta::Shown::encode`), so that a listing
    // reads one row an object where it read 300,000 metadata rows besides at 100,000 objects. Not in
    // an index: a value may be longer than an index entry may be.
    Migration { sql: "ALTER TABLE object ADD COLUMN shown TEXT;", then: Some(fill_shown), indexes: "" },
];

fn fill_shown(tx: &mut ::postgres::Transaction) -> Result<()> {
    keep_shown(tx, None)
}

/// Writes into the rows of objects `ids` (every object's for None) what a listing shows of them, from
/// their metadata: after a write that adds or removes own rows of an object already stored.
pub(crate) fn keep_shown(tx: &mut impl values::Sql, ids: Option<&[i64]>) -> Result<()> {
    let ids: Vec<i64> = match ids {
        Some(ids) => ids.to_vec(),
        None => tx.rows("SELECT id FROM object", &[])?.iter().map(|r| r.get(0)).collect(),
    };
    let mut shown = super::meta::Listings::new(ids.iter().copied());
    for r in tx.rows(&listing_sql(true), &[&ids])? {
        shown.take(r.get(0), r.get(1), r.get(2), r.get(3));
    }
    let texts: Vec<String> = shown.shown().map(super::meta::Shown::into_encoded).collect();
    tx.run(
        "UPDATE object SET shown = u.s FROM UNNEST($1::bigint[], $2::text[]) AS u(i, s) WHERE object.id = u.i",
        &[&ids, &texts],
    )?;
    Ok(())
}

/// A name ($2) as the lookups of a kind's newest object of it say it: the name itself, and its folded
/// form too, so that whatever the server's estimates (on a new library, tables it has never
/// measured, growing within the import's transaction), every index it may choose narrows to the
/// name. Without the folded form it could take the index of folded names for its kind alone and
/// read every newest object of the kind for each name an import stores: an import into a new
/// library grew with the square of its size.
const NEWEST_NAMED: &str = "name = $2 AND lower(name) = lower($2)";

/// The newest objects of a kind ($1) in a listing's order, the first $2 of them where `first`: by
/// name regardless of case, then as written, both by their bytes (as SQLite's NOCASE and binary
/// orders, and not the server's locale), from object_listing.
fn list_sql(first: bool) -> String {
    format!(
        "SELECT {INFO_COLS} FROM object o WHERE o.latest AND o.kind = $1 \
         ORDER BY lower(o.name) COLLATE \"C\", o.name COLLATE \"C\"{}",
        if first { " LIMIT $2" } else { "" }
    )
}

/// [`list_sql`] with what a listing shows of each (`shown`) after the columns of INFO_COLS.
fn shown_list_sql() -> String {
    list_sql(false).replace(" FROM object o", ", o.shown FROM object o")
}

/// What a listing shows of the objects $1, or of every object: the rows meta_listed holds. Its keys
/// are written out, as the server uses a partial index only where it can prove the statement's
/// condition implies the index's.
fn listing_sql(some: bool) -> String {
    let keys = super::meta::listed_in_sql();
    let which = if some { "object = ANY($1) AND " } else { "" };
    format!("SELECT object, key, text, id FROM meta WHERE {which}origin <> 2 AND key IN ({keys})")
}

/// The newest object of a kind ($1) and name ($2), the name as written or regardless of case.
fn find_sql(exact: bool) -> String {
    if exact {
        return format!("SELECT {INFO_COLS} FROM object o WHERE o.kind = $1 AND o.latest AND {NEWEST_NAMED}");
    }
    // Of the names that differ only in case, the first: found first, then ordered. Planned with the
    // LIMIT, the server would walk every name of the kind in order, betting on an early match, which
    // a new name (each an import stores) never gives.
    format!(
        "WITH hit AS MATERIALIZED (SELECT {INFO_COLS} FROM object o \
         WHERE o.kind = $1 AND o.latest AND lower(o.name) = lower($2)) \
         SELECT * FROM hit ORDER BY name LIMIT 1"
    )
}

/// The schema version this build writes.
pub fn latest_version() -> i64 {
    MIGRATIONS.len() as i64
}

/// A library URL: `postgres://` or `postgresql://`.
pub fn is_url(s: &str) -> bool {
    s.starts_with("postgres://") || s.starts_with("postgresql://")
}

/// The URL as it may be shown: without its password.
pub fn shown(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => {
            let user = &url[scheme + 3..at];
            let user = user.split(':').next().unwrap_or(user);
            format!("{}{user}@{}", &url[..scheme + 3], &url[at + 1..])
        }
        _ => url.to_string(),
    }
}

pub struct PgStore {
    client: RefCell<Prepared>,
    url: String,
    /// Whether this open made the schema (the database had never held a library).
    made_now: bool,
    /// Who this client is, as stored with each version it writes.
    by: String,
}

const INFO_COLS: &str = "o.id, o.kind, o.name, o.version, o.latest, o.created";
/// How many columns INFO_COLS names.
const INFO_COUNT: usize = 6;

fn info_row(r: &Row) -> ObjectInfo {
    let kind: String = r.get(1);
    ObjectInfo {
        id: ObjectId(r.get(0)),
        kind: Kind::parse(&kind).unwrap_or(Kind::Model),
        name: r.get(2),
        version: r.get::<_, i32>(3) as u32,
        latest: r.get(4),
        created: r.get(5),
    }
}

fn now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

/// Who this client is, as the conflict message names a writer: the server's user, and the
/// client's user and host.
fn client_name(server_user: &str) -> String {
    match super::writer() {
        w if w.is_empty() => server_user.to_string(),
        w => format!("{server_user} ({w})"),
    }
}

/// What went wrong connecting, said so that the user can act on it.
fn connect_error(url: &str, e: ::postgres::Error) -> DbError {
    let at = shown(url);
    let message = match e.code() {
        Some(c) if *c == SqlState::INVALID_PASSWORD || *c == SqlState::INVALID_AUTHORIZATION_SPECIFICATION => format!(
            "{at}: the server refused the user name or password; check the user and password in the URL (postgres://USER:PASSWORD@HOST/DB)"
        ),
        Some(c) if *c == SqlState::INVALID_CATALOG_NAME => {
            let db = url.rsplit('/').next().unwrap_or("").split('?').next().unwrap_or("");
            format!("{at}: the server has no database {db}; create it first (createdb {db}, or CREATE DATABASE {db})")
        }
        Some(_) => format!("{at}: {}", e.as_db_error().map(|d| d.message().to_string()).unwrap_or(e.to_string())),
        None => {
            let refused = std::error::Error::source(&e)
                .and_then(|s| s.downcast_ref::<std::io::Error>())
                .is_some_and(|io| io.kind() == std::io::ErrorKind::ConnectionRefused);
            if refused {
                format!(
                    "{at}: no PostgreSQL server answers there (connection refused): is it running, on that host and port?"
                )
            } else {
                format!("{at}: cannot connect: {e}")
            }
        }
    };
    DbError::Server(message)
}

impl From<::postgres::Error> for DbError {
    fn from(e: ::postgres::Error) -> DbError {
        match e.as_db_error() {
            Some(d) => DbError::Server(format!("the server said: {}", d.message())),
            None => DbError::Server(format!("the connection to the server failed: {e}")),
        }
    }
}

impl PgStore {
    /// Connects to the library at `url` and brings its schema up to date (made on first use). A
    /// database of a newer schema is refused before anything is written to it.
    pub fn open(url: &str) -> Result<PgStore> {
        PgStore::connect(url, true)
    }

    /// [`PgStore::open`] of a database that holds a library already: one animdb never used is
    /// refused and left as it is.
    pub fn open_existing(url: &str) -> Result<PgStore> {
        PgStore::connect(url, false)
    }

    fn connect(url: &str, create: bool) -> Result<PgStore> {
        let mut client = prepared::connect(url).map_err(|e| connect_error(url, e))?;
        // A library at this build's schema, as nearly every open finds it: who this client is and
        // the version in one round trip (a command's own reads are a few more), without the lock
        // and the checks a migration takes.
        if let Ok(messages) = client.simple_query("SELECT current_user, version FROM animdb_schema") {
            let row = messages.iter().find_map(|m| match m {
                ::postgres::SimpleQueryMessage::Row(r) => Some((r.get(0)?.to_string(), r.get(1)?.parse::<i64>().ok()?)),
                _ => None,
            });
            if let Some((server_user, _)) = row.filter(|(_, v)| *v == latest_version()) {
                let by = client_name(&server_user);
                let client = RefCell::new(Prepared::new(client, url));
                return Ok(PgStore { client, url: url.to_string(), made_now: false, by });
            }
        }
        let found = {
            let mut tx = client.transaction()?;
            if !create && tx.query_one("SELECT to_regclass('animdb_schema') IS NULL", &[])?.get(0) {
                return Err(DbError::Invalid(format!(
                    "{}: this database holds no animdb library (animdb has never used it)",
                    shown(url)
                )));
            }
            // One client migrates at a time; the others wait here and then find it done.
            tx.execute("SELECT pg_advisory_xact_lock(7401001)", &[])?;
            tx.execute("CREATE TABLE IF NOT EXISTS animdb_schema (version BIGINT NOT NULL)", &[])?;
            let found: i64 = match tx.query_opt("SELECT version FROM animdb_schema", &[])? {
                Some(r) => r.get(0),
                None => {
                    tx.execute("INSERT INTO animdb_schema (version) VALUES (0)", &[])?;
                    0
                }
            };
            if found > latest_version() {
                return Err(DbError::TooNew { path: shown(url), found, supported: latest_version() });
            }
            for (k, m) in MIGRATIONS.iter().enumerate().skip(found as usize) {
                tx.batch_execute(m.sql)?;
                if let Some(fill) = m.then {
                    fill(&mut tx)?;
                }
                tx.batch_execute(m.indexes)?;
                tx.execute("UPDATE animdb_schema SET version = $1", &[&(k as i64 + 1)])?;
            }
            tx.commit()?;
            found
        };
        let server_user: String = client.query_one("SELECT current_user", &[])?.get(0);
        let by = client_name(&server_user);
        Ok(PgStore { client: RefCell::new(Prepared::new(client, url)), url: url.to_string(), made_now: found == 0, by })
    }

    pub fn made_now(&self) -> bool {
        self.made_now
    }

    /// The schema version the library is at.
    pub fn schema_version(&self) -> Result<i64> {
        Ok(self.client.borrow_mut().query_one("SELECT version FROM animdb_schema", &[])?.get(0))
    }

    /// The library's URL, without its password.
    pub fn url(&self) -> String {
        shown(&self.url)
    }

    /// The URL as given, password and all: for opening the library again in this process.
    pub fn full_url(&self) -> &str {
        &self.url
    }

    /// A number that changes whenever any client commits a write: what the application watches to
    /// show other users' changes.
    pub fn data_version(&self) -> Result<i64> {
        Ok(self.client.borrow_mut().query_one("SELECT n FROM generation", &[])?.get(0))
    }

    /// An object's metadata rows that meet `cond` besides, in the order they were stored.
    fn meta_where(&self, cond: &str, id: ObjectId) -> Result<Vec<MetaEntry>> {
        let sql = format!("SELECT key, text, num, origin FROM meta WHERE object = $1 {cond} ORDER BY id");
        Ok(self.client.borrow_mut().query(&sql, &[&id.0])?.iter().map(meta_row).collect())
    }

    fn infos(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, ObjectInfo>> {
        let raw: Vec<i64> = ids.iter().map(|i| i.0).collect();
        let rows = self
            .client
            .borrow_mut()
            .query(&format!("SELECT {INFO_COLS} FROM object o WHERE o.id = ANY($1)"), &[&raw])?;
        Ok(rows.iter().map(|r| (ObjectId(r.get(0)), info_row(r))).collect())
    }

    fn related(&self, sql: &str, id: ObjectId) -> Result<Vec<ObjectInfo>> {
        Ok(self.client.borrow_mut().query(sql, &[&id.0])?.iter().map(info_row).collect())
    }

    /// A write transaction: every one counts in `generation`, so other clients see it.
    fn write(&mut self) -> Result<PreparedTx<'_>> {
        let mut tx = self.client.get_mut().transaction()?;
        tx.execute("UPDATE generation SET n = n + 1", &[])?;
        Ok(tx)
    }
}

fn parents_in(tx: &mut PreparedTx, id: ObjectId) -> Result<Vec<ObjectId>> {
    Ok(tx.query("SELECT parent FROM contains WHERE child = $1", &[&id.0])?.iter().map(|r| ObjectId(r.get(0))).collect())
}

fn note_keys<'k>(tx: &mut PreparedTx, keys: impl IntoIterator<Item = &'k str>) -> Result<()> {
    let mut seen: Vec<&str> = keys.into_iter().collect();
    seen.sort_unstable();
    seen.dedup();
    tx.execute("INSERT INTO meta_key (key) SELECT * FROM UNNEST($1::text[]) ON CONFLICT DO NOTHING", &[&seen])?;
    Ok(())
}

fn same_own_meta(tx: &mut PreparedTx, id: ObjectId, meta: &[MetaEntry]) -> Result<bool> {
    let rows = tx.query("SELECT key, text FROM meta WHERE object = $1 AND origin = 0 AND key <> 'name'", &[&id.0])?;
    Ok(super::rank::same_own(rows.iter().map(|r| (r.get(0), r.get(1))).collect(), meta))
}

fn link_children(
    tx: &mut PreparedTx,
    id: ObjectId,
    children: &[(ChildRef, Option<String>)],
    batch_ids: &[ObjectId],
) -> Result<()> {
    let mut ids = Vec::with_capacity(children.len());
    let mut nodes = Vec::with_capacity(children.len());
    for (child, node) in children {
        ids.push(match child {
            ChildRef::Stored(c) => c.0,
            ChildRef::Batch(k) if *k < batch_ids.len() => batch_ids[*k].0,
            ChildRef::Batch(k) => return Err(DbError::Invalid(format!("batch child {k} comes after its container"))),
        });
        nodes.push(node.as_deref());
    }
    if ids.is_empty() {
        return Ok(());
    }
    // One statement for all of them (a round trip each was most of a scene's store): the children
    // not linked before are linked, the first place of each kept, and their metadata carried up
    // child by child in the children's order, each child's by key (as both stores keep it).
    tx.execute(
        "WITH u AS (SELECT c, n, k FROM UNNEST($2::bigint[], $3::text[]) WITH ORDINALITY AS u(c, n, k) WHERE c <> $1), \
         linked AS (INSERT INTO contains (parent, child, node) SELECT $1, c, n FROM u ORDER BY k \
                    ON CONFLICT DO NOTHING RETURNING child), \
         first AS (SELECT c, MIN(k) AS k FROM u GROUP BY c) \
         INSERT INTO meta (object, kind, live, key, text, num, origin, via, value) \
         SELECT $1, o.kind, o.latest, m.key, m.text, m.num, 2, m.object, m.value \
         FROM linked l JOIN first f ON f.c = l.child JOIN meta m ON m.object = l.child JOIN object o ON o.id = $1 \
         ORDER BY f.k, m.key COLLATE \"C\", m.id",
        &[&id.0, &ids, &nodes],
    )?;
    Ok(())
}

fn meta_row(r: &Row) -> MetaEntry {
    MetaEntry { key: r.get(0), text: r.get(1), num: r.get(2), origin: Origin::from_code(r.get::<_, i16>(3) as i64) }
}

impl Store for PgStore {
    fn put_batch_made(&mut self, batch: Vec<NewObject>, expect: Option<&Expect>) -> Result<Vec<(ObjectId, bool)>> {
        let by = self.by.clone();
        let mut tx = self.write()?;
        if let Some(e) = expect {
            // The newest row is locked first: a writer of the same name waits here for this one, and
            // then reads (anew, as READ COMMITTED does for each statement) what that one stored.
            tx.query(
                &format!("SELECT 1 FROM object WHERE kind = $1 AND {NEWEST_NAMED} AND latest FOR UPDATE"),
                &[&e.kind.as_str(), &e.name],
            )?;
            let newest = tx.query_opt(
                &format!(
                    "SELECT version, created, stored_by FROM object WHERE kind = $1 AND {NEWEST_NAMED} AND latest"
                ),
                &[&e.kind.as_str(), &e.name],
            )?;
            if let Some(r) = newest.filter(|r| r.get::<_, i32>(0) as u32 > e.version) {
                return Err(DbError::Conflict {
                    kind: e.kind,
                    name: e.name.clone(),
                    read: e.version,
                    version: r.get::<_, i32>(0) as u32,
                    created: r.get(1),
                    by: r.get(2),
                });
            }
        }
        let mut ids: Vec<ObjectId> = Vec::with_capacity(batch.len());
        let mut made: Vec<bool> = Vec::with_capacity(batch.len());
        // Each object's own rows, its name first, and their values: those of the whole batch at once
        // (a statement an object was a round trip each).
        let owns: Vec<Vec<MetaEntry>> = batch
            .iter()
            .map(|obj| {
                std::iter::once(MetaEntry::text("name", obj.name.clone(), Origin::Own))
                    .chain(obj.meta.iter().filter(|m| m.key != "name").cloned())
                    .collect()
            })
            .collect();
        let pairs: Vec<(&str, &str)> = owns.iter().flatten().map(|m| (m.key.as_str(), m.text.as_str())).collect();
        let values = values::Values::default().ids(&mut tx, &pairs)?;
        let mut at = 0;
        let puts: Vec<put::Put> = batch
            .iter()
            .zip(&owns)
            .map(|(obj, own)| {
                at += own.len();
                put::Put { obj, own, values: &values[at - own.len()..at] }
            })
            .collect();
        let stored = put::store(&mut tx, &puts, &by)?;
        // Then what each holds, in the batch's order: an object's children come before it, their
        // own carried-up rows with them.
        for (obj, (id, m)) in batch.iter().zip(stored) {
            link_children(&mut tx, id, &obj.children, &ids)?;
            ids.push(id);
            made.push(m);
        }
        tx.commit().map_err(|e| match e.code() {
            Some(c) if *c == SqlState::UNIQUE_VIOLATION => DbError::Invalid(
                "another client stored one of these names at the same moment: nothing was stored; try again".into(),
            ),
            _ => e.into(),
        })?;
        Ok(ids.into_iter().zip(made).collect())
    }

    fn find(&self, kind: Option<Kind>, name: &str) -> Result<Option<ObjectInfo>> {
        let kinds: Vec<Kind> = kind.map(|k| vec![k]).unwrap_or(Kind::ALL.to_vec());
        let mut client = self.client.borrow_mut();
        // The name as written, then regardless of case: each by an index (object_by_name,
        // object_by_lower_name), whatever the library's size.
        for exact in [true, false] {
            let sql = find_sql(exact);
            for k in &kinds {
                if let Some(r) = client.query_opt(&sql, &[&k.as_str(), &name])? {
                    return Ok(Some(info_row(&r)));
                }
            }
        }
        Ok(None)
    }

    fn load(&self, id: ObjectId) -> Result<Object> {
        let Source { info, vrml, channels, children, parents, .. } = self.source(id)?;
        let rows = self
            .client
            .borrow_mut()
            .query("SELECT idx, parent, type, def, name FROM node WHERE object = $1 ORDER BY idx", &[&id.0])?;
        let nodes = rows
            .iter()
            .map(|r| NodeRow {
                index: r.get::<_, i32>(0) as u32,
                parent: r.get::<_, Option<i32>>(1).map(|p| p as u32),
                node_type: r.get(2),
                def: r.get(3),
                name: r.get(4),
            })
            .collect();
        Ok(Object { info, vrml, nodes, channels, meta: self.meta(id)?, children, parents })
    }

    fn source(&self, id: ObjectId) -> Result<Source> {
        let Outline { info, channels, children, parents, .. } = self.outline(id, super::Held::All)?;
        let mut client = self.client.borrow_mut();
        let vrml: String = client.query_one("SELECT vrml FROM object WHERE id = $1", &[&id.0])?.get(0);
        let placed = client
            .query("SELECT child, node FROM contains WHERE parent = $1", &[&id.0])?
            .iter()
            .map(|r| (ObjectId(r.get(0)), r.get(1)))
            .collect();
        Ok(Source { info, vrml, channels, children, parents, placed })
    }

    fn outline(&self, id: ObjectId, held: super::Held) -> Result<Outline> {
        let info = {
            let mut client = self.client.borrow_mut();
            let row = client
                .query_opt(&format!("SELECT {INFO_COLS} FROM object o WHERE o.id = $1"), &[&id.0])?
                .ok_or_else(|| DbError::Invalid(format!("no object with id {}", id.0)))?;
            info_row(&row)
        };
        let channels = self
            .client
            .borrow_mut()
            .query(
                "SELECT interpolator, kind, target, field, keys FROM channel WHERE object = $1 ORDER BY id",
                &[&id.0],
            )?
            .iter()
            .map(|r| ChannelRow {
                interpolator: r.get(0),
                kind: r.get(1),
                target: r.get(2),
                field: r.get(3),
                keys: r.get::<_, i32>(4) as u32,
            })
            .collect();
        let (children, held) = held.read(
            || {
                self.related(
                    &format!("SELECT {INFO_COLS} FROM contains c JOIN object o ON o.id = c.child WHERE c.parent = $1 ORDER BY o.kind, o.name"),
                    id,
                )
            },
            |most| {
                let mut client = self.client.borrow_mut();
                let first = client
                    .query(
                        &format!(
                            "SELECT {INFO_COLS} FROM contains c JOIN object o ON o.id = c.child WHERE c.parent = $1 \
                             ORDER BY c.child LIMIT $2"
                        ),
                        &[&id.0, &(most as i64)],
                    )?
                    .iter()
                    .map(info_row)
                    .collect();
                let n: i64 = client.query_one("SELECT COUNT(*) FROM contains WHERE parent = $1", &[&id.0])?.get(0);
                Ok((first, n as usize))
            },
        )?;
        Ok(Outline {
            info,
            channels,
            children,
            held,
            parents: self.related(
                &format!("SELECT {INFO_COLS} FROM contains c JOIN object o ON o.id = c.parent WHERE c.child = $1 ORDER BY o.kind, o.name"),
                id,
            )?,
        })
    }

    fn names_starting(&self, prefix: &str, most: usize) -> Result<(Vec<String>, usize)> {
        let (from, to) = super::name_range(prefix);
        let (mut names, mut n) = (Vec::new(), 0);
        let mut client = self.client.borrow_mut();
        // A range of object_listing, whose names are folded by the server and in order of their bytes.
        let which = "FROM object o WHERE o.latest AND o.kind = $1 \
             AND lower(o.name) COLLATE \"C\" >= lower($2) COLLATE \"C\" AND lower(o.name) COLLATE \"C\" < lower($3) COLLATE \"C\"";
        for k in Kind::ALL {
            let found = client.query(
                &format!("SELECT o.name {which} ORDER BY lower(o.name) COLLATE \"C\", o.name COLLATE \"C\" LIMIT $4"),
                &[&k.as_str(), &from, &to, &(most as i64)],
            )?;
            names.extend(found.iter().map(|r| r.get::<_, String>(0)));
            n += client.query_one(&format!("SELECT COUNT(*) {which}"), &[&k.as_str(), &from, &to])?.get::<_, i64>(0)
                as usize;
        }
        names.truncate(most);
        Ok((names, n))
    }

    fn list(&self, kind: Option<Kind>) -> Result<Vec<ObjectInfo>> {
        // A kind at a time, each in its order by the index of that order (object_listing): a sort of
        // the whole library spilled to disk.
        let mut out = Vec::new();
        for k in Kind::ALL.into_iter().filter(|k| kind.is_none_or(|want| want == *k)) {
            out.extend(self.client.borrow_mut().query(&list_sql(false), &[&k.as_str()])?.iter().map(info_row));
        }
        Ok(out)
    }

    fn list_first(&self, kind: Kind, limit: usize) -> Result<Vec<ObjectInfo>> {
        let rows = self
            .client
            .borrow_mut()
            .query(&list_sql(true), &[&kind.as_str(), &i64::try_from(limit).unwrap_or(i64::MAX)])?;
        Ok(rows.iter().map(info_row).collect())
    }

    fn info(&self, id: ObjectId) -> Result<ObjectInfo> {
        self.infos(&[id])?.remove(&id).ok_or_else(|| DbError::Invalid(format!("no object has the id {}", id.0)))
    }

    fn meta(&self, id: ObjectId) -> Result<Vec<MetaEntry>> {
        self.meta_where("", id)
    }

    fn own_meta(&self, id: ObjectId) -> Result<Vec<MetaEntry>> {
        // By the index of own rows (meta_own): a scene's carried-up rows are never read.
        self.meta_where("AND origin <> 2", id)
    }

    fn listing(&self, kind: Option<Kind>) -> Result<Vec<(ObjectInfo, super::meta::Shown)>> {
        // What each shows is kept in its row: a kind at a time in the listing's order, as `list`.
        let mut client = self.client.borrow_mut();
        let mut out = Vec::new();
        for k in Kind::ALL.into_iter().filter(|k| kind.is_none_or(|want| want == *k)) {
            for r in client.query(&shown_list_sql(), &[&k.as_str()])? {
                let shown = super::meta::Shown::decode(r.get::<_, Option<&str>>(INFO_COUNT).unwrap_or(""));
                out.push((info_row(&r), shown));
            }
        }
        Ok(out)
    }

    fn history(&self, kind: Kind, name: &str) -> Result<Vec<ObjectInfo>> {
        let rows = self.client.borrow_mut().query(
            &format!("SELECT {INFO_COLS} FROM object o WHERE o.kind = $1 AND o.name = $2 ORDER BY o.version"),
            &[&kind.as_str(), &name],
        )?;
        Ok(rows.iter().map(info_row).collect())
    }

    fn remove(&mut self, kind: Option<Kind>, name: &str) -> Result<usize> {
        let mut tx = self.write()?;
        let n = tx.execute(
            "DELETE FROM object WHERE name = $1 AND ($2::text IS NULL OR kind = $2)",
            &[&name, &kind.map(|k| k.as_str())],
        )?;
        tx.commit()?;
        Ok(n as usize)
    }

    fn query(&self, q: &Query) -> Result<Vec<Hit>> {
        super::rank::answer(self, q, self, |ids| self.infos(ids))
    }

    fn weights(&self) -> Result<Vec<(String, f64)>> {
        let rows = self.client.borrow_mut().query("SELECT attribute, weight FROM weight ORDER BY attribute", &[])?;
        Ok(rows.iter().map(|r| (r.get(0), r.get(1))).collect())
    }

    fn set_weight(&mut self, attribute: &str, weight: f64) -> Result<()> {
        super::rank::check_weight(self.attributes()?, attribute, weight)?;
        let mut tx = self.write()?;
        tx.execute(
            "INSERT INTO weight (attribute, weight) VALUES ($1, $2) ON CONFLICT (attribute) DO UPDATE SET weight = $2",
            &[&attribute, &weight],
        )?;
        tx.commit()?;
        Ok(())
    }

    fn set_attribute(&mut self, id: ObjectId, key: &str, value: Option<&str>) -> Result<()> {
        let (key, entry) = super::rank::attribute_change(key, value)?;
        let info = self.info(id)?;
        let derived: bool = self
            .client
            .get_mut()
            .query_one(
                "SELECT EXISTS (SELECT 1 FROM meta WHERE object = $1 AND key = $2 AND origin = 1)",
                &[&id.0, &key],
            )?
            .get(0);
        if derived {
            return Err(super::rank::derived(&key, &info.name));
        }
        let mut tx = self.write()?;
        tx.execute("DELETE FROM meta WHERE object = $1 AND key = $2 AND origin = 0", &[&id.0, &key])?;
        if let Some(e) = &entry {
            let value = values::Values::default().ids(&mut tx, &[(key.as_str(), e.text.as_str())])?[0];
            tx.execute(
                "INSERT INTO meta (object, kind, live, key, text, num, origin, value) \
                 SELECT id, kind, latest, $2::text, $3::text, $4::float8, 0, $5::bigint FROM object WHERE id = $1",
                &[&id.0, &key, &e.text, &e.num, &value],
            )?;
            note_keys(&mut tx, [key.as_str()])?;
        }
        keep_shown(&mut tx, Some(&[id.0]))?;
        for parent in super::rank::containers_bottom_up(id, |at| parents_in(&mut tx, at))? {
            tx.execute("DELETE FROM meta WHERE object = $1 AND key = $2 AND origin = 2", &[&parent.0, &key])?;
            tx.execute(
                "INSERT INTO meta (object, kind, live, key, text, num, origin, via, value) \
                 SELECT c.parent, o.kind, o.latest, m.key, m.text, m.num, 2, c.child, m.value \
                 FROM contains c JOIN meta m ON m.object = c.child JOIN object o ON o.id = c.parent \
                 WHERE c.parent = $1 AND m.key = $2 ORDER BY c.child, m.id",
                &[&parent.0, &key],
            )?;
        }
        tx.commit()?;
        Ok(())
    }

    fn attributes(&self) -> Result<Vec<String>> {
        let rows = self.client.borrow_mut().query("SELECT key FROM meta_key", &[])?;
        Ok(super::rank::attributes(rows.iter().map(|r| r.get(0)).collect()))
    }

    fn dump(&self, sink: &mut dyn FnMut(super::copy::Row) -> Result<()>) -> Result<()> {
        let mut client = self.client.borrow_mut();
        let mut tx = client
            .client()?
            .build_transaction()
            .isolation_level(IsolationLevel::RepeatableRead)
            .read_only(true)
            .start()?;
        super::copy::dump_pg(&mut tx, sink)
    }

    fn restore(&mut self, replace: bool) -> Result<Box<dyn super::copy::Restore + '_>> {
        let tx = self.write()?;
        Ok(Box::new(super::copy::PgRestore::begin(tx.into_inner(), replace)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_url_is_shown_without_its_password() {
        assert_eq!(shown("postgres://anna:s3cret@db.studio:5432/lib"), "postgres://anna@db.studio:5432/lib");
        assert_eq!(shown("postgres://db.studio/lib"), "postgres://db.studio/lib");
        assert!(is_url("postgresql://x/y") && !is_url("lib.db"));
    }

    /// On the test server (`ANIMDB_TEST_PG`), in a library of 20,000 models: a name is found by an
    /// index, as written and regardless of case.
    /// A new library of its own on the test server (`ANIMDB_TEST_PG`), dropped with this; `None`
    /// (said) without a server, which fails where a server is required.
    struct NewLibrary {
        admin: ::postgres::Client,
        name: String,
        url: String,
    }

    impl NewLibrary {
        fn make(prefix: &str) -> Option<NewLibrary> {
            let Some(admin) = std::env::var("ANIMDB_TEST_PG").ok().filter(|u| !u.is_empty()) else {
                assert!(std::env::var_os("ANIMDB_REQUIRE_ORACLES").is_none(), "ANIMDB_TEST_PG names no server");
                eprintln!("skipped: no PostgreSQL server");
                return None;
            };
            let name = format!("animdb_{prefix}_{}", std::process::id());
            let mut c = prepared::connect(&admin).unwrap();
            c.batch_execute(&format!("DROP DATABASE IF EXISTS {name}")).unwrap();
            c.batch_execute(&format!("CREATE DATABASE {name}")).unwrap();
            let url = format!("{}/{name}", admin.rsplit_once('/').map(|(b, _)| b).unwrap_or(&admin));
            drop(PgStore::open(&url).unwrap());
            Some(NewLibrary { admin: c, name, url })
        }
    }

    impl Drop for NewLibrary {
        fn drop(&mut self) {
            let _ = self.admin.batch_execute(&format!("DROP DATABASE IF EXISTS {} WITH (FORCE)", self.name));
        }
    }

    #[test]
    fn a_name_is_found_by_an_index_as_written_and_regardless_of_case() {
        let Some(new) = NewLibrary::make("plan") else { return };
        let mut lib = prepared::connect(&new.url).unwrap();
        // A library of some size, as the planner sees it.
        lib.batch_execute(
            "INSERT INTO object (kind, name, version, vrml, created) \
             SELECT 'model', 'M' || g, 1, '', 0 FROM generate_series(1, 20000) g; ANALYZE object",
        )
        .unwrap();
        for (exact, index) in [(true, "Index"), (false, "object_by_lower_name")] {
            let rows = lib.query(&format!("EXPLAIN {}", find_sql(exact)), &[&"model", &"C1234"]).unwrap();
            let plan: Vec<String> = rows.iter().map(|r| r.get(0)).collect();
            assert!(plan.iter().any(|l| l.contains(index)), "exact {exact}: {plan:?}");
            assert!(!plan.iter().any(|l| l.contains("Seq Scan on object")), "{plan:?}");
        }
    }

    /// What the server plans for `sql` with `args`: each line.
    fn plan(lib: &mut ::postgres::Client, sql: &str, args: &[&(dyn ::postgres::types::ToSql + Sync)]) -> Vec<String> {
        lib.query(&format!("EXPLAIN {sql}"), args).unwrap().iter().map(|r| r.get(0)).collect()
    }

    /// Issue 29: on a library of 20,000 models, every read a ranked query makes, and the write that
    /// gives rows their values, goes by an index: no sequential scan of a table that grows with the
    /// library. (An argument reads few rows: a read of a whole attribute may rightly scan.)
    #[test]
    fn every_read_of_a_ranked_query_is_by_an_index() {
        let Some(new) = NewLibrary::make("rank") else { return };
        let mut lib = prepared::connect(&new.url).unwrap();
        lib.batch_execute(
            r#"INSERT INTO object (kind, name, version, vrml, created)
                 SELECT 'model', 'M' || g, 1, '', 0 FROM generate_series(1, 20000) g;
               INSERT INTO meta (object, kind, live, key, text, num, origin)
                 SELECT id, 'model', TRUE, 'name', name, NULL::float8, 0 FROM object
                 UNION ALL SELECT id, 'model', TRUE, 'color', 'c' || (id % 10), NULL, 1 FROM object
                 UNION ALL SELECT id, 'model', TRUE, 'size', (id / 1000.0)::text, (id / 1000.0)::float8, 1 FROM object
                 UNION ALL SELECT id, 'model', TRUE, 'rating', 'r' || id, NULL, 0 FROM object WHERE id % 1000 = 0;
               INSERT INTO meta_value (key, folded, grams) SELECT DISTINCT key, lower(text), num IS NULL FROM meta;
               UPDATE meta m SET value = v.id FROM meta_value v WHERE v.key = m.key AND v.folded = lower(m.text);
               INSERT INTO meta_gram (key, gram, value) SELECT DISTINCT key, substr(folded, i, 3), id
                 FROM meta_value, generate_series(1, 8) i WHERE grams AND i <= length(folded) - 2;
               INSERT INTO contains (parent, child) SELECT 1, id FROM object WHERE id > 1;
               ANALYZE;"#,
        )
        .unwrap();
        let (name, rating, model, size) = ("name", "rating", "model", "size");
        let grams: Vec<&str> = vec!["m12", "123"];
        let ids: Vec<i64> = vec![1, 2, 3];
        let (lo, hi) = (1.0f64, 1.5f64);
        let (m1234, r1000) = ("m1234", "r1000");
        type Args<'a> = Vec<&'a (dyn ::postgres::types::ToSql + Sync)>;
        let args: Vec<Args> = vec![
            vec![&name, &m1234],
            vec![&rating],
            vec![&rating],
            vec![&name, &grams],
            vec![&name, &grams],
            vec![&ids],
            vec![&ids, &model],
            vec![&model, &rating],
            vec![&model, &size, &lo, &hi],
            vec![&model, &rating],
            vec![&model, &rating],
            vec![&ids],
        ];
        let statements = rank::statements();
        assert_eq!(statements.len(), args.len());
        let (keys, texts, has) = (vec!["rating"], vec![r1000], vec![true]);
        let (at, gram): (Vec<i64>, Vec<&str>) = (vec![1], vec!["r10"]);
        let ids_args: Args = vec![&keys, &texts, &has, &at, &gram];
        // And a listing: a kind's objects in order, a few objects' listed rows.
        let (list, listing, shown) = (list_sql(false), listing_sql(true), shown_list_sql());
        let (model_args, ids_only): (Args, Args) = (vec![&model], vec![&ids]);
        let more = [
            (&values::IDS, &ids_args),
            (&list.as_str(), &model_args),
            (&shown.as_str(), &model_args),
            (&listing.as_str(), &ids_only),
        ];
        for (sql, a) in statements.iter().zip(&args).chain(more) {
            let steps = plan(&mut lib, sql, a);
            let scans: Vec<&String> = steps.iter().filter(|l| l.contains("Seq Scan on")).collect();
            assert!(scans.is_empty(), "{sql}: {steps:#?}");
            assert!(steps.iter().any(|l| l.contains("Index")), "{sql}: {steps:#?}");
        }
        // The listing's order is the index's: nothing is sorted.
        let steps = plan(&mut lib, &list, &model_args);
        assert!(!steps.iter().any(|l| l.contains("Sort")), "{steps:#?}");
    }

    /// A library of schema 4 (whose metadata rows have no values) is answered after its migration as
    /// it was before.
    #[test]
    fn a_version_4_library_gets_the_values_its_queries_find() {
        let Some(new) = NewLibrary::make("v4") else { return };
        let mut lib = prepared::connect(&new.url).unwrap();
        // Back to schema 4, as a library made by the build before: what schemas 5 and 6 added dropped.
        lib.batch_execute(
            "DROP TABLE meta_value, meta_gram; DROP INDEX meta_by_key, object_listing, meta_listed; \
             ALTER TABLE meta DROP COLUMN value; ALTER TABLE object DROP COLUMN shown; \
             CREATE INDEX meta_live ON meta (kind) WHERE live; UPDATE animdb_schema SET version = 4;
             INSERT INTO object (id, kind, name, version, vrml, created) VALUES
                 (1, 'model', 'Wolf', 1, '', 0), (2, 'model', 'Dog', 1, '', 0);
             INSERT INTO meta (object, kind, live, key, text, num, origin) VALUES
                 (1, 'model', TRUE, 'name', 'Wolf', NULL, 0), (1, 'model', TRUE, 'category', 'Animal', NULL, 0),
                 (1, 'model', TRUE, 'size', '1.5', 1.5, 1),
                 (2, 'model', TRUE, 'name', 'Dog', NULL, 0), (2, 'model', TRUE, 'category', 'animal', NULL, 0),
                 (2, 'model', TRUE, 'size', '0.6', 0.6, 1);
             INSERT INTO meta_key (key) VALUES ('name'), ('category'), ('size');",
        )
        .unwrap();
        let store = PgStore::open(&new.url).unwrap();
        assert_eq!(store.schema_version().unwrap(), latest_version());
        crate::db::lookup::answers_wolf_and_dog(&store);
        let unvalued: i64 = lib.query_one("SELECT COUNT(*) FROM meta WHERE value IS NULL", &[]).unwrap().get(0);
        assert_eq!(unvalued, 0);
        // And each lists what its rows say.
        let listed: Vec<(String, Vec<(&str, String)>)> = store
            .listing(None)
            .unwrap()
            .into_iter()
            .map(|(o, s)| (o.name, s.iter().map(|(k, t)| (k, t.to_string())).collect()))
            .collect();
        let shown = |c: &str, s: &str| vec![("category", c.to_string()), ("size", s.to_string())];
        assert_eq!(listed, [("Dog".to_string(), shown("animal", "0.6")), ("Wolf".to_string(), shown("Animal", "1.5"))]);
    }

    #[test]
    fn a_new_librarys_lookups_of_a_name_narrow_to_the_name() {
        let Some(new) = NewLibrary::make("new") else { return };
        // Tables the server has never measured, as in an import's transaction into a new library:
        // each lookup of a name's newest version must still go by the name, not read a whole kind.
        let mut lib = prepared::connect(&new.url).unwrap();
        let lookups = [
            format!("SELECT id, version FROM object WHERE kind = $1 AND {NEWEST_NAMED} AND latest FOR UPDATE"),
            format!("UPDATE object SET latest = FALSE WHERE kind = $1 AND {NEWEST_NAMED} AND latest"),
            format!(
                "UPDATE meta SET live = FALSE WHERE object IN (SELECT id FROM object WHERE kind = $1 AND {NEWEST_NAMED} AND latest)"
            ),
            find_sql(true),
        ];
        for sql in &lookups {
            let rows = lib.query(&format!("EXPLAIN {sql}"), &[&"model", &"M1234"]).unwrap();
            let plan: Vec<String> = rows.iter().map(|r| r.get(0)).collect();
            let on_object =
                plan.iter().position(|l| l.contains("on object")).unwrap_or_else(|| panic!("{sql}: {plan:?}"));
            let cond =
                plan[on_object..].iter().find(|l| l.contains("Index Cond")).unwrap_or_else(|| panic!("{plan:?}"));
            assert!(cond.contains("name"), "{sql}: the name narrows the scan: {plan:?}");
        }
    }
}

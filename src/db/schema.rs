//! The database schema, versioned in `PRAGMA user_version` by rusqlite_migration, and how a file is opened.

use std::path::Path;

use rusqlite::{Connection, OpenFlags};
use rusqlite_migration::{M, Migrations};

use super::{DbError, Result};

const V1: &str = r#"
CREATE TABLE object (
    id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL CHECK (kind IN ('scene', 'model', 'motion')),
    name TEXT NOT NULL,
    version INTEGER NOT NULL CHECK (version >= 1),
    latest INTEGER NOT NULL DEFAULT 1 CHECK (latest IN (0, 1)),
    vrml TEXT NOT NULL,
    created REAL NOT NULL,
    UNIQUE (kind, name, version)
);
CREATE INDEX object_by_name ON object (name, kind, latest);
CREATE INDEX object_latest ON object (kind, latest);

-- A model in a scene, a motion in a scene, a motion on a model; an object may sit in many containers.
CREATE TABLE contains (
    parent INTEGER NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    child INTEGER NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    node TEXT,
    PRIMARY KEY (parent, child)
) WITHOUT ROWID;
CREATE INDEX contains_child ON contains (child);

-- The structure of each object's scene graph (its field values are in object.vrml).
CREATE TABLE node (
    object INTEGER NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    parent INTEGER,
    type TEXT NOT NULL,
    def TEXT,
    name TEXT,
    PRIMARY KEY (object, idx)
) WITHOUT ROWID;

-- What each interpolator of a motion drives, by name.
CREATE TABLE channel (
    object INTEGER NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    interpolator TEXT NOT NULL,
    kind TEXT NOT NULL,
    target TEXT NOT NULL,
    field TEXT NOT NULL,
    keys INTEGER NOT NULL
);
CREATE INDEX channel_object ON channel (object);

-- origin: 0 own, 1 derived, 2 propagated up from the contained object `via`.
-- kind and live repeat the object's kind and whether it is its name's newest version, so that the
-- metadata a query ranks (the newest objects of each kind) is read in one pass without joins.
CREATE TABLE meta (
    object INTEGER NOT NULL REFERENCES object (id) ON DELETE CASCADE,
    kind TEXT NOT NULL,
    live INTEGER NOT NULL CHECK (live IN (0, 1)),
    key TEXT NOT NULL,
    text TEXT NOT NULL,
    num REAL,
    origin INTEGER NOT NULL CHECK (origin IN (0, 1, 2)),
    via INTEGER REFERENCES object (id) ON DELETE CASCADE
);
CREATE INDEX meta_object ON meta (object, key);
CREATE INDEX meta_via ON meta (via) WHERE via IS NOT NULL;

-- Every key ever stored, so that a query's attributes are checked without scanning the metadata.
CREATE TABLE meta_key (key TEXT PRIMARY KEY) WITHOUT ROWID;

-- The metadata-weights tool: how much each attribute counts in a score.
CREATE TABLE weight (
    attribute TEXT PRIMARY KEY,
    weight REAL NOT NULL CHECK (weight >= 0)
) WITHOUT ROWID;
INSERT INTO weight (attribute, weight) VALUES
    ('name', 3), ('category', 2), ('keywords', 1.5), ('type', 1.5), ('color', 1), ('size', 1), ('duration', 1);
"#;

/// Who stored each version (user@host), for the message a writer gets when another stored first.
const V2: &str = "ALTER TABLE object ADD COLUMN stored_by TEXT NOT NULL DEFAULT '';";

/// A name looked up regardless of case (`find`'s second try, what every name an import stores goes
/// through) by an index, not a scan of every object: without it an import slows with the library.
const V3: &str = "CREATE INDEX object_by_folded_name ON object (kind, latest, name COLLATE NOCASE);";

/// What a ranked query reads by an index instead of every metadata row (issue 29: a query on a
/// library of 100,000 objects read all 2.8 million rows, seconds each time): each attribute's
/// distinct values in lower case and their padded trigrams (`=`, `~`, LIKE find values there, then
/// the rows holding them), and the newest objects' rows by kind and attribute in order of number
/// (comparisons, and the rare test that reads every value of an attribute).
const V4: &str = r#"
-- grams: whether meta_gram holds the value's trigrams. A value without a letter (a number, a
-- vector, a colour) has none there: it is most of the values stored, a `~` of text rarely means one,
-- and those of a key are few enough to be read whole when it does (meta_value_bare).
CREATE TABLE meta_value (
    id INTEGER PRIMARY KEY,
    key TEXT NOT NULL,
    folded TEXT NOT NULL,
    grams INTEGER NOT NULL CHECK (grams IN (0, 1)),
    UNIQUE (key, folded)
);
CREATE INDEX meta_value_bare ON meta_value (key) WHERE grams = 0;
CREATE TABLE meta_gram (
    key TEXT NOT NULL,
    gram TEXT NOT NULL,
    value INTEGER NOT NULL,
    PRIMARY KEY (key, gram, value)
) WITHOUT ROWID;
ALTER TABLE meta ADD COLUMN value INTEGER;
"#;

/// The indexes of [`V4`], made after the rows have their values (one sort each, not an index
/// updated row by row). `meta_own` holds each object's own and derived rows, never the values
/// carried up from what it contains (a scene of 20,000 models carries 280,000): what a listing
/// (`ls`) and the Database view show of it; `object_created`
/// when each object was stored, which the table holds after its VRML; `object_by_folded_name`, made
/// again, a listing of a kind in its order without reading the table.
const V4_INDEXES: &str = r#"
CREATE INDEX meta_by_value ON meta (value, kind, object) WHERE live = 1;
CREATE INDEX meta_by_key ON meta (kind, key, num, object) WHERE live = 1;
CREATE INDEX meta_own ON meta (object, key, text, num, origin) WHERE origin <> 2;
CREATE INDEX object_created ON object (id, created);
DROP INDEX object_by_folded_name;
CREATE INDEX object_by_folded_name ON object (kind, latest, name COLLATE NOCASE, name, version);
"#;

fn v4_values(tx: &rusqlite::Transaction) -> rusqlite_migration::HookResult {
    super::sqlite::values::fill(tx)?;
    tx.execute_batch(V4_INDEXES)?;
    Ok(())
}

/// A listing of the whole library (`ls`) read in one pass over what it shows, where it read every
/// own row (1.4 million on 100,000 objects, for 300,000 shown), and its objects in their order with
/// when each was stored from one index, where each object's row was read past its VRML. The keys are
/// [`super::meta::LISTED`], written as the listing's statement writes them (SQLite uses a partial
/// index only for a condition it finds written in its own); `origin` is held too, as SQLite reads
/// the table for a column the statement names that its index does not hold.
const V5: &str = r#"
CREATE INDEX meta_listed ON meta (object, key, text, origin)
    WHERE origin <> 2 AND key IN ('category', 'type', 'size', 'duration', 'joints');
DROP INDEX object_by_folded_name;
CREATE INDEX object_by_folded_name ON object (kind, latest, name COLLATE NOCASE, name, version, created);
"#;

/// What a listing shows of each object, kept in its row and at the end of the index of the
/// listing's order, so that `ls` of a whole library reads that index alone, where it read 300,000
/// metadata rows besides (245 ms on 100,000 objects). Written with each object, and again where its
/// own rows change (`meta::Shown::encode`).
const V6: &str = "ALTER TABLE object ADD COLUMN shown TEXT;";

fn v6_shown(tx: &rusqlite::Transaction) -> rusqlite_migration::HookResult {
    super::sqlite::keep_shown(tx, None).map_err(|e| rusqlite_migration::HookError::Hook(e.to_string()))?;
    tx.execute_batch(
        "DROP INDEX object_by_folded_name;
         CREATE INDEX object_by_folded_name ON object (kind, latest, name COLLATE NOCASE, name, version, created, shown);",
    )?;
    Ok(())
}

pub fn migrations() -> Migrations<'static> {
    Migrations::new(vec![
        M::up(V1),
        M::up(V2),
        M::up(V3),
        M::up_with_hook(V4, v4_values),
        M::up(V5),
        M::up_with_hook(V6, v6_shown),
    ])
}

/// The schema version this build writes.
pub fn latest_version() -> i64 {
    6
}

const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";

/// Opens (creating if asked) a database file and brings its schema up to date. A file that is not
/// SQLite, or whose schema is newer than this build, is refused before anything is written to it.
pub fn open(path: &Path, create: bool) -> Result<Connection> {
    let shown = path.display().to_string();
    let existing = path.exists();
    if existing {
        let mut head = [0u8; 16];
        let n = std::io::Read::read(
            &mut std::fs::File::open(path).map_err(|e| DbError::Invalid(format!("{shown}: {e}")))?,
            &mut head,
        )
        .unwrap_or(0);
        // An empty file is a new database; anything else must be SQLite.
        if n > 0 && (n < 16 || head != SQLITE_MAGIC) {
            let text: String =
                head[..n].iter().map(|&b| if b.is_ascii_graphic() || b == b' ' { b as char } else { '.' }).collect();
            return Err(DbError::NotSqlite { path: shown, head: text });
        }
    } else if !create {
        return Err(DbError::Invalid(format!("{shown}: no such database")));
    }
    let flags = if create {
        OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_CREATE
    } else {
        OpenFlags::SQLITE_OPEN_READ_WRITE
    } | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let (mut conn, found) = connect(path, flags, existing && read_only_file(path))?;
    if found > latest_version() {
        return Err(DbError::TooNew { path: shown, found, supported: latest_version() });
    }
    // Version 0 with tables of its own is another program's database (a browser's history, say): it
    // is not made animdb's by adding tables and switching it to WAL behind its owner's back.
    if found == 0 {
        let mut st = conn.prepare(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name",
        )?;
        let tables: Vec<String> = st.query_map([], |r| r.get(0))?.collect::<rusqlite::Result<_>>()?;
        drop(st);
        if !tables.is_empty() {
            let some = tables.iter().take(3).cloned().collect::<Vec<_>>().join(", ");
            return Err(DbError::Invalid(format!(
                "{shown} is another program's SQLite database (tables {some}{}), not animdb's: it is left as it is; give --db a new file for a library",
                if tables.len() > 3 { ", …" } else { "" }
            )));
        }
    }
    conn.pragma_update(None, "foreign_keys", true)?;
    // Index updates of big imports and the first query's read of the metadata stay in memory.
    conn.pragma_update(None, "cache_size", -65536)?;
    // Statement journals (a multi-row INSERT … SELECT inside the import's transaction) stay in memory
    // instead of a temporary file written page by page.
    conn.pragma_update(None, "temp_store", "MEMORY")?;
    if conn.is_readonly(rusqlite::MAIN_DB)? {
        // Read as it is: nothing is migrated or switched, and every write says why it cannot be. A
        // library of an older version is not read: what later versions add is what its reads go by
        // (the values a query finds, what a listing shows of each object); an empty file holds
        // nothing to read.
        if found < latest_version() {
            return Err(DbError::Invalid(format!(
                "{shown} is read-only for you and {}: it cannot be made ready without writing to it; copy it somewhere you may write (cp {shown} mine.db; animdb --db mine.db …) or ask its owner to open it once",
                if found == 0 {
                    "empty".to_string()
                } else {
                    format!("at schema version {found}, older than this animdb's {}", latest_version())
                }
            )));
        }
        return Ok(conn);
    }
    // Said without the schema's SQL, which is no help to anyone whose disk is full.
    migrations().to_latest(&mut conn).map_err(|e| match e {
        rusqlite_migration::Error::RusqliteError { err, .. } => match err.sqlite_error_code() {
            Some(rusqlite::ErrorCode::DiskFull) => {
                DbError::Invalid(format!("{shown}: disk full: there is no room to make the database"))
            }
            _ => DbError::Invalid(format!("{shown}: the database cannot be made ready: {err}")),
        },
        other => DbError::Migration(other),
    })?;
    // WAL is set outside the migrations: it is a property of the file, not of the schema.
    conn.pragma_update(None, "journal_mode", "WAL")?;
    conn.pragma_update(None, "synchronous", "NORMAL")?;
    // Fewer, larger checkpoints: imports write in bursts.
    conn.pragma_update(None, "wal_autocheckpoint", 16384)?;
    Ok(conn)
}

/// Opens a connection to an existing database to read it, whoever may write it: nothing is
/// migrated or switched, and no file is made beside it for a database this user may not write
/// (`animdb doctor`).
pub fn open_for_reading(path: &Path) -> Result<Connection> {
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    Ok(connect(path, flags, read_only_file(path))?.0)
}

/// A connection and the schema version it reads. SQLite opens a file its user may not write for
/// reading only, and says so in `is_readonly`. But a reader of a WAL database makes the -wal and
/// -shm files when they are not there, owned by the reader, and the owner can no longer write: a
/// database not being written (no -wal) is read as immutable instead, which makes no file. The same
/// where the folder cannot take them.
fn connect(path: &Path, flags: OpenFlags, read_only: bool) -> Result<(Connection, i64)> {
    let shown = path.display().to_string();
    let immutable = || {
        Connection::open_with_flags(
            format!("file:{}?immutable=1", uri_path(path)),
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_URI | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(|source| DbError::Open { path: shown.clone(), source })
    };
    let mut conn = if read_only && !wal_of(path).exists() {
        immutable()?
    } else {
        Connection::open_with_flags(path, flags).map_err(|source| DbError::Open { path: shown.clone(), source })?
    };
    conn.busy_timeout(super::sqlite::BUSY)?;
    let mut found = user_version(&conn, &shown);
    if matches!(&found, Err(DbError::Open { source, .. }) if is_cantopen(source)) && read_only {
        conn = immutable()?;
        found = user_version(&conn, &shown);
    }
    Ok((conn, found?))
}

fn user_version(conn: &Connection, shown: &str) -> Result<i64> {
    conn.query_row("PRAGMA user_version", [], |r| r.get(0)).map_err(|e| match e {
        rusqlite::Error::SqliteFailure(f, _) if f.code == rusqlite::ErrorCode::NotADatabase => {
            DbError::NotSqlite { path: shown.to_string(), head: "(corrupt header)".into() }
        }
        e => DbError::Open { path: shown.to_string(), source: e },
    })
}

/// The errors of reading a WAL database whose -shm file cannot be made (SQLITE_CANTOPEN, or
/// SQLITE_READONLY_CANTINIT and its kin).
fn is_cantopen(e: &rusqlite::Error) -> bool {
    matches!(e, rusqlite::Error::SqliteFailure(f, _)
        if matches!(f.code, rusqlite::ErrorCode::CannotOpen | rusqlite::ErrorCode::ReadOnly))
}

/// Whether this process may not write the file or its directory (where SQLite's -wal and -shm go).
pub fn read_only_file(path: &Path) -> bool {
    let writable = |p: &Path| rustix::fs::access(p, rustix::fs::Access::WRITE_OK).is_ok();
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    !writable(path) || !writable(dir)
}

fn wal_of(path: &Path) -> std::path::PathBuf {
    let mut p = path.as_os_str().to_owned();
    p.push("-wal");
    p.into()
}

/// A path as an SQLite URI's path: the characters a URI gives a meaning to are escaped.
fn uri_path(path: &Path) -> String {
    let abs = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = String::new();
    for c in abs.to_string_lossy().chars() {
        match c {
            '%' | '?' | '#' => out.push_str(&format!("%{:02X}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn migrations_are_valid() {
        migrations().validate().unwrap();
    }

    /// A library made by the first schema is brought to the latest on open, its objects kept.
    #[test]
    fn a_version_1_library_is_migrated_and_keeps_what_it_holds() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v1.db");
        {
            let mut conn = Connection::open(&path).unwrap();
            Migrations::new(vec![M::up(V1)]).to_latest(&mut conn).unwrap();
            conn.execute_batch(
                "INSERT INTO object (kind, name, version, latest, vrml, created) VALUES ('model', 'old', 1, 1, '', 0)",
            )
            .unwrap();
        }
        let conn = open(&path, false).unwrap();
        let v: i64 = conn.query_row("PRAGMA user_version", [], |r| r.get(0)).unwrap();
        assert_eq!(v, latest_version());
        let (name, by): (String, String) =
            conn.query_row("SELECT name, stored_by FROM object", [], |r| Ok((r.get(0)?, r.get(1)?))).unwrap();
        assert_eq!((name.as_str(), by.as_str()), ("old", ""));
    }

    /// A library of schema 3 (whose metadata rows have no values) is answered after its migration as
    /// it was before: by `=`, `~` (through the trigrams made for it), LIKE and numbers.
    #[test]
    fn a_version_3_library_gets_the_values_its_queries_find() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v3.db");
        {
            let mut conn = Connection::open(&path).unwrap();
            Migrations::new(vec![M::up(V1), M::up(V2), M::up(V3)]).to_latest(&mut conn).unwrap();
            conn.execute_batch(
                "INSERT INTO object (id, kind, name, version, latest, vrml, created) VALUES
                     (1, 'model', 'Wolf', 1, 1, '', 0), (2, 'model', 'Dog', 1, 1, '', 0);
                 INSERT INTO meta (object, kind, live, key, text, num, origin) VALUES
                     (1, 'model', 1, 'name', 'Wolf', NULL, 0), (1, 'model', 1, 'category', 'Animal', NULL, 0),
                     (1, 'model', 1, 'size', '1.5', 1.5, 1),
                     (2, 'model', 1, 'name', 'Dog', NULL, 0), (2, 'model', 1, 'category', 'animal', NULL, 0),
                     (2, 'model', 1, 'size', '0.6', 0.6, 1);
                 INSERT INTO meta_key (key) VALUES ('name'), ('category'), ('size');",
            )
            .unwrap();
        }
        let store = crate::db::SqliteStore::open(&path, false).unwrap();
        crate::db::lookup::answers_wolf_and_dog(&store);
        let unvalued: i64 =
            store.connection().query_row("SELECT COUNT(*) FROM meta WHERE value IS NULL", [], |r| r.get(0)).unwrap();
        assert_eq!(unvalued, 0);
    }

    #[test]
    fn new_database_is_at_the_latest_version_in_wal_mode() {
        let dir = tempfile::tempdir().unwrap();
        let conn = open(&dir.path().join("a.db"), true).unwrap();
        let v: i64 = conn.query_row("PRAGMA user_version", [], |r| r.get(0)).unwrap();
        assert_eq!(v, latest_version());
        let mode: String = conn.query_row("PRAGMA journal_mode", [], |r| r.get(0)).unwrap();
        assert_eq!(mode, "wal");
        let fk: i64 = conn.query_row("PRAGMA foreign_keys", [], |r| r.get(0)).unwrap();
        assert_eq!(fk, 1);
    }
}

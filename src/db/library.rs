//! A library wherever it is kept: an SQLite file on this machine, or a database on a PostgreSQL
//! server shared by a studio (`postgres://user@host/db`). The command line and the application open
//! one by its location and use it through [`Store`]; what only one kind has (a file's path, a
//! read-only file) is asked here.

use std::path::Path;

use super::copy::{Restore, Row};
use super::meta::MetaEntry;
use super::postgres::{self, PgStore};
use super::query::Query;
use super::{Expect, Hit, Kind, NewObject, Object, ObjectId, ObjectInfo, Result, Source, SqliteStore, Store};

// A process holds one or two libraries: the size of the larger variant costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
pub enum Library {
    Sqlite(SqliteStore),
    Postgres(PgStore),
}

impl Library {
    /// The library at `location`: a PostgreSQL URL, else an SQLite file; made where there is none
    /// when `create` (a file made is empty: seeding is the caller's).
    pub fn open(location: &str, create: bool) -> Result<Library> {
        if postgres::is_url(location) {
            let store = if create { PgStore::open(location)? } else { PgStore::open_existing(location)? };
            return Ok(Library::Postgres(store));
        }
        Ok(Library::Sqlite(SqliteStore::open(Path::new(location), create)?))
    }

    /// Where it is, as it may be shown: a file's path, or the server's URL without its password.
    pub fn location(&self) -> String {
        match self {
            Library::Sqlite(s) => s.path().display().to_string(),
            Library::Postgres(p) => p.url(),
        }
    }

    /// A number that changes when another process or client commits to the library.
    pub fn data_version(&self) -> Result<i64> {
        match self {
            Library::Sqlite(s) => s.data_version(),
            Library::Postgres(p) => p.data_version(),
        }
    }

    /// Whether its user may only read it (a file they may not write).
    pub fn read_only(&self) -> bool {
        match self {
            Library::Sqlite(s) => s.read_only(),
            Library::Postgres(_) => false,
        }
    }

    /// Whether this open made it (a server database animdb had never used): it is then empty.
    pub fn made_now(&self) -> bool {
        match self {
            Library::Sqlite(_) => false,
            Library::Postgres(p) => p.made_now(),
        }
    }
}

macro_rules! each {
    ($self:ident, $s:ident => $e:expr) => {
        match $self {
            Library::Sqlite($s) => $e,
            Library::Postgres($s) => $e,
        }
    };
}

impl Store for Library {
    fn put_batch_made(&mut self, batch: Vec<NewObject>, expect: Option<&Expect>) -> Result<Vec<(ObjectId, bool)>> {
        each!(self, s => s.put_batch_made(batch, expect))
    }
    fn find(&self, kind: Option<Kind>, name: &str) -> Result<Option<ObjectInfo>> {
        each!(self, s => s.find(kind, name))
    }
    fn load(&self, id: ObjectId) -> Result<Object> {
        each!(self, s => s.load(id))
    }
    fn source(&self, id: ObjectId) -> Result<Source> {
        each!(self, s => s.source(id))
    }
    fn outline(&self, id: ObjectId, held: super::Held) -> Result<super::Outline> {
        each!(self, s => s.outline(id, held))
    }
    fn list(&self, kind: Option<Kind>) -> Result<Vec<ObjectInfo>> {
        each!(self, s => s.list(kind))
    }
    fn listing(&self, kind: Option<Kind>) -> Result<Vec<(ObjectInfo, super::meta::Shown)>> {
        each!(self, s => s.listing(kind))
    }
    fn list_first(&self, kind: Kind, limit: usize) -> Result<Vec<ObjectInfo>> {
        each!(self, s => s.list_first(kind, limit))
    }
    fn names_starting(&self, prefix: &str, most: usize) -> Result<(Vec<String>, usize)> {
        each!(self, s => s.names_starting(prefix, most))
    }
    fn own_meta(&self, id: ObjectId) -> Result<Vec<MetaEntry>> {
        each!(self, s => s.own_meta(id))
    }
    fn info(&self, id: ObjectId) -> Result<ObjectInfo> {
        each!(self, s => s.info(id))
    }
    fn meta(&self, id: ObjectId) -> Result<Vec<MetaEntry>> {
        each!(self, s => s.meta(id))
    }
    fn history(&self, kind: Kind, name: &str) -> Result<Vec<ObjectInfo>> {
        each!(self, s => s.history(kind, name))
    }
    fn remove(&mut self, kind: Option<Kind>, name: &str) -> Result<usize> {
        each!(self, s => s.remove(kind, name))
    }
    fn query(&self, q: &Query) -> Result<Vec<Hit>> {
        each!(self, s => s.query(q))
    }
    fn weights(&self) -> Result<Vec<(String, f64)>> {
        each!(self, s => s.weights())
    }
    fn set_weight(&mut self, attribute: &str, weight: f64) -> Result<()> {
        each!(self, s => s.set_weight(attribute, weight))
    }
    fn set_attribute(&mut self, id: ObjectId, key: &str, value: Option<&str>) -> Result<()> {
        each!(self, s => s.set_attribute(id, key, value))
    }
    fn attributes(&self) -> Result<Vec<String>> {
        each!(self, s => s.attributes())
    }
    fn dump(&self, sink: &mut dyn FnMut(Row) -> Result<()>) -> Result<()> {
        each!(self, s => s.dump(sink))
    }
    fn restore(&mut self, replace: bool) -> Result<Box<dyn Restore + '_>> {
        each!(self, s => s.restore(replace))
    }
}

//! The animation database: scenes, models and motions as scene graphs with metadata, versions and
//! containment, answered by ranked metadata queries.
//!
//! Callers use the [`Store`] trait; [`sqlite::SqliteStore`] implements it on an SQLite file. Another
//! database (a server one) can implement the same trait without touching callers.

pub mod copy;
pub mod export;
pub mod import;
#[cfg(test)]
pub mod index;
pub mod library;
pub mod lookup;
pub mod meta;
pub mod postgres;
pub mod provenance;
pub mod query;
pub mod rank;
pub mod rows;
pub mod schema;
pub mod sqlite;

use std::fmt;

pub use meta::{MetaEntry, Origin};
pub use query::Query;
pub use sqlite::SqliteStore;

/// The three kinds of object of the paper's object model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Scene,
    Model,
    Motion,
}

impl Kind {
    pub const ALL: [Kind; 3] = [Kind::Scene, Kind::Model, Kind::Motion];

    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Scene => "scene",
            Kind::Model => "model",
            Kind::Motion => "motion",
        }
    }

    pub fn parse(s: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.as_str().eq_ignore_ascii_case(s))
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct ObjectId(pub i64);

/// A node of an object's scene graph, as a row: the structure without the field values.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NodeRow {
    pub index: u32,
    pub parent: Option<u32>,
    pub node_type: String,
    pub def: Option<String>,
    /// An H-Anim `name` field.
    pub name: Option<String>,
}

/// One interpolator of a stored motion and what it drives, by name (the motion's VRML cannot hold
/// ROUTEs to joints of a model stored elsewhere).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ChannelRow {
    pub interpolator: String,
    pub kind: String,
    /// The driven node: its H-Anim joint name, else its DEF name.
    pub target: String,
    pub field: String,
    pub keys: u32,
}

/// The version of a name a writer read, and so expects to be the newest when it stores the next.
#[derive(Debug, Clone, PartialEq)]
pub struct Expect {
    pub kind: Kind,
    pub name: String,
    pub version: u32,
}

/// Who writes, as a conflict names them: the user and the machine.
pub fn writer() -> String {
    let user = std::env::var("USER").or_else(|_| std::env::var("LOGNAME")).unwrap_or_default();
    let host = std::fs::read_to_string("/etc/hostname").map(|h| h.trim().to_string()).unwrap_or_default();
    match (user.is_empty(), host.is_empty()) {
        (false, false) => format!("{user}@{host}"),
        (false, true) => user,
        (true, false) => format!("someone on {host}"),
        (true, true) => String::new(),
    }
}

/// A child of an object in a batch: one stored before, or one of the same batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChildRef {
    Stored(ObjectId),
    Batch(usize),
}

/// An object to store.
#[derive(Debug, Clone)]
pub struct NewObject {
    pub kind: Kind,
    pub name: String,
    /// The object's scene graph as a VRML97 file.
    pub vrml: String,
    pub nodes: rows::NodeRows,
    pub channels: Vec<ChannelRow>,
    /// Own and derived metadata (propagated metadata is added by the store).
    pub meta: Vec<MetaEntry>,
    /// Contained objects, with the DEF name of the node where each sits.
    pub children: Vec<(ChildRef, Option<String>)>,
}

/// A stored object without its scene graph.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ObjectInfo {
    pub id: ObjectId,
    pub kind: Kind,
    pub name: String,
    pub version: u32,
    /// Whether this is the newest version of its name.
    pub latest: bool,
    /// Seconds since 1970.
    pub created: f64,
}

/// What building an object's scene graph reads: its VRML, the channels that bind a motion to its
/// model, and what contains it and what it contains (not the node index or the metadata, which the
/// graph does not need and which are most of an object's rows).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Source {
    pub info: ObjectInfo,
    pub vrml: String,
    pub channels: Vec<ChannelRow>,
    pub children: Vec<ObjectInfo>,
    pub parents: Vec<ObjectInfo>,
    /// Where each child sits in the object's scene graph: the DEF name of its node.
    pub placed: Vec<(ObjectId, Option<String>)>,
}

/// Who an object is, the channels that bind a motion to its model, what it holds and what holds it:
/// a [`Source`] without its VRML (megabytes for a scene of 20,000 models) and where each child sits.
#[derive(Debug, Clone)]
pub struct Outline {
    pub info: ObjectInfo,
    pub channels: Vec<ChannelRow>,
    /// What it holds, as [`Held`] asked: all of them by kind then name, or the first few stored.
    pub children: Vec<ObjectInfo>,
    /// How many objects it holds in all.
    pub held: usize,
    pub parents: Vec<ObjectInfo>,
}

/// The range of names that start with `prefix`, as a store's index of names regardless of case
/// orders them (the prefix folded as that index folds it): from the prefix to the prefix and the
/// last character there is, which sorts after every character a name goes on with.
pub(crate) fn name_range(prefix: &str) -> (String, String) {
    (prefix.to_string(), format!("{prefix}\u{10FFFF}"))
}

/// Which of what an object holds an [`Outline`] lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Held {
    /// Every one, by kind then name.
    All,
    /// The first n in the order they were stored (a scene of 20,000 models is named by a few: its
    /// 20,000 took 35 ms to read in order).
    First(usize),
}

impl Held {
    /// What an outline lists of what an object holds and how many it holds: every one as `all`
    /// reads them (the count is theirs), or what `first` reads of the first n stored with its count.
    pub(crate) fn read(
        self,
        all: impl FnOnce() -> Result<Vec<ObjectInfo>>,
        first: impl FnOnce(usize) -> Result<(Vec<ObjectInfo>, usize)>,
    ) -> Result<(Vec<ObjectInfo>, usize)> {
        match self {
            Held::All => all().map(|a| {
                let n = a.len();
                (a, n)
            }),
            Held::First(most) => first(most),
        }
    }
}

/// A stored object with everything about it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Object {
    pub info: ObjectInfo,
    pub vrml: String,
    pub nodes: Vec<NodeRow>,
    pub channels: Vec<ChannelRow>,
    pub meta: Vec<MetaEntry>,
    pub children: Vec<ObjectInfo>,
    pub parents: Vec<ObjectInfo>,
}

/// A query result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Hit {
    pub object: ObjectInfo,
    /// From 0 to 1: the weighted share of the conditions met, and how well.
    pub score: f64,
    /// The scene whose metadata matched first, when the object was found inside it.
    pub scene: Option<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum DbError {
    #[error("{path}: not an animdb database: the file is not SQLite (its first bytes are {head:?})")]
    NotSqlite { path: String, head: String },
    #[error(
        "{path}: the database is at schema version {found}, newer than this animdb (which knows up to {supported}); upgrade animdb to open it"
    )]
    TooNew { path: String, found: i64, supported: i64 },
    #[error("{path}: cannot open the database: {source}")]
    Open { path: String, source: rusqlite::Error },
    /// Another writer stored `name` again after this one read `read`.
    #[error(
        "{name} was stored again since it was read: version {version} {}{}, over the version {read} read here",
        age(*created),
        if by.is_empty() { String::new() } else { format!(" by {by}") }
    )]
    Conflict { kind: Kind, name: String, read: u32, version: u32, created: f64, by: String },
    /// A PostgreSQL server's refusal or a lost connection, said as the user can act on it.
    #[error("{0}")]
    Server(String),
    #[error("database error: {0}")]
    Sqlite(#[from] rusqlite::Error),
    #[error("schema migration failed: {0}")]
    Migration(#[from] rusqlite_migration::Error),
    #[error("no {} named {name}{}", kind.map(|k| k.as_str()).unwrap_or("object"), suggestion.as_ref().map(|s| format!("; did you mean {s}?")).unwrap_or_default())]
    NotFound { kind: Option<Kind>, name: String, suggestion: Option<String> },
    #[error(transparent)]
    Query(#[from] query::QueryError),
    #[error(
        "{path} is open for reading only (you may not write the file or its folder): this would change it; work on a copy (cp {path} mine.db, then --db mine.db) or ask its owner"
    )]
    ReadOnly { path: String },
    #[error(
        "the {kind} {name} would be {} MB of VRML, more than the {} MB one object of a library may be: import a part of the file",
        bytes / 1_000_000,
        limit / 1_000_000
    )]
    TooBig { kind: Kind, name: String, bytes: usize, limit: usize },
    /// A copy into a library that holds objects, not asked to replace them.
    #[error(
        "the library to copy into holds {objects} object {} already: a copy goes into an empty one (a new file, or a server database animdb has not used); nothing was copied",
        if *objects == 1 { "version" } else { "versions" }
    )]
    NotEmpty { objects: i64 },
    #[error("{0}")]
    Invalid(String),
}

/// The most VRML text one object may be: SQLite's longest value (SQLITE_MAX_LENGTH), said before
/// anything is written rather than as "string or blob too big" after.
pub const MAX_OBJECT_BYTES: usize = 1_000_000_000;

pub type Result<T> = std::result::Result<T, DbError>;

/// The animation database, whatever holds it.
pub trait Store {
    /// Stores a batch of objects in one transaction: all of them or none. An object whose kind and name
    /// are stored already becomes that name's next version; the earlier ones stay as history.
    fn put_batch(&mut self, batch: Vec<NewObject>) -> Result<Vec<ObjectId>> {
        self.put_batch_expecting(batch, None)
    }

    /// [`Store::put_batch`], refused whole with [`DbError::Conflict`] where the newest version of
    /// `expect`'s name is no longer the one its writer read: checked inside the write's transaction,
    /// so that of two writers from one version exactly one stores.
    fn put_batch_expecting(&mut self, batch: Vec<NewObject>, expect: Option<&Expect>) -> Result<Vec<ObjectId>> {
        Ok(self.put_batch_made(batch, expect)?.into_iter().map(|(id, _)| id).collect())
    }

    /// [`Store::put_batch_expecting`], saying of each object whether this write made it (`false`: an
    /// identical newest version was there, and is kept): of two writers storing the same file at
    /// once, one made it and one did not.
    fn put_batch_made(&mut self, batch: Vec<NewObject>, expect: Option<&Expect>) -> Result<Vec<(ObjectId, bool)>>;

    /// The newest version of the object called `name` (of `kind`, or of any kind).
    fn find(&self, kind: Option<Kind>, name: &str) -> Result<Option<ObjectInfo>>;

    fn load(&self, id: ObjectId) -> Result<Object>;

    /// The part of [`Store::load`] a scene graph is built from.
    fn source(&self, id: ObjectId) -> Result<Source>;

    /// What [`Store::source`] says of an object without its VRML: what a view of the library shows
    /// of it, and who holds it.
    fn outline(&self, id: ObjectId, held: Held) -> Result<Outline>;

    /// Objects, newest versions only, by kind then name.
    fn list(&self, kind: Option<Kind>) -> Result<Vec<ObjectInfo>>;

    /// The newest objects as [`Store::list`] orders them, each with what a listing shows of it: its
    /// own or derived value of each of [`meta::LISTED`] it has (the first stored), in that order.
    fn listing(&self, kind: Option<Kind>) -> Result<Vec<(ObjectInfo, meta::Shown)>> {
        self.list(kind)?
            .into_iter()
            .map(|o| {
                let meta = self.meta(o.id)?;
                Ok((o, meta::Shown::of(&meta)))
            })
            .collect()
    }

    /// The first `limit` newest objects of `kind`, as [`Store::list`] orders them.
    fn list_first(&self, kind: Kind, limit: usize) -> Result<Vec<ObjectInfo>> {
        let mut list = self.list(Some(kind))?;
        list.truncate(limit);
        Ok(list)
    }

    /// The names of the newest objects that start with `prefix` regardless of ASCII case, the first
    /// `most` of them in a listing's order (a kind at a time), and how many there are in all: what a
    /// name being typed may complete to, without reading a library of 100,000 names for each Tab.
    fn names_starting(&self, prefix: &str, most: usize) -> Result<(Vec<String>, usize)> {
        let low = prefix.to_ascii_lowercase();
        let all: Vec<String> =
            self.list(None)?.into_iter().map(|o| o.name).filter(|n| n.to_ascii_lowercase().starts_with(&low)).collect();
        let n = all.len();
        Ok((all.into_iter().take(most).collect(), n))
    }

    /// An object's own and derived metadata, without what is carried up from what it contains (a
    /// scene of 20,000 models carries 280,000 values).
    fn own_meta(&self, id: ObjectId) -> Result<Vec<meta::MetaEntry>> {
        Ok(self.meta(id)?.into_iter().filter(|m| m.origin != Origin::Propagated).collect())
    }

    /// Who an object is, without the rest of [`Store::load`].
    fn info(&self, id: ObjectId) -> Result<ObjectInfo>;

    /// An object's metadata (own, derived, carried up), without the rest of [`Store::load`].
    fn meta(&self, id: ObjectId) -> Result<Vec<meta::MetaEntry>>;

    /// Every version of a name, oldest first.
    fn history(&self, kind: Kind, name: &str) -> Result<Vec<ObjectInfo>>;

    /// Removes every version of the named object(s); returns how many rows went.
    fn remove(&mut self, kind: Option<Kind>, name: &str) -> Result<usize>;

    /// Ranked results: scene-level matches first, then the others, each by score.
    fn query(&self, q: &Query) -> Result<Vec<Hit>>;

    fn weights(&self) -> Result<Vec<(String, f64)>>;

    fn set_weight(&mut self, attribute: &str, weight: f64) -> Result<()>;

    /// Sets (or, with `None`, removes) a user-given attribute of the stored object `id`, in place, and
    /// carries the change up to every object that contains it, as storing would have. A value that
    /// reads as a number is one. The name and what is derived from the scene graph are not attributes a
    /// user sets: they change with the graph.
    fn set_attribute(&mut self, id: ObjectId, key: &str, value: Option<&str>) -> Result<()>;

    /// Every metadata attribute a query may name: the standard ones and those stored.
    fn attributes(&self) -> Result<Vec<String>>;

    /// Every row the library holds, as [`copy::Row`] orders them, read in one snapshot (what
    /// another writer commits meanwhile is not seen): what [`copy::copy`] reads.
    fn dump(&self, sink: &mut dyn FnMut(copy::Row) -> Result<()>) -> Result<()>;

    /// Begins taking [`Store::dump`]'s rows into this library, in one transaction that only
    /// [`copy::Restore::commit`] keeps. The library must hold no object, unless `replace`: then
    /// what it holds goes, in the same transaction.
    fn restore(&mut self, replace: bool) -> Result<Box<dyn copy::Restore + '_>>;
}

/// How long ago a time in seconds since 1970 was, as a person says it ("3 min ago").
pub fn age(secs: f64) -> String {
    let now =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(secs);
    let s = (now - secs).max(0.0) as u64;
    match s {
        0..120 => format!("{s} s ago"),
        120..7200 => format!("{} min ago", s / 60),
        7200..172800 => format!("{} h ago", s / 3600),
        _ => format!("{} days ago", s / 86400),
    }
}

/// The closest stored name to `name`, for "did you mean".
pub fn suggest_name(store: &dyn Store, kind: Option<Kind>, name: &str) -> Option<String> {
    let names = store.list(kind).ok()?;
    crate::vrml::error::suggest(name, names.iter().map(|o| o.name.as_str()))
}

/// The stored objects that contain a version of `kind` `name` (each container version once, oldest
/// first): what removing it would leave holding a graph whose object is gone.
pub fn users(store: &dyn Store, kind: Kind, name: &str) -> Result<Vec<ObjectInfo>> {
    let mut out: Vec<ObjectInfo> = Vec::new();
    for v in store.history(kind, name)? {
        for p in store.outline(v.id, Held::First(0))?.parents {
            if !out.iter().any(|o| o.id == p.id) {
                out.push(p);
            }
        }
    }
    out.sort_by_key(|o| o.id);
    Ok(out)
}

/// How [`users`] reads in a message: `scene Croquet v1, scene Croquet_2 v3`.
pub fn list_users(users: &[ObjectInfo]) -> String {
    users.iter().map(|o| format!("{} {} v{}", o.kind, o.name, o.version)).collect::<Vec<_>>().join(", ")
}

/// The kinds of the stored objects called `name`: more than one, and a command that removes must ask
/// which.
pub fn kinds_named(store: &dyn Store, name: &str) -> Result<Vec<Kind>> {
    let mut out = Vec::new();
    for k in Kind::ALL {
        if store.find(Some(k), name)?.is_some() {
            out.push(k);
        }
    }
    Ok(out)
}

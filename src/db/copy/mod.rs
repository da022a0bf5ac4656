//! A library copied whole from one store to another (`animdb db copy`): every version of every
//! object with who stored it and when, its scene graph's rows, what contains what, every metadata
//! row in its order, the keys ever stored and the weights — row for row, ids kept.
//!
//! The source is read as [`Row`]s in one snapshot ([`Store::dump`]); the destination, which must hold
//! no object unless asked to replace them, takes them in one transaction ([`Store::restore`]), reads
//! them back inside it, and commits only when what it reads is what was sent: a copy is whole or not
//! there, and a destination replaced is replaced whole or left as it was.

mod postgres;
mod sqlite;

use std::hash::{Hash, Hasher};

use super::meta::MetaEntry;
use super::{ChannelRow, DbError, Kind, NodeRow, ObjectId, ObjectInfo, Result, Store};

pub(crate) use postgres::{PgRestore, dump_pg};
pub(crate) use sqlite::{SqliteRestore, dump_sqlite};

/// An object's row: who it is, who stored it, and its scene graph as VRML.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectRow {
    pub info: ObjectInfo,
    pub stored_by: String,
    pub vrml: String,
}

/// One row of a library as stored, whatever holds it. [`Store::dump`] gives them table by table in
/// this order, each table in a fixed order, so that a row only names objects given before it.
#[derive(Debug, Clone, PartialEq)]
pub enum Row {
    Object(ObjectRow),
    Node(ObjectId, NodeRow),
    Channel(ObjectId, ChannelRow),
    Contains {
        parent: ObjectId,
        child: ObjectId,
        node: Option<String>,
    },
    /// A metadata row of an object; a carried-up one names the contained object it came from.
    Meta {
        object: ObjectId,
        entry: MetaEntry,
        via: Option<ObjectId>,
    },
    /// A metadata key ever stored (a query may name it).
    Key(String),
    Weight {
        attribute: String,
        weight: f64,
    },
}

/// Takes the rows of [`Store::dump`] into a library, inside one transaction: dropped without
/// [`Restore::commit`], nothing of them is kept.
pub trait Restore {
    fn put(&mut self, row: Row) -> Result<()>;
    /// What the transaction holds now, as [`Store::dump`] would give it once committed.
    fn dump(&mut self, sink: &mut dyn FnMut(Row) -> Result<()>) -> Result<()>;
    fn commit(self: Box<Self>) -> Result<()>;
}

/// Where a copy is: sending the rows, or reading them back from the destination.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Sending,
    ReadingBack,
}

/// How many rows of each table a library holds.
#[derive(Debug, Default, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Counts {
    /// Names: the newest version of each.
    pub objects: usize,
    /// Every version of every name.
    pub versions: usize,
    pub nodes: usize,
    pub channels: usize,
    pub contains: usize,
    pub meta: usize,
    pub keys: usize,
    pub weights: usize,
}

/// The tables, as a copy's messages name them.
const TABLES: [&str; 7] = ["object", "node", "channel", "containment", "metadata", "metadata key", "weight"];

impl Counts {
    /// Rows of every table.
    pub fn rows(&self) -> usize {
        self.versions + self.nodes + self.channels + self.contains + self.meta + self.keys + self.weights
    }
}

/// The rows seen, counted and hashed a table each: two stores that give equal tallies gave the
/// same rows.
#[derive(Default)]
struct Tally {
    counts: Counts,
    hashes: [std::hash::DefaultHasher; 7],
}

impl Tally {
    fn add(&mut self, row: &Row) {
        let c = &mut self.counts;
        let table = match row {
            Row::Object(_) => 0,
            Row::Node(..) => 1,
            Row::Channel(..) => 2,
            Row::Contains { .. } => 3,
            Row::Meta { .. } => 4,
            Row::Key(_) => 5,
            Row::Weight { .. } => 6,
        };
        let h = &mut self.hashes[table];
        match row {
            Row::Object(o) => {
                c.versions += 1;
                c.objects += o.info.latest as usize;
                let i = &o.info;
                (i.id, i.kind, &i.name, i.version, i.latest, i.created.to_bits(), &o.stored_by, &o.vrml).hash(h);
            }
            Row::Node(id, n) => {
                c.nodes += 1;
                (id, n.index, n.parent, &n.node_type, &n.def, &n.name).hash(h);
            }
            Row::Channel(id, ch) => {
                c.channels += 1;
                (id, &ch.interpolator, &ch.kind, &ch.target, &ch.field, ch.keys).hash(h);
            }
            Row::Contains { parent, child, node } => {
                c.contains += 1;
                (parent, child, node).hash(h);
            }
            Row::Meta { object, entry: e, via } => {
                c.meta += 1;
                (object, &e.key, &e.text, e.num.map(f64::to_bits), e.origin.code(), via).hash(h);
            }
            Row::Key(k) => {
                c.keys += 1;
                k.hash(h);
            }
            Row::Weight { attribute, weight } => {
                c.weights += 1;
                (attribute, weight.to_bits()).hash(h);
            }
        }
    }

    fn rows(&self, table: usize) -> usize {
        let c = &self.counts;
        [c.versions, c.nodes, c.channels, c.contains, c.meta, c.keys, c.weights][table]
    }

    /// How `back` differs from this, as a copy's error says it; `None` where it does not.
    fn differs(&self, back: &Tally) -> Option<String> {
        let table = (0..TABLES.len())
            .find(|&t| self.rows(t) != back.rows(t) || self.hashes[t].finish() != back.hashes[t].finish())?;
        let (sent, read) = (self.rows(table), back.rows(table));
        Some(if sent == read {
            format!("its {} rows read back with other values than were sent", TABLES[table])
        } else {
            format!("{sent} {} rows were sent and {read} read back", TABLES[table])
        })
    }
}

/// Copies the library `from` into `to`, which must hold no object (a new file, a server database
/// animdb has not used, or one whose objects were all removed) unless `replace` (its objects then
/// go, in the copy's transaction): its keys and weights become `from`'s. `progress` hears how many rows were sent, then how many read back, every thousand or so. Returns what
/// `to` holds, as read back from it before the copy was committed.
pub fn copy(
    from: &dyn Store,
    to: &mut dyn Store,
    replace: bool,
    progress: &mut dyn FnMut(Stage, &Counts),
) -> Result<Counts> {
    let mut restore = to.restore(replace)?;
    let mut sent = Tally::default();
    from.dump(&mut |row| {
        sent.add(&row);
        if sent.counts.rows() % 1024 == 1 {
            progress(Stage::Sending, &sent.counts);
        }
        restore.put(row)
    })?;
    let mut back = Tally::default();
    restore.dump(&mut |row| {
        back.add(&row);
        if back.counts.rows() % 1024 == 1 {
            progress(Stage::ReadingBack, &back.counts);
        }
        Ok(())
    })?;
    if let Some(how) = sent.differs(&back) {
        return Err(DbError::Invalid(format!(
            "the copy does not read back as what was read: {how}; nothing was copied"
        )));
    }
    restore.commit()?;
    Ok(back.counts)
}

/// The error of a restore into a library that holds objects, not asked to replace them.
pub(crate) fn not_empty(objects: i64) -> DbError {
    DbError::NotEmpty { objects }
}

/// A kind as stored, refused where it is none of the three.
pub(crate) fn kind_of(s: &str) -> Result<Kind> {
    Kind::parse(s)
        .ok_or_else(|| DbError::Invalid(format!("an object of kind {s:?}, which is none of scene, model, motion")))
}

/// The error of a metadata row of an object not given before it.
pub(crate) fn unknown(object: ObjectId) -> DbError {
    DbError::Invalid(format!("a metadata row of object {}, which the copy has not given", object.0))
}

/// Keys and weights in one order whatever the store's collation: by their bytes.
pub(crate) fn sorted<T>(mut rows: Vec<(String, T)>) -> Vec<(String, T)> {
    rows.sort_by(|a, b| a.0.as_bytes().cmp(b.0.as_bytes()));
    rows
}

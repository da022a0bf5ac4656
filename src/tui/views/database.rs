//! The Database view (Table 1 task 24, and inspecting the library's metadata): the stored objects by
//! kind, and the selected one's metadata (own, derived, carried up), what it contains and is part of,
//! and its versions.

use animdb::db::{Kind, Object, ObjectId, ObjectInfo, Store};

/// Up to this many contained objects, a selected object's carried-up metadata is listed with its
/// own; past it (a scene of 20,000 models carries 280,000 values) only its own and derived are, and
/// a line says where the rest is.
pub const CARRIED_SHOWN: usize = 100;

/// How many of what the selected object holds are named (then how many more): a scene of 20,000
/// models is not one line of 20,000.
pub const NAMED: usize = 20;

#[derive(Default)]
pub struct DbView {
    /// None: every kind.
    pub kind: Option<Kind>,
    pub objects: Vec<ObjectInfo>,
    pub cursor: usize,
    /// The rows the list showed at its last draw: a page, for PageUp and PageDown.
    pub page: usize,
    pub detail: Option<Object>,
    /// How many objects the selected one holds (its detail names the first [`NAMED`]).
    pub held: usize,
    pub history: Vec<ObjectInfo>,
    /// Each version of the selected name, newest first: (version, when stored, how it was made).
    pub versions: Vec<(u32, f64, String)>,
    /// The ranked query's weights, by attribute.
    pub weights: Vec<(String, f64)>,
    /// The library changed while the view was not shown: it reads it again when it is next drawn
    /// (a library of 100,000 objects is not listed again for every statement run in another view).
    pub stale: bool,
}

impl DbView {
    pub fn refresh(&mut self, store: &dyn Store) {
        self.objects = store.list(self.kind).unwrap_or_default();
        self.stale = false;
        self.select(store);
    }

    /// Reads the library again where it changed while the view was not shown.
    pub fn fresh(&mut self, store: &dyn Store) {
        if self.stale {
            self.refresh(store);
        }
    }

    /// Reads what the view shows of the object under the cursor.
    pub fn select(&mut self, store: &dyn Store) {
        self.cursor = self.cursor.min(self.objects.len().saturating_sub(1));
        let sel = self.objects.get(self.cursor);
        let found = sel.and_then(|o| detail(store, o.id).ok());
        self.held = found.as_ref().map_or(0, |(_, n)| *n);
        self.detail = found.map(|(o, _)| o);
        self.history = sel.and_then(|o| store.history(o.kind, &o.name).ok()).unwrap_or_default();
        self.versions = self
            .history
            .iter()
            .rev()
            .map(|h| {
                let meta = store.own_meta(h.id).unwrap_or_default();
                (h.version, h.created, animdb::db::provenance::version_summary(&meta))
            })
            .collect();
        self.weights = store.weights().unwrap_or_default();
    }

    /// Each version as the view shows it, newest first: when it was stored, said as of now (the view
    /// may stay open for minutes on one selection), and how it was made.
    pub fn version_lines(&self) -> Vec<(u32, String)> {
        let line = |(v, when, what): &(u32, f64, String)| (*v, format!("v{v}  {}  {what}", animdb::db::age(*when)));
        self.versions.iter().map(line).collect()
    }

    /// Whether `command` only moves the cursor (the list stays as it is).
    pub fn moves(&self, name: &str) -> bool {
        super::moved(self.cursor, name, self.objects.len(), self.page.max(1)).is_some()
    }

    pub fn command(&mut self, name: &str) {
        if let Some(c) = super::moved(self.cursor, name, self.objects.len(), self.page.max(1)) {
            self.cursor = c;
            return;
        }
        if name == "kind_filter" {
            self.kind = match self.kind {
                None => Some(Kind::Scene),
                Some(Kind::Scene) => Some(Kind::Model),
                Some(Kind::Model) => Some(Kind::Motion),
                Some(Kind::Motion) => None,
            };
            self.cursor = 0;
        }
    }
}

/// What the view shows of an object: who it is, its metadata (carried-up values only when it holds
/// few objects, see [`CARRIED_SHOWN`]), the first it holds and how many, and what holds it; not its
/// scene graph.
fn detail(store: &dyn Store, id: ObjectId) -> animdb::db::Result<(Object, usize)> {
    let src = store.outline(id, animdb::db::Held::First(NAMED))?;
    let meta = if src.held <= CARRIED_SHOWN { store.meta(id)? } else { store.own_meta(id)? };
    let held = src.held;
    let object = Object {
        info: src.info,
        vrml: String::new(),
        nodes: Vec::new(),
        channels: src.channels,
        meta,
        children: src.children,
        parents: src.parents,
    };
    Ok((object, held))
}

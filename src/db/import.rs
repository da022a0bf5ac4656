//! Import: a scene graph (from a VRML97 or BVH file) becomes a scene object, a model object for each
//! humanoid or top-level model, and a motion object for each motion, with derived metadata and
//! containment, stored in one transaction.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use super::meta::{self, MetaEntry, Origin};
use super::rows::NodeRows;
use super::{ChannelRow, ChildRef, Kind, NewObject, ObjectId, Result, Store};
use crate::load::{self, LoadOptions};
use crate::scene::attach::unique_name;
use crate::scene::carry;
use crate::scene::extract::{subscene, subscene_among};
use crate::scene::hanim::{self, HAnim};
use crate::scene::motion::{self, Motion};
use crate::scene::summary;
use crate::scene::{NodeId, Scene};
use crate::vrml::{self, ReadError};

#[derive(Debug, Clone, Default)]
pub struct ImportOptions {
    /// The scene's name (default: the file's stem).
    pub name: Option<String>,
    /// Metadata given by the user, for the scene and everything in it.
    pub meta: Vec<MetaEntry>,
    pub load: LoadOptions,
}

/// What one import stored.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Imported {
    pub source: Option<String>,
    pub objects: Vec<StoredObject>,
    pub warnings: Vec<crate::diagnostic::Diagnostic>,
}

/// One object of an import, as it is in the database after it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StoredObject {
    pub kind: Kind,
    pub name: String,
    pub id: ObjectId,
    /// Whether the import made this version; `false` where the newest version stored was the same
    /// (same scene graph, same own metadata) and is the one kept.
    pub made: bool,
}

impl Imported {
    pub fn count(&self, k: Kind) -> usize {
        self.objects.iter().filter(|o| o.kind == k).count()
    }

    /// The scene the import stored (or found unchanged).
    pub fn scene(&self) -> Option<&StoredObject> {
        self.objects.iter().find(|o| o.kind == Kind::Scene)
    }

    /// Whether nothing was stored: every object was there already, unchanged.
    pub fn unchanged(&self) -> bool {
        self.objects.iter().all(|o| !o.made)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{0}")]
    Read(#[from] ReadError),
    #[error("{0}")]
    Db(#[from] super::DbError),
}

impl ImportError {
    pub fn diagnostic(&self) -> crate::diagnostic::Diagnostic {
        match self {
            ImportError::Read(e) => e.diagnostic(),
            ImportError::Db(e) => crate::diagnostic::Diagnostic::error(e.to_string()),
        }
    }
}

/// The structure of a scene graph as rows: depth-first, each node with its parent's index.
pub fn node_rows(scene: &Scene) -> NodeRows {
    let mut rows = NodeRows::default();
    let mut seen = vec![false; scene.nodes.len()];
    fn walk(scene: &Scene, id: NodeId, parent: Option<u32>, rows: &mut NodeRows, seen: &mut [bool]) {
        if std::mem::replace(&mut seen[id.0 as usize], true) {
            return;
        }
        let n = scene.node(id);
        let name = n.field("name").and_then(|v| v.as_str());
        let index = rows.push(parent, n.type_name(), n.def, name);
        scene.for_each_child(id, |c| walk(scene, c, Some(index), rows, seen));
    }
    for r in scene.roots() {
        walk(scene, r, None, &mut rows, &mut seen);
    }
    rows
}

pub fn model_name(scene: &Scene, id: NodeId, scene_name: &str, k: usize) -> String {
    let n = scene.node(id);
    let hanim_name = n.field("name").and_then(|v| v.as_str()).filter(|s| !s.is_empty());
    let def = n.def.filter(|d| !d.is_empty());
    match (n.hanim(), hanim_name, def) {
        // A Humanoid DEFed as "Humanoid" is better known by its H-Anim name.
        (Some(HAnim::Humanoid), Some(name), Some(d)) if d.eq_ignore_ascii_case("humanoid") => name.to_string(),
        (_, _, Some(d)) => d.to_string(),
        (_, Some(name), None) => name.to_string(),
        _ => format!("{scene_name}_model{k}"),
    }
}

/// The models of a scene: top-level nodes holding shapes, and humanoids wherever they are.
pub fn model_roots(scene: &Scene) -> Vec<NodeId> {
    let label = |id: NodeId| {
        let n = scene.node(id);
        n.label().unwrap_or_else(|| n.type_name())
    };
    // A top-level node is taken by its name: one named as a model is (an unnamed Transform holding
    // nothing, beside one holding a shape, is taken with it).
    let roots = scene.roots();
    let flags = summary::model_flags(scene, &roots);
    let top: HashSet<&str> = roots.iter().zip(&flags).filter(|(_, m)| **m).map(|(id, _)| label(*id)).collect();
    let mut out: Vec<NodeId> = roots.into_iter().filter(|id| top.contains(label(*id))).collect();
    let humanoids = hanim::humanoids(scene);
    if humanoids.is_empty() {
        return out;
    }
    // The nodes under the top-level models, gathered once: a walk of every model for each humanoid
    // cost models × humanoids.
    let mut under = vec![false; scene.nodes.len()];
    let mark = |root: NodeId, under: &mut [bool]| {
        for id in subtree(scene, root) {
            under[id.0 as usize] = true;
        }
    };
    for m in &out {
        mark(*m, &mut under);
    }
    for h in humanoids {
        if !under[h.0 as usize] {
            mark(h, &mut under);
            out.push(h);
        }
    }
    out
}

/// Every node under `root` (itself included).
fn subtree(scene: &Scene, root: NodeId) -> foldhash::HashSet<NodeId> {
    let mut seen = <foldhash::HashSet<NodeId> as foldhash::HashSetExt>::new();
    let mut stack = vec![root];
    while let Some(id) = stack.pop() {
        if seen.insert(id) {
            stack.extend(scene.children_of(id));
        }
    }
    seen
}

/// What a motion drives, by name, for storing beside its VRML.
pub fn channels(scene: &Scene, m: &Motion) -> Vec<ChannelRow> {
    let mut out = Vec::new();
    for c in &m.channels {
        for t in &c.targets {
            let node = scene.node(t.node);
            let target = if node.hanim() == Some(HAnim::Joint) {
                node.field("name").and_then(|v| v.as_str()).map(str::to_string)
            } else {
                None
            }
            .or_else(|| node.def.map(str::to_string))
            .unwrap_or_default();
            out.push(ChannelRow {
                interpolator: scene.node(c.interpolator).def.map(str::to_string).unwrap_or_default(),
                kind: c.kind.name().to_string(),
                target,
                field: t.field.clone(),
                keys: c.keys as u32,
            });
        }
    }
    out
}

/// The motion's own nodes (TimeSensor and interpolators) as a scene of their own.
pub fn motion_scene(scene: &Scene, m: &Motion) -> Scene {
    let mut roots = vec![m.sensor];
    roots.extend(m.channels.iter().map(|c| c.interpolator));
    subscene(scene, &roots)
}

/// Names and metadata given to particular objects of a scene (by their kind and the name the scene
/// gives them: a model's DEF, a motion's name), as a catalog does.
#[derive(Debug, Clone, Default)]
pub struct Naming {
    pub objects: HashMap<(Kind, String), (Option<String>, Vec<MetaEntry>)>,
    /// Objects whose own metadata is all given here (a file animdb wrote lists all of it): they do not
    /// take what the version before them had.
    pub described: HashSet<(Kind, String)>,
}

impl Naming {
    fn name(&self, kind: Kind, found: &str) -> String {
        self.objects.get(&(kind, found.to_string())).and_then(|o| o.0.clone()).unwrap_or_else(|| found.to_string())
    }
    fn meta(&self, kind: Kind, found: &str) -> Vec<MetaEntry> {
        self.objects.get(&(kind, found.to_string())).map(|o| o.1.clone()).unwrap_or_default()
    }
}

/// Most models of one scene stored as objects of their own. A file of a million top-level boxes
/// stays whole in its scene, but a million model objects (each with its metadata, carried up to the
/// scene) would cost minutes to store and bury every other model in `ls` and in rankings.
pub const MAX_MODELS: usize = 20_000;

/// The objects a scene becomes, children before containers (motions, then models, then the scene).
pub struct SceneBatch {
    pub objects: Vec<NewObject>,
    /// Models past [`MAX_MODELS`], kept in the scene only.
    pub unstored_models: usize,
}

impl SceneBatch {
    /// What the user is told about the models left in the scene only.
    pub fn warning(&self) -> Option<String> {
        (self.unstored_models > 0).then(|| {
            format!(
                "the scene has {} models: the first {MAX_MODELS} are stored as models of their own, the other {} are kept in the scene only (import a part of the file to store them)",
                MAX_MODELS + self.unstored_models,
                self.unstored_models
            )
        })
    }
}

pub fn batch_for_scene(
    scene_name: &str,
    scene: &Scene,
    source: Option<&str>,
    own: &[MetaEntry],
    naming: &Naming,
) -> SceneBatch {
    let mut batch = Vec::new();
    let mut names: HashSet<String> = HashSet::new();
    let source_meta = source.map(|s| MetaEntry::text("source", s, Origin::Derived));
    let with_common = |mut m: Vec<MetaEntry>| {
        m.extend(own.iter().cloned());
        m.extend(source_meta.clone());
        m
    };
    let motions = motion::motions(scene);
    // A catalogue that names a model placed by a Transform of the scene's own takes the model from
    // inside it, so that the same model placed elsewhere in another scene stays one object.
    let label = |id: NodeId| scene.node(id).label().map(str::to_string).unwrap_or_default();
    let known = |id: NodeId| naming.objects.contains_key(&(Kind::Model, label(id)));
    let mut models: Vec<NodeId> = model_roots(scene);
    let unstored_models = models.len().saturating_sub(MAX_MODELS);
    let total_models = models.len();
    models.truncate(MAX_MODELS);
    let models: Vec<NodeId> = models
        .into_iter()
        .map(|root| match scene.children_of(root).as_slice() {
            [only] if !known(root) && known(*only) => *only,
            _ => root,
        })
        .collect();
    let rest = meta::AtRest::of(scene, &models);
    let mut motion_index = Vec::new();
    for m in &motions {
        let name = unique_name(&naming.name(Kind::Motion, &m.name), &mut names);
        let mut meta = meta::motion_meta(scene, m);
        meta.extend(naming.meta(Kind::Motion, &m.name));
        let ms = motion_scene(scene, m);
        batch.push(NewObject {
            kind: Kind::Motion,
            name,
            vrml: vrml::write(&ms),
            nodes: node_rows(&ms),
            channels: channels(scene, m),
            meta: with_common(meta),
            children: Vec::new(),
        });
        motion_index.push(batch.len() - 1);
    }
    let mut model_index = Vec::new();
    let mut model_names: HashSet<String> = HashSet::new();
    // The nodes each motion moves, looked up in each model's nodes, gathered once a model: a walk
    // of the model for each target of each motion was a cost of models × motions × targets.
    let targets: Vec<Vec<NodeId>> = motions.iter().map(|m| m.target_nodes()).collect();
    let routes = scene.routes();
    for (k, &root) in models.iter().enumerate() {
        let found = model_name(scene, root, scene_name, k + 1);
        let nodes = subtree(scene, root);
        let name = unique_name(&naming.name(Kind::Model, &found), &mut model_names);
        let mut meta = meta::model_meta(scene, root, &rest);
        meta.extend(naming.meta(Kind::Model, &found));
        let ms = subscene_among(scene, &[root], &routes);
        // A motion is on the model whose nodes it moves.
        let children = motions
            .iter()
            .zip(&motion_index)
            .zip(&targets)
            .filter(|(_, ts)| ts.iter().any(|t| nodes.contains(t)))
            .map(|((_, &i), _)| (ChildRef::Batch(i), scene.node(root).def.map(str::to_string)))
            .collect();
        batch.push(NewObject {
            kind: Kind::Model,
            name,
            vrml: vrml::write(&ms),
            nodes: node_rows(&ms),
            channels: Vec::new(),
            meta: with_common(meta),
            children,
        });
        model_index.push((batch.len() - 1, root));
    }
    let mut children: Vec<(ChildRef, Option<String>)> =
        model_index.iter().map(|(i, root)| (ChildRef::Batch(*i), scene.node(*root).def.map(str::to_string))).collect();
    children.extend(
        motion_index
            .iter()
            .zip(&motions)
            .map(|(i, m)| (ChildRef::Batch(*i), scene.node(m.sensor).def.map(str::to_string))),
    );
    // The scene's text and its rows are each a walk of the whole graph (seconds for millions of
    // nodes): they are made side by side.
    let (vrml, nodes) = std::thread::scope(|s| {
        let rows = s.spawn(|| node_rows(scene));
        (vrml::write(scene), rows.join().expect("the rows of a scene are made without panicking"))
    });
    batch.push(NewObject {
        kind: Kind::Scene,
        name: scene_name.to_string(),
        vrml,
        nodes,
        channels: Vec::new(),
        meta: with_common({
            let mut m = meta::scene_meta(scene, total_models, &motions, &rest);
            m.extend(naming.meta(Kind::Scene, scene_name));
            m
        }),
        children,
    });
    SceneBatch { objects: batch, unstored_models }
}

/// Stores a scene graph as objects, in one transaction.
pub fn import_scene(
    store: &mut dyn Store,
    name: &str,
    scene: &Scene,
    source: Option<&str>,
    own: &[MetaEntry],
) -> Result<Imported> {
    put(store, batch_for_scene(name, scene, source, own, &Naming::default()), source, None)
}

fn put(
    store: &mut dyn Store,
    batch: SceneBatch,
    source: Option<&str>,
    expect: Option<&super::Expect>,
) -> Result<Imported> {
    within(&batch.objects, super::MAX_OBJECT_BYTES)?;
    let warnings = batch
        .warning()
        .map(|w| {
            let d = crate::diagnostic::Diagnostic::warning(w);
            match source {
                Some(s) => d.origin(s),
                None => d,
            }
        })
        .into_iter()
        .collect();
    let named: Vec<(Kind, String)> = batch.objects.iter().map(|o| (o.kind, o.name.clone())).collect();
    // Whether this write made each: said by the store inside its transaction, so that of two imports
    // of one file at once, one says stored and the other unchanged.
    let ids = store.put_batch_made(batch.objects, expect)?;
    Ok(Imported {
        source: source.map(str::to_string),
        objects: named
            .into_iter()
            .zip(ids)
            .map(|((kind, name), (id, made))| StoredObject { kind, name, id, made })
            .collect(),
        warnings,
    })
}

/// Every object's VRML at most `limit` bytes.
fn within(objects: &[NewObject], limit: usize) -> Result<()> {
    match objects.iter().find(|o| o.vrml.len() > limit) {
        Some(o) => Err(super::DbError::TooBig { kind: o.kind, name: o.name.clone(), bytes: o.vrml.len(), limit }),
        None => Ok(()),
    }
}

/// Stores a scene a session made as the next version of `name` (SAVE … TO DATABASE), in one transaction:
/// each object keeps the own metadata (category, keywords, …) of the stored object it is a new version
/// of, which the scene graph does not carry. Derived metadata is worked out afresh.
/// Stores `scene` as the next version of `name`, with its models and motions, in one transaction;
/// with `read`, only if the newest stored version is still that one ([`super::DbError::Conflict`]
/// else).
pub fn save_scene(
    store: &mut dyn Store,
    name: &str,
    scene: &Scene,
    source: Option<&str>,
    read: Option<u32>,
) -> Result<Imported> {
    save_scene_with(store, name, scene, source, read, &|_, _| None)
}

/// [`save_scene`] with what a session knows of the objects it made (their provenance, what they
/// inherit).
pub fn save_scene_with(
    store: &mut dyn Store,
    name: &str,
    scene: &Scene,
    source: Option<&str>,
    read: Option<u32>,
    extra: &super::export::Extra,
) -> Result<Imported> {
    let mut batch = batch_for_scene(name, scene, source, &[], &Naming::default());
    inherit_own_meta(store, &mut batch, &Naming::default())?;
    super::export::add_extra(&mut batch.objects, extra);
    let expect = read.map(|version| super::Expect { kind: Kind::Scene, name: name.to_string(), version });
    put(store, batch, source, expect.as_ref())
}

/// Reads a VRML97 or BVH file and stores what it holds. A file animdb wrote gives back each motion's
/// own clock and what the library knew of each object ([`crate::scene::carry`]); an object the file
/// says nothing of keeps the own metadata (category, keywords, …) of the version it follows, so that an
/// import never leaves the library knowing less.
pub fn import_file(
    store: &mut dyn Store,
    path: &Path,
    opts: &ImportOptions,
) -> std::result::Result<Imported, ImportError> {
    let mut loaded = load::read_scene(path, &opts.load)?;
    let shown = path.display().to_string();
    let mut own = opts.meta.clone();
    if let load::Format::Bvh { frame_time, .. } = loaded.format {
        own.push(MetaEntry::num("frame_time", frame_time, Origin::Derived));
    }
    let mut notes = Vec::new();
    let mut naming = Naming::default();
    let mut weights = Vec::new();
    let mut title = None;
    if let Some((carried, bad)) = carry::unpack(&mut loaded.parsed.scene) {
        for b in bad {
            notes.push(
                crate::diagnostic::Diagnostic::warning(format!(
                    "animdb's record {} of the file's WorldInfo was not read: {}",
                    b.line, b.message
                ))
                .origin(shown.clone()),
            );
        }
        for d in carried.objects {
            let Some(kind) = Kind::parse(&d.kind) else { continue };
            if kind == Kind::Scene && title.is_none() {
                title = Some(d.name.clone());
            }
            let mut meta: Vec<MetaEntry> =
                d.meta.iter().filter_map(|(k, v)| MetaEntry::parse_pair(&format!("{k}={v}"))).collect();
            meta.extend(super::provenance::entries(&d.sources, &d.made_by));
            naming.described.insert((kind, d.stored_as.clone().unwrap_or_else(|| d.name.clone())));
            naming.objects.insert((kind, d.name), (d.stored_as, meta));
        }
        weights = carried.weights;
    }
    let name = opts.name.clone().or(title).unwrap_or_else(|| load::stem(path));
    let mut batch = batch_for_scene(&name, &loaded.parsed.scene, Some(&shown), &own, &naming);
    // The batch holds all that is stored: the scene graph (of a 200 MB file, 540 MB) is let go
    // before the store holds its copy of the batch's VRML.
    drop(std::mem::take(&mut loaded.parsed.scene));
    inherit_own_meta(store, &mut batch, &naming)?;
    let mut imported = put(store, batch, Some(&shown), None)?;
    // The library's weights stay as its users set them: only an attribute it has no weight for takes
    // the file's.
    let known: HashSet<String> = store.weights()?.into_iter().map(|(a, _)| a).collect();
    for (attribute, w) in weights.into_iter().filter(|(a, w)| !known.contains(a) && w.is_finite() && *w >= 0.0) {
        store.set_weight(&attribute, w)?;
    }
    let stored = std::mem::take(&mut imported.warnings);
    imported.warnings = loaded.parsed.warnings.iter().map(|w| w.diagnostic()).chain(notes).chain(stored).collect();
    Ok(imported)
}

/// Each object of `batch` the file did not describe keeps the own metadata of the newest version of
/// its name that it does not set itself.
fn inherit_own_meta(store: &dyn Store, batch: &mut SceneBatch, naming: &Naming) -> Result<()> {
    for o in &mut batch.objects {
        if naming.described.contains(&(o.kind, o.name.clone())) {
            continue;
        }
        let Some(prev) = store.find(Some(o.kind), &o.name)? else { continue };
        let own = store.meta(prev.id)?.into_iter().filter(|m| m.origin == Origin::Own);
        for m in own.filter(|m| !super::provenance::is_provenance(&m.key)) {
            if !o.meta.iter().any(|e| e.key == m.key) {
                o.meta.push(m);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn models_past_the_limit_stay_in_the_scene_and_are_said() {
        let mut text = String::from("#VRML V2.0 utf8\n");
        for k in 0..MAX_MODELS + 3 {
            text.push_str(&format!("DEF M{k} Transform {{ children Shape {{ geometry Box {{ }} }} }}\n"));
        }
        let scene = crate::vrml::read_str(&text).unwrap().scene;
        let batch = batch_for_scene("many", &scene, Some("many.wrl"), &[], &Naming::default());
        assert_eq!(batch.unstored_models, 3);
        assert_eq!(batch.objects.iter().filter(|o| o.kind == Kind::Model).count(), MAX_MODELS);
        let warning = batch.warning().unwrap();
        assert!(warning.contains(&format!("has {} models", MAX_MODELS + 3)), "{warning}");
        // The scene keeps all of them, and says how many it holds.
        let s = batch.objects.iter().find(|o| o.kind == Kind::Scene).unwrap();
        assert!(s.vrml.contains(&format!("DEF M{} ", MAX_MODELS + 2)));
        let models = s.meta.iter().find(|m| m.key == "models").unwrap();
        assert_eq!(models.num, Some((MAX_MODELS + 3) as f64));
    }

    #[test]
    fn an_object_longer_than_the_library_stores_is_refused_by_name() {
        let scene =
            crate::vrml::read_str("#VRML V2.0 utf8\nDEF Box1 Transform { children Shape { geometry Box { } } }\n")
                .unwrap()
                .scene;
        let batch = batch_for_scene("boxes", &scene, None, &[], &Naming::default());
        assert!(within(&batch.objects, 1 << 20).is_ok());
        let e = within(&batch.objects, 40).unwrap_err().to_string();
        assert!(e.starts_with("the model Box1 would be 0 MB of VRML, more than the 0 MB"), "{e}");
    }
}

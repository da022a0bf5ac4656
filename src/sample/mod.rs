//! The sample library: the scenes, models and motions the paper's scripts use (Maggie, Barmaid, Nancy,
//! Andy, the dog, the balls, the furniture), generated here, written to `sample_db/` as VRML97 files and
//! a catalog, and embedded in the binary to seed new databases.

pub mod figure;
pub mod motions;
pub mod props;
pub mod scenes;

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::db::import::{Naming, batch_for_scene};
use crate::db::meta::{MetaEntry, Origin};
use crate::db::{ChildRef, Kind, NewObject, Result, Store};
use crate::scene::Scene;
use crate::vrml;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/sample_files.rs"));
}

/// One object of a sample scene: how the scene knows it, the name it is stored under, its metadata.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectEntry {
    pub kind: String,
    /// The model's DEF name or the motion's name in the scene.
    pub node: String,
    /// Stored under this name instead (two different balls are both `ball` in their scenes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default)]
    pub meta: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneEntry {
    pub name: String,
    #[serde(default)]
    pub meta: BTreeMap<String, String>,
    #[serde(default)]
    pub objects: Vec<ObjectEntry>,
}

impl SceneEntry {
    pub fn file(&self) -> String {
        format!("{}.wrl", self.name)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Catalog {
    pub scene: Vec<SceneEntry>,
}

/// Every sample scene, freshly generated.
pub fn library() -> Vec<(SceneEntry, Scene)> {
    vec![
        scenes::nancy_walking(),
        scenes::andy_standing(),
        scenes::maggie_on_sofa(),
        scenes::barmaid_wiping_table(),
        scenes::dog_wagging(),
        scenes::dog_kicking(),
        scenes::dog_running(),
        scenes::croquet(),
        scenes::tennis(),
        scenes::bowling_alley(),
        scenes::scene_with_room(),
        scenes::bedroom(),
    ]
}

const HEADER: &str = "# The sample library of animdb, written by `animdb sample-db --write sample_db/`.\n\
                      # Each [[scene]] is the file <name>.wrl; its objects are named and described here.\n\n";

/// The files of the sample library: name → text.
pub fn files() -> Vec<(String, String)> {
    let lib = library();
    let catalog = Catalog { scene: lib.iter().map(|(e, _)| e.clone()).collect() };
    let mut out: Vec<(String, String)> = lib.iter().map(|(e, s)| (e.file(), vrml::write(s))).collect();
    out.push((
        "catalog.toml".into(),
        format!("{HEADER}{}", toml::to_string(&catalog).expect("the catalog serialises")),
    ));
    out
}

/// Writes the sample library into `dir`.
pub fn write_dir(dir: &Path) -> std::io::Result<Vec<String>> {
    std::fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    for (name, text) in files() {
        std::fs::write(dir.join(&name), text)?;
        written.push(name);
    }
    Ok(written)
}

/// The sample files embedded in this binary.
pub fn embedded_files() -> &'static [(&'static str, &'static str)] {
    embedded::FILES
}

fn entry_meta(m: &BTreeMap<String, String>) -> Vec<MetaEntry> {
    m.iter().filter_map(|(k, v)| MetaEntry::parse_pair(&format!("{k}={v}"))).collect()
}

/// The names the sample library stores: its scenes, models and motions.
pub fn names() -> Vec<String> {
    let Some((_, text)) = embedded_files().iter().find(|f| f.0 == "catalog.toml") else { return Vec::new() };
    let Ok(catalog) = toml::from_str::<Catalog>(text) else { return Vec::new() };
    catalog
        .scene
        .iter()
        .flat_map(|s| {
            std::iter::once(s.name.clone()).chain(s.objects.iter().map(|o| o.name.clone().unwrap_or(o.node.clone())))
        })
        .collect()
}

/// Stores the embedded sample library, in one transaction.
pub fn seed(store: &mut dyn Store) -> Result<()> {
    let files = embedded_files();
    let text = |n: &str| files.iter().find(|f| f.0 == n).map(|f| f.1);
    let catalog: Catalog = toml::from_str(text("catalog.toml").ok_or_else(|| invalid("catalog.toml is missing"))?)
        .map_err(|e| invalid(&format!("catalog.toml: {e}")))?;
    let mut batch: Vec<NewObject> = Vec::new();
    for entry in &catalog.scene {
        let file = entry.file();
        let vrml_text = text(&file).ok_or_else(|| invalid(&format!("{file} is missing")))?;
        let scene = vrml::read_str(vrml_text).map_err(|e| invalid(&format!("{file}: {e}")))?.scene;
        let mut naming = Naming::default();
        for o in &entry.objects {
            let kind = Kind::parse(&o.kind)
                .ok_or_else(|| invalid(&format!("{file}: kind {} is not model or motion", o.kind)))?;
            naming.objects.insert((kind, o.node.clone()), (o.name.clone(), entry_meta(&o.meta)));
        }
        let mut own = entry_meta(&entry.meta);
        for m in &mut own {
            m.origin = Origin::Own;
        }
        let offset = batch.len();
        let mut part = batch_for_scene(&entry.name, &scene, Some(&format!("sample_db/{file}")), &[], &naming).objects;
        // The scene's own metadata is the scene's alone; its objects have theirs from the catalog.
        if let Some(s) = part.iter_mut().find(|o| o.kind == Kind::Scene) {
            s.meta.extend(own);
        }
        for o in &mut part {
            for c in &mut o.children {
                if let ChildRef::Batch(k) = &mut c.0 {
                    *k += offset;
                }
            }
        }
        batch.extend(part);
    }
    store.put_batch(batch)?;
    Ok(())
}

fn invalid(msg: &str) -> crate::db::DbError {
    crate::db::DbError::Invalid(format!("sample library: {msg}"))
}

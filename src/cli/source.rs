//! What a command reads: a VRML97 or BVH file, standard input (`-`), or an object of the database by
//! name. `render`, `info`, `pose`, `retarget` and `map` take any of them the same way.

use std::path::{Path, PathBuf};

use animdb::db::{Kind, Store, export};
use animdb::diagnostic::Diagnostic;
use animdb::vrml::Parsed;

use super::db::DbArgs;

/// A name no stored object has (a path, or a name with a file's extension): a file that is not
/// there is said to be missing rather than looked up in a database, which would be made for it.
fn looks_like_a_file(source: &str) -> bool {
    const EXTENSIONS: [&str; 6] = ["wrl", "wrz", "gz", "vrml", "bvh", "x3dv"];
    source.contains('/')
        || Path::new(source)
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// A file, or standard input for `-`, with the reader's warnings; what is wrong with it as a
/// diagnostic.
pub fn read_diagnosed(path: &Path) -> Result<Parsed, Box<Diagnostic>> {
    if path == Path::new("-") {
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut std::io::stdin().lock(), &mut bytes)
            .map_err(|e| Box::new(Diagnostic::error(format!("cannot read standard input: {e}"))))?;
        let named = Path::new("<stdin>");
        return animdb::load::read_scene_bytes(&bytes, named, &Default::default())
            .map(|l| l.parsed)
            .map_err(|e| Box::new(e.diagnostic()));
    }
    animdb::load::read_scene(path, &Default::default()).map(|l| l.parsed).map_err(|e| Box::new(e.diagnostic()))
}

/// [`read_diagnosed`], its error drawn in full.
pub fn read_file(path: &Path) -> Result<Parsed, String> {
    read_diagnosed(path).map_err(|d| d.to_string())
}

/// A file when one is there (or the name looks like one), else a scene, model or motion of the
/// database, assembled as `export` writes it.
pub fn read(source: &str, db: &DbArgs) -> Result<Parsed, String> {
    let path = PathBuf::from(source);
    if source == "-" || path.exists() || looks_like_a_file(source) {
        return read_file(&path);
    }
    let store = super::db::open(db)?;
    let found = Kind::ALL.into_iter().find_map(|k| store.find(Some(k), source).ok().flatten()).ok_or_else(|| {
        let hint =
            animdb::db::suggest_name(&store, None, source).map(|s| format!("; did you mean {s}?")).unwrap_or_default();
        format!("error: {source} is neither a file nor an object of the database{hint}")
    })?;
    let scene = export::assemble(&store, found.id).map_err(|e| format!("error: {e}"))?;
    Ok(Parsed { scene, warnings: Vec::new() })
}

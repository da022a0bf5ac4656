//! Reading a scene from any file animdb understands: VRML97 (plain or gzip) or BVH, told apart by content.

use std::path::Path;

use crate::bvh;
use crate::vrml::{self, Parsed, ReadError, ReadOptions};

/// How to read a file, whatever its format.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    pub vrml: ReadOptions,
    /// BVH units to metres; detected from the skeleton when not given.
    pub bvh_scale: Option<f64>,
}

pub fn is_bvh(bytes: &[u8]) -> bool {
    let b = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let start = b.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(b.len());
    b[start..].len() >= 9 && b[start..start + 9].eq_ignore_ascii_case(b"HIERARCHY")
}

/// The files under `dir` (every level down, in name order) that [`read_scene`] reads by their names:
/// `.wrl`, `.wrz`, `.wrl.gz` and `.bvh`, in any case. Folders that cannot be read are left out.
pub fn scene_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            let p = e.path();
            // A link to a folder is not followed: a link back up would never end.
            match e.file_type() {
                Ok(t) if t.is_dir() => stack.push(p),
                Ok(_) if is_scene_name(&p) && p.is_file() => out.push(p),
                _ => {}
            }
        }
    }
    out.sort();
    out
}

fn is_scene_name(p: &Path) -> bool {
    let n = p.file_name().and_then(|n| n.to_str()).unwrap_or("").to_lowercase();
    [".wrl", ".wrz", ".wrl.gz", ".bvh"].iter().any(|e| n.ends_with(e))
}

/// The file's stem without `.wrl` / `.gz` / `.bvh`: the name an imported object gets by default.
pub fn stem(path: &Path) -> String {
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    let mut s = name.as_str();
    for ext in [".gz", ".wrz", ".wrl", ".bvh", ".WRL", ".BVH"] {
        s = s.strip_suffix(ext).unwrap_or(s);
    }
    s.to_string()
}

/// What a file held, and what its format says beyond the scene graph.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub parsed: Parsed,
    pub format: Format,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Format {
    Vrml,
    Bvh { frames: usize, frame_time: f64, scale: f64 },
}

/// A scene from a VRML97 or BVH file. VRML is read as it comes (see [`vrml::stream`]), not held whole.
pub fn read_scene(path: &Path, opts: &LoadOptions) -> Result<Loaded, ReadError> {
    use std::io::Read;
    let io = |source| ReadError::Io { path: path.to_path_buf(), source };
    let mut file = std::fs::File::open(path).map_err(io)?;
    // Enough to tell BVH by its first word, past any blank lines.
    let mut head = Vec::new();
    (&mut file).take(4096).read_to_end(&mut head).map_err(io)?;
    if is_bvh(&head) {
        file.read_to_end(&mut head).map_err(io)?;
        return read_scene_bytes(&head, path, opts);
    }
    let parsed = vrml::read_from(std::io::Cursor::new(head).chain(file), Some(path), &opts.vrml, true)?;
    Ok(Loaded { parsed, format: Format::Vrml })
}

/// The same, of bytes read elsewhere (standard input); `path` names them in messages and is where
/// relative urls are read from.
pub fn read_scene_bytes(bytes: &[u8], path: &Path, opts: &LoadOptions) -> Result<Loaded, ReadError> {
    if is_bvh(bytes) {
        let data = bvh::read_bytes(bytes, Some(path))?;
        let conv = bvh::to_scene(&data, &bvh::ToScene { name: stem(path), scale: opts.bvh_scale });
        let format = Format::Bvh { frames: data.frames(), frame_time: data.frame_time, scale: conv.scale };
        return Ok(Loaded { parsed: Parsed { scene: conv.scene, warnings: Vec::new() }, format });
    }
    Ok(Loaded { parsed: vrml::read_bytes_at(bytes, path, &opts.vrml)?, format: Format::Vrml })
}

#[cfg(test)]
mod scene_files_tests {
    #[test]
    fn scene_files_are_found_at_every_level_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir_all(d.join("a/b")).unwrap();
        for f in ["x.wrl", "a/Y.WRL", "a/b/z.wrl.gz", "a/walk.bvh", "a/notes.txt", "a/b/w.wrz", "readme"] {
            std::fs::write(d.join(f), "").unwrap();
        }
        let found: Vec<String> =
            super::scene_files(d).iter().map(|p| p.strip_prefix(d).unwrap().display().to_string()).collect();
        assert_eq!(found, ["a/Y.WRL", "a/b/w.wrz", "a/b/z.wrl.gz", "a/walk.bvh", "x.wrl"]);
    }
}

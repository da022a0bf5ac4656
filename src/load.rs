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

/// A scene from a VRML97 or BVH file.
pub fn read_scene(path: &Path, opts: &LoadOptions) -> Result<Loaded, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_path_buf(), source })?;
    if is_bvh(&bytes) {
        let data = bvh::read_bytes(&bytes, Some(path))?;
        let conv = bvh::to_scene(&data, &bvh::ToScene { name: stem(path), scale: opts.bvh_scale });
        let format = Format::Bvh { frames: data.frames(), frame_time: data.frame_time, scale: conv.scale };
        return Ok(Loaded { parsed: Parsed { scene: conv.scene, warnings: Vec::new() }, format });
    }
    Ok(Loaded { parsed: vrml::read_bytes_at(&bytes, path, &opts.vrml)?, format: Format::Vrml })
}

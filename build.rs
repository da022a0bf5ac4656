//! Embeds the sample library (`sample_db/`, written by `animdb sample-db --write sample_db/`) in the
//! binary, so a new database is seeded with no file to install.

use std::fmt::Write;

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_db");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().to_string())
                .filter(|n| n.ends_with(".wrl") || n == "catalog.toml")
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    let mut out = String::from("/// The files of `sample_db/`, by name.\npub const FILES: &[(&str, &str)] = &[\n");
    for n in &names {
        let path = dir.join(n);
        println!("cargo:rerun-if-changed={}", path.display());
        let _ = writeln!(out, "    ({n:?}, include_str!({:?})),", path.display().to_string());
    }
    out.push_str("];\n");
    let dest = std::path::Path::new(&std::env::var("OUT_DIR").unwrap()).join("sample_files.rs");
    std::fs::write(dest, out).unwrap();
}

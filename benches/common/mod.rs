//! What several benchmarks start from: the paper's Table 3 script and the sample library.
// Each benchmark uses some of these.
#![allow(dead_code)]

use std::cell::RefCell;

/// `../shared/scripts/table3.ops`, or None (said on stderr) where it is not beside the checkout.
pub fn table3_script() -> Option<String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scripts/table3.ops");
    match std::fs::read_to_string(&path) {
        Ok(text) => Some(text),
        Err(_) => {
            eprintln!("skipped: {} is not there", path.display());
            None
        }
    }
}

/// A new database in `dir` holding the sample library.
pub fn sample_store(dir: &tempfile::TempDir) -> RefCell<animdb::db::SqliteStore> {
    let mut store = animdb::db::SqliteStore::open(&dir.path().join("b.db"), true).unwrap();
    animdb::sample::seed(&mut store).unwrap();
    RefCell::new(store)
}

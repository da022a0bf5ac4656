//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `../shared/corpus` beside the repository, where the corpus of other people's files lives. Tests that
/// need it are skipped, saying so, when it is absent, unless `ANIMDB_REQUIRE_CORPUS` is set (as in CI).
pub fn corpus() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus");
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var_os("ANIMDB_REQUIRE_CORPUS").is_some() {
        panic!("ANIMDB_REQUIRE_CORPUS is set but {} does not exist", dir.display());
    }
    eprintln!("skipped: {} is not there", dir.display());
    None
}

pub fn corpus_files(sub: &str, ext: &str) -> Vec<PathBuf> {
    let Some(dir) = corpus() else { return Vec::new() };
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join(sub))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

pub fn nancy() -> Option<PathBuf> {
    corpus().map(|c| c.join("vrml/nancy_h-anim.wrl"))
}

pub fn animdb(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_animdb")).args(args).output().expect("run animdb")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An external program from Debian's packages used as an oracle. Missing: the test is skipped, saying
/// why, unless `ANIMDB_REQUIRE_ORACLES` is set (CI installs them and sets it).
pub fn oracle(name: &str) -> Option<PathBuf> {
    let found = std::env::var_os("PATH")
        .and_then(|paths| std::env::split_paths(&paths).map(|p| p.join(name)).find(|p| p.is_file()));
    if found.is_none() {
        if std::env::var_os("ANIMDB_REQUIRE_ORACLES").is_some() {
            panic!("ANIMDB_REQUIRE_ORACLES is set but {name} is not installed");
        }
        let package = match name {
            "xvfb-run" => "xvfb",
            "import" | "convert" => "imagemagick",
            "view3dscene" | "tovrmlx3d" => "view3dscene",
            other => other,
        };
        eprintln!("skipped: {name} is not installed (Debian package {package})");
    }
    found
}

/// The text of one of the paper's scripts in `../shared/scripts` (skipped like the corpus when absent).
pub fn shared_script(name: &str) -> Option<String> {
    let p = corpus()?.join("../scripts").join(name);
    Some(std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
}

/// The session after running `text` on a fresh copy of the sample library in `dir`.
pub fn run_on_sample<'s>(
    db: &'s std::cell::RefCell<animdb::db::SqliteStore>,
    text: &str,
) -> animdb::ops::session::Session<'s> {
    let stmts = animdb::ops::parse_script(text).unwrap();
    let mut s = animdb::ops::session::Session::new(db);
    for st in &stmts {
        s.execute(&st.statement).unwrap_or_else(|e| panic!("{}: {e}", st.statement));
    }
    s
}

pub fn sample_store(dir: &tempfile::TempDir) -> animdb::db::SqliteStore {
    let mut s = animdb::db::SqliteStore::open(&dir.path().join("s.db"), true).unwrap();
    animdb::sample::seed(&mut s).unwrap();
    s
}

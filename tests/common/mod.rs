//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod keys;
pub mod pty;
pub mod rusage;
pub mod tmux;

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

/// Standard error with each diagnostic's first two lines joined ([`located`]): tests look for
/// `file:line:col: error: message`.
pub fn stderr(o: &Output) -> String {
    located(&stderr_raw(o))
}

pub fn stderr_raw(o: &Output) -> String {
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

/// A PNG's pixels as RGBA, whatever its colour type and depth: width, height, bytes.
pub fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let mut decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    // Palette, grey and 16-bit pictures come out as 8-bit RGB(A).
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let rgba = match info.color_type {
        png::ColorType::Rgba => buf,
        png::ColorType::Rgb => buf.chunks(3).flat_map(|c| [c[0], c[1], c[2], 255]).collect(),
        png::ColorType::GrayscaleAlpha => buf.chunks(2).flat_map(|c| [c[0], c[0], c[0], c[1]]).collect(),
        _ => buf.iter().flat_map(|g| [*g, *g, *g, 255]).collect(),
    };
    (info.width, info.height, rgba)
}

/// One X server at a time: `xvfb-run -a` picks a free display, but two started at once can pick the same.
static XVFB: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Held while a test's `xvfb-run` runs.
pub fn one_x_server() -> std::sync::MutexGuard<'static, ()> {
    XVFB.lock().unwrap_or_else(|e| e.into_inner())
}

/// view3dscene's 320 × 240 picture of `file` at `time` as RGBA (written to `out` too), or why it made
/// none (with the file's name as FILE, so that two failures compare).
pub fn view3dscene(file: &Path, time: f64, out: &Path) -> Result<(u32, u32, Vec<u8>), String> {
    let _one_at_a_time = one_x_server();
    let run = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 640x480x24", "view3dscene"])
        .arg(file)
        .args(["--geometry", "320x240", "--screenshot", &time.to_string()])
        .arg(out)
        .output()
        .unwrap();
    if !out.exists() {
        return Err(String::from_utf8_lossy(&run.stderr).replace(&file.display().to_string(), "FILE"));
    }
    Ok(read_png(out))
}

/// Diagnostics as `file:line:col: error: message` lines: the renderer writes `error: message` and
/// then ` --> file:line:col`; tests that look for a place and a message read them joined. The other
/// lines (the quoted source, the help) stay as they are.
pub fn located(text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < lines.len() {
        let line = lines[k];
        let head = ["error: ", "warning: "].iter().find_map(|w| line.strip_prefix(w).map(|m| (w.trim_end(), m)));
        let at = lines.get(k + 1).and_then(|n| n.trim_start().strip_prefix("--> "));
        match (head, at) {
            (Some((word, message)), Some(at)) => {
                out.push(format!("{at}: {word} {message}"));
                k += 2;
            }
            _ => {
                out.push(line.to_string());
                k += 1;
            }
        }
    }
    out.join("\n")
}

/// The test PostgreSQL server (`ANIMDB_TEST_PG`, as `.ci/postgres` prints it) and databases of
/// each test's own on it.
pub mod pg {
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// The server's admin URL; `None` (the test says so and skips) without one, unless
    /// `ANIMDB_REQUIRE_ORACLES` is set (CI starts one).
    pub fn server() -> Option<String> {
        match std::env::var("ANIMDB_TEST_PG") {
            Ok(url) if !url.is_empty() => Some(url),
            _ if std::env::var_os("ANIMDB_REQUIRE_ORACLES").is_some() => {
                panic!("ANIMDB_REQUIRE_ORACLES is set but ANIMDB_TEST_PG names no PostgreSQL server")
            }
            _ => {
                eprintln!("skipped: no PostgreSQL server (eval \"$(.ci/postgres)\" starts one)");
                None
            }
        }
    }

    /// A new empty database on the server, named for this process and test.
    pub fn fresh_database(admin: &str) -> String {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let name = format!("animdb_t{}_{}", std::process::id(), NEXT.fetch_add(1, Ordering::Relaxed));
        let mut c = postgres::Client::connect(admin, postgres::NoTls).expect("the test server answers");
        c.batch_execute(&format!("CREATE DATABASE {name}")).expect("a test database");
        name
    }

    /// The URL of database `name` on the server of `admin`.
    pub fn url_of(admin: &str, name: &str) -> String {
        let base = admin.rsplit_once('/').map(|(b, _)| b).unwrap_or(admin);
        format!("{base}/{name}")
    }
}

/// Where the tip of limb end `end` (below `parent`) is in the world at `t`: what a paw or a hand meets
/// things with ([`animdb::scene::touch::tip`]).
pub fn tip_of(scene: &animdb::scene::Scene, t: f64, end: &str, parent: &str) -> nalgebra::Vector3<f64> {
    let ev = animdb::scene::eval::evaluate(scene, t, &animdb::scene::eval::EvalOptions::default());
    let pl = ev.placements();
    let joint = |name: &str| {
        pl.iter()
            .find(|p| scene.node(p.node).field("name").and_then(|v| v.as_str()) == Some(name))
            .map(|p| p.node)
            .unwrap_or_else(|| panic!("no {name}"))
    };
    animdb::scene::touch::tip(&ev, &pl, joint(end), Some(joint(parent))).expect("the limb has a tip")
}

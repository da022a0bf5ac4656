//! `animdb db copy FROM TO`: a library moved whole between an SQLite file and a PostgreSQL server.

use std::path::Path;
use std::process::ExitCode;

use animdb::db::DbError;
use animdb::db::copy::{self, Counts};
use animdb::db::library::Library;
use animdb::db::postgres::is_url;

use super::out::{count, tell};

/// What `db copy --json` prints: the two libraries and what the copy holds, read back from it.
#[derive(serde::Serialize)]
struct Copied {
    from: String,
    to: String,
    #[serde(flatten)]
    counts: Counts,
}

pub fn copy(from: &str, to: &str, replace: bool, as_json: bool) -> Result<ExitCode, String> {
    if same_library(from, to) {
        return Err(format!("error: {from} is both FROM and TO: copy a library into another"));
    }
    let source = Library::open(from, false).map_err(|e| format!("error: {e}"))?;
    let bar = super::progress::counter("rows");
    bar.set_message(format!("{} → {}", source.location(), shown(to)));
    let counts = if !is_url(to) && new_file(Path::new(to)) {
        into_new_file(&source, Path::new(to), &bar)?
    } else {
        let mut target = Library::open(to, true).map_err(|e| format!("error: {e}"))?;
        run(&source, &mut target, replace, &bar)?
    };
    bar.finish_and_clear();
    let (from, to) = (source.location(), shown(to));
    if as_json {
        return super::json::print(&Copied { from, to, counts });
    }
    let c = &counts;
    tell!(
        "copied {} ({}) from {from} to {to}: {}, {}, {}, {}, {} and {}, each read back from {to}",
        count(c.objects, "object"),
        count(c.versions, "version"),
        count(c.nodes, "node"),
        count(c.channels, "channel"),
        count(c.contains, "containment"),
        count(c.meta, "metadata row"),
        count(c.keys, "metadata key"),
        count(c.weights, "weight"),
    );
    Ok(ExitCode::SUCCESS)
}

fn run(source: &Library, target: &mut Library, replace: bool, bar: &indicatif::ProgressBar) -> Result<Counts, String> {
    let mut stage = None;
    copy::copy(source, target, replace, &mut |now, c| {
        if stage != Some(now) {
            stage = Some(now);
            let doing = match now {
                copy::Stage::Sending => "copying",
                copy::Stage::ReadingBack => "reading the copy back",
            };
            bar.set_prefix(doing);
        }
        bar.set_position(c.rows() as u64)
    })
    .map_err(|e| {
        let help = match e {
            DbError::NotEmpty { .. } => "\n  help: --replace replaces what it holds with the copy, in one transaction",
            _ => "",
        };
        format!("error: copying into {}: {e}{help}", target.location())
    })
}

/// A new file is made under another name and put in place once the copy is committed: a copy that
/// fails, or is killed, leaves no library at TO, not an empty one.
fn into_new_file(source: &Library, path: &Path, bar: &indicatif::ProgressBar) -> Result<Counts, String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("error: cannot create {}: {e}", dir.display()))?;
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let making = path.with_file_name(format!(".{name}.{}.making", std::process::id()));
    let made = (|| {
        let mut target = Library::open(&making.to_string_lossy(), true).map_err(|e| format!("error: {e}"))?;
        let counts = run(source, &mut target, false, bar)?;
        // Closing checkpoints the write-ahead log into the file, so that the file alone is whole.
        drop(target);
        std::fs::hard_link(&making, path).map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => {
                format!("error: {} was made by another process meanwhile: it is left as it is", path.display())
            }
            _ => format!("error: cannot create {}: {e}", path.display()),
        })?;
        Ok(counts)
    })();
    for suffix in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{}{suffix}", making.display()));
    }
    made
}

fn new_file(path: &Path) -> bool {
    !path.exists()
}

fn shown(location: &str) -> String {
    if is_url(location) { animdb::db::postgres::shown(location) } else { location.to_string() }
}

fn same_library(a: &str, b: &str) -> bool {
    if is_url(a) || is_url(b) {
        return shown(a) == shown(b);
    }
    let canonical = |p: &str| std::fs::canonicalize(p).ok();
    a == b || canonical(a).is_some_and(|c| Some(c) == canonical(b))
}

//! `import`, `ls`, `query`, `show`, `export`, `rm`, `weights`: commands on the animation database.

use super::out::{say, tell};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use animdb::db::import::{ImportOptions, import_file};
use animdb::db::meta::{ATTRIBUTES, MetaEntry};
use animdb::db::{self, Kind, SqliteStore, Store, export, query};
use animdb::vrml;

/// Where the database is and how to make it.
#[derive(clap::Args, Clone, Debug)]
pub struct DbArgs {
    /// The database file (created, and seeded with the sample library, if it does not exist; default:
    /// animdb.db in the user's data directory).
    #[arg(long, env = "ANIMDB_DB", value_name = "PATH", value_hint = clap::ValueHint::FilePath)]
    pub db: Option<PathBuf>,
    /// Create the database empty instead of seeding it with the sample library (no effect on one
    /// that exists).
    #[arg(long)]
    pub empty: bool,
}

/// The user's database: in the data directory (e.g. ~/.local/share/animdb/animdb.db).
pub fn default_db_path() -> PathBuf {
    directories::ProjectDirs::from("", "", "animdb")
        .map(|d| d.data_dir().join("animdb.db"))
        .unwrap_or_else(|| PathBuf::from("animdb.db"))
}

pub fn open(args: &DbArgs) -> Result<SqliteStore, String> {
    let path = args.db.clone().unwrap_or_else(default_db_path);
    let fresh = !path.exists() || std::fs::metadata(&path).map(|m| m.len() == 0).unwrap_or(true);
    if fresh && let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("error: cannot create {}: {e}", dir.display()))?;
    }
    if !fresh && args.empty {
        tell!("warning: --empty has no effect: {} exists (it makes a new database empty)", path.display());
    }
    if fresh && !args.empty {
        // Made and seeded under another name, then put in place: a process killed meanwhile leaves no
        // database at all (the next run makes it again), never one that is there but empty.
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let making = path.with_file_name(format!(".{name}.{}.making", std::process::id()));
        let made = (|| {
            let mut store = SqliteStore::open(&making, true).map_err(|e| format!("error: {e}"))?;
            animdb::sample::seed(&mut store)
                .map_err(|e| format!("error: seeding {} with the sample library: {e}", path.display()))?;
            // Closing checkpoints the write-ahead log into the file, so that the file alone is whole.
            drop(store);
            // A link, not a rename: it fails where another process made the library first, and that
            // one (which may hold its imports already) is kept.
            match std::fs::hard_link(&making, &path) {
                Ok(()) => Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
                Err(e) => Err(format!("error: cannot create {}: {e}", path.display())),
            }
        })();
        for suffix in ["", "-wal", "-shm"] {
            let _ = std::fs::remove_file(format!("{}{suffix}", making.display()));
        }
        made?;
    }
    SqliteStore::open(&path, true).map_err(|e| format!("error: {e}"))
}

fn err(e: impl std::fmt::Display) -> String {
    format!("error: {e}")
}

pub fn import(
    args: &DbArgs,
    files: &[PathBuf],
    name: Option<String>,
    meta: &[String],
    scale: Option<f64>,
) -> Result<ExitCode, String> {
    if name.is_some() && files.len() > 1 {
        return Err("error: --name names one imported file; give one file or leave --name out".into());
    }
    let meta: Vec<MetaEntry> = meta
        .iter()
        .map(|m| {
            MetaEntry::parse_pair(m)
                .ok_or_else(|| format!("error: --meta takes key=value (key of letters, digits, _), not {m:?}"))
        })
        .collect::<Result<_, _>>()?;
    let mut store = open(args)?;
    let opts = ImportOptions { name, meta, load: animdb::load::LoadOptions { bvh_scale: scale, ..Default::default() } };
    let mut failed = 0;
    let n = files.len();
    for (k, f) in files.iter().enumerate() {
        match import_file(&mut store, f, &opts) {
            Ok(imp) => {
                for w in &imp.warnings {
                    tell!("{w}");
                }
                let scene = imp.objects.iter().find(|o| o.0 == Kind::Scene).map(|o| o.1.clone()).unwrap_or_default();
                tell!(
                    "[{}/{n}] {}: scene {scene}, {} models, {} motions",
                    k + 1,
                    f.display(),
                    imp.count(Kind::Model),
                    imp.count(Kind::Motion)
                );
            }
            Err(e) => {
                failed += 1;
                tell!("[{}/{n}] {e}", k + 1);
            }
        }
    }
    if failed > 0 {
        tell!("{failed} of {n} files not imported");
        return Ok(ExitCode::FAILURE);
    }
    Ok(ExitCode::SUCCESS)
}

fn meta_value(store: &SqliteStore, id: db::ObjectId, keys: &[&str]) -> String {
    let Ok(o) = store.load(id) else { return String::new() };
    keys.iter()
        .filter_map(|k| {
            o.meta.iter().find(|m| m.key == *k && m.origin != db::Origin::Propagated).map(|m| format!("{k}={}", m.text))
        })
        .collect::<Vec<_>>()
        .join(" ")
}

pub fn ls(args: &DbArgs, kind: Option<Kind>, json: bool) -> Result<ExitCode, String> {
    let store = open(args)?;
    let list = store.list(kind).map_err(err)?;
    if json {
        say!("{}", serde_json::to_string_pretty(&list).map_err(err)?);
        return Ok(ExitCode::SUCCESS);
    }
    for o in &list {
        let extra = meta_value(&store, o.id, &["category", "type", "size", "duration", "joints"]);
        say!("{:<7} {:<32} v{:<3} {extra}", o.kind.as_str(), o.name, o.version);
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run_query(args: &DbArgs, text: &str, json: bool) -> Result<ExitCode, String> {
    let q = query::parse_query(text).map_err(|e| {
        let help = e.help().map(|h| format!("\n  = help: {h}")).unwrap_or_default();
        format!("error: query:{e}{help}\n  | {text}")
    })?;
    let store = open(args)?;
    let hits = store.query(&q).map_err(err)?;
    if json {
        say!("{}", serde_json::to_string_pretty(&hits).map_err(err)?);
        return Ok(ExitCode::SUCCESS);
    }
    say!("{q}");
    for (k, h) in hits.iter().enumerate() {
        let via = h.scene.as_ref().map(|s| format!("  (in scene {s})")).unwrap_or_default();
        say!("{:>3}. {:.3}  {:<7} {}{via}", k + 1, h.score, h.object.kind.as_str(), h.object.name);
    }
    if hits.is_empty() {
        say!("no matches");
    }
    Ok(ExitCode::SUCCESS)
}

fn find(store: &SqliteStore, kind: Option<Kind>, name: &str) -> Result<db::ObjectInfo, String> {
    store.find(kind, name).map_err(err)?.ok_or_else(|| {
        err(db::DbError::NotFound { kind, name: name.into(), suggestion: db::suggest_name(store, kind, name) })
    })
}

pub fn show(args: &DbArgs, name: &str, kind: Option<Kind>, json: bool) -> Result<ExitCode, String> {
    let store = open(args)?;
    let info = find(&store, kind, name)?;
    let o = store.load(info.id).map_err(err)?;
    let history = store.history(info.kind, &info.name).map_err(err)?;
    if json {
        #[derive(serde::Serialize)]
        struct Shown<'a> {
            object: &'a db::Object,
            history: &'a [db::ObjectInfo],
        }
        let mut shown = o.clone();
        shown.vrml = String::new();
        say!("{}", serde_json::to_string_pretty(&Shown { object: &shown, history: &history }).map_err(err)?);
        return Ok(ExitCode::SUCCESS);
    }
    say!("{} {} (version {} of {})", o.info.kind, o.info.name, o.info.version, history.len());
    say!("metadata:");
    for m in o.meta.iter().filter(|m| m.origin != db::Origin::Propagated) {
        say!("  {:<14} {:<28} ({:?})", m.key, m.text, m.origin);
    }
    let carried = o.meta.iter().filter(|m| m.origin == db::Origin::Propagated).count();
    if carried > 0 {
        say!("  … and {carried} values carried up from what it contains");
    }
    if !o.children.is_empty() {
        say!("contains:");
        for c in &o.children {
            say!("  {} {} v{}", c.kind, c.name, c.version);
        }
    }
    if !o.parents.is_empty() {
        say!("in:");
        for p in &o.parents {
            say!("  {} {} v{}", p.kind, p.name, p.version);
        }
    }
    if !o.channels.is_empty() {
        say!("channels ({}):", o.channels.len());
        for c in &o.channels {
            say!("  {} -> {}.{} ({} keys)", c.interpolator, c.target, c.field, c.keys);
        }
    }
    say!("scene graph: {} nodes", o.nodes.len());
    Ok(ExitCode::SUCCESS)
}

pub fn export_cmd(args: &DbArgs, name: &str, kind: Option<Kind>, out: &Path) -> Result<ExitCode, String> {
    let store = open(args)?;
    let info = find(&store, kind, name)?;
    let scene = export::assemble(&store, info.id).map_err(err)?;
    let text = vrml::write(&scene);
    if out == Path::new("-") {
        super::out::data(&text);
    } else {
        animdb::ops::journal::write_atomically(out, text.as_bytes())
            .map_err(|e| format!("error: cannot write {}: {e}", out.display()))?;
        tell!("wrote {} {} to {}", info.kind, info.name, out.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub fn seed(args: &DbArgs) -> Result<ExitCode, String> {
    // Opened as --empty: a database made now would otherwise be seeded twice.
    let mut store = open(&DbArgs { db: args.db.clone(), empty: true })?;
    animdb::sample::seed(&mut store).map_err(err)?;
    tell!("stored the sample library in {}", store.path().display());
    Ok(ExitCode::SUCCESS)
}

pub fn rm(args: &DbArgs, name: &str, kind: Option<Kind>) -> Result<ExitCode, String> {
    let mut store = open(args)?;
    if kind.is_none() {
        let kinds = db::kinds_named(&store, name).map_err(err)?;
        if kinds.len() > 1 {
            let list: Vec<&str> = kinds.iter().map(|k| k.as_str()).collect();
            return Err(format!(
                "error: {name} names a {}: say which to remove with --kind {}",
                list.join(" and a "),
                list.join("|")
            ));
        }
    }
    let info = find(&store, kind, name)?;
    let n = store.remove(Some(kind.unwrap_or(info.kind)), &info.name).map_err(err)?;
    tell!("removed {} {} ({n} version{})", info.kind, info.name, if n == 1 { "" } else { "s" });
    Ok(ExitCode::SUCCESS)
}

pub fn weights(args: &DbArgs, set: &[String]) -> Result<ExitCode, String> {
    let mut store = open(args)?;
    for s in set {
        let (a, w) = s.split_once('=').ok_or_else(|| format!("error: weights take attribute=weight, not {s:?}"))?;
        let w: f64 = w.trim().parse().map_err(|_| format!("error: the weight of {a} must be a number, not {w:?}"))?;
        store.set_weight(a.trim(), w).map_err(err)?;
    }
    let ws = store.weights().map_err(err)?;
    for (a, desc) in ATTRIBUTES {
        let w = ws.iter().find(|(k, _)| k == a).map(|(_, w)| *w).unwrap_or(1.0);
        say!("{a:<14} {w:<5} {desc}");
    }
    Ok(ExitCode::SUCCESS)
}

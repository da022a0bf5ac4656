//! `import`, `ls`, `query`, `show`, `export`, `rm`, `weights`: commands on the animation database.

use super::json;
use super::out::{self, say, tell};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use animdb::db::import::{ImportOptions, import_file};
use animdb::db::library::Library;
use animdb::db::meta::{ATTRIBUTES, MetaEntry};
use animdb::db::{self, Kind, Origin, SqliteStore, Store, export, query};
use animdb::diagnostic::Form;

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

/// Where the library is, as `--db` or `ANIMDB_DB` says (a file's path or a PostgreSQL URL).
pub fn location(args: &DbArgs) -> String {
    args.db.clone().unwrap_or_else(default_db_path).to_string_lossy().into_owned()
}

pub fn open(args: &DbArgs) -> Result<Library, String> {
    let location = location(args);
    if db::postgres::is_url(&location) {
        let mut lib = Library::open(&location, true).map_err(err)?;
        match (lib.made_now(), args.empty) {
            // A server database animdb had never used: seeded as a new file would be.
            (true, false) => animdb::sample::seed(&mut lib)
                .map_err(|e| format!("error: seeding {} with the sample library: {e}", lib.location()))?,
            (false, true) => {
                tell!("warning: --empty has no effect: {} holds a library already", lib.location())
            }
            _ => {}
        }
        return Ok(lib);
    }
    open_file(args, Path::new(&location)).map(Library::Sqlite)
}

fn open_file(args: &DbArgs, path: &Path) -> Result<SqliteStore, String> {
    let path = path.to_path_buf();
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
            // Said of the library the user named, not of the file it is made in.
            let mut store = SqliteStore::open(&making, true).map_err(|e| {
                format!("error: {}", e.to_string().replace(&making.display().to_string(), &path.display().to_string()))
            })?;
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

pub struct ImportArgs<'a> {
    pub files: &'a [PathBuf],
    pub name: Option<String>,
    pub meta: &'a [String],
    pub scale: Option<f64>,
    pub quiet: bool,
    pub json: bool,
}

/// What `import --json` says of one file.
#[derive(serde::Serialize)]
struct FileImport {
    file: String,
    /// `stored` (a new version of something), `unchanged` (all there already) or `failed`.
    status: &'static str,
    scene: Option<json::Record>,
    models: usize,
    motions: usize,
    /// The objects this import made new versions of.
    stored: Vec<json::Record>,
    warnings: Vec<String>,
    error: Option<String>,
}

pub fn import(args: &DbArgs, a: ImportArgs) -> Result<ExitCode, String> {
    if a.name.is_some() && a.files.len() > 1 {
        return Err("error: --name names one imported file; give one file or leave --name out".into());
    }
    let meta: Vec<MetaEntry> = a
        .meta
        .iter()
        .map(|m| {
            MetaEntry::parse_pair(m)
                .ok_or_else(|| format!("error: --meta takes key=value (key of letters, digits, _), not {m:?}"))
        })
        .collect::<Result<_, _>>()?;
    // Nothing to store, no database opened (or made): not one of the files is there.
    let mut store = if a.files.iter().any(|f| f.exists()) { Some(open(args)?) } else { None };
    let opts = ImportOptions {
        name: a.name,
        meta,
        load: animdb::load::LoadOptions { bvh_scale: a.scale, ..Default::default() },
    };
    let mut failed = 0;
    let n = a.files.len();
    let mut report = Vec::new();
    let bar = super::progress::bar(n, if n == 1 { "file" } else { "files" });
    let say = |line: String| super::progress::say_above(&bar, &line);
    for (k, f) in a.files.iter().enumerate() {
        bar.set_message(f.display().to_string());
        let at = if n > 1 { format!("[{}/{n}] ", k + 1) } else { String::new() };
        let done = match store.as_mut() {
            Some(store) => import_file(store, f, &opts),
            None => Err(animdb::db::import::ImportError::Read(animdb::vrml::ReadError::Io {
                path: f.clone(),
                source: std::fs::metadata(f).err().unwrap_or_else(|| std::io::ErrorKind::NotFound.into()),
            })),
        };
        bar.inc(1);
        match (done, store.as_ref()) {
            (Ok(imp), Some(store)) => {
                if !a.quiet && !a.json {
                    for w in &imp.warnings {
                        say(w.to_string());
                    }
                }
                let scene = imp.scene();
                let version = |o: &animdb::db::import::StoredObject| store.info(o.id).map(|i| i.version).unwrap_or(0);
                let name = scene.map(|s| s.name.clone()).unwrap_or_default();
                let (models, motions) = (imp.count(Kind::Model), imp.count(Kind::Motion));
                if a.json {
                    let info = |o: &animdb::db::import::StoredObject| store.info(o.id).map_err(err);
                    report.push(FileImport {
                        file: f.display().to_string(),
                        status: if imp.unchanged() { "unchanged" } else { "stored" },
                        scene: scene.map(|s| info(s).and_then(|i| json::record(store, &i))).transpose()?,
                        models,
                        motions,
                        stored: imp
                            .objects
                            .iter()
                            .filter(|o| o.made)
                            .map(|o| info(o).and_then(|i| json::record(store, &i)))
                            .collect::<Result<_, _>>()?,
                        warnings: imp.warnings.iter().map(|w| w.render(Form::Line)).collect(),
                        error: None,
                    });
                } else if a.quiet {
                    // Errors only.
                } else if imp.unchanged() {
                    let v = scene.map(version).unwrap_or(0);
                    say(format!("{at}{}: unchanged (scene {name} v{v} is this file already)", f.display()));
                } else {
                    let made = imp.objects.iter().filter(|o| o.made).count();
                    let v = scene.map(version).unwrap_or(0);
                    say(format!(
                        "{at}{}: stored scene {name} v{v}, {}, {} ({})",
                        f.display(),
                        out::count(models, "model"),
                        out::count(motions, "motion"),
                        out::count(made, "new version")
                    ));
                }
            }
            (Ok(_), None) => unreachable!("an import without a store"),
            (Err(e), _) => {
                failed += 1;
                if a.json {
                    report.push(FileImport {
                        file: f.display().to_string(),
                        status: "failed",
                        scene: None,
                        models: 0,
                        motions: 0,
                        stored: Vec::new(),
                        warnings: Vec::new(),
                        error: Some(e.diagnostic().render(Form::Line)),
                    });
                } else {
                    say(format!("{at}{e}"));
                }
            }
        }
    }
    bar.finish_and_clear();
    if a.json {
        json::print(&report)?;
    } else if failed > 0 && n > 1 {
        tell!("{failed} of {n} files not imported");
    }
    Ok(if failed > 0 { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

/// What `ls` shows of an object beside its name, in this order.
pub fn ls(args: &DbArgs, kind: Option<Kind>, as_json: bool) -> Result<ExitCode, String> {
    let store = open(args)?;
    if as_json {
        let list = store.list(kind).map_err(err)?;
        return json::print(&json::records(&store, &list)?);
    }
    let list = store.listing(kind).map_err(err)?;
    // The name column as wide as the longest name, so that long names do not break the columns.
    let width = list.iter().map(|(o, _)| o.name.chars().count()).max().unwrap_or(0).max(4);
    // Written into one text as it goes: a line and a value an allocation each were most of what
    // a listing of a whole library cost.
    let mut text = String::with_capacity(list.len() * 64);
    // Pushed piece by piece: the formatting machinery's padding was a fifth of what a listing of a
    // whole library cost.
    let padded = |text: &mut String, s: &str, width: usize| {
        text.push_str(s);
        text.extend(std::iter::repeat_n(' ', width.saturating_sub(s.chars().count())));
    };
    let inert = animdb::text::inert_line;
    for (o, shown) in &list {
        padded(&mut text, o.kind.as_str(), 6);
        text.push(' ');
        padded(&mut text, &inert(&o.name), width);
        text.push_str("  v");
        let at = text.len();
        let _ = std::fmt::Write::write_fmt(&mut text, format_args!("{}", o.version));
        text.extend(std::iter::repeat_n(' ', (at + 3).saturating_sub(text.len())));
        text.push(' ');
        for (k, (key, value)) in shown.iter().enumerate() {
            if k > 0 {
                text.push(' ');
            }
            text.push_str(key);
            text.push('=');
            text.push_str(&inert(&value));
            text.push_str(match key {
                "duration" => " s",
                "size" => " m",
                _ => "",
            });
        }
        text.push('\n');
    }
    super::out::block(&text);
    Ok(ExitCode::SUCCESS)
}

/// A query result as `query --json` prints it.
#[derive(serde::Serialize)]
struct Ranked {
    rank: usize,
    score: f64,
    /// The scene whose metadata matched, when the object was found through it.
    scene: Option<String>,
    object: json::Record,
}

pub fn run_query(args: &DbArgs, text: &str, as_json: bool) -> Result<ExitCode, String> {
    let q = query::parse_query_loosely(text).map_err(|e| e.diagnostic(text).to_string())?;
    let store = open(args)?;
    let hits = store.query(&q).map_err(err)?;
    // Standard output is the results; what was asked, as the language writes it, goes beside them.
    tell!("{q}");
    if as_json {
        let ranked: Vec<Ranked> = hits
            .iter()
            .enumerate()
            .map(|(k, h)| {
                Ok(Ranked {
                    rank: k + 1,
                    // Scores are summed in single precision: its shortest decimal, not f32 noise.
                    score: animdb::decimal::of_f32(h.score),
                    scene: h.scene.clone(),
                    object: json::record(&store, &h.object)?,
                })
            })
            .collect::<Result<_, String>>()?;
        json::print(&ranked)?;
    } else {
        let width = hits.iter().map(|h| h.object.name.chars().count()).max().unwrap_or(0);
        for (k, h) in hits.iter().enumerate() {
            let (kind, name) = (h.object.kind.as_str(), &h.object.name);
            match &h.scene {
                Some(s) => say!("{:>3}. {:.3}  {kind:<6} {name:<width$}  (in scene {s})", k + 1, h.score),
                None => say!("{:>3}. {:.3}  {kind:<6} {name}", k + 1, h.score),
            }
        }
    }
    if hits.is_empty() {
        // As grep: no match is not an error, but a script can tell it from a match.
        tell!("no matches");
        return Ok(ExitCode::FAILURE);
    }
    tell!("{}", out::count(hits.len(), "match"));
    Ok(ExitCode::SUCCESS)
}

fn find(store: &Library, kind: Option<Kind>, name: &str) -> Result<db::ObjectInfo, String> {
    store.find(kind, name).map_err(err)?.ok_or_else(|| {
        err(db::DbError::NotFound { kind, name: name.into(), suggestion: db::suggest_name(store, kind, name) })
    })
}

/// `show --json`: the object's record, then what the text shows of it.
#[derive(serde::Serialize)]
struct Shown<'a> {
    object: json::Record,
    /// Where each attribute of `object.metadata` comes from: `own` (given) or `derived` (computed).
    origin: BTreeMap<&'a str, Origin>,
    /// Values carried up from the objects it contains, by attribute.
    carried_up: BTreeMap<String, json::Value>,
    contains: Vec<json::Record>,
    contained_in: Vec<json::Record>,
    channels: &'a [db::ChannelRow],
    nodes: usize,
    /// Where this version came from: the objects it was made from and the statements that made it.
    provenance: Provenance,
    /// Every version of the name, oldest first.
    history: Vec<json::Record>,
}

#[derive(serde::Serialize)]
struct Provenance {
    derived_from: Vec<Source>,
    made_by: Vec<String>,
    /// The file it was imported from, or `animdb session` for a session's save.
    source: Option<String>,
}

#[derive(serde::Serialize)]
struct Source {
    name: String,
    /// 0 where the version is not known.
    version: u32,
}

fn provenance_of(meta: &[MetaEntry]) -> Provenance {
    let (sources, made_by) = db::provenance::read(meta);
    Provenance {
        derived_from: sources.into_iter().map(|(name, version)| Source { name, version }).collect(),
        made_by,
        source: meta.iter().find(|m| m.key == "source").map(|m| m.text.clone()),
    }
}

pub fn show(args: &DbArgs, name: &str, kind: Option<Kind>, as_json: bool) -> Result<ExitCode, String> {
    let store = open(args)?;
    let info = find(&store, kind, name)?;
    let o = store.load(info.id).map_err(err)?;
    let history = store.history(info.kind, &info.name).map_err(err)?;
    if as_json {
        let carried: Vec<MetaEntry> = o
            .meta
            .iter()
            .filter(|m| m.origin == Origin::Propagated)
            .map(|m| MetaEntry { origin: Origin::Own, ..m.clone() })
            .collect();
        return json::print(&Shown {
            object: json::record_with(&o.info, &o.meta),
            origin: o
                .meta
                .iter()
                .filter(|m| m.origin != Origin::Propagated)
                .map(|m| (m.key.as_str(), m.origin))
                .collect(),
            carried_up: json::metadata(&carried),
            contains: json::records(&store, &o.children)?,
            contained_in: json::records(&store, &o.parents)?,
            channels: &o.channels,
            nodes: o.nodes.len(),
            provenance: provenance_of(&o.meta),
            history: json::records(&store, &history)?,
        });
    }
    say!("{} {} (version {} of {})", o.info.kind, o.info.name, o.info.version, history.len());
    say!("metadata:");
    for m in o.meta.iter().filter(|m| m.origin != Origin::Propagated && !db::provenance::is_provenance(&m.key)) {
        say!("  {:<14} {:<28} ({})", m.key, m.text, m.origin.as_str());
    }
    let carried = o.meta.iter().filter(|m| m.origin == Origin::Propagated).count();
    if carried > 0 {
        say!("  … and {} carried up from what it contains", out::count(carried, "value"));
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
            say!("  {} -> {}.{} ({})", c.interpolator, c.target, c.field, out::count(c.keys as usize, "key"));
        }
    }
    say!("scene graph: {}", out::count(o.nodes.len(), "node"));
    let made = provenance_of(&o.meta);
    if !made.derived_from.is_empty() || !made.made_by.is_empty() {
        say!("made {}:", db::provenance::how_made(&o.meta, false));
        for s in &made.made_by {
            say!("  {s}");
        }
    }
    say!("history:");
    for h in &history {
        let newest = if h.latest { "  (newest)" } else { "" };
        // What each version is: where it came from, how it was made, how long it plays.
        let meta = store.meta(h.id).map_err(err)?;
        let what = db::provenance::version_summary(&meta);
        say!("  v{:<3} {}  {}{newest}  {what}", h.version, json::rfc3339(h.created), db::age(h.created));
    }
    Ok(ExitCode::SUCCESS)
}

/// What `export --json` and `rm --json` say they did.
#[derive(serde::Serialize)]
struct Done {
    object: json::Record,
    /// The file written (`export`), `-` for standard output.
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bytes: Option<usize>,
    /// How many versions were removed (`rm`).
    #[serde(skip_serializing_if = "Option::is_none")]
    removed_versions: Option<usize>,
}

pub fn export_cmd(
    args: &DbArgs,
    name: &str,
    kind: Option<Kind>,
    out: &Path,
    as_json: bool,
) -> Result<ExitCode, String> {
    let store = open(args)?;
    let info = find(&store, kind, name)?;
    let scene = export::assemble(&store, info.id).map_err(err)?;
    let text = animdb::ops::generate::file_text(&store, &info.name, &scene, &|_, _| None).map_err(err)?;
    if out == Path::new("-") {
        if as_json {
            return Err("error: --json and -o - would both write to standard output: give -o a file".into());
        }
        super::out::data(&text);
        return Ok(ExitCode::SUCCESS);
    }
    animdb::ops::journal::write_atomically(out, text.as_bytes())
        .map_err(|e| format!("error: cannot write {}: {e}", out.display()))?;
    // What is reported is what the file holds, read back.
    let written = std::fs::metadata(out).map(|m| m.len() as usize).unwrap_or(text.len());
    if as_json {
        return json::print(&Done {
            object: json::record(&store, &info)?,
            file: Some(out.display().to_string()),
            bytes: Some(written),
            removed_versions: None,
        });
    }
    tell!("wrote {} {} v{} to {} ({} bytes)", info.kind, info.name, info.version, out.display(), written);
    Ok(ExitCode::SUCCESS)
}

pub fn seed(args: &DbArgs, as_json: bool) -> Result<ExitCode, String> {
    // Opened as --empty: a database made now would otherwise be seeded twice.
    let mut store = open(&DbArgs { db: args.db.clone(), empty: true })?;
    animdb::sample::seed(&mut store).map_err(err)?;
    if as_json {
        // What the database holds now, read from it.
        let objects = store.list(None).map_err(err)?;
        return json::print(&serde_json::json!({
            "database": store.location(),
            "objects": json::records(&store, &objects)?,
        }));
    }
    tell!("stored the sample library in {}", store.location());
    Ok(ExitCode::SUCCESS)
}

pub fn rm(args: &DbArgs, name: &str, kind: Option<Kind>, force: bool, as_json: bool) -> Result<ExitCode, String> {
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
    // As `git branch -d` refuses a branch not merged: what other objects hold stays unless forced.
    let users = db::users(&store, info.kind, &info.name).map_err(err)?;
    if !users.is_empty() && !force {
        return Err(format!(
            "error: {} {} is in {}: removing it would leave {} without it in the library (remove those first, or --force to remove it anyway)",
            info.kind,
            info.name,
            db::list_users(&users),
            if users.len() == 1 { "that" } else { "those" }
        ));
    }
    let record = json::record(&store, &info)?;
    let n = store.remove(Some(kind.unwrap_or(info.kind)), &info.name).map_err(err)?;
    if as_json {
        return json::print(&Done { object: record, file: None, bytes: None, removed_versions: Some(n) });
    }
    tell!("removed {} {} ({})", info.kind, info.name, out::count(n, "version"));
    Ok(ExitCode::SUCCESS)
}

/// A weight of the ranked query, as `weights --json` prints it.
#[derive(serde::Serialize)]
struct Weight {
    attribute: String,
    weight: f64,
    description: &'static str,
}

pub fn weights(args: &DbArgs, set: &[String], as_json: bool) -> Result<ExitCode, String> {
    let mut store = open(args)?;
    for s in set {
        let (a, w) = s.split_once('=').ok_or_else(|| format!("error: weights take attribute=weight, not {s:?}"))?;
        let w: f64 = w.trim().parse().map_err(|_| format!("error: the weight of {a} must be a number, not {w:?}"))?;
        store.set_weight(a.trim(), w).map_err(err)?;
    }
    let ws = store.weights().map_err(err)?;
    let mut all: Vec<Weight> = ATTRIBUTES
        .iter()
        .map(|(a, desc)| Weight {
            attribute: a.to_string(),
            weight: ws.iter().find(|(k, _)| k == a).map(|(_, w)| *w).unwrap_or(1.0),
            description: desc,
        })
        .collect();
    // And the attributes of the library's own that a user gave a weight (`weights mood=3`).
    for (a, w) in ws.iter().filter(|(a, _)| !ATTRIBUTES.iter().any(|(k, _)| k == a)) {
        all.push(Weight { attribute: a.clone(), weight: *w, description: "an attribute of this library's own" });
    }
    if as_json {
        return json::print(&all);
    }
    for w in &all {
        say!("{:<14} {:<5} {}", w.attribute, w.weight, w.description);
    }
    Ok(ExitCode::SUCCESS)
}

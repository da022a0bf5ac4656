//! The animation database, on both stores in one run: an SQLite file, and a database on the
//! PostgreSQL server `ANIMDB_TEST_PG` names (`eval "$(.ci/postgres)"` starts one; without it the
//! PostgreSQL figures are skipped, said on stderr). Ranked queries over 100,000 objects, importing
//! the corpus and nancy_h-anim.wrl, SAVE … TO DATABASE of Table 3's scene; then bulk metadata
//! inserts (SQLite's bulk path) and reading a BVH file (animdb's reader against the `bvh_anim`
//! crate). The run ends with each figure's PostgreSQL / SQLite ratio, read from criterion's results.

mod common;

use std::cell::RefCell;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use animdb::db::library::Library;
use animdb::db::meta::{MetaEntry, Origin};
use animdb::db::query::parse_query;
use animdb::db::{ChildRef, Kind, NewObject, ObjectId, SqliteStore, Store};
use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group};
const CATEGORIES: [&str; 20] = [
    "animal",
    "human",
    "furniture",
    "vehicle",
    "plant",
    "building",
    "ball",
    "tool",
    "weapon",
    "robot",
    "toy",
    "food",
    "instrument",
    "machine",
    "prop",
    "creature",
    "terrain",
    "light",
    "camera",
    "effect",
];
const COLORS: [&str; 8] = ["red", "green", "blue", "brown", "black", "white", "gray", "yellow"];
const SYLLABLES: [&str; 16] =
    ["dra", "gon", "ka", "mi", "tor", "bel", "lu", "xa", "ren", "po", "sy", "dul", "vin", "qua", "ne", "ho"];

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn pick<'a>(&mut self, v: &[&'a str]) -> &'a str {
        v[(self.next() % v.len() as u64) as usize]
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn model(rng: &mut Rng, k: usize) -> NewObject {
    let name: String = (0..3).map(|_| rng.pick(&SYLLABLES)).collect::<String>() + &k.to_string();
    let cat = rng.pick(&CATEGORIES);
    NewObject {
        kind: Kind::Model,
        name,
        vrml: format!("#VRML V2.0 utf8\nDEF M{k} Transform {{ children Shape {{ geometry Box {{ }} }} }}\n"),
        nodes: Default::default(),
        channels: vec![],
        meta: vec![
            MetaEntry::text("category", cat, Origin::Own),
            MetaEntry::text("type", if cat == "human" { "humanoid" } else { "rigid" }, Origin::Derived),
            MetaEntry::num("size", 0.1 + rng.unit() * 3.0, Origin::Derived),
            MetaEntry::num("height", 0.1 + rng.unit() * 2.0, Origin::Derived),
            MetaEntry::text("color", rng.pick(&COLORS), Origin::Derived),
            MetaEntry::text("keywords", format!("{} {}", rng.pick(&SYLLABLES), rng.pick(&CATEGORIES)), Origin::Own),
            MetaEntry::num("joints", (rng.next() % 40) as f64, Origin::Derived),
        ],
        children: vec![],
    }
}

/// 100,000 models in 1,000 scenes of 100.
fn big_store(path: &Path) -> SqliteStore {
    let mut store = SqliteStore::open(path, true).unwrap();
    let mut rng = Rng(0x2545F4914F6CDD1D);
    for s in 0..1000 {
        let mut batch: Vec<NewObject> = (0..100).map(|k| model(&mut rng, s * 100 + k)).collect();
        batch.push(NewObject {
            kind: Kind::Scene,
            name: format!("scene{s}"),
            vrml: "#VRML V2.0 utf8\n".into(),
            nodes: Default::default(),
            channels: vec![],
            meta: vec![MetaEntry::text("category", "world", Origin::Own)],
            children: (0..100).map(|k| (ChildRef::Batch(k), None)).collect(),
        });
        store.put_batch(batch).unwrap();
    }
    store
}

/// The two stores a figure is measured on.
#[derive(Clone, Copy, PartialEq)]
enum On {
    Sqlite,
    Postgres,
}

impl On {
    fn name(self) -> &'static str {
        match self {
            On::Sqlite => "sqlite",
            On::Postgres => "postgresql",
        }
    }
}

/// Where the libraries of a run are: a folder for the files, and a database of the run's own on
/// the test server (dropped at the end), when there is one.
struct Places {
    dir: tempfile::TempDir,
    pg: Option<Server>,
}

struct Server {
    admin: String,
    name: String,
    url: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Ok(mut c) = postgres::Client::connect(&self.admin, postgres::NoTls) {
            let _ = c.batch_execute(&format!("DROP DATABASE IF EXISTS {} WITH (FORCE)", self.name));
        }
    }
}

impl Places {
    fn new() -> Places {
        let pg = match std::env::var("ANIMDB_TEST_PG") {
            Ok(admin) if !admin.is_empty() => {
                let name = format!("animdb_bench_{}", std::process::id());
                let mut c = postgres::Client::connect(&admin, postgres::NoTls).expect("the PostgreSQL server answers");
                // One statement a call: several would run as one transaction, which these may not.
                c.batch_execute(&format!("DROP DATABASE IF EXISTS {name}")).unwrap();
                c.batch_execute(&format!("CREATE DATABASE {name}")).unwrap();
                let base = admin.rsplit_once('/').map(|(b, _)| b.to_string()).unwrap_or_else(|| admin.clone());
                let url = format!("{base}/{name}");
                Some(Server { admin, name, url })
            }
            _ => {
                eprintln!(
                    "skipped: the PostgreSQL figures (no ANIMDB_TEST_PG; eval \"$(.ci/postgres)\" starts a server)"
                );
                None
            }
        };
        Places { dir: tempfile::tempdir().unwrap(), pg }
    }

    fn stores(&self) -> Vec<On> {
        if self.pg.is_some() { vec![On::Sqlite, On::Postgres] } else { vec![On::Sqlite] }
    }

    fn location(&self, on: On, file: &str) -> String {
        match on {
            On::Sqlite => self.dir.path().join(file).to_string_lossy().into_owned(),
            On::Postgres => self.pg.as_ref().expect("a server").url.clone(),
        }
    }

    /// An empty library (on the server: the run's database with every table emptied).
    fn empty(&self, on: On, file: &str) -> Library {
        let at = self.location(on, file);
        match on {
            On::Sqlite => {
                for suffix in ["", "-wal", "-shm"] {
                    let _ = std::fs::remove_file(format!("{at}{suffix}"));
                }
            }
            On::Postgres => {
                // Made (or brought up to date) first, then emptied as a new one is.
                drop(Library::open(&at, true).unwrap());
                let mut c = postgres::Client::connect(&at, postgres::NoTls).unwrap();
                c.batch_execute(
                    "TRUNCATE object, contains, node, channel, meta, meta_key RESTART IDENTITY; \
                     UPDATE generation SET n = n + 1",
                )
                .unwrap();
            }
        }
        Library::open(&at, true).unwrap()
    }
}

const QUERIES: [(&str, &str); 3] = [
    ("eq_and_range", "QUERY MODEL WHERE category = 'animal' AND size < 1.5 LIMIT 20"),
    ("fuzzy_name", "QUERY MODEL WHERE name ~ 'dragonka' LIMIT 20"),
    ("or_weighted", "QUERY MODEL WHERE category = 'robot' OR color = 'red' LIMIT 20"),
];

fn query(c: &mut Criterion) {
    let places = Places::new();
    // ANIMDB_BENCH_DB keeps the SQLite library for looking into (EXPLAIN QUERY PLAN) after the run.
    let path =
        std::env::var_os("ANIMDB_BENCH_DB").map(PathBuf::from).unwrap_or_else(|| places.dir.path().join("big.db"));
    let _ = std::fs::remove_file(&path);
    let big = Library::Sqlite(big_store(&path));
    let mut libraries = vec![(On::Sqlite, big)];
    if places.pg.is_some() {
        // The same library on the server, row for row: `db copy`'s path.
        let mut pg = places.empty(On::Postgres, "");
        let t = Instant::now();
        let copied = animdb::db::copy::copy(&libraries[0].1, &mut pg, false, &mut |_, _| ()).unwrap();
        eprintln!("copied the 100k library to the server in {:.1} s ({copied:?})", t.elapsed().as_secs_f64());
        libraries.push((On::Postgres, pg));
    }
    let mut g = c.benchmark_group("query_100k");
    for (label, text) in QUERIES {
        let q = parse_query(text).unwrap();
        let want = libraries[0].1.query(&q).unwrap();
        assert_eq!(want.len(), 20, "{text}");
        for (on, lib) in &libraries {
            let got = lib.query(&q).unwrap();
            let ranked = |h: &[animdb::db::Hit]| h.iter().map(|h| (h.object.name.clone(), h.score)).collect::<Vec<_>>();
            assert_eq!(ranked(&got), ranked(&want), "{text} on {}", on.name());
            g.bench_function(BenchmarkId::new(label, on.name()), |b| b.iter(|| lib.query(black_box(&q)).unwrap()));
        }
    }
    // The first query after opening also reads the metadata into memory.
    let q = parse_query(QUERIES[0].1).unwrap();
    g.sample_size(10);
    for on in libraries.iter().map(|(on, _)| *on) {
        let at = match on {
            On::Sqlite => path.to_string_lossy().into_owned(),
            On::Postgres => places.location(on, ""),
        };
        g.bench_function(BenchmarkId::new("first_after_open", on.name()), |b| {
            b.iter_batched(|| Library::open(&at, false).unwrap(), |s| s.query(&q).unwrap(), BatchSize::PerIteration)
        });
    }
    g.finish();
}

/// The corpus's VRML97 and BVH files.
fn corpus() -> Option<Vec<PathBuf>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus");
    if !dir.exists() {
        eprintln!("skipped: ../shared/corpus is not there");
        return None;
    }
    let mut files = Vec::new();
    for sub in ["vrml", "bvh"] {
        for e in std::fs::read_dir(dir.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "wrl" || x == "bvh" || x == "gz") {
                files.push(p);
            }
        }
    }
    files.sort();
    Some(files)
}

fn import(c: &mut Criterion) {
    let Some(files) = corpus() else { return };
    let places = Places::new();
    let mut g = c.benchmark_group("import");
    g.sample_size(10);
    for on in places.stores() {
        // Every file of the corpus into an empty library, as `animdb import` of them all does.
        g.bench_function(BenchmarkId::new("corpus", on.name()), |b| {
            b.iter_custom(|iters| {
                let mut spent = Duration::ZERO;
                for _ in 0..iters {
                    let mut lib = places.empty(on, "corpus.db");
                    let t = Instant::now();
                    for f in &files {
                        animdb::db::import::import_file(&mut lib, f, &Default::default()).unwrap();
                    }
                    spent += t.elapsed();
                }
                spent
            })
        });
    }
    let nancy = files.iter().find(|f| f.ends_with("nancy_h-anim.wrl")).expect("nancy_h-anim.wrl in the corpus");
    for on in places.stores() {
        let mut lib = places.empty(on, "nancy.db");
        let mut n = 0;
        g.bench_function(BenchmarkId::new("nancy_h-anim.wrl", on.name()), |b| {
            b.iter_batched(
                || {
                    n += 1;
                    animdb::db::import::ImportOptions { name: Some(format!("nancy{n}")), ..Default::default() }
                },
                |opts| animdb::db::import::import_file(&mut lib, nancy, &opts).unwrap(),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

/// `SAVE … TO DATABASE` of the scene Table 3 builds on the sample library: the scene, and the models
/// and motions it holds, stored in one transaction.
fn save(c: &mut Criterion) {
    let Some(table3) = common::table3_script() else { return };
    let stmts = animdb::ops::parse_script(&table3).unwrap();
    let save = animdb::ops::parse_script("SAVE Maggie_kickingDog_rollingBall TO DATABASE").unwrap();
    let places = Places::new();
    let mut g = c.benchmark_group("save_table3");
    g.sample_size(10);
    for on in places.stores() {
        g.bench_function(on.name(), |b| {
            b.iter_custom(|iters| {
                let mut spent = Duration::ZERO;
                for _ in 0..iters {
                    let mut lib = places.empty(on, "save.db");
                    animdb::sample::seed(&mut lib).unwrap();
                    let store = RefCell::new(lib);
                    let mut session = animdb::ops::session::Session::new(&store);
                    for st in &stmts {
                        session.execute(&st.statement).unwrap();
                    }
                    let t = Instant::now();
                    session.execute(&save[0].statement).unwrap();
                    spent += t.elapsed();
                }
                spent
            })
        });
    }
    g.finish();
}

fn insert(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut store = SqliteStore::open(&dir.path().join("ins.db"), true).unwrap();
    let ids = store
        .put_batch(
            (0..100)
                .map(|k| NewObject {
                    kind: Kind::Model,
                    name: format!("m{k}"),
                    vrml: String::new(),
                    nodes: Default::default(),
                    channels: vec![],
                    meta: vec![],
                    children: vec![],
                })
                .collect(),
        )
        .unwrap();
    let mut rng = Rng(7);
    let rows: Vec<(ObjectId, MetaEntry)> = (0..10_000)
        .map(|k| {
            let id = ids[k % ids.len()];
            if k % 2 == 0 {
                (id, MetaEntry::num("size", rng.unit(), Origin::Derived))
            } else {
                (id, MetaEntry::text("keywords", rng.pick(&SYLLABLES), Origin::Own))
            }
        })
        .collect();
    let mut g = c.benchmark_group("insert");
    g.throughput(Throughput::Elements(rows.len() as u64));
    // Each round inserts the same 10,000 rows again after the last round's are deleted (not timed), so
    // every round sees the same table.
    g.bench_function("meta_rows_10k", |b| {
        b.iter_custom(|iters| {
            let mut spent = std::time::Duration::ZERO;
            for _ in 0..iters {
                store.connection().execute("DELETE FROM meta WHERE key IN ('size', 'keywords')", []).unwrap();
                let t = std::time::Instant::now();
                store.insert_meta(black_box(&rows)).unwrap();
                spent += t.elapsed();
            }
            spent
        })
    });
    g.finish();
}

fn bvh(c: &mut Criterion) {
    let cmu = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus/bvh/cmu_131_01.bvh");
    if !cmu.exists() {
        eprintln!("skipped: ../shared/corpus is not there");
        return;
    }
    let bytes = std::fs::read(&cmu).unwrap();
    let mut g = c.benchmark_group("bvh_parse_cmu_131_01");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("animdb", |b| b.iter(|| animdb::bvh::read_bytes(black_box(&bytes), None).unwrap()));
    g.bench_function("bvh_anim", |b| b.iter(|| bvh_anim::from_bytes(black_box(&bytes)).unwrap()));
    g.finish();
}

/// Each figure measured on both stores, with PostgreSQL's time over SQLite's: read from the
/// estimates criterion has just written (the medians).
fn ratios() {
    let root = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
        .join("criterion");
    let median = |dir: &Path| -> Option<f64> {
        let text = std::fs::read_to_string(dir.join("new/estimates.json")).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        v["median"]["point_estimate"].as_f64()
    };
    let figures = [
        "query_100k/eq_and_range",
        "query_100k/fuzzy_name",
        "query_100k/or_weighted",
        "query_100k/first_after_open",
        "import/corpus",
        "import/nancy_h-anim.wrl",
        "save_table3",
    ];
    println!("\n{:<30} {:>12} {:>12} {:>8}", "figure (median)", "sqlite", "postgresql", "ratio");
    for f in figures {
        let at = root.join(f.replace('/', std::path::MAIN_SEPARATOR_STR));
        let (Some(s), Some(p)) = (median(&at.join("sqlite")), median(&at.join("postgresql"))) else { continue };
        let shown = |ns: f64| if ns >= 1e6 { format!("{:.2} ms", ns / 1e6) } else { format!("{:.1} µs", ns / 1e3) };
        println!("{f:<30} {:>12} {:>12} {:>7.2}×", shown(s), shown(p), p / s);
    }
}

criterion_group!(benches, query, import, save, insert, bvh);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    ratios();
}

//! The animation database: ranked queries over 100,000 objects, bulk metadata inserts, importing
//! nancy_h-anim.wrl, and reading a BVH file (animdb's reader against the `bvh_anim` crate).

use std::hint::black_box;
use std::path::Path;

use animdb::db::meta::{MetaEntry, Origin};
use animdb::db::query::parse_query;
use animdb::db::{ChildRef, Kind, NewObject, ObjectId, SqliteStore, Store};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};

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
        nodes: vec![],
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
            nodes: vec![],
            channels: vec![],
            meta: vec![MetaEntry::text("category", "world", Origin::Own)],
            children: (0..100).map(|k| (ChildRef::Batch(k), None)).collect(),
        });
        store.put_batch(batch).unwrap();
    }
    store
}

fn query(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    // ANIMDB_BENCH_DB keeps the database for looking into (EXPLAIN QUERY PLAN) after the run.
    let path =
        std::env::var_os("ANIMDB_BENCH_DB").map(std::path::PathBuf::from).unwrap_or_else(|| dir.path().join("big.db"));
    let _ = std::fs::remove_file(&path);
    let store = big_store(&path);
    let mut g = c.benchmark_group("query_100k");
    for (label, text) in [
        ("eq_and_range", "QUERY MODEL WHERE category = 'animal' AND size < 1.5 LIMIT 20"),
        ("fuzzy_name", "QUERY MODEL WHERE name ~ 'dragonka' LIMIT 20"),
        ("or_weighted", "QUERY MODEL WHERE category = 'robot' OR color = 'red' LIMIT 20"),
    ] {
        let q = parse_query(text).unwrap();
        let hits = store.query(&q).unwrap();
        assert_eq!(hits.len(), 20, "{text}");
        g.bench_function(label, |b| b.iter(|| store.query(black_box(&q)).unwrap()));
    }
    // The first query after opening also reads the metadata into memory.
    let q = parse_query("QUERY MODEL WHERE category = 'animal' AND size < 1.5 LIMIT 20").unwrap();
    g.sample_size(10);
    g.bench_function("first_after_open", |b| {
        b.iter_batched(|| SqliteStore::open(&path, false).unwrap(), |s| s.query(&q).unwrap(), BatchSize::PerIteration)
    });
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
                    nodes: vec![],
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

fn import(c: &mut Criterion) {
    let nancy = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus/vrml/nancy_h-anim.wrl");
    let cmu = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus/bvh/cmu_131_01.bvh");
    if !nancy.exists() || !cmu.exists() {
        eprintln!("skipped: ../shared/corpus is not there");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut store = SqliteStore::open(&dir.path().join("imp.db"), true).unwrap();
    let mut n = 0;
    c.bench_function("import/nancy_h-anim.wrl", |b| {
        b.iter_batched(
            || {
                n += 1;
                animdb::db::import::ImportOptions { name: Some(format!("nancy{n}")), ..Default::default() }
            },
            |opts| animdb::db::import::import_file(&mut store, &nancy, &opts).unwrap(),
            BatchSize::SmallInput,
        )
    });
    let bytes = std::fs::read(&cmu).unwrap();
    let mut g = c.benchmark_group("bvh_parse_cmu_131_01");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("animdb", |b| b.iter(|| animdb::bvh::read_bytes(black_box(&bytes), None).unwrap()));
    g.bench_function("bvh_anim", |b| b.iter(|| bvh_anim::from_bytes(black_box(&bytes)).unwrap()));
    g.finish();
}

criterion_group!(benches, query, insert, import);
criterion_main!(benches);

//! How `check` and `import` grow with their input: generated files of 1, 10 and 100 MB of four shapes
//! (top-level Transforms, one mesh, a warning on every line, a BVH of many joints), each command run
//! as the real binary, timed by criterion, its peak memory taken from the kernel (`wait4`'s rusage)
//! for that one process. The peer reads the same file in a process of its own, the same way: the
//! `vrml97` crate for VRML, `bvh_anim` for BVH. Sizes: `ANIMDB_SCALE_MB=1,10` to run fewer, shapes: `ANIMDB_SCALE_SHAPES=joints`;
//! `ANIMDB_SCALE_ONCE=1` runs each command once instead (see [`once`]).
//!
//! `ANIMDB_SCALE_LIBRARY=1` measures a studio-sized library instead (issue 29, see [`library`]): it
//! is built of five files of 20,000 models each, imported one after another, then every command is
//! timed on it; with `ANIMDB_TEST_PG` (a server, as `.ci/postgres` starts one) the same on
//! PostgreSQL.

#[path = "../tests/common/rusage.rs"]
mod rusage;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode, Throughput, criterion_group};

#[derive(Clone, Copy)]
enum Shape {
    Transforms,
    Mesh,
    Warnings,
    Joints,
}

impl Shape {
    const ALL: [Shape; 4] = [Shape::Transforms, Shape::Mesh, Shape::Warnings, Shape::Joints];

    fn name(self) -> &'static str {
        match self {
            Shape::Transforms => "transforms",
            Shape::Mesh => "mesh",
            Shape::Warnings => "warnings",
            Shape::Joints => "joints",
        }
    }

    fn ext(self) -> &'static str {
        if matches!(self, Shape::Joints) { "bvh" } else { "wrl" }
    }
}

/// Writes `bytes` (about) of `shape` to `path`.
fn generate(shape: Shape, bytes: usize, path: &Path) {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut n = 0usize;
    let mut put = |out: &mut std::io::BufWriter<std::fs::File>, s: &str| {
        out.write_all(s.as_bytes()).unwrap();
        n += s.len();
        n
    };
    match shape {
        Shape::Transforms | Shape::Warnings => {
            put(&mut out, "#VRML V2.0 utf8\n");
            let mut k = 0;
            // A zero rotation axis is read as no rotation, with a warning each time.
            let rotation = if matches!(shape, Shape::Warnings) { " rotation 0 0 0 1" } else { "" };
            while put(
                &mut out,
                &format!(
                    "DEF T{k} Transform {{ translation {} {} 0{rotation} children Shape {{ geometry Box {{ size 0.5 0.5 0.5 }} }} }}\n",
                    k % 1000,
                    k / 1000
                ),
            ) < bytes
            {
                k += 1;
            }
        }
        Shape::Mesh => {
            // Points and triangles in the proportion of a real mesh: about as many of each.
            let points = bytes / 48;
            put(&mut out, "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [\n");
            for k in 0..points {
                put(
                    &mut out,
                    &format!("{:.4} {:.4} {:.4},\n", (k % 997) as f32 * 0.01, (k % 991) as f32 * 0.01, k as f32 * 1e-5),
                );
            }
            put(&mut out, "] } coordIndex [\n");
            for k in 0..points.saturating_sub(2) {
                put(&mut out, &format!("{} {} {} -1,\n", k, k + 1, k + 2));
            }
            put(&mut out, "] } }\n");
        }
        Shape::Joints => {
            // Chains of eight joints under one root, two frames: the hierarchy is most of the file.
            let per_joint = 150;
            let joints = (bytes / per_joint).max(8);
            let chains = joints / 8;
            put(
                &mut out,
                "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n",
            );
            for c in 0..chains {
                for d in 0..8 {
                    let pad = "  ".repeat(d + 1);
                    put(
                        &mut out,
                        &format!(
                            "{pad}JOINT j{c}_{d}\n{pad}{{\n{pad}  OFFSET 0 1 0\n{pad}  CHANNELS 3 Zrotation Xrotation Yrotation\n"
                        ),
                    );
                }
                let pad = "  ".repeat(9);
                put(&mut out, &format!("{pad}End Site\n{pad}{{\n{pad}  OFFSET 0 1 0\n{pad}}}\n"));
                for d in (0..8).rev() {
                    put(&mut out, &format!("{}}}\n", "  ".repeat(d + 1)));
                }
            }
            put(&mut out, "}\nMOTION\nFrames: 2\nFrame Time: 0.033333\n");
            for f in 0..2 {
                let mut line = String::from("0 90 0 0 0 0");
                for _ in 0..chains * 8 {
                    line.push_str(if f == 0 { " 0 0 0" } else { " 5 0 0" });
                }
                line.push('\n');
                put(&mut out, &line);
            }
        }
    }
    out.flush().unwrap();
}

/// Runs `cmd` to its end: how long it took and its peak resident memory in bytes, from the kernel's
/// account of that process alone.
fn measured(cmd: &mut Command) -> (Duration, u64) {
    let (took, peak, code) = ran(cmd);
    assert_eq!(code, Some(0), "{cmd:?} failed");
    (took, peak)
}

/// [`measured`], and how the command ended (a refusal is an answer too).
#[expect(clippy::zombie_processes, reason = "reaped by wait4, in rusage::wait")]
fn ran(cmd: &mut Command) -> (Duration, u64, Option<i32>) {
    let start = Instant::now();
    let child = cmd.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    let ended = rusage::wait(&child, true).unwrap();
    (start.elapsed(), ended.peak, ended.code)
}

/// The shapes named by `ANIMDB_SCALE_SHAPES` (`transforms,joints`), else all of them.
fn shapes() -> Vec<Shape> {
    let Ok(names) = std::env::var("ANIMDB_SCALE_SHAPES") else { return Shape::ALL.to_vec() };
    Shape::ALL.into_iter().filter(|s| names.split(',').any(|n| n.trim() == s.name())).collect()
}

fn animdb(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_animdb"));
    c.args(args);
    c
}

/// The peer, in a process of its own: this benchmark's binary again, told to read one file.
fn peer(file: &Path) -> Command {
    let mut c = Command::new(std::env::current_exe().unwrap());
    c.env(PEER, file);
    c
}

const PEER: &str = "ANIMDB_SCALE_PEER";

fn run_peer(file: &Path) {
    let bytes = std::fs::read(file).unwrap();
    if file.extension().is_some_and(|e| e == "bvh") {
        bvh_anim::from_bytes(&bytes[..]).expect("bvh_anim reads the file");
    } else {
        vrml97::parse_bytes(&bytes, "file:///scale.wrl").expect("vrml97 reads the file");
    }
}

fn sizes() -> Vec<usize> {
    std::env::var("ANIMDB_SCALE_MB")
        .unwrap_or_else(|_| "1,10,100".into())
        .split(',')
        .map(|s| s.trim().parse().expect("ANIMDB_SCALE_MB is a list of sizes in MB"))
        .collect()
}

fn scale(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut peaks: Vec<String> = Vec::new();
    for shape in shapes() {
        let mut g = c.benchmark_group(format!("scale_{}", shape.name()));
        g.sample_size(10).sampling_mode(SamplingMode::Flat).warm_up_time(Duration::from_millis(1));
        g.measurement_time(Duration::from_secs(5));
        for mb in sizes() {
            let file: PathBuf = dir.path().join(format!("{}_{mb}.{}", shape.name(), shape.ext()));
            generate(shape, mb * 1_000_000, &file);
            let size = std::fs::metadata(&file).unwrap().len();
            g.throughput(Throughput::Bytes(size));
            let f = file.to_str().unwrap().to_string();
            let db = dir.path().join("lib.db");
            let mut peak = |what: &str, bytes: u64| {
                peaks.push(format!(
                    "{} {what} {mb} MB: peak {:.1} MB, {:.2}× the file",
                    shape.name(),
                    bytes as f64 / 1e6,
                    bytes as f64 / size as f64
                ))
            };
            let mut most = 0;
            g.bench_function(format!("check_{mb}MB"), |b| {
                b.iter_custom(|n| {
                    (0..n)
                        .map(|_| {
                            let (t, m) = measured(&mut animdb(&["check", &f]));
                            most = most.max(m);
                            t
                        })
                        .sum()
                })
            });
            peak("check", most);
            let mut most = 0;
            g.bench_function(format!("peer_read_{mb}MB"), |b| {
                b.iter_custom(|n| {
                    (0..n)
                        .map(|_| {
                            let (t, m) = measured(&mut peer(&file));
                            most = most.max(m);
                            t
                        })
                        .sum()
                })
            });
            peak(if matches!(shape, Shape::Joints) { "bvh_anim" } else { "vrml97" }, most);
            let mut most = 0;
            g.bench_function(format!("import_{mb}MB"), |b| {
                b.iter_custom(|n| {
                    (0..n)
                        .map(|_| {
                            for ext in ["", "-wal", "-shm"] {
                                let _ = std::fs::remove_file(format!("{}{ext}", db.display()));
                            }
                            let (t, m) =
                                measured(&mut animdb(&["--db", db.to_str().unwrap(), "--empty", "import", &f]));
                            most = most.max(m);
                            t
                        })
                        .sum()
                })
            });
            peak("import", most);
            std::fs::remove_file(&file).unwrap();
        }
        g.finish();
    }
    for p in peaks {
        println!("{p}");
    }
}

/// `ANIMDB_SCALE_ONCE=1`: each command run once, its time and peak printed as it ends, for sizes
/// where criterion's ten samples would take too long (the 100 MB files: the peer's BVH reader alone
/// takes minutes there).
fn once() {
    let dir = tempfile::tempdir().unwrap();
    for shape in shapes() {
        for mb in sizes() {
            let file: PathBuf = dir.path().join(format!("{}_{mb}.{}", shape.name(), shape.ext()));
            generate(shape, mb * 1_000_000, &file);
            let size = std::fs::metadata(&file).unwrap().len() as f64;
            let f = file.to_str().unwrap();
            let db = dir.path().join(format!("{}_{mb}.db", shape.name()));
            let peer_name = if matches!(shape, Shape::Joints) { "bvh_anim" } else { "vrml97" };
            for (what, mut cmd) in [
                ("check", animdb(&["check", f])),
                ("import", animdb(&["--db", db.to_str().unwrap(), "--empty", "import", f])),
                (peer_name, peer(&file)),
            ] {
                let (t, peak, code) = ran(&mut cmd);
                let refused = if code == Some(0) { String::new() } else { format!(" (refused: exit {code:?})") };
                println!(
                    "{} {what} {mb} MB{refused}: {:.2} s, peak {:.1} MB, {:.2}× the file",
                    shape.name(),
                    t.as_secs_f64(),
                    peak as f64 / 1e6,
                    peak as f64 / size
                );
            }
            std::fs::remove_file(&file).unwrap();
        }
    }
}

/// One file of the studio library: `n` models from `first` on, each a top-level Transform with a
/// Box and a Material (five colours), as the issue measured.
fn models_file(first: usize, n: usize, path: &Path) {
    const COLOURS: [&str; 5] = ["1 0 0", "0 1 0", "0 0 1", "1 1 0", "0.5 0.5 0.5"];
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(out, "#VRML V2.0 utf8").unwrap();
    for k in first..first + n {
        writeln!(
            out,
            "DEF M{k} Transform {{ translation {} {} 0 children Shape {{ appearance Appearance {{ material Material {{ diffuseColor {} }} }} geometry Box {{ size 0.5 0.5 0.5 }} }} }}",
            k % 1000,
            k / 1000,
            COLOURS[k % 5]
        )
        .unwrap();
    }
    out.flush().unwrap();
}

/// The commands timed on the library, each as the real binary: what a user types.
const COMMANDS: [(&str, &[&str]); 6] = [
    ("query_fuzzy_name", &["query", "MODEL WHERE name ~ 'M1234' LIMIT 5"]),
    ("query_colour", &["query", "MODEL WHERE color = 'red' LIMIT 5"]),
    ("query_size_and_colour", &["query", "MODEL WHERE size < 0.6 AND color = 'blue' LIMIT 5"]),
    ("ls_scenes", &["ls", "--kind", "scene"]),
    ("ls", &["ls"]),
    ("show", &["show", "M1234"]),
];

/// Builds the studio library at `db` (a file, or a server database's URL) from five files of 20,000
/// models, printing each import's time and peak memory: the first into an empty library, the last
/// into one of 80,000 objects.
fn build_library(db: &str, dir: &Path) {
    for k in 0..5 {
        let file = dir.join(format!("models_{k}.wrl"));
        models_file(k * 20_000, 20_000, &file);
        let (t, peak) = measured(&mut animdb(&["--db", db, "--empty", "import", file.to_str().unwrap()]));
        println!(
            "{db}: import of 20,000 models into {} objects: {:.2} s, peak {:.0} MB",
            k * 20_001,
            t.as_secs_f64(),
            peak as f64 / 1e6
        );
    }
}

/// Issue 29: every command on a library of 100,000 models in 5 scenes (2.8 million metadata rows),
/// each timed by criterion over runs of the real binary; the import of two new models into it; and
/// the same commands on the empty library's sample (the figures beside them).
fn library(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut stores = vec![("sqlite", dir.path().join("studio.db").to_str().unwrap().to_string())];
    if let Ok(url) = std::env::var("ANIMDB_TEST_PG") {
        let mut admin = postgres::Client::connect(&url, postgres::NoTls).expect("the ANIMDB_TEST_PG server");
        // One at a time: statements sent together run in one transaction, where DROP DATABASE may not.
        admin.batch_execute("DROP DATABASE IF EXISTS animdb_scale").unwrap();
        admin.batch_execute("CREATE DATABASE animdb_scale").unwrap();
        stores.push(("postgres", url.replace("/postgres", "/animdb_scale")));
    }
    // The sample library first (what `cargo run` opens: 12 scenes), then the studio's.
    let sample = dir.path().join("sample.db").to_str().unwrap().to_string();
    let mut runs = vec![("sample".to_string(), sample)];
    runs.extend(stores.iter().map(|(n, db)| (n.to_string(), db.clone())));
    for (name, db) in &runs {
        if name != "sample" {
            build_library(db, dir.path());
            // The library at rest, as a user finds it: the commands are not timed against the kernel
            // still writing the import's half gigabyte out.
            let _ = std::process::Command::new("sync").status();
        }
        let mut g = c.benchmark_group(format!("library_{name}"));
        g.sample_size(10).sampling_mode(SamplingMode::Flat).warm_up_time(Duration::from_millis(1));
        g.measurement_time(Duration::from_secs(3));
        for (what, args) in COMMANDS {
            let mut full = vec!["--db", db.as_str()];
            // The sample has no M1234: its dog is shown and searched for instead, a ball for the rest.
            full.extend(args.iter().map(|a| match (name == "sample", *a) {
                (true, "M1234") => "dog",
                (true, "MODEL WHERE name ~ 'M1234' LIMIT 5") => "MODEL WHERE name ~ 'dgo' LIMIT 5",
                (true, "MODEL WHERE size < 0.6 AND color = 'blue' LIMIT 5") => {
                    "MODEL WHERE size < 0.6 AND color = 'red' LIMIT 5"
                }
                (_, a) => a,
            }));
            g.bench_function(what, |b| b.iter_custom(|n| (0..n).map(|_| measured(&mut animdb(&full)).0).sum()));
        }
        let mut next = 1_000_000;
        g.bench_function("import_two_models", |b| {
            b.iter_custom(|n| {
                (0..n)
                    .map(|_| {
                        let file = dir.path().join("two.wrl");
                        models_file(next, 2, &file);
                        next += 2;
                        measured(&mut animdb(&["--db", db.as_str(), "import", file.to_str().unwrap()])).0
                    })
                    .sum()
            })
        });
        g.finish();
    }
}

fn main() {
    if let Some(file) = std::env::var_os(PEER) {
        run_peer(Path::new(&file));
        return;
    }
    if std::env::var_os("ANIMDB_SCALE_LIBRARY").is_some() {
        let mut c = Criterion::default().configure_from_args();
        library(&mut c);
        c.final_summary();
        return;
    }
    if std::env::var_os("ANIMDB_SCALE_ONCE").is_some() {
        once();
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}

criterion_group!(benches, scale);

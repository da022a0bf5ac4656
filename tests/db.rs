//! The animation database on real SQLite files: import of the corpus, ranked queries, versions, the
//! sample library, and the refusal of bad input without harm to the file.

mod common;

use std::path::{Path, PathBuf};

use animdb::db::meta::{MetaEntry, Origin};
use animdb::db::query::parse_query;
use animdb::db::{Kind, NewObject, SqliteStore, Store};
use common::*;

fn db_in(dir: &tempfile::TempDir) -> PathBuf {
    dir.path().join("test.db")
}

fn run(db: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec!["--db", db.to_str().unwrap()];
    all.extend_from_slice(args);
    animdb(&all)
}

fn ok(db: &Path, args: &[&str]) -> String {
    let out = run(db, args);
    assert!(out.status.success(), "animdb {args:?} failed:\n{}", stderr(&out));
    stdout(&out)
}

fn json(db: &Path, args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok(db, args)).unwrap()
}

/// An attribute of the object `show --json` shows (docs/JSON.md): its own or derived value.
fn meta_of(v: &serde_json::Value, key: &str) -> Option<serde_json::Value> {
    v["object"]["metadata"].get(key).cloned()
}

#[test]
fn every_corpus_file_imports_with_right_counts() {
    let files: Vec<PathBuf> = corpus_files("vrml", "wrl").into_iter().chain(corpus_files("bvh", "bvh")).collect();
    if files.is_empty() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = db_in(&dir);
    let mut args = vec!["--empty", "import"];
    args.extend(files.iter().map(|f| f.to_str().unwrap()));
    let out = run(&db, &args);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(stderr(&out).lines().filter(|l| l.starts_with('[')).count(), files.len(), "{}", stderr(&out));

    let cmu_model = json(&db, &["show", "cmu_131_01", "--kind", "model", "--json"]);
    assert_eq!(meta_of(&cmu_model, "joints").unwrap(), 31.0);
    assert_eq!(meta_of(&cmu_model, "humanoid").unwrap(), "yes");
    let cmu_motion = json(&db, &["show", "cmu_131_01", "--kind", "motion", "--json"]);
    assert_eq!(meta_of(&cmu_motion, "frames").unwrap(), 994.0);
    let ft = meta_of(&cmu_motion, "frame_time").unwrap().as_f64().unwrap();
    assert!((ft - 1.0 / 120.0).abs() < 1e-6, "{ft}");
    assert_eq!(cmu_motion["channels"].as_array().unwrap().len(), 32);

    let nancy = json(&db, &["show", "nancy", "--kind", "model", "--json"]);
    assert_eq!(meta_of(&nancy, "joints").unwrap(), 17.0);
    let motions: Vec<String> =
        nancy["contains"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap().to_string()).collect();
    assert_eq!(motions, ["Jump", "Run", "Stand", "Walk"]);
    let walk = json(&db, &["show", "Walk", "--json"]);
    assert_eq!(meta_of(&walk, "duration").unwrap(), 2.0);
    let mixamo = json(&db, &["show", "mixamo_test_freebvh", "--kind", "motion", "--json"]);
    assert_eq!(meta_of(&mixamo, "frames").unwrap(), 69.0);
}

#[test]
fn imported_bvh_matches_its_own_forward_kinematics() {
    use animdb::bvh;
    use animdb::scene::eval::{EvalOptions, evaluate};
    use animdb::scene::motion;
    use animdb::scene::summary;
    let Some(c) = corpus() else { return };
    for file in ["bvh/cmu_131_01.bvh", "bvh/mixamo_test_freebvh.bvh", "bvh/bvh_anim_test_simple.bvh"] {
        let data = bvh::read_file(&c.join(file)).unwrap();
        let conv = bvh::to_scene(&data, &bvh::ToScene { name: "m".into(), scale: None });
        let motions = motion::motions(&conv.scene);
        assert_eq!(motions.len(), 1);
        let n = data.frames();
        for f in [0, 1, n / 3, n / 2, n - 1] {
            let t = if n > 1 { conv.duration * f as f64 / (n - 1) as f64 } else { 0.0 };
            let pose = summary::pose(&conv.scene, t, Some(&motions[0]));
            let want = data.world_positions(f);
            assert_eq!(pose.joints.len(), data.joints.len());
            for (j, joint) in data.joints.iter().enumerate() {
                let got = pose.joints.iter().find(|p| p.name == joint.name).unwrap().position;
                let w = want[j] * conv.scale;
                let d = ((got[0] - w.x).powi(2) + (got[1] - w.y).powi(2) + (got[2] - w.z).powi(2)).sqrt();
                assert!(d < 1e-4, "{file} frame {f} joint {}: {d} m off ({got:?} vs {w:?})", joint.name);
            }
        }
        let _ = evaluate(&conv.scene, 0.0, &EvalOptions::default());
    }
}

#[test]
fn cmu_is_scaled_to_a_person_and_its_channel_orders_are_kept() {
    let Some(c) = corpus() else { return };
    let data = animdb::bvh::read_file(&c.join("bvh/cmu_131_01.bvh")).unwrap();
    assert_eq!(data.joints.len(), 31);
    assert_eq!(data.frames(), 994);
    use animdb::bvh::Channel::*;
    let hips = &data.joints[0];
    assert_eq!(hips.channels, [Xposition, Yposition, Zposition, Zrotation, Yrotation, Xrotation]);
    assert!(data.joints.iter().any(|j| j.channels == [Zrotation, Xrotation, Yrotation]));
    assert!(data.joints.iter().any(|j| j.channels == [Zrotation, Yrotation, Xrotation]));
    let conv = animdb::bvh::to_scene(&data, &Default::default());
    assert!((conv.height - 1.7).abs() < 0.05, "{}", conv.height);
    let mixamo = animdb::bvh::read_file(&c.join("bvh/mixamo_test_freebvh.bvh")).unwrap();
    assert_eq!(animdb::bvh::to_scene(&mixamo, &Default::default()).scale, 0.01);
}

#[test]
fn malformed_bvh_gives_a_located_error() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.bvh");
    std::fs::write(
        &bad,
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Wobble\n}\nMOTION\n",
    )
    .unwrap();
    let out = run(&db_in(&dir), &["--empty", "import", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("bad.bvh:5:34: error: expected a channel (Xposition"), "{err}");
    std::fs::write(&bad, "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 1 Xrotation\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n1\n2\n").unwrap();
    let err = stderr(&run(&db_in(&dir), &["import", bad.to_str().unwrap()]));
    assert!(err.contains("bad.bvh:12:1: error: unexpected end of file: expected frame 3 of 3"), "{err}");
}

#[test]
fn the_sample_library_seeds_a_new_database() {
    let dir = tempfile::tempdir().unwrap();
    let db = db_in(&dir);
    let list = json(&db, &["ls", "--json"]);
    let names: Vec<(String, String)> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|o| (o["kind"].as_str().unwrap().into(), o["name"].as_str().unwrap().into()))
        .collect();
    let has = |k: &str, n: &str| assert!(names.contains(&(k.to_string(), n.to_string())), "no {k} {n} in {names:?}");
    // Everything the paper's scripts name.
    for m in ["Maggie", "Barmaid", "Nancy", "Andy", "dog", "bed", "sofa", "table", "room", "ball1"] {
        has("model", m);
    }
    for s in [
        "Maggie_on_sofa",
        "Barmaid_wiping_table",
        "Croquet",
        "Tennis",
        "Dog_Wagging",
        "Dog_kicking",
        "Bowling_Alley",
        "Scene",
    ] {
        has("scene", s);
    }
    for m in ["walking", "wiping", "wagging", "kicking", "running", "falling", "rolling", "sitting"] {
        has("motion", m);
    }
    // The same dog is in three scenes.
    let dog = json(&db, &["show", "dog", "--json"]);
    assert_eq!(dog["contained_in"].as_array().unwrap().len(), 3);
    // --empty makes an empty one.
    let empty = dir.path().join("empty.db");
    assert_eq!(json(&empty, &["--empty", "ls", "--json"]), serde_json::json!([]));
}

#[test]
fn sample_db_folder_is_what_animdb_generates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_db");
    for (name, text) in animdb::sample::files() {
        let committed = std::fs::read_to_string(dir.join(&name)).unwrap_or_default();
        assert!(committed == text, "sample_db/{name} is stale: run `animdb sample-db --write sample_db/`");
        let embedded = animdb::sample::embedded_files().iter().find(|f| f.0 == name).map(|f| f.1);
        assert_eq!(embedded, Some(text.as_str()), "the binary embeds another {name}");
    }
}

#[test]
fn scene_level_matches_come_first() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = SqliteStore::open(&db_in(&dir), true).unwrap();
    animdb::sample::seed(&mut store).unwrap();
    // A ball in no scene that matches better than any: found on its own, it still comes after the balls
    // found through their scenes.
    let lone = NewObject {
        kind: Kind::Model,
        name: "ball_ball_ball".into(),
        vrml: "#VRML V2.0 utf8\n".into(),
        nodes: Default::default(),
        channels: vec![],
        meta: vec![MetaEntry::text("category", "ball", Origin::Own), MetaEntry::text("keywords", "ball", Origin::Own)],
        children: vec![],
    };
    store.put_batch(vec![lone]).unwrap();
    let hits = store.query(&parse_query("QUERY MODEL WHERE category = 'ball' OR keywords ~ 'ball'").unwrap()).unwrap();
    let last = hits.last().unwrap();
    assert_eq!(last.object.name, "ball_ball_ball");
    assert!(last.scene.is_none());
    assert!(hits[..hits.len() - 1].iter().all(|h| h.scene.is_some()), "{hits:#?}");
    assert!(last.score >= hits[0].score, "the lone ball scores at least as high");
}

#[test]
fn changing_a_weight_changes_the_order() {
    let dir = tempfile::tempdir().unwrap();
    let db = db_in(&dir);
    let q = "QUERY MODEL WHERE category = 'furniture' OR color = 'brown'";
    let order = |db: &Path| -> Vec<String> {
        json(db, &["query", q, "--json"])
            .as_array()
            .unwrap()
            .iter()
            .map(|h| h["object"]["name"].as_str().unwrap().to_string())
            .collect()
    };
    let before = order(&db);
    // The dog is brown but not furniture; the sofa is furniture but blue.
    let pos = |v: &[String], n: &str| v.iter().position(|x| x == n).unwrap();
    assert!(pos(&before, "sofa") < pos(&before, "dog"), "{before:?}");
    ok(&db, &["weights", "color=5", "category=0.5"]);
    let after = order(&db);
    assert!(pos(&after, "dog") < pos(&after, "sofa"), "{after:?}");
    let shown = ok(&db, &["weights"]);
    assert!(shown.lines().any(|l| l.starts_with("color") && l.contains(" 5 ")), "{shown}");
}

#[test]
fn unknown_attribute_lists_the_known_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&db_in(&dir), &["query", "QUERY MODEL WHERE colour = 'red'"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains(
            "unknown attribute `colour` (did you mean `color`?); the attributes are: name, category, type, size"
        ),
        "{err}"
    );
    let out = run(&db_in(&dir), &["query", "QUERY MODEL WHERE size <"]);
    assert!(
        stderr(&out).contains("query:1:25: error: expected a condition, found the end of the query"),
        "{}",
        stderr(&out)
    );
}

fn sha(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

#[test]
fn a_file_that_is_not_sqlite_is_refused_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("notes.db");
    std::fs::write(&p, "these are my notes, not a database\n").unwrap();
    let before = sha(&p);
    let out = run(&p, &["ls"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("not an animdb database: the file is not SQLite"), "{}", stderr(&out));
    assert_eq!(sha(&p), before);
    assert!(!dir.path().join("notes.db-wal").exists());
}

#[test]
fn a_newer_database_is_refused_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("future.db");
    {
        let c = rusqlite::Connection::open(&p).unwrap();
        c.execute_batch("CREATE TABLE object (id INTEGER PRIMARY KEY); PRAGMA user_version = 7;").unwrap();
    }
    let before = sha(&p);
    let out = run(&p, &["ls"]);
    assert!(!out.status.success());
    let said = format!(
        "schema version 7, newer than this animdb (which knows up to {})",
        animdb::db::schema::latest_version()
    );
    assert!(stderr(&out).contains(&said), "{}", stderr(&out));
    assert_eq!(sha(&p), before);
}

#[test]
fn saving_a_name_again_keeps_its_history() {
    let Some(c) = corpus() else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = db_in(&dir);
    let f = c.join("vrml/castle_moving.wrl");
    ok(&db, &["--empty", "import", f.to_str().unwrap(), "--name", "moving"]);
    ok(&db, &["import", f.to_str().unwrap(), "--name", "moving", "--meta", "keywords=second"]);
    let shown = json(&db, &["show", "moving", "--kind", "scene", "--json"]);
    assert_eq!(shown["history"].as_array().unwrap().len(), 2);
    assert_eq!(shown["object"]["version"], 2);
    assert_eq!(meta_of(&shown, "keywords").unwrap(), "second");
    assert_eq!(shown["history"][0]["latest"], false);
    // Importing the very same thing again changes nothing.
    ok(&db, &["import", f.to_str().unwrap(), "--name", "moving", "--meta", "keywords=second"]);
    let again = json(&db, &["show", "moving", "--kind", "scene", "--json"]);
    assert_eq!(again["history"].as_array().unwrap().len(), 2);
    let model = json(&db, &["show", "MySphere", "--json"]);
    assert_eq!(model["history"].as_array().unwrap().len(), 2);
    // Queries see the newest versions only.
    let hits = json(&db, &["query", "QUERY SCENE WHERE name = 'moving'", "--json"]);
    assert_eq!(hits.as_array().unwrap().len(), 1);
    assert_eq!(hits[0]["object"]["version"], 2);
    ok(&db, &["rm", "moving"]);
    assert!(!run(&db, &["show", "moving", "--kind", "scene"]).status.success());
}

#[test]
fn an_export_reads_back_and_names_a_missing_object_with_a_suggestion() {
    let dir = tempfile::tempdir().unwrap();
    let db = db_in(&dir);
    let out = dir.path().join("walk.wrl");
    ok(&db, &["export", "walking", "-o", out.to_str().unwrap()]);
    let p = animdb::vrml::read_file(&out, &Default::default()).unwrap();
    let motions = animdb::scene::motion::motions(&p.scene);
    assert_eq!(motions.len(), 1);
    assert_eq!(motions[0].channels.iter().map(|c| c.targets.len()).sum::<usize>(), 13);
    let err = stderr(&run(&db, &["export", "walkign", "-o", out.to_str().unwrap()]));
    assert!(err.contains("no object named walkign; did you mean walking?"), "{err}");
}

#[test]
fn bulk_metadata_is_found_by_the_next_query() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = SqliteStore::open(&db_in(&dir), true).unwrap();
    animdb::sample::seed(&mut store).unwrap();
    let q = parse_query("QUERY MODEL WHERE mood = 'grumpy'").unwrap();
    assert!(store.query(&q).is_err(), "mood is not an attribute yet");
    let dog = store.find(Some(Kind::Model), "dog").unwrap().unwrap();
    let rows: Vec<_> = (0..200)
        .map(|k| (dog.id, MetaEntry::text("mood", if k == 0 { "grumpy" } else { "calm" }, Origin::Own)))
        .collect();
    store.insert_meta(&rows).unwrap();
    let hits = store.query(&q).unwrap();
    assert_eq!(hits.len(), 1);
    assert_eq!(hits[0].object.name, "dog");
    assert_eq!(hits[0].scene, None, "the scenes did not get the new rows");
}

#[test]
fn an_attribute_set_in_place_is_carried_up_and_can_be_taken_back() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = sample_store(&dir);
    let names = |store: &SqliteStore, q: &str| -> Vec<String> {
        store
            .query(&parse_query(q).unwrap())
            .unwrap()
            .into_iter()
            .filter(|h| h.score > 0.99)
            .map(|h| h.object.name)
            .collect()
    };
    let bed = store.find(Some(Kind::Model), "bed").unwrap().unwrap();
    let versions = store.history(Kind::Model, "bed").unwrap().len();
    store.set_attribute(bed.id, "mood", Some("cosy")).unwrap();
    assert_eq!(names(&store, "QUERY MODEL WHERE mood = 'cosy'"), ["bed"]);
    // Every scene holding the bed carries the attribute up, as if the bed had been stored with it.
    let holding: Vec<String> =
        store.load(bed.id).unwrap().parents.into_iter().filter(|p| p.kind == Kind::Scene).map(|p| p.name).collect();
    assert!(!holding.is_empty());
    let mut found = names(&store, "QUERY SCENE WHERE mood = 'cosy'");
    found.sort();
    let mut want = holding.clone();
    want.sort();
    assert_eq!(found, want);
    assert_eq!(store.history(Kind::Model, "bed").unwrap().len(), versions, "in place: no new version");
    // A number is a number: ranges find it.
    store.set_attribute(bed.id, "firmness", Some("7")).unwrap();
    assert_eq!(names(&store, "QUERY MODEL WHERE firmness >= 5"), ["bed"]);
    // Changed, then removed, everywhere.
    store.set_attribute(bed.id, "mood", Some("stern")).unwrap();
    assert!(names(&store, "QUERY SCENE WHERE mood = 'cosy'").is_empty());
    store.set_attribute(bed.id, "mood", None).unwrap();
    assert!(names(&store, "QUERY MODEL WHERE mood = 'stern'").is_empty());
    assert!(names(&store, "QUERY SCENE WHERE mood = 'stern'").is_empty());
    // What a user may not set is refused, and changes nothing.
    let e = store.set_attribute(bed.id, "size", Some("3")).unwrap_err().to_string();
    assert!(e.contains("size of bed is derived from its scene graph"), "{e}");
    assert!(store.set_attribute(bed.id, "name", Some("cot")).is_err());
    assert!(store.set_attribute(bed.id, "two words", Some("x")).is_err());
    assert_eq!(names(&store, "QUERY MODEL WHERE firmness >= 5"), ["bed"]);
}

#[test]
fn another_programs_sqlite_file_is_refused_and_left_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("places.sqlite");
    {
        let c = rusqlite::Connection::open(&path).unwrap();
        c.execute_batch(
            "CREATE TABLE moz_places (id INTEGER PRIMARY KEY, url TEXT); INSERT INTO moz_places (url) VALUES ('x');",
        )
        .unwrap();
    }
    let before = std::fs::read(&path).unwrap();
    let o = animdb(&["--db", path.to_str().unwrap(), "ls"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("another program's SQLite database (tables moz_places)"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&path).unwrap(), before, "not a byte changed");
    assert!(!dir.path().join("places.sqlite-wal").exists(), "not switched to WAL");
}

#[test]
fn a_process_killed_while_it_makes_the_library_leaves_none_or_a_whole_one() {
    let dir = tempfile::tempdir().unwrap();
    for k in 0..12u64 {
        let db = dir.path().join(format!("lib{k}.db"));
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_animdb"))
            .args(["--db", db.to_str().unwrap(), "ls"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(5 + k * 15));
        let _ = child.kill();
        let _ = child.wait();
        // Whatever the moment of the kill, the next run finds the whole sample library.
        let o = animdb(&["--db", db.to_str().unwrap(), "ls", "--kind", "scene"]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(stdout(&o).lines().count(), 12, "kill after {} ms:\n{}", 5 + k * 15, stdout(&o));
    }
}

#[test]
fn six_imports_at_once_into_one_library_all_succeed() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lib.db");
    // Made first, then six writers at once; and six more at once on a library none of them has made.
    for (k, fresh) in [(0, false), (1, true)] {
        let db = if fresh { dir.path().join("fresh.db") } else { db.clone() };
        if !fresh {
            assert!(animdb(&["--db", db.to_str().unwrap(), "ls"]).status.success());
        }
        let children: Vec<_> = (0..6)
            .map(|i| {
                let f = dir.path().join(format!("crate{k}_{i}.wrl"));
                let body = format!(
                    "#VRML V2.0 utf8\nDEF Crate{k}_{i} Transform {{ children Shape {{ geometry Box {{}} }} }}\n"
                );
                std::fs::write(&f, body).unwrap();
                std::process::Command::new(env!("CARGO_BIN_EXE_animdb"))
                    .args(["--db", db.to_str().unwrap(), "import", f.to_str().unwrap()])
                    .stdout(std::process::Stdio::piped())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for (i, c) in children.into_iter().enumerate() {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "import {i} of 6: {}", stderr(&o));
        }
        let o = animdb(&["--db", db.to_str().unwrap(), "ls", "--kind", "model"]);
        let listed = stdout(&o);
        for i in 0..6 {
            assert!(listed.contains(&format!("Crate{k}_{i}")), "Crate{k}_{i} is stored:\n{listed}");
        }
        let c = rusqlite::Connection::open(&db).unwrap();
        let ok: String = c.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
        assert_eq!(ok, "ok");
    }
}

/// A command run as a user who may read the library but not write it: as root, the test runs it as
/// `nobody` (setpriv, util-linux); as anyone else, the file and its folder are made read-only.
fn as_a_reader(bin: &Path, db: &Path, args: &[&str]) -> std::process::Output {
    let mut cmd = if rustix::process::geteuid().is_root() {
        let mut c = std::process::Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups"]).arg(bin);
        c
    } else {
        std::process::Command::new(bin)
    };
    cmd.arg("--db").arg(db).args(args).env("HOME", db.parent().unwrap());
    cmd.output().expect("run animdb as a reader")
}

/// Makes the library `db` in `dir` one that [`as_a_reader`] may only read: the binary copied beside it
/// (where the other user may run it whatever the build folder's permissions), and the modes of the
/// file and its folder set. The binary, and the folder's mode.
fn only_readable(dir: &tempfile::TempDir, db: &Path) -> (PathBuf, u32) {
    use std::os::unix::fs::PermissionsExt;
    let bin = dir.path().join("animdb");
    std::fs::copy(env!("CARGO_BIN_EXE_animdb"), &bin).unwrap();
    let root = rustix::process::geteuid().is_root();
    let (dir_mode, file_mode) = if root { (0o755, 0o644) } else { (0o555, 0o444) };
    std::fs::set_permissions(db, std::fs::Permissions::from_mode(file_mode)).unwrap();
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(dir_mode)).unwrap();
    (bin, dir_mode)
}

#[test]
fn a_library_its_user_may_only_read_is_read_and_every_write_is_refused_saying_why() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let db = db_in(&dir);
    ok(&db, &["ls"]);
    let (bin, dir_mode) = only_readable(&dir, &db);
    let before = sha(&db);

    let out = as_a_reader(&bin, &db, &["ls", "--kind", "scene"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("Bedroom"), "{}", stdout(&out));
    let out = as_a_reader(&bin, &db, &["query", "QUERY SCENE WHERE category = 'interior'"]);
    assert!(out.status.success() && stdout(&out).contains("1."), "{}", stderr(&out));

    let file = corpus_files("bvh", "bvh").into_iter().next();
    let script = dir.path().join("save.ops");
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::write(&script, "OPEN Bedroom\nSAVE Bedroom TO DATABASE\n").unwrap();
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(dir_mode)).unwrap();
    let mut writes: Vec<Vec<String>> = vec![
        vec!["rm".into(), "Bedroom".into()],
        vec!["weights".into(), "name=2".into()],
        vec!["run".into(), script.display().to_string()],
    ];
    if let Some(f) = &file {
        writes.push(vec!["import".into(), f.display().to_string()]);
    }
    for w in &writes {
        let args: Vec<&str> = w.iter().map(String::as_str).collect();
        let out = as_a_reader(&bin, &db, &args);
        assert!(!out.status.success(), "{w:?} succeeded on a read-only library");
        let err = stderr(&out);
        assert!(err.contains("is open for reading only") && err.contains("work on a copy"), "{w:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // The reader left the library as it was, and made no file beside it that would keep its owner
    // from writing.
    assert_eq!(sha(&db), before);
    let beside: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("test.db"))
        .collect();
    assert_eq!(beside, ["test.db"], "files beside the library");
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::set_permissions(&db, std::fs::Permissions::from_mode(0o644)).unwrap();
    let out = run(&db, &["rm", "Bedroom"]);
    assert!(out.status.success(), "the owner can still write: {}", stderr(&out));
}

/// A library of an older schema that its user may only read cannot be brought up to date, and its
/// reads go by what the newer schema adds: it is refused, saying what to do, and left as it was.
#[test]
fn an_older_library_its_user_may_only_read_is_refused_saying_why() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let db = db_in(&dir);
    ok(&db, &["ls", "--kind", "scene"]);
    {
        // Back to schema 5, as the build before left it (what schema 6 added taken away).
        let c = rusqlite::Connection::open(&db).unwrap();
        c.execute_batch(
            "DROP INDEX object_by_folded_name;
             CREATE INDEX object_by_folded_name ON object (kind, latest, name COLLATE NOCASE, name, version, created);
             ALTER TABLE object DROP COLUMN shown;
             PRAGMA user_version = 5;
             PRAGMA wal_checkpoint(TRUNCATE);",
        )
        .unwrap();
    }
    let (bin, _) = only_readable(&dir, &db);
    let before = sha(&db);
    let out = as_a_reader(&bin, &db, &["ls"]);
    let err = stderr(&out);
    assert!(!out.status.success(), "{}", stdout(&out));
    assert!(err.contains("at schema version 5, older than this animdb's 6"), "{err}");
    assert!(err.contains("ask its owner to open it once") && !err.contains("panicked"), "{err}");
    assert_eq!(sha(&db), before);
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o755)).unwrap();
    std::fs::set_permissions(&db, std::fs::Permissions::from_mode(0o644)).unwrap();
    // Its owner opens it, and it is brought up to date and listed.
    assert!(ok(&db, &["ls", "--kind", "scene"]).contains("Bedroom"));
}

//! Reuse (issue 27): what animdb writes comes back as it was, and what the library holds stays whole. A file it wrote, imported into
//! another library, gives back the same models and motions (by name, duration and joints) and the
//! metadata the library had; exported again, it poses as the first file did. Through the CLI, on
//! real files.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use common::*;

fn json(args: &[&str]) -> serde_json::Value {
    let o = animdb(args);
    assert!(o.status.success(), "animdb {}: {}", args.join(" "), stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("animdb {}: {e}", args.join(" ")))
}

fn db(path: &Path) -> String {
    path.to_str().unwrap().to_string()
}

/// What a stored scene holds: its models by name, and its motions by name with their duration and
/// the joints (or nodes) they drive.
#[derive(Debug, PartialEq)]
struct Held {
    models: BTreeSet<String>,
    motions: BTreeMap<String, (f64, BTreeSet<String>)>,
}

fn held(library: &Path, scene: &str) -> Held {
    let d = db(library);
    let show = json(&["--db", &d, "show", scene, "--kind", "scene", "--json"]);
    let mut h = Held { models: BTreeSet::new(), motions: BTreeMap::new() };
    for c in show["contains"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap().to_string();
        match c["kind"].as_str().unwrap() {
            "model" => {
                h.models.insert(name);
            }
            "motion" => {
                let m = json(&["--db", &d, "show", &name, "--kind", "motion", "--json"]);
                let joints =
                    m["channels"].as_array().unwrap().iter().map(|c| c["target"].as_str().unwrap().to_string());
                let duration = c["metadata"]["duration"].as_f64().unwrap();
                h.motions.insert(name, (duration, joints.collect()));
            }
            _ => {}
        }
    }
    h
}

/// The two hold the same, durations within a frame (1/30 s) and in fact to the microsecond.
fn assert_same(a: &Held, b: &Held, what: &str) {
    assert_eq!(a.models, b.models, "{what}: the models");
    assert_eq!(a.motions.keys().collect::<Vec<_>>(), b.motions.keys().collect::<Vec<_>>(), "{what}: the motions");
    for (name, (d, joints)) in &a.motions {
        let (e, others) = &b.motions[name];
        assert!((d - e).abs() < 1e-6, "{what}: {name} lasts {d} s, then {e} s");
        assert_eq!(joints, others, "{what}: the joints {name} drives");
    }
}

/// The largest distance between where the two files put each joint and node, at many times over two
/// of the first file's periods (off the key grid).
fn pose_gap(a: &Path, b: &Path) -> f64 {
    let read = |p: &Path| animdb::vrml::read_file(p, &Default::default()).unwrap().scene;
    let (sa, sb) = (read(a), read(b));
    let length = animdb::scene::clock::story_length(&sa).max(1.0);
    let mut worst = 0.0f64;
    for k in 0..48 {
        let t = 2.0 * length * (k as f64 + 0.31) / 48.0;
        let (pa, pb) = (animdb::scene::summary::pose(&sa, t, None), animdb::scene::summary::pose(&sb, t, None));
        let place = |p: &animdb::scene::summary::PoseReport| -> BTreeMap<String, [f64; 3]> {
            p.joints
                .iter()
                .chain(&p.nodes)
                .map(|j| (j.def.clone().unwrap_or_else(|| j.name.clone()), j.position))
                .collect()
        };
        let (ma, mb) = (place(&pa), place(&pb));
        assert_eq!(ma.keys().collect::<Vec<_>>(), mb.keys().collect::<Vec<_>>(), "the same nodes are placed");
        for (name, p) in &ma {
            let q = mb[name];
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            worst = worst.max(d);
        }
    }
    worst
}

fn import(library: &Path, file: &Path) -> serde_json::Value {
    let v = json(&["--db", &db(library), "import", file.to_str().unwrap(), "--json"]);
    v.as_array().unwrap()[0].clone()
}

/// [`import`] into a library made empty, without the sample library.
fn import_alone(library: &Path, file: &Path) -> serde_json::Value {
    let v = json(&["--db", &db(library), "--empty", "import", file.to_str().unwrap(), "--json"]);
    v.as_array().unwrap()[0].clone()
}

#[test]
fn table3_written_and_imported_elsewhere_comes_back_as_the_session_saved_it() {
    let Some(text) = shared_script("table3.ops") else { return };
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.db"), dir.path().join("b.db"));
    let script = dir.path().join("t3.ops");
    let scene = "Maggie_kickingDog_rollingBall";
    std::fs::write(&script, format!("{text}\nSAVE {scene} TO DATABASE\n")).unwrap();
    let t3 = dir.path().join("t3.wrl");
    let o = animdb(&["--db", &db(&a), "run", script.to_str().unwrap(), "-o", t3.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The file names each motion's clock for it: a reader sees five motions, not one master.
    let body = std::fs::read_to_string(&t3).unwrap();
    for m in ["sitting", "petting", "falling", "kicking_wagging", "rolling"] {
        assert!(body.contains(&format!("DEF {m}_Time TimeSensor")), "no clock of {m}");
    }
    let got = import(&b, &t3);
    assert_eq!(got["scene"]["name"], scene, "the scene comes back under its name: {got}");
    let (saved, imported) = (held(&a, scene), held(&b, scene));
    assert_eq!(saved.motions.len(), 5, "{saved:?}");
    assert_same(&saved, &imported, "imported from the file");
    // The scene's duration is the one its file plays: 3.2 s (a whole number of the 0.2 s petting loop),
    // in both libraries.
    let duration = |l: &Path| {
        json(&["--db", &db(l), "show", scene, "--kind", "scene", "--json"])["object"]["metadata"]["duration"]
            .as_f64()
            .unwrap()
    };
    assert!(
        (duration(&a) - 3.2).abs() < 1e-6 && (duration(&b) - 3.2).abs() < 1e-6,
        "{} {}",
        duration(&a),
        duration(&b)
    );
    // What the library knew of its models came with them: the newest Maggie is still a human.
    for (model, category) in [("Maggie", "human"), ("bed", "furniture"), ("dog_bed", "furniture")] {
        let m = json(&["--db", &db(&b), "show", model, "--kind", "model", "--json"]);
        assert_eq!(m["object"]["metadata"]["category"], category, "{model}: {}", m["object"]);
    }
    // Every derived object says where it came from, in the library that saved it and in the one the
    // file went to, and takes its sources' category where no statement gave it one.
    for library in [&a, &b] {
        for (kind, name, from, category) in [
            ("motion", "petting", vec!["wiping"], "gesture"),
            ("motion", "kicking_wagging", vec!["kicking", "wagging"], "gesture"),
            ("motion", "rolling", vec!["rolling"], "physics"),
            ("model", "green_ball", vec!["ball1"], "ball"),
        ] {
            let shown = json(&["--db", &db(library), "show", name, "--kind", kind, "--json"]);
            let sources: Vec<&str> = shown["provenance"]["derived_from"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["name"].as_str().unwrap())
                .collect();
            assert_eq!(sources, from, "{name} in {}: {}", library.display(), shown["provenance"]);
            let made = shown["provenance"]["made_by"].as_array().unwrap();
            assert!(!made.is_empty() && made.iter().all(|s| s.as_str().is_some()), "{name}: {made:?}");
            assert_eq!(shown["object"]["metadata"]["category"], category, "{name} in {}", library.display());
        }
        let q = animdb(&["--db", &db(library), "query", "MOTION WHERE derived_from = 'wiping'"]);
        assert!(q.status.success() && stdout(&q).contains("motion petting"), "{}{}", stdout(&q), stderr(&q));
    }
    // The roll the session saved is told from the 3 s original: what each version is and how it was made.
    let o = animdb(&["--db", &db(&a), "show", "rolling", "--kind", "motion"]);
    let text = stdout(&o);
    let v1 = text.lines().find(|l| l.trim_start().starts_with("v1 ")).unwrap_or_else(|| panic!("{text}"));
    let v2 = text.lines().find(|l| l.trim_start().starts_with("v2 ")).unwrap_or_else(|| panic!("{text}"));
    assert!(v1.contains("3 s, from sample_db/Bowling_Alley.wrl"), "{v1}");
    assert!(v2.contains("1 s, from rolling v1 by 5 statements"), "{v2}");
    assert!(text.contains("  CHANGE SPEED Maggie_kickingDog_rollingBall.green_ball.rolling BY 2\n"), "{text}");
    // Exported from there, the scene plays as the first file did, and imported again it is no change.
    let back = dir.path().join("back.wrl");
    let o = animdb(&["--db", &db(&b), "export", scene, "--kind", "scene", "-o", back.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let gap = pose_gap(&t3, &back);
    assert!(gap <= 1e-6, "the exported scene poses {gap} m away from the file it came from");
    let again = import(&b, &back);
    assert_eq!(again["status"], "unchanged", "{again}");
}

#[test]
fn every_scene_of_the_sample_library_comes_back_from_its_file() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.db");
    let scenes = json(&["--db", &db(&a), "ls", "--kind", "scene", "--json"]);
    let names: Vec<String> =
        scenes.as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap().to_string()).collect();
    assert!(names.len() >= 8, "{names:?}");
    for (k, name) in names.iter().enumerate() {
        let first = dir.path().join(format!("{k}.wrl"));
        let o = animdb(&["--db", &db(&a), "export", name, "--kind", "scene", "-o", first.to_str().unwrap()]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let fresh = dir.path().join(format!("{k}.db"));
        import_alone(&fresh, &first);
        assert_same(&held(&a, name), &held(&fresh, name), name);
        // The category the sample library gives the scene came with it.
        let category = |l: &Path| {
            json(&["--db", &db(l), "show", name, "--kind", "scene", "--json"])["object"]["metadata"]["category"].clone()
        };
        assert_eq!(category(&a), category(&fresh), "{name}");
        let second = dir.path().join(format!("{k}b.wrl"));
        let o = animdb(&["--db", &db(&fresh), "export", name, "--kind", "scene", "-o", second.to_str().unwrap()]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let gap = pose_gap(&first, &second);
        assert!(gap <= 1e-6, "{name}: exported again it poses {gap} m away");
    }
}

#[test]
fn every_corpus_file_written_back_comes_back() {
    let files: Vec<PathBuf> = corpus_files("vrml", "wrl").into_iter().chain(corpus_files("bvh", "bvh")).collect();
    if corpus().is_none() {
        return;
    }
    assert!(files.len() >= 6, "{files:?}");
    let dir = tempfile::tempdir().unwrap();
    for (k, file) in files.iter().enumerate() {
        let shown = file.display().to_string();
        let one = dir.path().join(format!("{k}.db"));
        let got = import_alone(&one, file);
        let name = got["scene"]["name"].as_str().unwrap().to_string();
        let first = dir.path().join(format!("{k}.wrl"));
        let o = animdb(&["--db", &db(&one), "export", &name, "--kind", "scene", "-o", first.to_str().unwrap()]);
        assert!(o.status.success(), "{shown}: {}", stderr(&o));
        let two = dir.path().join(format!("{k}b.db"));
        let back = import_alone(&two, &first);
        assert_eq!(back["scene"]["name"], name.as_str(), "{shown}");
        assert_same(&held(&one, &name), &held(&two, &name), &shown);
        let second = dir.path().join(format!("{k}b.wrl"));
        let o = animdb(&["--db", &db(&two), "export", &name, "--kind", "scene", "-o", second.to_str().unwrap()]);
        assert!(o.status.success(), "{shown}: {}", stderr(&o));
        let gap = pose_gap(&first, &second);
        assert!(gap <= 1e-6, "{shown}: exported again it poses {gap} m away");
    }
}

#[test]
fn what_a_stored_scene_contains_is_not_removed_behind_its_back() {
    let dir = tempfile::tempdir().unwrap();
    let a = db(&dir.path().join("a.db"));
    let o = animdb(&["--db", &a, "rm", "ball1", "--kind", "model"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("model ball1 is in scene Croquet v1") && e.contains("--force"), "{e}");
    let still = json(&["--db", &a, "show", "ball1", "--kind", "model", "--json"]);
    assert_eq!(still["object"]["name"], "ball1");
    // Forced, it goes, and Croquet still opens whole (its graph holds the ball) without it among its
    // objects or its carried-up metadata.
    let o = animdb(&["--db", &a, "rm", "ball1", "--kind", "model", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let croquet = json(&["--db", &a, "show", "Croquet", "--kind", "scene", "--json"]);
    let contains = croquet["contains"].as_array().unwrap();
    assert!(contains.iter().all(|c| c["name"] != "ball1"), "{contains:?}");
    assert!(croquet["carried_up"].to_string().find("ball1").is_none(), "{}", croquet["carried_up"]);
    let out = dir.path().join("c.wrl");
    let o = animdb(&["--db", &a, "export", "Croquet", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&out).unwrap().contains("DEF ball1 "));
}

#[test]
fn importing_a_file_again_never_leaves_the_library_knowing_less() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("l.db");
    let file = dir.path().join("crates.wrl");
    let crate_of = |size: f64| {
        format!(
            "#VRML V2.0 utf8\nDEF crate Transform {{ children Shape {{ geometry Box {{ size {size} {size} {size} }} }} }}\n"
        )
    };
    std::fs::write(&file, crate_of(1.0)).unwrap();
    let o = animdb(&[
        "--db",
        &db(&lib),
        "--empty",
        "import",
        file.to_str().unwrap(),
        "--meta",
        "category=furniture",
        "--meta",
        "keywords=wooden crate",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The file changed by someone else's program, which knows nothing of the library's metadata.
    std::fs::write(&file, crate_of(2.0)).unwrap();
    let again = import(&lib, &file);
    assert_eq!(again["status"], "stored", "{again}");
    let shown = json(&["--db", &db(&lib), "show", "crate", "--kind", "model", "--json"]);
    assert_eq!(shown["object"]["version"], 2);
    assert_eq!(shown["object"]["metadata"]["category"], "furniture", "{}", shown["object"]);
    assert_eq!(shown["object"]["metadata"]["keywords"], "wooden crate", "{}", shown["object"]);
    assert_eq!(shown["object"]["metadata"]["size"], 2.0);
    // The same file once more changes nothing, and makes no version.
    let same = import(&lib, &file);
    assert_eq!(same["status"], "unchanged", "{same}");
}

//! Every `--json` output against the shapes of docs/JSON.md: one test a command, the real binary on a
//! real database.

mod common;

use serde_json::Value;

use common::{animdb, stderr, stdout};

struct Lib {
    _dir: tempfile::TempDir,
    db: String,
    path: std::path::PathBuf,
}

fn lib() -> Lib {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lib.db");
    let db = path.to_str().unwrap().to_string();
    assert!(animdb(&["ls", "--db", &db]).status.success());
    Lib { _dir: dir, db, path }
}

fn json(args: &[&str]) -> (Value, std::process::Output) {
    let o = animdb(args);
    let v: Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: not one JSON document ({e}):\n{}\n{}", stdout(&o), stderr(&o)));
    (v, o)
}

fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v.as_object().expect("an object").keys().map(String::as_str).collect();
    k.sort();
    k
}

fn has_exactly(v: &Value, want: &[&str]) {
    let mut want = want.to_vec();
    want.sort();
    assert_eq!(keys(v), want, "{v}");
}

fn is_rfc3339(s: &str) -> bool {
    let b = s.as_bytes();
    s.len() == 20 && b[4] == b'-' && b[7] == b'-' && b[10] == b'T' && b[13] == b':' && b[16] == b':' && b[19] == b'Z'
}

/// No number carries the digits of an f32 widened to f64.
fn no_f32_noise(v: &Value) {
    match v {
        Value::Number(n) => {
            let text = n.to_string();
            let digits = text.trim_start_matches('-').replace('.', "").trim_start_matches('0').len();
            assert!(digits <= 12, "{text} carries single-precision noise");
        }
        Value::Array(a) => a.iter().for_each(no_f32_noise),
        Value::Object(o) => o.values().for_each(no_f32_noise),
        _ => {}
    }
}

/// A Record (docs/JSON.md).
fn record(v: &Value) {
    has_exactly(v, &["id", "kind", "name", "version", "latest", "created", "metadata"]);
    assert!(v["id"].is_i64());
    assert!(matches!(v["kind"].as_str(), Some("scene" | "model" | "motion")), "{v}");
    assert!(v["name"].is_string());
    assert!(v["version"].as_u64().is_some_and(|n| n >= 1));
    assert!(v["latest"].is_boolean());
    assert!(is_rfc3339(v["created"].as_str().unwrap()), "{}", v["created"]);
    for (k, m) in v["metadata"].as_object().unwrap() {
        let scalar = |m: &Value| m.is_number() || m.is_string();
        assert!(scalar(m) || m.as_array().is_some_and(|a| a.iter().all(scalar)), "{k}: {m}");
    }
    no_f32_noise(v);
}

#[test]
fn ls_is_an_array_of_records_with_the_metadata_the_text_shows() {
    let l = lib();
    let (v, _) = json(&["ls", "--json", "--db", &l.db]);
    let all = v.as_array().unwrap();
    assert!(all.len() > 30);
    all.iter().for_each(record);
    let dog = all.iter().find(|r| r["name"] == "dog").unwrap();
    assert_eq!(dog["metadata"]["category"], "animal");
    assert!(dog["metadata"]["size"].is_number());
    let text = stdout(&animdb(&["ls", "--db", &l.db]));
    let line = text.lines().find(|l| l.split_whitespace().nth(1) == Some("dog")).unwrap();
    assert!(line.contains("category=animal"), "{line}");
}

#[test]
fn query_is_ranked_records() {
    let l = lib();
    let (v, o) = json(&["query", "MODEL WHERE category = 'animal'", "--json", "--db", &l.db]);
    assert!(o.status.success());
    assert!(stderr(&o).contains("QUERY MODEL WHERE category = 'animal'"), "{}", stderr(&o));
    let hits = v.as_array().unwrap();
    assert!(!hits.is_empty());
    for (k, h) in hits.iter().enumerate() {
        has_exactly(h, &["rank", "score", "scene", "object"]);
        assert_eq!(h["rank"].as_u64(), Some(k as u64 + 1));
        let score = h["score"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&score));
        // The shortest decimal of the single-precision score, not its f64 noise.
        assert_eq!(score.to_string(), (score as f32).to_string(), "{score}");
        assert!(h["scene"].is_null() || h["scene"].is_string());
        record(&h["object"]);
    }
    // The same object is the same record in ls.
    let (all, _) = json(&["ls", "--json", "--db", &l.db]);
    let first = &hits[0]["object"];
    assert!(all.as_array().unwrap().contains(first), "{first}");
    // No match: an empty array, and exit 1 as grep.
    let (v, o) = json(&["query", "MODEL WHERE category = 'nothing at all'", "--json", "--db", &l.db]);
    assert_eq!(v, Value::Array(vec![]));
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn show_is_a_record_and_what_it_holds() {
    let l = lib();
    let (v, _) = json(&["show", "Croquet", "--json", "--db", &l.db]);
    has_exactly(
        &v,
        &["object", "origin", "carried_up", "contains", "contained_in", "channels", "nodes", "provenance", "history"],
    );
    record(&v["object"]);
    has_exactly(&v["provenance"], &["derived_from", "made_by", "source"]);
    // Counts are integers, not 17.0.
    assert!(v["object"]["metadata"]["models"].is_u64(), "{}", v["object"]["metadata"]);
    for (k, o) in v["origin"].as_object().unwrap() {
        assert!(matches!(o.as_str(), Some("own" | "derived")), "{k}: {o}");
        assert!(v["object"]["metadata"].get(k).is_some());
    }
    v["contains"].as_array().unwrap().iter().for_each(record);
    v["history"].as_array().unwrap().iter().for_each(record);
    assert!(v["nodes"].as_u64().unwrap() > 0);
    let (ls, _) = json(&["ls", "--json", "--db", &l.db]);
    assert!(ls.as_array().unwrap().contains(&v["object"]), "show and ls disagree on Croquet");

    let (v, _) = json(&["show", "walking", "--json", "--db", &l.db]);
    for c in v["channels"].as_array().unwrap() {
        has_exactly(c, &["interpolator", "kind", "target", "field", "keys"]);
    }
}

#[test]
fn import_says_stored_then_unchanged() {
    let Some(nancy) = common::nancy() else { return };
    let l = lib();
    let f = nancy.to_str().unwrap();
    let (v, o) = json(&["import", f, "--json", "--db", &l.db]);
    assert!(o.status.success());
    let one = &v.as_array().unwrap()[0];
    has_exactly(one, &["file", "status", "scene", "models", "motions", "stored", "warnings", "error"]);
    assert_eq!(one["status"], "stored");
    record(&one["scene"]);
    assert!(!one["stored"].as_array().unwrap().is_empty());
    one["stored"].as_array().unwrap().iter().for_each(record);
    let (v, _) = json(&["import", f, "--json", "--db", &l.db]);
    assert_eq!(v[0]["status"], "unchanged");
    assert_eq!(v[0]["stored"], Value::Array(vec![]));
    assert_eq!(v[0]["scene"]["version"], 1);
    // The text says so too.
    let o = animdb(&["import", f, "--db", &l.db]);
    assert!(stderr(&o).contains("unchanged (scene nancy_h-anim v1"), "{}", stderr(&o));
    let (v, o) = json(&["import", "/nonexistent.wrl", "--json", "--db", &l.db]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(v[0]["status"], "failed");
    assert!(v[0]["error"].as_str().unwrap().contains("cannot read"));
}

#[test]
fn export_and_rm_say_what_they_did() {
    let l = lib();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.wrl");
    let (v, _) = json(&["export", "Croquet", "-o", out.to_str().unwrap(), "--json", "--db", &l.db]);
    has_exactly(&v, &["object", "file", "bytes"]);
    record(&v["object"]);
    assert_eq!(v["bytes"].as_u64().unwrap(), std::fs::metadata(&out).unwrap().len());
    let (v, _) = json(&["rm", "Tennis", "--json", "--db", &l.db]);
    has_exactly(&v, &["object", "removed_versions"]);
    record(&v["object"]);
    assert_eq!(v["removed_versions"], 1);
    assert!(!stdout(&animdb(&["ls", "--db", &l.db])).contains(" Tennis "));
    let _ = &l.path;
}

#[test]
fn weights_are_listed() {
    let l = lib();
    let (v, _) = json(&["weights", "category=3", "--json", "--db", &l.db]);
    for w in v.as_array().unwrap() {
        has_exactly(w, &["attribute", "weight", "description"]);
    }
    assert!(v.as_array().unwrap().iter().any(|w| w["attribute"] == "category" && w["weight"] == 3.0));
}

#[test]
fn check_reports_each_file() {
    let Some(nancy) = common::nancy() else { return };
    let (v, o) = json(&["check", nancy.to_str().unwrap(), "/nonexistent.wrl", "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let files = v.as_array().unwrap();
    for f in files {
        has_exactly(f, &["file", "ok", "nodes", "routes", "protos", "joints", "motions", "warnings", "error"]);
    }
    assert_eq!(files[0]["ok"], true);
    assert_eq!(files[0]["joints"], 17);
    assert_eq!(files[1]["ok"], false);
    assert!(files[1]["error"].is_string());
}

#[test]
fn pose_numbers_carry_no_single_precision_noise() {
    let Some(nancy) = common::nancy() else { return };
    let (v, _) = json(&["pose", nancy.to_str().unwrap(), "--time", "0.5", "--json"]);
    has_exactly(&v, &["time", "motion", "joints", "nodes"]);
    for j in v["joints"].as_array().unwrap() {
        has_exactly(j, &["name", "def", "node_type", "position"]);
        assert_eq!(j["position"].as_array().unwrap().len(), 3);
    }
    no_f32_noise(&v);
    assert_eq!(v["joints"][0]["position"][0].to_string(), "-0.00405");
}

#[test]
fn map_uses_lowercase_words() {
    let Some(nancy) = common::nancy() else { return };
    let Some(corpus) = common::corpus() else { return };
    let bvh = std::fs::read_dir(corpus.join("bvh"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.extension().is_some_and(|e| e == "bvh")
                && stdout(&animdb(&["info", p.to_str().unwrap()])).contains("Hips")
        })
        .expect("a BVH file of a person in the corpus");
    let (v, _) = json(&["map", bvh.to_str().unwrap(), nancy.to_str().unwrap(), "--json"]);
    has_exactly(&v, &["source_convention", "target_convention", "pairs", "unmatched_source", "unmatched_target"]);
    for c in ["source_convention", "target_convention"] {
        assert!(matches!(v[c].as_str(), Some("hanim" | "cmu" | "mixamo")), "{}", v[c]);
    }
    let pairs = v["pairs"].as_array().unwrap();
    assert!(!pairs.is_empty());
    for p in pairs {
        assert!(matches!(p["how"].as_str(), Some("explicit" | "name" | "alias")), "{p}");
    }
}

#[test]
fn info_matches_its_shape() {
    let Some(nancy) = common::nancy() else { return };
    let (v, _) = json(&["info", nancy.to_str().unwrap(), "--json"]);
    has_exactly(&v, &["nodes", "routes", "protos", "models", "humanoids", "motions"]);
    for m in v["motions"].as_array().unwrap() {
        has_exactly(m, &["name", "sensor", "duration", "loop", "keys", "interpolators", "targets", "starts", "ends"]);
    }
    no_f32_noise(&v);
}

#[test]
fn retarget_reports_what_the_file_does() {
    let Some(corpus) = common::corpus() else { return };
    let bvh = corpus.join("bvh");
    let Some(file) = std::fs::read_dir(&bvh).unwrap().map(|e| e.unwrap().path()).find(|p| {
        p.extension().is_some_and(|e| e == "bvh") && stdout(&animdb(&["info", p.to_str().unwrap()])).contains("Hips")
    }) else {
        return;
    };
    let info = json(&["info", file.to_str().unwrap(), "--json"]).0;
    let motion = info["motions"][0]["name"].as_str().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.wrl");
    let (v, o) = json(&[
        "retarget",
        file.to_str().unwrap(),
        "--motion",
        &motion,
        "--target",
        "0.2,1.0,0.3",
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    has_exactly(&v, &["motion", "file", "frames", "end_effector", "chain", "contact", "miss_mm", "warnings"]);
    assert!(v["miss_mm"].as_f64().unwrap() >= 0.0);
    assert!(out.exists());
}

#[test]
fn doctor_is_an_object_of_sections() {
    let l = lib();
    let (v, o) = json(&["doctor", "--json", "--db", &l.db]);
    assert!(o.status.success());
    has_exactly(&v, &["terminal", "database", "configuration"]);
    for section in v.as_object().unwrap().values() {
        assert!(section.as_object().unwrap().values().all(|x| x.is_string()), "{section}");
    }
    assert_eq!(v["database"]["path"], l.db.as_str());
    assert_eq!(v["database"]["integrity"], "ok");
}

#[test]
fn run_is_one_record_a_statement() {
    let l = lib();
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("s.ops");
    std::fs::write(&script, "GET walking FROM Nancy SAVE AS w\nCROP w BI 50\n").unwrap();
    let (v, o) = json(&["run", script.to_str().unwrap(), "--json", "--db", &l.db]);
    assert_eq!(o.status.code(), Some(1), "a parse error stops the script before it runs");
    assert_eq!(v.as_array().unwrap().len(), 1, "{v}");
    assert_eq!(v[0]["line"], 2);
    assert!(v[0]["error"].as_str().unwrap().contains(":2:8: error: expected BY"), "{v}");
    std::fs::write(&script, "GET walking FROM Nancy SAVE AS w\nCROP w BY 50\nCROP nosuch BY 50\n").unwrap();
    let (v, o) = json(&["run", script.to_str().unwrap(), "--json", "--db", &l.db]);
    assert_eq!(o.status.code(), Some(1));
    let ran = v.as_array().unwrap();
    assert_eq!(ran.len(), 3);
    for r in ran {
        has_exactly(r, &["file", "line", "col", "statement", "result", "notes", "error"]);
    }
    assert_eq!(ran[0]["result"], "w");
    assert!(ran[0]["error"].is_null() && ran[2]["result"].is_null());
    assert!(ran[2]["error"].as_str().unwrap().contains("nosuch"), "{}", ran[2]);
    assert_eq!(ran[2]["line"], 3);
}

#[test]
fn render_reports_the_png_as_read_back() {
    let l = lib();
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("c.png");
    let (v, o) = json(&[
        "render",
        "Croquet",
        "--frames",
        "3",
        "--size",
        "64x48",
        "-o",
        png.to_str().unwrap(),
        "--json",
        "--db",
        &l.db,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    has_exactly(&v, &["file", "width", "height", "frames", "bytes", "times"]);
    assert_eq!((v["width"].as_u64(), v["height"].as_u64(), v["frames"].as_u64()), (Some(64), Some(48), Some(3)));
    assert_eq!(v["bytes"].as_u64().unwrap(), std::fs::metadata(&png).unwrap().len());
    assert_eq!(v["times"].as_array().unwrap().len(), 3);
    let o = animdb(&["render", "Croquet", "--braille", "--json", "--db", &l.db]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--json reports the PNG written with -o FILE"));
}

#[test]
fn sample_db_says_what_it_wrote_and_stored() {
    let dir = tempfile::tempdir().unwrap();
    let (v, _) = json(&["sample-db", "--write", dir.path().join("lib").to_str().unwrap(), "--json"]);
    has_exactly(&v, &["dir", "files"]);
    assert!(v["files"].as_array().unwrap().iter().any(|f| f == "catalog.toml"));
    let db = dir.path().join("s.db");
    let (v, _) = json(&["sample-db", "--seed", "--json", "--db", db.to_str().unwrap()]);
    has_exactly(&v, &["database", "objects"]);
    let objects = v["objects"].as_array().unwrap();
    assert!(objects.len() > 30);
    objects.iter().for_each(record);
}

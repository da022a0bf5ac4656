//! `animdb run` on the paper's scripts: section 2 runs whole and writes VRML that reads back; `--check`
//! prints canonical text; an error names the file, line and statement and keeps what ran before.

mod common;

use common::*;

fn script(name: &str) -> Option<std::path::PathBuf> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scripts").join(name);
    p.exists().then_some(p)
}

#[test]
fn section2_runs_and_writes_its_scene() {
    let Some(p) = script("section2.ops") else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let out = dir.path().join("andy.wrl");
    let run = animdb(&[
        "--db",
        db.to_str().unwrap(),
        "run",
        p.to_str().unwrap(),
        "--scene",
        "Andy_in_room",
        "--keep-clocks",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    let text = stdout(&run);
    assert!(text.contains("CROP Andy.walking1 BY 50\n  -> Andy_in_room"), "{text}");
    let scene = animdb::vrml::read_file(&out, &Default::default()).unwrap().scene;
    let ms = animdb::scene::motion::motions(&scene);
    let walk = ms.iter().find(|m| m.name == "walking1").unwrap();
    assert!((walk.duration - 0.6).abs() < 1e-9, "CROP BY 50 of Nancy's 1.2 s walk: {}", walk.duration);
}

#[test]
fn check_prints_the_canonical_text() {
    let Some(p) = script("fragments.ops") else { return };
    let run = animdb(&["run", "--check", p.to_str().unwrap()]);
    assert!(run.status.success());
    assert_eq!(stdout(&run).lines().count(), 5);
    assert!(stdout(&run).contains("JOIN kicking WITH dog_wagging.wagging WHEN (50, 60)"));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ops");
    std::fs::write(&bad, "GET walking FROM Nancy\nCROP walking BY\n").unwrap();
    let run = animdb(&["run", "--check", bad.to_str().unwrap()]);
    assert!(!run.status.success());
    assert!(
        stderr(&run).contains(
            "bad.ops:3:1: error: expected the percentage of the duration to keep, found the end of the script"
        ),
        "{}",
        stderr(&run)
    );
}

#[test]
fn a_failing_statement_is_located_and_the_run_writes_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let src = dir.path().join("s.ops");
    std::fs::write(&src, "DELETE sofa FROM Maggie_on_sofa SAVE AS M\nEDIT sofa POSITION (1, 0, 0) OF M\n").unwrap();
    let out = dir.path().join("m.wrl");
    let run = animdb(&["--db", db.to_str().unwrap(), "run", src.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(1));
    assert!(
        stderr(&run).contains(
            "s.ops:2:6: error: no node named sofa in M\n  |\n2 | EDIT sofa POSITION (1, 0, 0) OF M\n  |      ^^^^\n"
        ),
        "{}",
        stderr(&run)
    );
    // A run that failed writes nothing that could pass for its result, and says so (issue 27).
    assert!(!out.exists(), "a failed run wrote {}", out.display());
    assert!(
        stderr(&run).contains(&format!("wrote nothing to {}: the script failed", out.display())),
        "{}",
        stderr(&run)
    );
    // A file already there stays as it was.
    std::fs::write(&out, "#VRML V2.0 utf8\n# yesterday's\n").unwrap();
    let run = animdb(&["--db", db.to_str().unwrap(), "run", src.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "#VRML V2.0 utf8\n# yesterday's\n");
    assert!(stderr(&run).contains("(the file there is as it was)"), "{}", stderr(&run));
}

#[test]
fn table3_runs_unchanged_and_tovrmlx3d_accepts_its_scene() {
    let Some(p) = script("table3.ops") else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("s.db");
    let out = dir.path().join("final.wrl");
    let run = animdb(&["--db", db.to_str().unwrap(), "run", p.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert_eq!(stdout(&run).matches("\n  -> ").count(), 22, "{}", stdout(&run));
    // The file plays each motion on a clock of its own, all of them looping together over the story:
    // the kick, which ends last, comes in at frame 50 (30 fps) and lasts 1.5 s; and on to a whole number
    // of the 0.2 s petting loop's cycles, so that the loop wraps without a seam.
    let scene = animdb::vrml::read_file(&out, &Default::default()).unwrap().scene;
    let ms = animdb::scene::motion::motions(&scene);
    let names: Vec<&str> = ms.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["sitting", "petting", "falling", "kicking_wagging", "rolling"]);
    let (story, cycles) = (50.0 / 30.0 + 1.5, ms[0].duration / 0.2);
    for m in &ms {
        assert!(m.looping && (m.duration - ms[0].duration).abs() < 1e-12, "{}: {}", m.name, m.duration);
    }
    assert!(ms[0].duration >= story && ms[0].duration < story + 0.2, "{}", ms[0].duration);
    assert!((cycles - cycles.round()).abs() < 1e-6, "{}", ms[0].duration);
    let Some(tool) = oracle("tovrmlx3d") else { return };
    let o = std::process::Command::new(tool).arg(&out).args(["--encoding", "classic"]).output().unwrap();
    assert!(o.status.success());
    let warnings: Vec<String> =
        String::from_utf8_lossy(&o.stderr).lines().filter(|l| l.contains("Warning")).map(str::to_string).collect();
    assert!(warnings.is_empty(), "{warnings:#?}");
}

#[test]
fn a_database_without_the_sample_library_says_how_to_get_it() {
    let Some(p) = script("table3.ops") else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("empty.db");
    let db = db.to_str().unwrap();
    let run = animdb(&["--db", db, "--empty", "run", p.to_str().unwrap()]);
    assert!(!run.status.success());
    assert!(
        stderr(&run).contains(
            "table3.ops:3:18: error: no scene or model named Maggie_on_sofa in this database; the sample library has one: `animdb sample-db --seed`"
        ),
        "{}",
        stderr(&run)
    );
    let seed = animdb(&["--db", db, "sample-db", "--seed"]);
    assert!(seed.status.success(), "{}", stderr(&seed));
    let run = animdb(&["--db", db, "run", p.to_str().unwrap()]);
    assert!(run.status.success(), "{}", stderr(&run));
    // Seeding a database that has the library already stores it as new versions, once.
    let fresh = dir.path().join("fresh.db");
    assert!(animdb(&["--db", fresh.to_str().unwrap(), "sample-db", "--seed"]).status.success());
    let ls = animdb(&["--db", fresh.to_str().unwrap(), "show", "Maggie_on_sofa", "--json"]);
    let shown: serde_json::Value = serde_json::from_slice(&ls.stdout).unwrap();
    assert_eq!(shown["history"].as_array().map(|h| h.len()), Some(1), "{shown}");
}

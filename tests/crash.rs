//! A process killed (SIGKILL) in the middle of a long import leaves a sound database holding exactly the
//! transactions that committed: every file's scene, model and motion, or none of them.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

#[test]
fn sigkill_mid_import_keeps_exactly_the_committed_transactions() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    std::fs::create_dir(&src).unwrap();
    // 3,400 files of a scene, a model and a motion each: 10,200 objects.
    let files = 3400;
    let mut paths = Vec::with_capacity(files);
    for k in 0..files {
        let p = src.join(format!("f{k:04}.wrl"));
        std::fs::write(
            &p,
            format!(
                "#VRML V2.0 utf8\nDEF Box{k} Transform {{ children Shape {{ geometry Box {{ size {} 1 1 }} }} }}\n\
                 DEF Clock{k} TimeSensor {{ loop TRUE cycleInterval 2 }}\n\
                 DEF Move{k} PositionInterpolator {{ key [ 0 1 ] keyValue [ 0 0 0, {k} 0 0 ] }}\n\
                 ROUTE Clock{k}.fraction_changed TO Move{k}.set_fraction\nROUTE Move{k}.value_changed TO Box{k}.set_translation\n",
                1 + k % 5
            ),
        )
        .unwrap();
        paths.push(p);
    }
    let db = dir.path().join("crash.db");
    let mut child = Command::new(env!("CARGO_BIN_EXE_animdb"))
        .arg("--db")
        .arg(&db)
        .arg("--empty")
        .arg("import")
        .args(&paths)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Each progress line is printed after its file's transaction committed.
    let mut reported = 0;
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    while reported < 1000 {
        match lines.next() {
            Some(Ok(l)) if l.starts_with('[') => reported += 1,
            Some(Ok(_)) => {}
            _ => break,
        }
    }
    child.kill().unwrap(); // SIGKILL on Unix
    let status = child.wait().unwrap();
    assert!(!status.success(), "the import finished before it could be killed");
    assert!(reported >= 1000, "only {reported} files were reported");

    let conn = rusqlite::Connection::open(&db).unwrap();
    let check: String = conn.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
    assert_eq!(check, "ok");
    let count = |kind: &str| -> i64 {
        conn.query_row("SELECT count(*) FROM object WHERE kind = ?1", [kind], |r| r.get(0)).unwrap()
    };
    let (scenes, models, motions) = (count("scene"), count("model"), count("motion"));
    // Whole transactions only: as many models and motions as scenes, each scene holding its two.
    assert_eq!((models, motions), (scenes, scenes));
    let linked: i64 = conn
        .query_row("SELECT count(*) FROM contains c JOIN object o ON o.id = c.parent WHERE o.kind = 'scene'", [], |r| {
            r.get(0)
        })
        .unwrap();
    assert_eq!(linked, 2 * scenes);
    let fk: i64 = conn.query_row("SELECT count(*) FROM pragma_foreign_key_check", [], |r| r.get(0)).unwrap();
    assert_eq!(fk, 0);
    // Everything reported committed is there; at most the one in flight when the signal came is more.
    assert!(scenes >= reported as i64, "{scenes} scenes stored, {reported} reported");
    assert!(scenes < files as i64, "the kill came after the import ended");
    // Every stored scene is complete: its metadata and its VRML.
    let bad: i64 = conn
        .query_row("SELECT count(*) FROM object o WHERE NOT EXISTS (SELECT 1 FROM meta m WHERE m.object = o.id AND m.key = 'name')", [], |r| r.get(0))
        .unwrap();
    assert_eq!(bad, 0);
    // And the database still opens for animdb and answers.
    let out = common::animdb(&["--db", db.to_str().unwrap(), "query", "QUERY SCENE WHERE name = 'f0001'"]);
    assert!(common::stdout(&out).contains("f0001"), "{}", common::stderr(&out));
}

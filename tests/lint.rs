//! `animdb lint` through the binary (issue 26): every motion of the library plays clean between its
//! keys, and a motion that thrashes between two keys — as the paper's KEEP example did before the IK
//! kept to its branch — is named where it does.

mod common;

use common::*;

#[test]
fn every_motion_of_the_library_plays_clean_and_a_thrashing_shoulder_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lib.db");
    let db = db.to_str().unwrap();
    let o = animdb(&["--db", db, "ls", "--kind", "motion", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let listed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = listed.as_array().unwrap().iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert!(names.len() >= 8, "the library's motions: {names:?}");
    for name in &names {
        let o = animdb(&["--db", db, "lint", name]);
        assert!(o.status.success(), "{name} does not play clean:\n{}{}", stdout(&o), stderr(&o));
    }
    // The wiping with its shoulder keys 178° apart at 1.533 and 1.567 s, as the KEEP retarget once
    // wrote it: exact at every key, thrashing between them.
    let wiping = dir.path().join("wiping.wrl");
    let o = animdb(&["--db", db, "export", "Barmaid_wiping_table", "-o", wiping.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&wiping).unwrap();
    let a = text.find("DEF r_shoulderXOI OrientationInterpolator {").expect("the shoulder's keys");
    // To the brace that closes the node.
    let mut depth = 0;
    let b = a
        + text[a..]
            .char_indices()
            .find(|&(_, c)| {
                depth += match c {
                    '{' => 1,
                    '}' => -1,
                    _ => 0,
                };
                c == '}' && depth == 0
            })
            .unwrap()
            .0
        + 1;
    let flipped = format!(
        "{}DEF r_shoulderXOI OrientationInterpolator {{\n      key [0, 0.7666667, 0.7833333, 1]\n      \
         keyValue [-1 0 0 0.2, -1 0 0 0.3, -1 0 0 3.4, -1 0 0 0.2]\n    }}{}",
        &text[..a],
        &text[b..]
    );
    let bad = dir.path().join("thrash.wrl");
    std::fs::write(&bad, flipped).unwrap();
    let o = animdb(&["lint", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let out = stdout(&o);
    let line = out.lines().find(|l| l.contains("r_shoulder turns")).unwrap_or_else(|| panic!("{out}"));
    let at: f64 = line.split(" at ").nth(1).and_then(|s| s.split(' ').next()).and_then(|s| s.parse().ok()).unwrap();
    assert!((1.533..=1.567).contains(&at), "named at {at} s: {line}");
    // And as JSON, the same finding.
    let o = animdb(&["lint", bad.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["ok"], false);
    let found = v["plays"][0]["findings"].as_array().unwrap();
    assert!(found.iter().any(|f| f["kind"] == "turn" && f["what"] == "r_shoulder"), "{found:?}");
}

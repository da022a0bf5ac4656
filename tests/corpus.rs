//! The compliance corpus: every real VRML97 file of `../shared/corpus` reads, checks, and round-trips.

mod common;

use animdb::scene::summary;
use animdb::vrml::{self, ReadOptions};
use common::*;

#[test]
fn every_corpus_file_passes_check() {
    let files = corpus_files("vrml", "wrl");
    if files.is_empty() {
        return;
    }
    let args: Vec<&str> = std::iter::once("check").chain(files.iter().map(|p| p.to_str().unwrap())).collect();
    let out = animdb(&args);
    assert!(out.status.success(), "check failed:\n{}", stderr(&out));
    let lines: Vec<String> = stdout(&out).lines().map(str::to_string).collect();
    assert_eq!(lines.len(), files.len(), "one summary line per file:\n{}", stdout(&out));
    for (line, f) in lines.iter().zip(&files) {
        assert!(line.starts_with(&format!("{}: ok:", f.display())), "{line}");
    }
}

#[test]
fn write_then_read_gives_the_same_scene() {
    for f in corpus_files("vrml", "wrl") {
        let a = vrml::read_file(&f, &ReadOptions::default()).unwrap();
        let text = vrml::write(&a.scene);
        let b = vrml::read_str(&text).unwrap_or_else(|e| panic!("{}: output does not read back: {e}", f.display()));
        assert!(a.scene == b.scene, "{}: scene changed in a round trip", f.display());
        // Canonical means a fixed point: writing again changes nothing.
        assert_eq!(text, vrml::write(&b.scene), "{}", f.display());
    }
}

#[test]
fn nancy_has_one_humanoid_with_17_joints_and_four_motions() {
    let Some(nancy) = nancy() else { return };
    let out = animdb(&["info", nancy.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let info: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let humanoids = info["humanoids"].as_array().unwrap();
    assert_eq!(humanoids.len(), 1);
    let joints = humanoids[0]["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 17);
    assert_eq!(joints[0]["name"], "HumanoidRoot");
    assert_eq!(joints[0]["parent"], serde_json::Value::Null);
    let knee = joints.iter().find(|j| j["name"] == "l_knee").unwrap();
    assert_eq!(knee["parent"], "l_hip");
    // The cycleIntervals written in the file.
    let motions: Vec<(String, f64)> = info["motions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| (m["name"].as_str().unwrap().to_string(), m["duration"].as_f64().unwrap()))
        .collect();
    assert_eq!(motions, vec![("Stand".into(), 0.01), ("Walk".into(), 2.0), ("Run".into(), 1.0), ("Jump".into(), 2.0)]);
    let walk = &info["motions"][1];
    assert_eq!(walk["interpolators"], 18);
    assert!(walk["targets"].as_array().unwrap().iter().any(|t| t == "hanim_l_knee.rotation"));
    // On the scene clock: the stance plays at once, the walk waits for its TouchSensor.
    let stand = &info["motions"][0];
    assert_eq!((stand["starts"].as_f64(), stand["ends"].as_f64()), (Some(0.0), Some(0.01)));
    assert_eq!((walk["starts"].as_f64(), walk["ends"].as_f64()), (None, None));
}

#[test]
fn nancy_summary_text_lists_the_hierarchy() {
    let Some(nancy) = nancy() else { return };
    let out = animdb(&["info", nancy.to_str().unwrap()]);
    let text = stdout(&out);
    assert!(text.contains("humanoids (1):"), "{text}");
    assert!(text.contains("        l_knee [hanim_l_knee]"), "{text}");
    assert!(text.contains("Walk: 2 s looping"), "{text}");
}

#[test]
fn finger_file_is_read_as_a_browser_reads_it() {
    let Some(c) = corpus() else { return };
    let p = vrml::read_file(&c.join("vrml/freewrl_22_finger.wrl"), &ReadOptions::default()).unwrap();
    let msgs: Vec<String> = p.warnings.iter().map(|w| w.diagnostic().render(animdb::diagnostic::Form::Line)).collect();
    assert!(msgs.iter().any(|m| m.contains(":12:29: warning: index1Animation has 5 keys but 3 keyValues")), "{msgs:?}");
    assert!(msgs.iter().any(|m| m.contains("zero length")), "{msgs:?}");
    let info = summary::info(&p.scene);
    assert_eq!(info.motions.len(), 3);
    assert_eq!(info.motions[0].name, "index1");
}

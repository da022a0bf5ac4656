//! Results a user can trust (issue 11): every figure a command reports about its result is measured on
//! the result as written and read back, and each finding of the issue stays fixed. Through the CLI
//! where the finding was a CLI one.

mod common;

use std::path::{Path, PathBuf};

use animdb::ops::session::{Session, Value};
use animdb::ops::{generate, parse_script};
use animdb::scene::Scene;
use animdb::scene::eval::{EvalOptions, evaluate};
use animdb::scene::motion::motions;
use common::*;
use nalgebra::Vector3;

fn db(dir: &tempfile::TempDir) -> PathBuf {
    dir.path().join("lib.db")
}

/// A joint's world position (`pose`'s own figure) in a file, with one motion playing from 0.
fn pose_of(file: &Path, motion: &str, t: f64, joint: &str) -> Vector3<f64> {
    let o = animdb(&["pose", file.to_str().unwrap(), "--motion", motion, "--time", &t.to_string(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let j = v["joints"].as_array().unwrap().iter().find(|j| j["name"] == joint).unwrap();
    let p: Vec<f64> = j["position"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    Vector3::new(p[0], p[1], p[2])
}

fn csv(v: Vector3<f64>) -> String {
    format!("{},{},{}", v.x, v.y, v.z)
}

/// The figure `retarget` reports: "… (T s) D mm from the target".
fn reported(err: &str) -> (f64, f64) {
    let line = err.lines().find(|l| l.starts_with("retargeted")).unwrap_or_else(|| panic!("{err}"));
    let open = line.rfind('(').unwrap();
    let t: f64 = line[open + 1..].split(' ').next().unwrap().parse().unwrap();
    let mm: f64 = line[line.find(") ").unwrap() + 2..].split(' ').next().unwrap().parse().unwrap();
    (t, mm)
}

fn barmaid(dir: &tempfile::TempDir) -> PathBuf {
    let bw = dir.path().join("bw.wrl");
    let o = animdb(&["--db", db(dir).to_str().unwrap(), "export", "Barmaid_wiping_table", "-o", bw.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    bw
}

#[test]
fn retarget_reports_what_the_written_loop_does() {
    let dir = tempfile::tempdir().unwrap();
    let bw = barmaid(&dir);
    let out = dir.path().join("r.wrl");
    let run = |target: Vector3<f64>, extra: &[&str]| {
        let t = format!("--target={}", csv(target));
        let mut args = vec!["retarget", bw.to_str().unwrap(), "--motion", "wiping", &t, "--end-effector", "r_wrist"];
        args.extend_from_slice(extra);
        args.extend(["-o", out.to_str().unwrap()]);
        let o = animdb(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    // The wrist's own end position: the end of a loop is its start, so the motion needs no change.
    let end = pose_of(&bw, "wiping", 1.9995, "r_wrist");
    let err = run(end, &[]);
    assert!(!err.contains("out of reach"), "{err}");
    assert!(err.contains("at the contact"), "{err}");
    assert!(reported(&err).1 < 0.05, "{err}");
    // 10 cm up and 15 cm forward, with the spine in the chain: the figure is what `pose` measures on the
    // file at the contact, and the file's loop has no seam.
    let target = end + Vector3::new(0.0, 0.1, 0.15);
    let err = run(target, &["--chain", "3"]);
    let (t, mm) = reported(&err);
    let measured = (pose_of(&out, "wiping", t, "r_wrist") - target).norm() * 1000.0;
    assert!((measured - mm).abs() < 0.05, "reported {mm} mm, the file puts the wrist {measured:.2} mm away: {err}");
    assert!(mm < 1.0, "{err}");
    let seam = (pose_of(&out, "wiping", 0.0, "r_wrist") - pose_of(&out, "wiping", 1.9999, "r_wrist")).norm();
    assert!(seam < 1e-3, "the loop jumps {seam} m at its end");
    // With the arm alone it is out of reach: the message says what would reach.
    let err = run(target, &[]);
    assert!(err.contains("out of reach") && err.contains("with --chain 3 (adding vl1) it reaches"), "{err}");
    let (t, mm) = reported(&err);
    let measured = (pose_of(&out, "wiping", t, "r_wrist") - target).norm() * 1000.0;
    assert!(mm > 1.0 && (measured - mm).abs() < 0.05, "reported {mm} mm, measured {measured:.2}");
}

fn run_script<'s>(store: &'s std::cell::RefCell<animdb::db::SqliteStore>, text: &str) -> Session<'s> {
    run_on_sample(store, text)
}

fn scene<'a>(s: &'a Session, name: &str) -> &'a Scene {
    match s.get(name) {
        Some(Value::Graph(g)) => g,
        _ => panic!("no scene {name}"),
    }
}

fn joint_world(s: &Scene, t: f64, name: &str, solo: Option<&str>) -> Vector3<f64> {
    let ms = motions(s);
    let m = solo.and_then(|n| ms.iter().find(|m| m.name == n));
    let p = animdb::scene::summary::pose(s, t, m);
    let j = p.joints.iter().chain(&p.nodes).find(|j| j.name == name).unwrap_or_else(|| panic!("no {name}"));
    Vector3::from(j.position)
}

/// Scene `scene_name` of `after`, written and read back, played as a browser plays it and judged
/// against the same scene of `before` (issue 26's bounds).
fn played(before: &Session, after: &Session, scene_name: &str, moved: &[&str]) -> animdb::lint::Report {
    let back = |s: &Session| animdb::vrml::read_str(&generate::vrml(scene(s, scene_name))).unwrap().scene;
    let moved: Vec<String> = moved.iter().map(|s| s.to_string()).collect();
    animdb::lint::scene_against_source(&back(before), &back(after), &moved)
}

#[test]
fn keep_holds_where_it_can_without_a_jump_and_every_shortfall_is_listed() {
    let dir = tempfile::tempdir().unwrap();
    let store = std::cell::RefCell::new(sample_store(&dir));
    let text = "RETARGET Barmaid_wiping_table.wiping TO nothing (-0.15, 1.05, 0.38) EFFECTOR r_wrist";
    let orig = run_script(&store, "OPEN Barmaid_wiping_table");
    let free = run_script(&store, text);
    let kept = run_script(&store, &format!("{text} KEEP r_elbow BELOW 1.10"));
    // Measured on the VRML as written, read back.
    let back = |s: &Session| animdb::vrml::read_str(&generate::vrml(scene(s, "Barmaid_wiping_table"))).unwrap().scene;
    let (free_s, kept_s) = (back(&free), back(&kept));
    let (mut over, mut held, mut could) = (Vec::new(), 0, 0);
    for k in 0..=60 {
        let t = k as f64 / 30.0 * 0.9999;
        let (s, e, w) = (
            joint_world(&kept_s, t, "r_shoulder", None),
            joint_world(&kept_s, t, "r_elbow", None),
            joint_world(&kept_s, t, "r_wrist", None),
        );
        let y_free = joint_world(&free_s, t, "r_elbow", None).y;
        // The lowest the elbow can be with the wrist where it is: the bottom of the circle it swings on.
        let (a, b, d) = ((e - s).norm(), (w - e).norm(), (w - s).norm());
        let n = (w - s) / d;
        let along = (a * a - b * b + d * d) / (2.0 * d);
        let lowest = (s + n * along).y - (a * a - along * along).max(0.0).sqrt() * (1.0 - n.y * n.y).sqrt();
        assert!(e.y <= y_free.max(1.10) + 1e-3, "at {t:.3} s KEEP raises the elbow: {:.4} vs {y_free:.4}", e.y);
        if lowest + 0.002 <= 1.10 {
            could += 1;
            if e.y <= 1.10 + 1e-3 {
                held += 1;
            }
        }
        if e.y > 1.101 {
            over.push(t);
        }
    }
    // Where the reach allows it, the elbow is held below in most frames: it gives way only where
    // holding it would fold the arm across the body in one step (as the solution of each frame alone
    // does, issue 26).
    assert!(held * 10 >= could * 6, "held in {held} of {could} frames where the reach allows it");
    // Played at 120 Hz, the arm moves as the wiping does: no thrash.
    let report = played(&orig, &kept, "Barmaid_wiping_table", &[]);
    assert!(report.passes(), "{}: {:?}", report.summary(), report.findings);
    // Every frame past the limit lies in a stretch the notes give, none left out.
    let stretches: Vec<(f64, f64)> = kept
        .notes
        .iter()
        .filter(|n| n.contains("past its limit"))
        .map(|n| {
            let secs: Vec<f64> = n.split(' ').filter_map(|w| w.parse().ok()).collect();
            if n.starts_with("from") { (secs[0], secs[1]) } else { (secs[0], secs[0]) }
        })
        .collect();
    for t in over {
        assert!(
            stretches.iter().any(|(a, b)| t >= a - 0.02 && t <= b + 0.02),
            "{t:.3} s is past the limit but in no stretch the notes give: {:?}",
            kept.notes
        );
    }
}

#[test]
fn the_correction_eases_out_after_the_contact_and_hold_keeps_it_until_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let store = std::cell::RefCell::new(sample_store(&dir));
    let text = "RETARGET Dog_kicking.kicking TO nothing (0.05, 0.35, 0.45) CONTACT 0.6s";
    let eased = run_script(&store, text);
    let held = run_script(&store, &format!("{text} HOLD"));
    let orig = run_script(&store, "OPEN Dog_kicking");
    let paw = |s: &Session, t: f64| joint_world(scene(s, "Dog_kicking"), t, "fl_wrist", Some("kicking"));
    // Both reach, as measured on the result played (the paw's own centre may be elsewhere: one turns
    // the paw, one carries it).
    for s in [&eased, &held] {
        assert!(s.notes[0].contains("reaches (0.050, 0.350, 0.450) at the contact (0.600 s)"), "{:?}", s.notes);
    }
    assert!((paw(&eased, 1.2) - paw(&orig, 1.2)).norm() < 1e-3, "the paw goes back to its own path");
    // Held, the paw stays at the target while the eased one has gone back down.
    let target = Vector3::new(0.05, 0.35, 0.45);
    let (h, e) = ((paw(&held, 0.85) - target).norm(), (paw(&eased, 0.85) - target).norm());
    assert!(h < (paw(&held, 0.6) - target).norm() + 0.02 && h + 0.05 < e, "HOLD keeps the paw there: {h} vs {e}");
    // Both end as the kick ends, so that played again (the file's clock loops) nothing jumps.
    let end = 1.4999;
    for s in [&eased, &held] {
        let off = (paw(s, end) - paw(&orig, end)).norm();
        assert!(off < 0.01, "the kick ends as it did, not {off} m from it");
        let report = played(&orig, s, "Dog_kicking", &["fl_shoulder", "fl_elbow", "fl_wrist"]);
        assert!(report.passes(), "{}: {:?}", report.summary(), report.findings);
    }
}

#[test]
fn a_short_loop_loops_seamlessly_on_the_master_clock() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("fast.ops");
    std::fs::write(&p, "CHANGE SPEED Nancy.walking BY 3\n").unwrap();
    let out = dir.path().join("fast.wrl");
    let o = animdb(&["--db", db(&dir).to_str().unwrap(), "run", p.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = animdb::vrml::read_file(&out, &Default::default()).unwrap().scene;
    let ms = motions(&s);
    let length = ms[0].duration;
    let ankle = |t: f64| joint_world(&s, t, "l_ankle", None);
    let dt = 1.0 / 240.0;
    let own = (0..(length / dt) as usize - 1).map(|k| (ankle((k + 1) as f64 * dt) - ankle(k as f64 * dt)).norm());
    let own = own.fold(0.0, f64::max);
    // At every wrap of the master (and of the walk inside it) the step is no larger than the walk's own.
    for wrap in [length, 2.0 * length] {
        let jump = (ankle(wrap + dt / 2.0) - ankle(wrap - dt / 2.0)).norm();
        assert!(jump <= own + 1e-6, "at {wrap} s the ankle jumps {jump:.4} m; its largest step is {own:.4} m");
    }
}

#[test]
fn the_paper_s_own_edit_is_no_change() {
    let dir = tempfile::tempdir().unwrap();
    let store = std::cell::RefCell::new(sample_store(&dir));
    let s = run_script(
        &store,
        "INSERT Dog_Wagging TO Scene PARENT ROOT SAVE AS S\n\
         EDIT Dog_Wagging POSITION (0, 0, 0) SIZE (1, 1, 1) ORIENTATION (0, 0, 0, 0) OF S SAVE AS T",
    );
    for t in [0.0, 0.4] {
        assert!(
            (joint_world(scene(&s, "S"), t, "tail_tip", None) - joint_world(scene(&s, "T"), t, "tail_tip", None))
                .norm()
                < 1e-6
        );
    }
}

#[test]
fn every_statement_of_table3_that_acts_on_the_scene_changes_the_written_vrml() {
    let Some(text) = shared_script("table3.ops") else { return };
    let dir = tempfile::tempdir().unwrap();
    let store = std::cell::RefCell::new(sample_store(&dir));
    let mut s = Session::new(&store);
    let mut last: Option<String> = None;
    for st in parse_script(&text).unwrap() {
        let made = s.execute(&st.statement).unwrap();
        let Some(Value::Graph(g)) = s.get(&made) else {
            // GET, and CROP of a motion outside any scene, make a motion value.
            continue;
        };
        let written = generate::vrml(g);
        assert_ne!(last.as_deref(), Some(written.as_str()), "line {}: {} changes nothing", st.line, st.text);
        last = Some(written);
    }
}

#[test]
fn extract_keeps_the_place_and_the_motions_and_delete_leaves_no_idle_clock() {
    let dir = tempfile::tempdir().unwrap();
    let store = std::cell::RefCell::new(sample_store(&dir));
    let s = run_script(
        &store,
        "OPEN Dog_Wagging\nEXTRACT dog FROM Dog_Wagging SAVE AS pup\nDELETE dog FROM Dog_Wagging SAVE AS empty",
    );
    let (whole, pup) = (scene(&s, "Dog_Wagging"), scene(&s, "pup"));
    for t in [0.0, 0.3, 0.7] {
        for j in ["root", "head", "tail_tip"] {
            let (a, b) = (joint_world(whole, t, j, None), joint_world(pup, t, j, None));
            assert!((a - b).norm() < 1e-5, "{j} at {t}: {a:?} in the scene, {b:?} extracted");
        }
    }
    assert_eq!(motions(pup).len(), 1, "the wagging comes along");
    let empty = scene(&s, "empty");
    let idle = empty
        .reachable()
        .into_iter()
        .filter(|id| {
            empty.node(*id).builtin().is_some_and(|b| b == animdb::scene::Builtin::TimeSensor || b.is_interpolator())
        })
        .count();
    assert_eq!(idle, 0, "DELETE leaves clocks or interpolators driving nothing");
}

#[test]
fn a_motion_of_the_database_is_named_by_one_rule() {
    let dir = tempfile::tempdir().unwrap();
    let store = std::cell::RefCell::new(sample_store(&dir));
    let mut s = Session::new(&store);
    let e = s.execute(&parse_script("CROP walking BY 50").unwrap()[0].statement).unwrap_err();
    assert!(e.to_string().contains("GET walking FROM Nancy_walking.Nancy first"), "{e}");
    assert!(!e.to_string().contains("sample-db"), "{e}");
    let made = s.execute(&parse_script("CROP Nancy.walking BY 50").unwrap()[0].statement).unwrap();
    let ms = motions(scene(&s, &made));
    assert!((ms.iter().find(|m| m.name == "walking").unwrap().duration - 0.6).abs() < 1e-9);
}

#[test]
fn a_one_letter_typo_finds_what_it_means() {
    let dir = tempfile::tempdir().unwrap();
    for term in ["anmal", "animl", "naimal"] {
        let q = format!("QUERY MODEL WHERE category ~ '{term}'");
        let o = animdb(&["--db", db(&dir).to_str().unwrap(), "query", &q]);
        assert!(o.status.success() && stdout(&o).contains("dog"), "{term}: {}{}", stdout(&o), stderr(&o));
    }
}

#[test]
fn map_refuses_unknown_pairs_and_files_without_a_skeleton() {
    let Some(nancy) = nancy() else { return };
    let n = nancy.to_str().unwrap();
    let o = animdb(&["map", n, n, "--pair", "l_hip=Foo"]);
    assert!(!o.status.success(), "{}", stdout(&o));
    assert!(stderr(&o).contains("no joint named Foo; the closest:"), "{}", stderr(&o));
    let dir = tempfile::tempdir().unwrap();
    let cube = dir.path().join("cube.wrl");
    std::fs::write(&cube, "#VRML V2.0 utf8\nShape { geometry Box {} }\n").unwrap();
    let o = animdb(&["map", cube.to_str().unwrap(), n]);
    assert!(!o.status.success() && stderr(&o).contains("has no skeleton"), "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn save_to_database_keeps_the_metadata_of_what_it_holds() {
    let dir = tempfile::tempdir().unwrap();
    let d = db(&dir);
    let p = dir.path().join("s.ops");
    std::fs::write(&p, "INSERT Andy TO Croquet\nSAVE Croquet TO DATABASE\n").unwrap();
    let o = animdb(&["--db", d.to_str().unwrap(), "run", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let q = animdb(&["--db", d.to_str().unwrap(), "query", "QUERY MODEL WHERE category = 'human'", "--json"]);
    let hits: serde_json::Value = serde_json::from_slice(&q.stdout).unwrap();
    assert!(hits.as_array().unwrap().iter().any(|h| h["object"]["name"] == "Andy"), "Andy is no longer human: {hits}");
    let ls = stdout(&animdb(&["--db", d.to_str().unwrap(), "ls", "--kind", "model"]));
    for (name, cat) in [("Andy", "human"), ("ball1", "ball"), ("ball2", "ball"), ("lawn", "environment")] {
        let line = ls.lines().find(|l| l.split_whitespace().nth(1) == Some(name)).unwrap_or_else(|| panic!("{ls}"));
        assert!(line.contains(&format!("category={cat}")), "{line}");
    }
    let show = animdb(&["--db", d.to_str().unwrap(), "show", "Croquet", "--kind", "scene"]);
    let text = stdout(&show);
    assert!(text.contains("version 2") && text.contains("category") && text.contains("sport"), "{text}");
}

#[test]
fn an_exported_motion_plays_when_the_file_opens() {
    let dir = tempfile::tempdir().unwrap();
    let d = db(&dir);
    let gun = dir.path().join("gun.wrl");
    std::fs::write(
        &gun,
        "#VRML V2.0 utf8\nDEF Gun Transform { children [\n DEF Barrel Transform { children Shape { geometry Box { size 0.1 0.1 0.5 } } }\n \
         DEF recoil_time TimeSensor { cycleInterval 0.5 }\n DEF recoilPI PositionInterpolator { key [0 0.5 1] keyValue [0 0 0, 0 0 0.2, 0 0 0] }\n \
         DEF touch TouchSensor {} ] }\nROUTE touch.touchTime TO recoil_time.set_startTime\n\
         ROUTE recoil_time.fraction_changed TO recoilPI.set_fraction\nROUTE recoilPI.value_changed TO Barrel.set_translation\n",
    )
    .unwrap();
    let o = animdb(&["--db", d.to_str().unwrap(), "--empty", "import", gun.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("recoil.wrl");
    let o = animdb(&[
        "--db",
        d.to_str().unwrap(),
        "export",
        "recoil_time",
        "--kind",
        "motion",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.matches("TimeSensor").count(), 1, "{text}");
    let s = animdb::vrml::read_str(&text).unwrap().scene;
    let barrel = s.find_def("Barrel").unwrap();
    let z =
        |t: f64| evaluate(&s, t, &EvalOptions::default()).value(barrel, "translation").unwrap().as_vec3().unwrap()[2];
    assert!((z(0.25) - 0.2).abs() < 1e-6, "the recoil plays from the start: {}", z(0.25));
}

#[test]
fn rm_of_a_name_two_kinds_share_asks_which() {
    let Some(corpus) = corpus() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = db(&dir);
    let bvh = corpus.join("bvh/cmu_131_01.bvh");
    let o = animdb(&["--db", d.to_str().unwrap(), "--empty", "import", bvh.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = animdb(&["--db", d.to_str().unwrap(), "rm", "cmu_131_01"]);
    assert!(!o.status.success() && stderr(&o).contains("--kind"), "{}", stderr(&o));
    let ls = stdout(&animdb(&["--db", d.to_str().unwrap(), "ls"]));
    assert_eq!(ls.matches("cmu_131_01").count(), 3, "nothing removed: {ls}");
    // The motion is held by its model and its scene: it goes only when forced (issue 27).
    let o = animdb(&["--db", d.to_str().unwrap(), "rm", "cmu_131_01", "--kind", "motion"]);
    assert!(
        !o.status.success() && stderr(&o).contains("is in model cmu_131_01 v1, scene cmu_131_01 v1"),
        "{}",
        stderr(&o)
    );
    let o = animdb(&["--db", d.to_str().unwrap(), "rm", "cmu_131_01", "--kind", "motion", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn nancy_s_walk_exported_walks_without_a_touch() {
    let Some(nancy) = nancy() else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = db(&dir);
    let o = animdb(&["--db", d.to_str().unwrap(), "--empty", "import", nancy.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for m in ["Walk", "Run", "Jump"] {
        let out = dir.path().join(format!("{m}.wrl"));
        let o = animdb(&["--db", d.to_str().unwrap(), "export", m, "--kind", "motion", "-o", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        let s = animdb::vrml::read_file(&out, &Default::default()).unwrap().scene;
        // Played as the file opens, with no motion chosen: the scene's own clock.
        let (a, b) = (joint_world(&s, 0.3, "l_ankle", None), joint_world(&s, 0.6, "l_ankle", None));
        assert!((a - b).norm() > 0.01, "{m} stands still: {a:?} {b:?}");
        let text = std::fs::read_to_string(&out).unwrap();
        assert_eq!(text.matches(&format!("DEF {m}_Time ")).count(), 1, "{m}'s clock is written once");
    }
}

#[test]
fn a_contact_at_the_end_and_a_chain_into_the_root_play_as_the_source_does() {
    let dir = tempfile::tempdir().unwrap();
    let store = std::cell::RefCell::new(sample_store(&dir));
    // The contact at the end of a kick that plays once: nothing jumps where the file's clock starts it
    // again (issue 26 measured 127° there).
    let orig = run_script(&store, "OPEN Dog_kicking");
    let end = run_script(&store, "RETARGET Dog_kicking.kicking TO nothing (0.05, 0.35, 0.45) CONTACT 1.5s");
    // Sent 15 cm higher, the contact inferred: carried there by the joints above, the paw is not spun
    // (its own joint turning too, it turned 10.8° a step where the kick turns it 4.6°; 9.6° are allowed).
    let higher = run_script(&store, "RETARGET Dog_kicking.kicking TO nothing (0.05, 0.35, 0.45)");
    assert!(higher.notes[0].contains("reaches (0.050, 0.350, 0.450)"), "{:?}", higher.notes);
    for s in [&end, &higher] {
        let report = played(&orig, s, "Dog_kicking", &["fl_shoulder", "fl_elbow", "fl_wrist"]);
        assert!(report.passes(), "{}: {:?}", report.summary(), report.findings);
    }
    // Out of reach with CHAIN 4: the chain stops below the root that carries the feet, which stay on
    // the floor, and the note says how to move the figure instead.
    let orig = run_script(&store, "OPEN Barmaid_wiping_table");
    let far =
        run_script(&store, "RETARGET Barmaid_wiping_table.wiping TO nothing (-0.9, 1, 0.5) EFFECTOR r_wrist CHAIN 4");
    assert!(far.notes.iter().any(|n| n.contains("the chain stops at")), "{:?}", far.notes);
    assert!(far.notes.iter().any(|n| n.contains("EDIT Barmaid POSITION")), "{:?}", far.notes);
    // And with CHAIN 3, 10 cm out of reach: the arm stretches toward it as smoothly as it wipes (issue
    // 26 measured the elbow turning 23° a step, a wrist at 11.6 m/s).
    let three =
        run_script(&store, "RETARGET Barmaid_wiping_table.wiping TO nothing (-0.9, 1, 0.5) EFFECTOR r_wrist CHAIN 3");
    assert!(three.notes[0].contains("comes within"), "{:?}", three.notes);
    for s in [&far, &three] {
        let report = played(&orig, s, "Barmaid_wiping_table", &["r_shoulder", "r_elbow", "r_wrist"]);
        assert!(report.passes(), "{}: {:?}", report.summary(), report.findings);
    }
}

#[test]
fn retargets_to_random_reachable_targets_play_as_their_source_does() {
    let dir = tempfile::tempdir().unwrap();
    let store = std::cell::RefCell::new(sample_store(&dir));
    let wiping = run_script(&store, "OPEN Barmaid_wiping_table");
    let kicking = run_script(&store, "OPEN Dog_kicking");
    // Seeded: the same cases on every run, so that a failure in CI is one anyone can run again.
    let mut draw = proptest::test_runner::TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha);
    let mut between = |a: f64, b: f64| proptest::prelude::RngExt::random_range(&mut draw, a..b);
    // The contact at the start, the middle and the end of the wiping loop, KEEP in the middle; and
    // the kick held from its middle.
    for case in 0..4 {
        let at = [0.1, 0.5, 1.0, 0.5][case];
        let (before, scene_name, motion, joint, chain) = if case < 3 {
            (&wiping, "Barmaid_wiping_table", "wiping", "r_wrist", ["r_shoulder", "r_elbow", "r_wrist"])
        } else {
            (&kicking, "Dog_kicking", "kicking", "fl_wrist", ["fl_shoulder", "fl_elbow", "fl_wrist"])
        };
        let duration = motions(scene(before, scene_name)).iter().find(|m| m.name == motion).unwrap().duration;
        let t = (at * duration).min(duration * 0.9999);
        // A target a few centimetres from where the joint is then: within reach.
        let here = joint_world(scene(before, scene_name), t, joint, Some(motion));
        let target = here + Vector3::new(between(-0.05, 0.05), between(-0.05, 0.05), between(-0.05, 0.05));
        let mut text = format!(
            "RETARGET {scene_name}.{motion} TO nothing ({:.3}, {:.3}, {:.3}) EFFECTOR {joint} CONTACT {:.3}s",
            target.x,
            target.y,
            target.z,
            at * duration
        );
        if case % 2 == 1 && case < 3 {
            let elbow = joint_world(scene(before, scene_name), t, "r_elbow", Some(motion)).y;
            text += &format!(" KEEP r_elbow BELOW {:.3}", elbow + 0.02);
        }
        if case == 3 {
            text += " HOLD";
        }
        let after = run_script(&store, &text);
        let report = played(before, &after, scene_name, &chain);
        assert!(report.passes(), "{text}: {}: {:?}", report.summary(), report.findings);
    }
}

//! animdb's output judged by another VRML implementation: Castle Game Engine's `tovrmlx3d` (a validating
//! reader) and `view3dscene` (a browser that renders a frame), from Debian's package view3dscene.
//! Skipped with a reason where they are not installed; CI installs them and makes their absence a failure.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::*;

/// Writes `animdb fmt` of every corpus file into a temporary folder beside copies of the files they
/// refer to (textures), so both versions see the same surroundings.
fn formatted_corpus() -> Option<(tempfile::TempDir, Vec<(PathBuf, PathBuf)>)> {
    let corpus = corpus()?.join("vrml");
    let dir = tempfile::tempdir().unwrap();
    let orig_dir = dir.path().join("orig");
    std::fs::create_dir(&orig_dir).unwrap();
    let mut pairs = Vec::new();
    for e in std::fs::read_dir(&corpus).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap();
        std::fs::copy(&p, orig_dir.join(name)).unwrap();
        if p.extension().is_some_and(|x| x == "wrl") {
            let out = animdb(&["fmt", p.to_str().unwrap()]);
            assert!(out.status.success(), "fmt {}: {}", p.display(), stderr(&out));
            let ours = dir.path().join(name);
            std::fs::write(&ours, &out.stdout).unwrap();
            pairs.push((orig_dir.join(name), ours));
        } else {
            std::fs::copy(&p, dir.path().join(name)).unwrap();
        }
    }
    pairs.sort();
    Some((dir, pairs))
}

fn warnings_of(tool: &Path, file: &Path) -> Vec<String> {
    let out = Command::new(tool).arg(file).args(["--encoding", "classic"]).output().unwrap();
    assert!(out.status.success(), "{} failed on {}", tool.display(), file.display());
    String::from_utf8_lossy(&out.stderr).lines().filter(|l| l.contains("Warning")).map(str::to_string).collect()
}

#[test]
fn tovrmlx3d_accepts_fmt_output_with_no_more_warnings() {
    let Some(tool) = oracle("tovrmlx3d") else { return };
    let Some((_dir, pairs)) = formatted_corpus() else { return };
    for (orig, ours) in &pairs {
        let (a, b) = (warnings_of(&tool, orig), warnings_of(&tool, ours));
        assert!(
            b.len() <= a.len(),
            "{}: {} warnings, the original {}:\n{}",
            ours.display(),
            b.len(),
            a.len(),
            b.join("\n")
        );
    }
}

/// The RGBA pixels of view3dscene's picture of `file` at `time`, or why it made none.
fn screenshot(file: &Path, time: f64, out: &Path) -> Result<Vec<u8>, String> {
    common::view3dscene(file, time, out).map(|(_, _, rgba)| rgba)
}

#[test]
fn view3dscene_renders_fmt_output_as_the_original() {
    let Some(_) = oracle("view3dscene") else { return };
    let Some(_) = oracle("xvfb-run") else { return };
    let Some((dir, pairs)) = formatted_corpus() else { return };
    for (orig, ours) in &pairs {
        let mut drawn = 0;
        for t in [0.0, 0.7, 1.9, 4.9] {
            let name = ours.file_stem().unwrap().to_string_lossy().to_string();
            let a = screenshot(orig, t, &dir.path().join(format!("{name}-{t}-orig.png")));
            let b = screenshot(ours, t, &dir.path().join(format!("{name}-{t}-ours.png")));
            match (a, b) {
                (Ok(a), Ok(b)) => {
                    assert!(a == b, "{}: the picture at {t} s differs from the original's", ours.display());
                    drawn += usize::from(a.iter().any(|&p| p != a[0]));
                }
                // view3dscene 4.2 throws on some originals (the finger's short keyValue list at some
                // times); then it must throw the same way on ours.
                (Err(a), Err(b)) => assert_eq!(a, b, "{}: view3dscene fails differently at {t} s", ours.display()),
                (a, b) => panic!("{}: at {t} s view3dscene on the original: {a:?}; on ours: {b:?}", ours.display()),
            }
        }
        // Comparing empty pictures would prove nothing.
        assert!(drawn > 0, "{}: every screenshot is blank", orig.display());
    }
}

fn pixels_or_fail(file: &Path, t: f64, out: &Path) -> Vec<u8> {
    screenshot(file, t, out).unwrap_or_else(|e| panic!("view3dscene cannot show {} at {t} s: {e}", file.display()))
}

fn blank(p: &[u8]) -> bool {
    p.iter().all(|&x| x == p[0])
}

#[test]
fn an_exported_bvh_import_plays_in_view3dscene() {
    let Some(_) = oracle("view3dscene") else { return };
    let Some(_) = oracle("xvfb-run") else { return };
    let Some(c) = corpus() else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("a.db");
    let bvh = c.join("bvh/cmu_131_01.bvh");
    let out = animdb(&["--db", db.to_str().unwrap(), "--empty", "import", bvh.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let wrl = dir.path().join("cmu.wrl");
    let out = animdb(&[
        "--db",
        db.to_str().unwrap(),
        "export",
        "cmu_131_01",
        "--kind",
        "motion",
        "-o",
        wrl.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let a = pixels_or_fail(&wrl, 1.0, &dir.path().join("a.png"));
    let b = pixels_or_fail(&wrl, 4.0, &dir.path().join("b.png"));
    assert!(!blank(&a) && !blank(&b), "the figure is not in view");
    assert!(a != b, "the motion does not show: the pictures at 1 s and 4 s are the same");
}

#[test]
fn every_sample_scene_plays_in_view3dscene() {
    let Some(_) = oracle("view3dscene") else { return };
    let Some(_) = oracle("xvfb-run") else { return };
    let Some(tool) = oracle("tovrmlx3d") else { return };
    let dir = tempfile::tempdir().unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_db");
    for (entry, scene) in animdb::sample::library() {
        let file = sample.join(entry.file());
        assert!(warnings_of(&tool, &file).is_empty(), "{}: tovrmlx3d warns", file.display());
        let moves = !animdb::scene::motion::motions(&scene).is_empty();
        let a = pixels_or_fail(&file, 0.25, &dir.path().join(format!("{}-a.png", entry.name)));
        let b = pixels_or_fail(&file, 0.9, &dir.path().join(format!("{}-b.png", entry.name)));
        assert!(!blank(&a), "{}: nothing in view", entry.name);
        if moves {
            assert!(a != b, "{}: its motion does not show (0.25 s and 0.9 s look the same)", entry.name);
        }
    }
}

/// Table 3's final scene as view3dscene plays it: the green ball lies by the dog, then rolls away into
/// the distance, while the figures move.
#[test]
fn view3dscene_plays_table3_ball_rolling_away() {
    let Some(_) = oracle("view3dscene") else { return };
    let Some(_) = oracle("xvfb-run") else { return };
    let Some(text) = shared_script("table3.ops") else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = std::cell::RefCell::new(sample_store(&dir));
    let session = run_on_sample(&db, &text);
    let Some(animdb::ops::session::Value::Graph(scene)) = session.get("Maggie_kickingDog_rollingBall") else {
        panic!("no final scene")
    };
    let file = dir.path().join("table3.wrl");
    std::fs::write(&file, animdb::ops::generate::vrml(scene)).unwrap();
    let shot = |t: f64| screenshot(&file, t, &dir.path().join(format!("at{t}.png"))).unwrap();
    // Pixels of the green ball: (x, y) of each, 320 × 240 RGBA.
    let green = |px: &[u8]| -> Vec<(usize, usize)> {
        px.chunks(4)
            .enumerate()
            .filter(|(_, c)| c[1] as i32 > c[0] as i32 + 50 && c[1] as i32 > c[2] as i32 + 40)
            .map(|(i, _)| (i % 320, i / 320))
            .collect()
    };
    let (early, late) = (shot(1.5), shot(3.0));
    let (g1, g3) = (green(&early), green(&late));
    eprintln!("green pixels: {} at 1.5 s, {} at 3 s", g1.len(), g3.len());
    assert!(g1.len() >= 12, "the ball by the dog shows: {} pixels", g1.len());
    assert!(g3.len() < g1.len() / 4, "the ball has rolled away: {} pixels at 3 s, {} at 1.5 s", g3.len(), g1.len());
    assert!(shot(1.0) != shot(2.0), "the figures move");
}

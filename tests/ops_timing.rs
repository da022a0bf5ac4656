//! CROP, DUPLICATE, CHANGE SPEED and PROJECT on a real motion (the sample Nancy's walk): the durations
//! `animdb info --json` reports, and the poses at matching times.

mod common;

use animdb::ops::timing::{change_speed, crop, duplicate, project, quicken};
use animdb::scene::Scene;
use animdb::scene::motion::motions;
use animdb::scene::summary::pose;

fn walk() -> Scene {
    animdb::sample::scenes::nancy_walking().1
}

fn knee(s: &Scene, t: f64) -> [f64; 3] {
    let ms = motions(s);
    let p = pose(s, t, Some(&ms[0]));
    p.joints.iter().find(|j| j.name == "l_ankle").unwrap().position
}

fn near(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() < 1e-4)
}

/// The duration `animdb info --json` reads from the written file.
fn info_duration(s: &Scene) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("m.wrl");
    std::fs::write(&f, animdb::vrml::write(s)).unwrap();
    let out = common::animdb(&["info", f.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["motions"][0]["duration"].as_f64().unwrap()
}

#[test]
fn crop_keeps_the_first_part() {
    let orig = walk();
    let mut s = orig.clone();
    let m = motions(&s).remove(0);
    crop(&mut s, &m, 50.0).unwrap();
    assert!((info_duration(&s) - 0.6).abs() < 1e-9);
    // The part as it was, up to the last 30 %, where the loop fades back to its first pose.
    for t in [0.0, 0.13, 0.3, 0.41] {
        assert!(near(knee(&s, t), knee(&orig, t)), "t {t}");
    }
    assert!(!near(knee(&s, 0.5), knee(&orig, 0.5)), "the seam fades");
    // No seam: the end of a cycle is its start, and no step across it is larger than the walk's own.
    let step = |s: &Scene, a: f64, b: f64| {
        let (p, q) = (knee(s, a), knee(s, b));
        (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt()
    };
    let own = (0..60).map(|k| step(&orig, k as f64 * 0.01, (k + 1) as f64 * 0.01)).fold(0.0, f64::max);
    let seam = step(&s, 0.595, 0.605);
    assert!(seam <= own, "the seam jumps {seam:.4} m, the walk's largest step {own:.4} m per 0.01 s");
    assert!(crop(&mut s.clone(), &m, 0.0).is_err() && crop(&mut s.clone(), &m, 150.0).is_err());
}

#[test]
fn duplicate_plays_it_again() {
    let orig = walk();
    let mut s = orig.clone();
    let m = motions(&s).remove(0);
    duplicate(&mut s, &m, 2.0).unwrap();
    assert!((info_duration(&s) - 2.4).abs() < 1e-9);
    for t in [0.0, 0.17, 0.6, 1.1] {
        assert!(near(knee(&s, t), knee(&orig, t)), "first play, t {t}");
        assert!(near(knee(&s, t + 1.2), knee(&orig, t)), "second play, t {t}");
    }
    assert!(duplicate(&mut s.clone(), &m, 1.5).is_err());
}

#[test]
fn change_speed_plays_it_faster() {
    let orig = walk();
    let mut s = orig.clone();
    let m = motions(&s).remove(0);
    change_speed(&mut s, &m, 2.0).unwrap();
    assert!((info_duration(&s) - 0.6).abs() < 1e-9);
    for t in [0.0, 0.1, 0.25, 0.5] {
        assert!(near(knee(&s, t), knee(&orig, 2.0 * t)), "t {t}");
    }
}

#[test]
fn project_keeps_a_window() {
    let orig = walk();
    let mut s = orig.clone();
    let m = motions(&s).remove(0);
    project(&mut s, &m, 0.3, 0.9).unwrap();
    assert!((info_duration(&s) - 0.6).abs() < 1e-9);
    for t in [0.0, 0.2, 0.41, 0.6] {
        assert!(near(knee(&s, t), knee(&orig, t + 0.3)), "t {t}");
    }
    assert!(project(&mut s.clone(), &m, 0.5, 3.0).is_err());
}

#[test]
fn quicken_plays_faster_at_one_instant_and_as_before_away_from_it() {
    let orig = walk();
    let m = motions(&orig).remove(0);
    let d = m.duration;
    let (at, width) = (0.5, 0.03 / d);
    let mut s = orig.clone();
    quicken(&mut s, &m, at, 1.4, width);
    let (t, h) = (at * d, 1.0 / 480.0);
    // The pose at the instant is kept, and the ankle passes through it 1.4 times as fast.
    assert!(near(knee(&s, t), knee(&orig, t)));
    let speed = |s: &Scene| {
        let (a, b) = (knee(s, t - h), knee(s, t + h));
        (0..3).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>().sqrt() / (2.0 * h)
    };
    let gain = speed(&s) / speed(&orig);
    assert!((gain - 1.4).abs() < 0.05, "the ankle moves {gain:.3} times as fast");
    // Far from it, and at the ends, it plays as it did; it lasts as long.
    for t in [0.0, 0.1 * d, at * d - 0.15, at * d + 0.15, 0.9 * d, d] {
        assert!(near(knee(&s, t), knee(&orig, t)), "t {t}");
    }
    assert!((info_duration(&s) - d).abs() < 1e-9);
}

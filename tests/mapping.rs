//! Motion mapping: Nancy's walk (H-Anim) and the CMU walk (BVH) onto the sample humanoid Andy, every leg,
//! arm and spine joint paired, and the walk played by Andy with his feet on the floor.

mod common;

use animdb::mapping::{auto_map, joint_names, transfer::transfer};
use animdb::scene::eval::{EvalOptions, evaluate};
use animdb::scene::motion::{find_motion, motions};
use animdb::scene::{Scene, math};
use common::*;

const BODY: [&str; 16] = [
    "HumanoidRoot",
    "l_hip",
    "l_knee",
    "l_ankle",
    "r_hip",
    "r_knee",
    "r_ankle",
    "vl1",
    "l_shoulder",
    "l_elbow",
    "l_wrist",
    "r_shoulder",
    "r_elbow",
    "r_wrist",
    "vc4",
    "skullbase",
];

fn andy() -> Scene {
    animdb::sample::scenes::andy_standing().1
}

fn load(rel: &str) -> Option<Scene> {
    let c = corpus()?;
    Some(animdb::load::read_scene(&c.join(rel), &Default::default()).unwrap().parsed.scene)
}

/// The lowest the ankles of `scene` get while `sensor` plays, less their height standing.
fn lowest_feet(scene: &Scene, sensor: animdb::scene::NodeId, duration: f64) -> f64 {
    let ankles: Vec<_> =
        ["l_ankle", "r_ankle"].iter().map(|n| animdb::scene::attach::find_target(scene, None, n).unwrap()).collect();
    let rest = |id| math::vec3(scene.field_value(id, "center").unwrap().as_vec3().unwrap()).y;
    let standing = ankles.iter().map(|a| rest(*a)).fold(f64::INFINITY, f64::min);
    let mut lowest = f64::INFINITY;
    for k in 0..=60 {
        let ev = evaluate(scene, duration * k as f64 / 60.0, &EvalOptions { solo: Some(sensor), ..Default::default() });
        for p in ev.placements() {
            if let Some(a) = ankles.iter().find(|a| **a == p.node) {
                lowest = lowest.min(
                    math::apply(
                        &p.world,
                        math::vec3([0.0, rest(*a) as f32, 0.0]) + {
                            let c = scene.field_value(*a, "center").unwrap().as_vec3().unwrap();
                            math::vec3([c[0], 0.0, c[2]])
                        },
                    )
                    .y,
                );
            }
        }
    }
    lowest - standing
}

fn check(source: &Scene, motion: &str) {
    let target = andy();
    let mapping = auto_map(&joint_names(source), &joint_names(&target), &[], false);
    for j in BODY {
        assert!(mapping.pairs.iter().any(|p| p.target == j), "{j} is not mapped: {mapping:#?}");
    }
    let ms = motions(source);
    let m = find_motion(&ms, source, motion).unwrap();
    let out = transfer(source, m, &target, &mapping, 30.0);
    let low = lowest_feet(&out.scene, out.sensor, m.duration);
    assert!(low.abs() < 0.03, "{motion}: the feet get {low:.3} m from the floor at their lowest");
    // The result is VRML97 that reads back, with the walk as its motion.
    let back = animdb::vrml::read_str(&animdb::vrml::write(&out.scene)).unwrap();
    assert_eq!(motions(&back.scene).len(), 1);
}

#[test]
fn nancy_walks_as_andy() {
    let Some(nancy) = load("vrml/nancy_h-anim.wrl") else { return };
    check(&nancy, "Walk");
}

#[test]
fn the_cmu_walk_plays_on_andy() {
    let Some(cmu) = load("bvh/cmu_131_01.bvh") else { return };
    let target = andy();
    let mapping = auto_map(&joint_names(&cmu), &joint_names(&target), &[], false);
    assert_eq!(mapping.source_convention, animdb::mapping::Convention::Cmu);
    assert_eq!(mapping.target_of("LeftShoulder"), Some("l_shoulder"));
    assert_eq!(mapping.target_of("LeftCollar"), None, "Andy has no collar bones");
    assert!(mapping.unmatched_source.contains(&"LThumb".to_string()));
    check(&cmu, "cmu_131_01");
}

#[test]
fn mixamo_names_and_mirroring_and_explicit_pairs() {
    let Some(mix) = load("bvh/mixamo_test_freebvh.bvh") else { return };
    let target = andy();
    let m = auto_map(&joint_names(&mix), &joint_names(&target), &[], false);
    assert_eq!(m.target_of("mixamorig:LeftArm"), Some("l_shoulder"));
    assert_eq!(m.target_of("mixamorig:RightUpLeg"), Some("r_hip"));
    let mirrored = auto_map(&joint_names(&mix), &joint_names(&target), &[], true);
    assert_eq!(mirrored.target_of("mixamorig:LeftArm"), Some("r_shoulder"));
    let explicit =
        auto_map(&joint_names(&mix), &joint_names(&target), &[("mixamorig:Spine2".into(), "vl1".into())], false);
    assert_eq!(explicit.target_of("mixamorig:Spine2"), Some("vl1"));
    assert_eq!(explicit.target_of("mixamorig:Spine"), None, "vl1 is taken by the explicit pair");
}

#[test]
fn map_command_prints_pairs_and_what_stayed_unmatched() {
    let Some(c) = corpus() else { return };
    let dir = tempfile::tempdir().unwrap();
    let andy = dir.path().join("andy.wrl");
    std::fs::write(&andy, animdb::vrml::write(&animdb::sample::scenes::andy_standing().1)).unwrap();
    let out = animdb(&["map", c.join("bvh/cmu_131_01.bvh").to_str().unwrap(), andy.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["pairs"].as_array().unwrap().iter().any(|p| p["source"] == "LeftKnee" && p["target"] == "l_knee"));
    assert!(v["unmatched_source"].as_array().unwrap().iter().any(|s| s == "RThumb"));
    let text = stdout(&animdb(&["map", c.join("bvh/cmu_131_01.bvh").to_str().unwrap(), andy.to_str().unwrap()]));
    assert!(text.contains("LeftKnee -> l_knee"), "{text}");
}

#[test]
fn retarget_command_writes_the_new_motion() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_db/Dog_kicking.wrl");
    let out = dir.path().join("kick.wrl");
    let run = animdb(&[
        "retarget",
        src.to_str().unwrap(),
        "--motion",
        "kicking",
        "--target",
        "0.1,0.3,0.55",
        "--contact",
        "0.4",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(
        stderr(&run).contains("end effector fl_wrist, chain fl_shoulder → fl_elbow → fl_wrist"),
        "{}",
        stderr(&run)
    );
    let p = animdb::vrml::read_file(&out, &Default::default()).unwrap();
    assert_eq!(motions(&p.scene).len(), 1);
    let bad = animdb(&["retarget", src.to_str().unwrap(), "--motion", "kicking", "--target", "0.1,0.3", "-o", "x.wrl"]);
    assert!(stderr(&bad).contains("--target takes X,Y,Z in metres"), "{}", stderr(&bad));
    let bad = animdb(&["retarget", src.to_str().unwrap(), "--motion", "kiking", "--target", "0,0,0", "-o", "x.wrl"]);
    assert!(stderr(&bad).contains("has no motion kiking; did you mean kicking?"), "{}", stderr(&bad));
}

//! `animdb pose` against positions worked out by hand from the keys written in nancy_h-anim.wrl.
//!
//! The times are chosen so that every rotation involved is either a key value as written or lies
//! between two keys about the same axis, where interpolation is linear in the angle; the expected
//! positions then follow from the joint centers with Rodrigues' formula alone.

mod common;

use common::*;

type V = [f64; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn cross(a: V, b: V) -> V {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Rodrigues: v rotated by `angle` about `axis`.
fn rotate(axis: V, angle: f64, v: V) -> V {
    let k = scale(axis, 1.0 / dot(axis, axis).sqrt());
    let (s, c) = angle.sin_cos();
    add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1.0 - c)))
}

/// A joint as the file describes it: center, and its rotation at the chosen time.
struct J {
    center: V,
    axis: V,
    angle: f64,
}

/// World position of point `p` given in the frame of the last joint of `chain` (root first). The root
/// also carries the translation `t`. A Joint maps x to t + c + R(x − c).
fn world(t: V, chain: &[J], p: V) -> V {
    let mut x = p;
    for j in chain.iter().rev() {
        x = add(j.center, rotate(j.axis, j.angle, sub(x, j.center)));
    }
    add(x, t)
}

const ROOT_C: V = [-0.00405, 0.855, -0.000113];
const SACRO_C: V = [0.0, 1.01, -0.0204];
const R_HIP_C: V = [-0.11, 0.892362, -0.0732533];
const R_KNEE_C: V = [-0.0699, 0.51, -0.0166];
const R_ANKLE_C: V = [-0.064, 0.0753, -0.0412];
const L_HIP_C: V = [0.122, 0.888271, -0.0693267];
const Z: V = [0.0, 0.0, 1.0];
const X: V = [1.0, 0.0, 0.0];

fn pose_of(time: f64) -> Option<serde_json::Value> {
    let nancy = nancy()?;
    let out = animdb(&["pose", nancy.to_str().unwrap(), "--motion", "Walk", "--time", &time.to_string(), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

fn joint(pose: &serde_json::Value, name: &str) -> V {
    let j =
        pose["joints"].as_array().unwrap().iter().find(|j| j["name"] == name).unwrap_or_else(|| panic!("no {name}"));
    let p = j["position"].as_array().unwrap();
    [p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()]
}

fn assert_near(got: V, want: V, what: &str) {
    let d = sub(got, want);
    assert!(dot(d, d).sqrt() < 1e-5, "{what}: got {got:?}, worked out {want:?}");
}

fn right_leg(sacro_angle: f64, hip: (V, f64), knee_angle: f64) -> [J; 4] {
    [
        J { center: ROOT_C, axis: Z, angle: 0.0 },
        J { center: SACRO_C, axis: Z, angle: sacro_angle },
        J { center: R_HIP_C, axis: hip.0, angle: hip.1 },
        J { center: R_KNEE_C, axis: X, angle: knee_angle },
    ]
}

#[test]
fn walk_at_a_quarter_second() {
    // t = 0.25 s of a 2 s cycle: fraction 0.125, a key of the hip, knee and root translation; the
    // sacroiliac lies a quarter of the way from −0.1056 to +0.09018 about z.
    let Some(pose) = pose_of(0.25) else { return };
    let t = [0.0, -0.008847, 0.0];
    let sacro = -0.1056 + 0.25 * (0.09018 + 0.1056);
    let chain = right_leg(sacro, ([-0.995, 0.02296, 0.09674], 0.4683), 0.8926);
    assert_near(joint(&pose, "HumanoidRoot"), add(ROOT_C, t), "HumanoidRoot");
    assert_near(joint(&pose, "r_hip"), world(t, &chain[..2], R_HIP_C), "r_hip");
    assert_near(joint(&pose, "r_knee"), world(t, &chain[..3], R_KNEE_C), "r_knee");
    assert_near(joint(&pose, "r_ankle"), world(t, &chain, R_ANKLE_C), "r_ankle");
}

#[test]
fn walk_at_one_second() {
    // Fraction 0.5: a key of every joint involved.
    let Some(pose) = pose_of(1.0) else { return };
    let t = [0.0, -0.01608, 0.0];
    let chain = right_leg(0.09018, ([-0.9131, -0.06243, -0.403], 0.3361), 0.3153);
    assert_near(joint(&pose, "r_ankle"), world(t, &chain, R_ANKLE_C), "r_ankle");
}

#[test]
fn walk_loops_into_its_second_cycle() {
    // 2.5 s is fraction 0.25 of the second cycle: the root translation key 0.25 and the sacroiliac
    // half way between its two first keys.
    let Some(pose) = pose_of(2.5) else { return };
    let t = [0.0, -0.03934, 0.0];
    let sacro = -0.1056 + 0.5 * (0.09018 + 0.1056);
    let chain = [J { center: ROOT_C, axis: Z, angle: 0.0 }, J { center: SACRO_C, axis: Z, angle: sacro }];
    assert_near(joint(&pose, "l_hip"), world(t, &chain, L_HIP_C), "l_hip");
    assert_near(joint(&pose, "r_hip"), world(t, &chain, R_HIP_C), "r_hip");
    // The cycle wraps: 0 s and 2 s are the same pose.
    let (a, b) = (pose_of(0.0).unwrap(), pose_of(2.0).unwrap());
    assert_near(joint(&a, "r_ankle"), joint(&b, "r_ankle"), "r_ankle at 0 s and 2 s");
}

#[test]
fn without_a_motion_nancy_stands_at_rest() {
    // Her motions wait for a TouchSensor; on the scene clock only Stand (identity keys) runs.
    let Some(nancy) = nancy() else { return };
    let out = animdb(&["pose", nancy.to_str().unwrap(), "--time", "1", "--json"]);
    let pose: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_near(joint(&pose, "r_ankle"), R_ANKLE_C, "r_ankle at rest");
}

#[test]
fn unknown_motion_is_named_with_a_suggestion() {
    let Some(nancy) = nancy() else { return };
    let out = animdb(&["pose", nancy.to_str().unwrap(), "--motion", "Wlak", "--time", "1"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("has no motion Wlak; did you mean Walk?"), "{err}");
    assert!(err.contains("Stand, Walk, Run, Jump"), "{err}");
}

#[test]
fn castle_sphere_moves_along_its_keys() {
    let Some(c) = corpus() else { return };
    let f = c.join("vrml/castle_moving.wrl");
    let out = animdb(&["pose", f.to_str().unwrap(), "--time", "2.5", "--json"]);
    let pose: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let sphere = pose["nodes"].as_array().unwrap().iter().find(|n| n["name"] == "MySphere").unwrap();
    // 2.5 s of 5 s: fraction 0.5, the key (10 10 0).
    assert_eq!(sphere["position"], serde_json::json!([10.0, 10.0, 0.0]));
}

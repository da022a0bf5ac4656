//! The sample motions, keyframed from simple periodic curves: walking, sitting, wiping (humanoids);
//! wagging, kicking, running (the dog); falling, rolling (balls).

use std::f64::consts::{PI, TAU};

use nalgebra::{Unit, UnitQuaternion, Vector3};

use super::figure::Figure;
use crate::scene::build::{Builder, v};
use crate::scene::math;
use crate::scene::{FieldValue, NodeId};

/// A motion before it is put in a scene: sampled at `keys` fractions.
pub struct MotionSpec {
    pub name: &'static str,
    pub duration: f64,
    pub looping: bool,
    pub keys: Vec<f64>,
    /// Joint name → its rotation at each key.
    pub rotations: Vec<(&'static str, Vec<UnitQuaternion<f64>>)>,
    /// Joint or node name → its translation at each key.
    pub translations: Vec<(&'static str, Vec<[f64; 3]>)>,
}

fn rx(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a)
}
fn ry(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a)
}
fn rz(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
}

fn keys(n: usize) -> Vec<f64> {
    (0..n).map(|k| k as f64 / (n - 1) as f64).collect()
}

/// Puts a motion on a figure: a TimeSensor `<name>_Time`, an OrientationInterpolator `<joint>XOI` per
/// rotating joint and a PositionInterpolator `<joint>XPI` per moving one, and their ROUTEs. Returns the
/// nodes to place in the scene.
pub fn add_motion(b: &mut Builder, fig: &Figure, m: &MotionSpec) -> Vec<NodeId> {
    add_motion_to(b, m, &|name| fig.joint(name))
}

pub fn add_motion_to(b: &mut Builder, m: &MotionSpec, target: &dyn Fn(&str) -> NodeId) -> Vec<NodeId> {
    let clock = b.node(
        "TimeSensor",
        Some(&format!("{}_Time", m.name)),
        vec![("cycleInterval", v::time(m.duration)), ("loop", v::boolean(m.looping))],
    );
    let key = FieldValue::MFloat(m.keys.iter().map(|k| *k as f32).collect());
    let mut out = vec![clock];
    let mut routes = Vec::new();
    for (joint, qs) in &m.rotations {
        let values = qs.iter().map(math::rotation).collect();
        let i = b.node(
            "OrientationInterpolator",
            Some(&format!("{joint}XOI")),
            vec![("key", key.clone()), ("keyValue", FieldValue::MRotation(values))],
        );
        routes.push((i, "set_rotation", target(joint)));
        out.push(i);
    }
    for (joint, ts) in &m.translations {
        let values = ts.iter().map(|t| [t[0] as f32, t[1] as f32, t[2] as f32]).collect();
        let i = b.node(
            "PositionInterpolator",
            Some(&format!("{joint}XPI")),
            vec![("key", key.clone()), ("keyValue", FieldValue::MVec3f(values))],
        );
        routes.push((i, "set_translation", target(joint)));
        out.push(i);
    }
    for (i, field, node) in routes {
        b.route(clock, "fraction_changed", i, "set_fraction");
        b.route(i, "value_changed", node, field);
    }
    out
}

/// A walk cycle on the spot: legs swing opposite each other, the knee bends in the swing, the arms
/// swing against the legs, the body bobs twice a cycle.
pub fn walking(height: f64) -> MotionSpec {
    let k = keys(17);
    let s = |p: f64| (TAU * p).sin();
    let c = |p: f64| (TAU * p).cos();
    let knee = |p: f64| 0.08 + 0.62 * c(p).max(0.0).powf(1.3);
    let hip = |p: f64| -0.42 * s(p);
    MotionSpec {
        name: "walking",
        duration: 1.2,
        looping: true,
        rotations: vec![
            ("l_hip", k.iter().map(|&p| rx(hip(p))).collect()),
            ("r_hip", k.iter().map(|&p| rx(hip(p + 0.5))).collect()),
            ("l_knee", k.iter().map(|&p| rx(knee(p))).collect()),
            ("r_knee", k.iter().map(|&p| rx(knee(p + 0.5))).collect()),
            ("l_ankle", k.iter().map(|&p| rx(-0.18 * s(p) - 0.1 * c(p).max(0.0))).collect()),
            ("r_ankle", k.iter().map(|&p| rx(-0.18 * s(p + 0.5) - 0.1 * c(p + 0.5).max(0.0))).collect()),
            ("l_shoulder", k.iter().map(|&p| rx(0.32 * s(p)) * rz(0.06)).collect()),
            ("r_shoulder", k.iter().map(|&p| rx(0.32 * s(p + 0.5)) * rz(-0.06)).collect()),
            ("l_elbow", k.iter().map(|&p| rx(-0.3 - 0.15 * s(p))).collect()),
            ("r_elbow", k.iter().map(|&p| rx(-0.3 - 0.15 * s(p + 0.5))).collect()),
            ("vl1", k.iter().map(|&p| ry(0.08 * s(p))).collect()),
            ("sacroiliac", k.iter().map(|&p| ry(-0.06 * s(p))).collect()),
        ],
        translations: vec![(
            "HumanoidRoot",
            k.iter().map(|&p| [0.0, -0.012 * height * (1.0 - (2.0 * TAU * p).cos()), 0.0]).collect(),
        )],
        keys: k,
    }
}

/// Sitting down: from standing, the body lowers onto a seat `seat` metres high `back` metres behind
/// it, the thighs coming to rest on the seat, then stays; the hands come to rest on the lap. The feet
/// stay flat where they stood: each key's hip and knee are solved for the leg (two links in the plane
/// it bends in) to reach from where the hip is to where the ankle was.
pub fn sitting(l: &super::figure::Looks, seat: f64, back: f64) -> MotionSpec {
    // Keys close enough that between two of them the feet stay within millimetres of the floor.
    let k = keys(25);
    let s = l.height / 1.7;
    let joints = super::figure::humanoid_joints(l);
    let at = |n: &str| joints.iter().find(|j| j.name == n).map(|j| j.at).unwrap_or([0.0; 3]);
    let (hip, knee, ankle) = (at("l_hip"), at("l_knee"), at("l_ankle"));
    // The thighs rest on the seat: the hip joint a thigh's thickness above it.
    let thigh_radius = 0.065 * s;
    let drop = hip[1] - (seat + thigh_radius + 0.005);
    // Down over the first half, smoothly; then seated.
    let w: Vec<f64> = k.iter().map(|&p| crate::ik::weight::smoothstep(p / 0.5)).collect();
    // Angles in the plane of y (up) and z (forward), as a turn about x adds to them.
    let angle = |y: f64, z: f64| z.atan2(y);
    let (thigh0, shin0) = ([knee[1] - hip[1], knee[2] - hip[2]], [ankle[1] - knee[1], ankle[2] - knee[2]]);
    let (a, b) = (thigh0[0].hypot(thigh0[1]), shin0[0].hypot(shin0[1]));
    let legs: Vec<(f64, f64)> = w
        .iter()
        .map(|&x| {
            let h = [hip[1] - drop * x, hip[2] - back * x];
            let d = [ankle[1] - h[0], ankle[2] - h[1]];
            let len = d[0].hypot(d[1]).min(a + b - 1e-9);
            // The knee in front of the line from hip to ankle.
            let gamma = ((a * a + len * len - b * b) / (2.0 * a * len)).clamp(-1.0, 1.0).acos();
            let thigh = angle(d[0], d[1]) - gamma;
            let knee_at = [h[0] + a * thigh.cos(), h[1] + a * thigh.sin()];
            let shin = angle(ankle[1] - knee_at[0], ankle[2] - knee_at[1]);
            let hip_turn = thigh - angle(thigh0[0], thigh0[1]);
            let knee_turn = shin - angle(shin0[0], shin0[1]) - hip_turn;
            (hip_turn, knee_turn)
        })
        .collect();
    let hips = |sign: f64| legs.iter().zip(&w).map(|(&(h, _), a)| rx(h) * rz(sign * 0.06 * a)).collect();
    MotionSpec {
        name: "sitting",
        duration: 3.0,
        looping: false,
        rotations: vec![
            ("l_hip", hips(1.0)),
            ("r_hip", hips(-1.0)),
            ("l_knee", legs.iter().map(|&(_, k)| rx(k)).collect()),
            ("r_knee", legs.iter().map(|&(_, k)| rx(k)).collect()),
            // The feet stay flat on the floor.
            ("l_ankle", legs.iter().map(|&(h, k)| rx(-(h + k))).collect()),
            ("r_ankle", legs.iter().map(|&(h, k)| rx(-(h + k))).collect()),
            ("vl1", k.iter().zip(&w).map(|(&p, a)| rx(0.25 * a * (1.0 - p) + 0.05 * a)).collect()),
            ("l_shoulder", w.iter().map(|&a| rx(-0.45 * a)).collect()),
            ("r_shoulder", w.iter().map(|&a| rx(-0.45 * a)).collect()),
            ("l_elbow", w.iter().map(|&a| rx(-0.9 * a)).collect()),
            ("r_elbow", w.iter().map(|&a| rx(-0.9 * a)).collect()),
        ],
        // Back onto the seat: from standing clear of its edge to sitting well on it.
        translations: vec![("HumanoidRoot", w.iter().map(|&a| [0.0, -drop * a, -back * a]).collect())],
        keys: k,
    }
}

/// Wiping a table: bent forward a little, the right hand goes round in circles on the table top while
/// the left hand rests on it.
pub fn wiping() -> MotionSpec {
    let k = keys(13);
    let s = |p: f64| (TAU * p).sin();
    let c = |p: f64| (TAU * p).cos();
    MotionSpec {
        name: "wiping",
        duration: 2.0,
        looping: true,
        rotations: vec![
            ("vl1", k.iter().map(|&p| rx(0.32 + 0.03 * s(p))).collect()),
            ("r_shoulder", k.iter().map(|&p| rx(-0.95 - 0.18 * c(p)) * rz(-0.1 + 0.35 * s(p))).collect()),
            ("r_elbow", k.iter().map(|&p| rx(-0.45 + 0.25 * c(p))).collect()),
            ("r_wrist", k.iter().map(|&p| rx(0.3) * ry(0.2 * s(p))).collect()),
            ("l_shoulder", k.iter().map(|_| rx(-0.7) * rz(0.15)).collect()),
            ("l_elbow", k.iter().map(|_| rx(-0.55)).collect()),
            ("skullbase", k.iter().map(|&p| rx(0.25) * ry(-0.12 * s(p))).collect()),
        ],
        translations: Vec::new(),
        keys: k,
    }
}

/// The dog wags its tail: raised, swinging side to side three times a cycle; the head nods along.
pub fn wagging() -> MotionSpec {
    let k = keys(25);
    MotionSpec {
        name: "wagging",
        duration: 1.2,
        looping: true,
        rotations: vec![
            ("tail_base", k.iter().map(|&p| rx(-0.5) * ry(0.7 * (3.0 * TAU * p).sin())).collect()),
            ("tail_tip", k.iter().map(|&p| ry(0.5 * (3.0 * TAU * p - 0.8).sin())).collect()),
            ("head", k.iter().map(|&p| rx(0.08 * (TAU * p).sin())).collect()),
            ("root", k.iter().map(|&p| ry(0.04 * (3.0 * TAU * p).sin())).collect()),
        ],
        translations: Vec::new(),
        keys: k,
    }
}

/// The dog kicks with its front left leg: it swings forward and up, the paw stretched out, and back.
pub fn kicking() -> MotionSpec {
    // A quick strike a third of a second in, then a slow return.
    let k = vec![0.0, 0.1, 0.17, 0.22, 0.3, 0.55, 1.0];
    let lift = [0.0, 0.35, 0.95, 1.25, 1.1, 0.4, 0.0];
    let elbow = [0.0, 0.5, 0.25, -0.1, 0.0, 0.3, 0.0];
    MotionSpec {
        name: "kicking",
        duration: 1.5,
        looping: false,
        rotations: vec![
            ("fl_shoulder", lift.iter().map(|&a| rx(-a)).collect()),
            ("fl_elbow", elbow.iter().map(|&a| rx(a)).collect()),
            ("fl_wrist", lift.iter().map(|&a| rx(-0.3 * a)).collect()),
            ("spine", lift.iter().map(|&a| rx(0.08 * a) * rz(-0.05 * a)).collect()),
            ("fr_shoulder", lift.iter().map(|&a| rx(0.1 * a)).collect()),
            ("head", lift.iter().map(|&a| rx(0.15 * a)).collect()),
        ],
        translations: Vec::new(),
        keys: k,
    }
}

/// The dog runs: a gallop on the spot, front legs together and hind legs together in opposite phase,
/// the back flexing and the body rising and falling.
pub fn running() -> MotionSpec {
    let k = keys(17);
    let s = |p: f64| (TAU * p).sin();
    let front = |p: f64| rx(-0.6 * s(p));
    let hind = |p: f64| rx(0.6 * s(p + 0.5));
    MotionSpec {
        name: "running",
        duration: 0.5,
        looping: true,
        rotations: vec![
            ("fl_shoulder", k.iter().map(|&p| front(p)).collect()),
            ("fr_shoulder", k.iter().map(|&p| front(p + 0.08)).collect()),
            ("fl_elbow", k.iter().map(|&p| rx(0.5 * (s(p) + 1.0) / 2.0)).collect()),
            ("fr_elbow", k.iter().map(|&p| rx(0.5 * (s(p + 0.08) + 1.0) / 2.0)).collect()),
            ("hl_hip", k.iter().map(|&p| hind(p)).collect()),
            ("hr_hip", k.iter().map(|&p| hind(p + 0.08)).collect()),
            ("hl_knee", k.iter().map(|&p| rx(-0.4 * (s(p + 0.5) + 1.0) / 2.0)).collect()),
            ("hr_knee", k.iter().map(|&p| rx(-0.4 * (s(p + 0.58) + 1.0) / 2.0)).collect()),
            ("spine", k.iter().map(|&p| rx(0.12 * s(p))).collect()),
            ("tail_base", k.iter().map(|&p| rx(-0.3 + 0.2 * s(p))).collect()),
        ],
        translations: vec![("root", k.iter().map(|&p| [0.0, 0.04 * (PI * 2.0 * p).sin().abs(), 0.0]).collect())],
        keys: k,
    }
}

/// A ball dropped from `from` metres bouncing on the floor, each bounce 30 % as high (radius `r`), at
/// rest before the motion ends.
pub fn falling(from: f64, r: f64, at: [f64; 3]) -> MotionSpec {
    let g = 9.81;
    let duration = 2.0;
    let k = keys(81);
    let ys = k.iter().map(|&p| {
        let mut t = p * duration;
        // First the drop, then bounces, each leaving at 0.55 of the speed it landed with.
        let fall = (2.0 * (from - r) / g).sqrt();
        if t < fall {
            return [at[0], from - 0.5 * g * t * t, at[2]];
        }
        t -= fall;
        let mut v = g * fall * 0.55;
        loop {
            let flight = 2.0 * v / g;
            if t < flight || flight < 1e-3 {
                let y = if flight < 1e-3 { 0.0 } else { v * t - 0.5 * g * t * t };
                return [at[0], r + y.max(0.0), at[2]];
            }
            t -= flight;
            v *= 0.55;
        }
    });
    MotionSpec {
        name: "falling",
        duration,
        looping: false,
        translations: vec![("ball", ys.collect())],
        rotations: Vec::new(),
        keys: k,
    }
}

/// A ball of radius `r` rolling `distance` metres along −z in `duration` seconds, turning as it rolls.
pub fn rolling(distance: f64, r: f64, duration: f64, y: f64) -> MotionSpec {
    let k = keys(121);
    // Rolling toward −z turns the ball about −x; keys close enough that no step passes half a turn.
    let axis = Unit::new_normalize(Vector3::new(-1.0, 0.0, 0.0));
    let ease = |p: f64| p * (2.0 - p);
    MotionSpec {
        name: "rolling",
        duration,
        looping: false,
        translations: vec![("ball", k.iter().map(|&p| [0.0, y, -distance * ease(p)]).collect())],
        rotations: vec![(
            "ball",
            k.iter().map(|&p| UnitQuaternion::from_axis_angle(&axis, distance * ease(p) / r)).collect(),
        )],
        keys: k,
    }
}

//! The generator's clocks: a scene with each motion on a clock of its own over the story's common
//! period plays as the scene did, and clocks that something else starts are left alone.

mod common;

use animdb::ops::session::Value;
use animdb::scene::clock::playable;

fn one_period(scene: &Scene) -> Scene {
    playable(scene).0
}
use animdb::scene::eval::{EvalOptions, evaluate};
use animdb::scene::motion::motions;
use animdb::scene::{NodeId, Scene};
use common::*;

/// Where every placed node's origin is at time t, in placement order (a node USEd twice is placed
/// twice), leaving out the clocks and interpolators the generator replaces.
fn origins(scene: &Scene, t: f64) -> Vec<(NodeId, nalgebra::Vector3<f64>)> {
    let ev = evaluate(scene, t, &EvalOptions::default());
    ev.placements()
        .into_iter()
        .filter(|p| {
            let b = scene.node(p.node).builtin();
            !b.is_some_and(|b| {
                b == animdb::scene::Builtin::TimeSensor || b == animdb::scene::Builtin::WorldInfo || b.is_interpolator()
            })
        })
        .map(|p| (p.node, animdb::scene::math::apply(&p.world, nalgebra::Vector3::zeros())))
        .collect()
}

fn assert_plays_the_same(scene: &Scene, clocked: &Scene, length: f64) {
    let mut worst = 0.0f64;
    for k in 0..120 {
        // Times off the frame grid, and the very start.
        let t = if k == 0 { 0.0 } else { length * (k as f64 - 0.37) / 120.0 };
        let (a, b) = (origins(scene, t), origins(clocked, t));
        assert_eq!(a.len(), b.len(), "the same nodes are placed");
        for ((n, p), (m, q)) in a.iter().zip(&b) {
            // A scene read back numbers its nodes anew: compare what they are.
            assert_eq!(scene.node(*n).def, clocked.node(*m).def);
            assert_eq!(scene.node(*n).type_name(), clocked.node(*m).type_name());
            worst = worst.max((p - q).norm());
        }
    }
    assert!(worst < 1e-4, "the clocked scene drifts {worst} m from the scene");
}

#[test]
fn table3_on_the_common_period_plays_as_its_scene() {
    let Some(text) = shared_script("table3.ops") else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = std::cell::RefCell::new(sample_store(&dir));
    let session = run_on_sample(&db, &text);
    let Some(Value::Graph(scene)) = session.get("Maggie_kickingDog_rollingBall") else { panic!("no final scene") };
    // The session keeps the motions apart, each with its own clock.
    let apart = motions(scene);
    let duration = |name: &str| apart.iter().find(|m| m.name == name).map(|m| m.duration);
    assert!((duration("petting").unwrap() - 0.2).abs() < 1e-9, "CROP BY 10 of the 2 s wipe: {:?}", duration("petting"));
    assert_eq!(duration("falling"), Some(2.0));
    // JOIN kicking WITH … wagging WHEN (50, 60): the wag plays, the kick comes in at frame 50 (30 fps).
    assert!((duration("kicking_wagging").unwrap() - (50.0 / 30.0 + 1.5)).abs() < 1e-9);
    // USE … WHEN (60, 90) cuts the 3 s roll to its first second; CHANGE SPEED BY 2 then DUPLICATE BY 2
    // leave that at 1 s: two plays of half a second.
    assert!((duration("rolling").unwrap() - 1.0).abs() < 1e-9, "{:?}", duration("rolling"));
    let clocked = one_period(scene);
    let ms = motions(&clocked);
    // Each motion keeps its clock and its name, all of them looping over the story.
    let names = |ms: &[animdb::scene::motion::Motion]| ms.iter().map(|m| m.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&ms), names(&apart));
    assert!(ms.iter().all(|m| m.looping && (m.duration - ms[0].duration).abs() < 1e-12));
    assert_plays_the_same(scene, &clocked, ms[0].duration);
    // And it reads back from its VRML text the same.
    let text = animdb::ops::generate::vrml(scene);
    let back = animdb::vrml::read_str(&text).unwrap().scene;
    assert_plays_the_same(scene, &back, ms[0].duration);
    story_of_table3(&back);
    // Her hand is on the dog's back, as the paper says, not its flank: where the stroke reaches the
    // dog (its contact, once she has sat down), her fingertips are on the top of its body under them.
    let Some(Value::Graph(petting)) = session.get("Maggie_pettingDog") else { panic!("no petting scene") };
    let ev = evaluate(petting, 3.0, &EvalOptions::default());
    let pl = ev.placements();
    let dog = pl.iter().position(|p| petting.node(p.node).def == Some("dog")).expect("the dog");
    let hand = tip_of(petting, 3.0, "r_wrist", "r_elbow");
    let heights =
        animdb::scene::surface::crossings(&animdb::scene::surface::triangles(&ev, &pl, Some(dog)), hand.x, hand.z);
    let top = heights.last().copied().expect("her hand is over the dog");
    assert!((hand.y - top).abs() < 0.01, "her hand is {:.3} m off the dog's back", hand.y - top);
}

/// The world points outlining the geometry under the node called `name` (DEF or H-Anim name) at `t`.
fn outline(scene: &Scene, t: f64, name: &str) -> Vec<nalgebra::Vector3<f64>> {
    let ev = evaluate(scene, t, &EvalOptions::default());
    let pl = ev.placements();
    let k = pl
        .iter()
        .position(|p| {
            let n = scene.node(p.node);
            n.def == Some(name) || n.field("name").and_then(|v| v.as_str()) == Some(name)
        })
        .unwrap_or_else(|| panic!("no {name}"));
    animdb::scene::bounds::world_points(&ev, &pl, Some(k))
}

/// The box around a node's geometry at `t`, and the distance from a point to it (0 inside).
fn boxed(scene: &Scene, t: f64, name: &str) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
    let pts = outline(scene, t, name);
    let lo = pts.iter().fold(nalgebra::Vector3::repeat(f64::INFINITY), |a, p| a.inf(p));
    let hi = pts.iter().fold(nalgebra::Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
    (lo, hi)
}

fn to_box(p: &nalgebra::Vector3<f64>, (lo, hi): &(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>)) -> f64 {
    (p - p.sup(lo).inf(hi)).norm()
}

/// The picture the paper's Table 3 makes (Figs. 17–23): a woman sitting on the bed petting the dog, the
/// dog kicking the ball, the ball rolling away over the floor. Checked on the file as a browser plays it.
fn story_of_table3(scene: &Scene) {
    let at = |t: f64, name: &str| -> nalgebra::Vector3<f64> {
        let pose = animdb::scene::summary::pose(scene, t, None);
        let p = pose
            .joints
            .iter()
            .chain(&pose.nodes)
            .find(|p| p.name == name || p.def.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no {name}"));
        nalgebra::Vector3::from(p.position)
    };
    // She stands clear of the bed at the start: no joint of hers inside it.
    let bed = boxed(scene, 0.0, "bed");
    let pose = animdb::scene::summary::pose(scene, 0.0, None);
    for j in pose.joints.iter().filter(|j| j.def.as_deref().is_some_and(|d| d.starts_with("Maggie_"))) {
        let p = nalgebra::Vector3::from(j.position);
        assert!(to_box(&p, &bed) > 0.005, "at 0 s her {} is inside the bed: {p:?}", j.name);
    }
    // Then she sits on it (its mattress is 0.45 m high, its side along z = 0.42).
    let hips = at(2.5, "sacroiliac");
    assert!(hips.y > 0.45 && hips.y < 0.62 && hips.z < 0.42, "her hips at {hips:?}");
    // Her right hand is on the dog (RETARGET … TO dog (0.1, 0.3, 0)), whenever her stroke comes by.
    for t in [2.0, 2.4, 2.8] {
        let dog = boxed(scene, t, "dog");
        let hand = outline(scene, t, "r_wrist").iter().map(|p| to_box(p, &dog)).fold(f64::INFINITY, f64::min);
        assert!(hand < 0.03, "at {t} s her hand is {hand:.3} m from the dog");
    }
    // The ball falls at the dog's feet, beside the dog's bed (not in it), and rests on the floor.
    let r = 0.046;
    let cushion = boxed(scene, 1.9, "dog_bed");
    let ball = at(1.9, "green_ball");
    assert!((ball.y - r).abs() < 0.003, "the ball rests on the floor: {ball:?}");
    assert!(
        outline(scene, 1.9, "green_ball").iter().all(|p| to_box(p, &cushion) > 1e-3),
        "the ball is in the dog's bed"
    );
    // The kick: the ball leaves when the paw strikes it, the paw moving toward it, its tip on the
    // ball's surface then.
    let step = 1.0 / 120.0;
    let still = at(1.9, "green_ball");
    let launch = (0..60)
        .map(|k| 1.9 + k as f64 * step)
        .find(|t| (at(*t + step, "green_ball") - still).norm() > 1e-4)
        .expect("the ball is kicked");
    assert!((launch - 2.0).abs() < 0.3, "the kick is at {launch:.3} s, far from frame 60");
    let ball_speed = (at(launch + 2.0 * step, "green_ball") - at(launch + step, "green_ball")).norm() / step;
    let tip = |t: f64| tip_of(scene, t, "fl_wrist", "fl_elbow");
    let paw_velocity = (tip(launch + step) - tip(launch - step)) / (2.0 * step);
    let toward = (still - tip(launch)).normalize();
    // A struck ball leaves at most twice as fast as what strikes it: the roll the script asks for
    // (CHANGE SPEED BY 2) leaves at 3.2 m/s, and the dog's swing (1.2 m/s at 0.6 of its size) is
    // quickened into the strike to half that. Before the kick was timed the paw moved toward the ball
    // at 0.3 m/s.
    assert!(
        paw_velocity.dot(&toward) >= ball_speed / 2.0,
        "at the launch ({launch:.3} s) the paw moves toward the ball at {:.2} m/s, the ball goes off at {ball_speed:.2}",
        paw_velocity.dot(&toward)
    );
    let gap = (tip(launch) - still).norm() - r;
    assert!(gap.abs() <= 0.02, "the paw is {gap:.3} m from the ball at the kick");
    // The paw is down again after the kick: the correction eases out.
    assert!(at(2.6, "fl_wrist").y < 0.16, "the paw stays lifted: {:?}", at(2.6, "fl_wrist"));
    // The ball rolls away over the floor and stays in the room (6 × 6 m around the scene's middle); its
    // speed never jumps by more than 0.5 m/s from one step to the next but at the kick, where DUPLICATE
    // repeats the roll and where the window ends it: it comes to rest.
    let mut last = at(launch, "green_ball");
    let mut speed = 0.0f64;
    for k in 1..=150 {
        let t = launch + k as f64 * step;
        let b = at(t, "green_ball");
        assert!((b.y - r).abs() < 0.003, "at {t:.3} s the ball floats at {:.3} m", b.y);
        assert!(b.x.abs() < 3.0 && b.z.abs() < 3.0, "at {t:.3} s the ball left the room: {b:?}");
        let v = (b - last).norm() / step;
        if k > 2 {
            assert!((v - speed).abs() <= 0.5, "at {t:.3} s the ball's speed jumps from {speed:.2} to {v:.2} m/s");
        }
        (last, speed) = (b, v);
    }
    assert!(speed < 0.01, "the ball is still rolling at {speed:.2} m/s when the roll ends");
    assert!((at(launch + 1.0, "green_ball") - still).norm() > 1.5, "the ball rolls away");
}

#[test]
fn two_clocks_on_one_field_hand_over_and_a_loop_is_unrolled() {
    let text = r#"#VRML V2.0 utf8
DEF Ball Transform { translation 0 5 0 children Shape { geometry Sphere { radius 0.1 } } }
DEF Fall TimeSensor { cycleInterval 1 }
DEF FallXPI PositionInterpolator { key [0 1] keyValue [0 1 0, 0 0 0] }
DEF Roll TimeSensor { cycleInterval 2 startTime 2 }
DEF RollXPI PositionInterpolator { key [0 0.5 1] keyValue [0 0 0, 1 0 0, 2 0 0] }
DEF Spin TimeSensor { cycleInterval 0.7 loop TRUE }
DEF SpinXOI OrientationInterpolator { key [0 0.5 1] keyValue [0 1 0 0, 0 1 0 3.14159, 0 1 0 6.28318] }
ROUTE Fall.fraction_changed TO FallXPI.set_fraction
ROUTE FallXPI.value_changed TO Ball.set_translation
ROUTE Roll.fraction_changed TO RollXPI.set_fraction
ROUTE RollXPI.value_changed TO Ball.set_translation
ROUTE Spin.fraction_changed TO SpinXOI.set_fraction
ROUTE SpinXOI.value_changed TO Ball.set_rotation
"#;
    let scene = animdb::vrml::read_str(text).unwrap().scene;
    let clocked = one_period(&scene);
    let ms = motions(&clocked);
    assert_eq!(ms.len(), 3);
    // The story lasts until the roll stops (4 s), and on to the end of the spin's sixth turn, so that
    // the endless spin wraps where it began.
    assert!((ms[0].duration - 4.2).abs() < 1e-9, "{}", ms[0].duration);
    let ball = scene.find_def("Ball").unwrap();
    let at =
        |s: &Scene, t: f64| evaluate(s, t, &EvalOptions::default()).value(ball, "translation").unwrap().into_owned();
    // Between the fall and the roll the ball rests where the fall left it.
    assert_eq!(at(&clocked, 1.5), animdb::scene::FieldValue::Vec3f([0.0, 0.0, 0.0]));
    let (a, b) = (at(&clocked, 3.0).as_vec3().unwrap(), at(&scene, 3.0).as_vec3().unwrap());
    assert!(a.iter().zip(&b).all(|(p, q)| (p - q).abs() < 1e-5), "{a:?} vs {b:?}");
    let rot = |s: &Scene, t: f64| evaluate(s, t, &EvalOptions::default()).value(ball, "rotation").unwrap().into_owned();
    for t in [0.2, 0.69, 0.71, 1.9, 3.3] {
        let (a, b) = (rot(&scene, t).as_rotation().unwrap(), rot(&clocked, t).as_rotation().unwrap());
        let (p, q) = (animdb::scene::math::quat(a), animdb::scene::math::quat(b));
        assert!(p.angle_to(&q) < 1e-4, "spin at {t}: {a:?} vs {b:?}");
    }
    assert_plays_the_same(&scene, &clocked, 4.0);
}

#[test]
fn a_clock_a_touch_starts_is_left_alone() {
    let text = r#"#VRML V2.0 utf8
DEF Box Transform { children [ DEF Touch TouchSensor {} Shape { geometry Box {} } ] }
DEF Go TimeSensor { cycleInterval 1 }
DEF GoXPI PositionInterpolator { key [0 1] keyValue [0 0 0, 1 0 0] }
ROUTE Touch.touchTime TO Go.set_startTime
ROUTE Go.fraction_changed TO GoXPI.set_fraction
ROUTE GoXPI.value_changed TO Box.set_translation
"#;
    let scene = animdb::vrml::read_str(text).unwrap().scene;
    let clocked = one_period(&scene);
    assert!(clocked.find_def("Go").is_some());
    assert_eq!(animdb::vrml::write(&clocked), animdb::vrml::write(&scene));
}

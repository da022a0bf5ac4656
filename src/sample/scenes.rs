//! The scenes of the sample library, each with the catalog entry that names and describes its objects.

use super::figure::{self, Figure, Looks};
use super::motions::{self, MotionSpec, add_motion, add_motion_to};
use super::props;
use super::{ObjectEntry, SceneEntry};
use crate::scene::build::{Builder, v};
use crate::scene::{NodeId, Scene};

fn meta(pairs: &[(&str, &str)]) -> std::collections::BTreeMap<String, String> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

fn obj(kind: &str, node: &str, name: Option<&str>, pairs: &[(&str, &str)]) -> ObjectEntry {
    ObjectEntry { kind: kind.into(), node: node.into(), name: name.map(str::to_string), meta: meta(pairs) }
}

/// The things every sample scene has: a viewpoint on what matters, a sky, examine navigation.
fn stage(b: &mut Builder, eye: [f64; 3], look: [f64; 3], what: &str) {
    let d = [look[0] - eye[0], look[1] - eye[1], look[2] - eye[2]];
    let yaw = d[0].atan2(-d[2]);
    let pitch = d[1].atan2((d[0] * d[0] + d[2] * d[2]).sqrt());
    let q = nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), -yaw)
        * nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), pitch);
    let r = crate::scene::math::rotation(&q);
    let vp = b.node(
        "Viewpoint",
        Some("View"),
        vec![
            ("position", v::vec3(eye[0], eye[1], eye[2])),
            ("orientation", v::rot(r[0] as f64, r[1] as f64, r[2] as f64, r[3] as f64)),
            ("description", v::string(what)),
        ],
    );
    b.top(vp);
    let nav = b.node(
        "NavigationInfo",
        None,
        vec![("type", crate::scene::FieldValue::MString(vec!["EXAMINE".into(), "ANY".into()]))],
    );
    b.top(nav);
    let sky =
        b.node("Background", None, vec![("skyColor", crate::scene::FieldValue::MColor(vec![[0.78, 0.82, 0.88]]))]);
    b.top(sky);
}

fn place_motion(b: &mut Builder, nodes: Vec<NodeId>, name: &str) {
    let g = b.node("Group", Some(&format!("{name}_Animation")), vec![("children", v::nodes(nodes))]);
    b.top(g);
}

fn human(b: &mut Builder, name: &str, l: &Looks, at: [f64; 3]) -> Figure {
    let f = figure::humanoid(b, name, l);
    if at != [0.0; 3] {
        b.scene
            .node_mut(f.root)
            .push_field(crate::scene::Field { name: "translation".into(), value: v::vec3(at[0], at[1], at[2]) });
    }
    b.top(f.root);
    f
}

/// How a motion meets the floor.
#[derive(Clone, Copy, PartialEq)]
enum Floor {
    /// Its feet are where the motion puts them (seated, the feet stay as the legs were bent to).
    AsMade,
    /// At every key the figure's lowest point is on the floor: a walk's body drops as its legs
    /// spread, a dog that lifts a paw stands on the other three.
    Stands,
    /// Lifted where a foot would go through the floor, free to leave it (a gallop's flights).
    Above,
}

fn moving(b: &mut Builder, fig: &Figure, m: MotionSpec, floor: Floor) {
    let m = if floor == Floor::AsMade { m } else { on_the_floor(b, fig, m, floor == Floor::Above) };
    let nodes = add_motion(b, fig, &m);
    place_motion(b, nodes, m.name);
}

/// The motion with its root joint raised or lowered at each key so that the figure's lowest point is
/// on the floor there (only raised, with `lift_only`): measured on the figure as built, playing it.
fn on_the_floor(b: &Builder, fig: &Figure, mut m: MotionSpec, lift_only: bool) -> MotionSpec {
    let mut trial = Builder { scene: b.scene.clone() };
    let nodes = add_motion(&mut trial, fig, &m);
    let sensor = nodes[0];
    place_motion(&mut trial, nodes, m.name);
    let scene = trial.finish();
    let prepared = crate::scene::eval::Prepared::new(&scene);
    let opts = crate::scene::eval::EvalOptions { solo: Some(sensor), context: None };
    let lows: Vec<f64> = m
        .keys
        .iter()
        .map(|k| {
            let ev = prepared.evaluate(k * m.duration, &opts);
            let pl = ev.placements();
            let at = pl.iter().position(|p| p.node == fig.root);
            crate::scene::bounds::bounds(&ev, &pl, at).map_or(0.0, |b| b.min.y)
        })
        .collect();
    let root = fig.joints[0].0.clone();
    let root: &'static str = if root == "HumanoidRoot" { "HumanoidRoot" } else { "root" };
    let n = m.keys.len();
    let slot = match m.translations.iter().position(|(j, _)| *j == root) {
        Some(i) => i,
        None => {
            m.translations.push((root, vec![[0.0; 3]; n]));
            m.translations.len() - 1
        }
    };
    for (t, low) in m.translations[slot].1.iter_mut().zip(&lows) {
        let lift = -low;
        t[1] += if lift_only { lift.max(0.0) } else { lift };
    }
    m
}

pub const NANCY: Looks = Looks {
    height: 1.68,
    skin: [0.93, 0.76, 0.62],
    shirt: [0.7, 0.1, 0.12],
    pants: [0.1, 0.25, 0.5],
    shoes: [0.9, 0.9, 0.9],
    hair: [0.45, 0.25, 0.1],
    build: 0.95,
};
pub const ANDY: Looks = Looks {
    height: 1.8,
    skin: [0.85, 0.66, 0.5],
    shirt: [0.15, 0.5, 0.25],
    pants: [0.3, 0.3, 0.32],
    shoes: [0.15, 0.1, 0.08],
    hair: [0.12, 0.08, 0.05],
    build: 1.12,
};
pub const MAGGIE: Looks = Looks {
    height: 1.64,
    skin: [0.95, 0.8, 0.68],
    shirt: [0.55, 0.3, 0.65],
    pants: [0.2, 0.2, 0.25],
    shoes: [0.3, 0.1, 0.1],
    hair: [0.85, 0.7, 0.35],
    build: 0.93,
};
pub const BARMAID: Looks = Looks {
    height: 1.66,
    skin: [0.78, 0.57, 0.42],
    shirt: [0.95, 0.95, 0.92],
    pants: [0.08, 0.08, 0.1],
    shoes: [0.08, 0.08, 0.08],
    hair: [0.1, 0.06, 0.04],
    build: 0.95,
};

const HUMAN: &[(&str, &str)] = &[("category", "human")];
const DOG_COAT: [f64; 3] = [0.55, 0.36, 0.2];

pub fn nancy_walking() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [2.4, 1.3, 3.4], [0.0, 0.85, 0.0], "Nancy walking");
    let f = human(&mut b, "Nancy", &NANCY, [0.0; 3]);
    moving(&mut b, &f, motions::walking(NANCY.height), Floor::Stands);
    let entry = SceneEntry {
        name: "Nancy_walking".into(),
        meta: meta(&[("category", "character"), ("keywords", "woman walking")]),
        objects: vec![
            obj("model", "Nancy", None, &[HUMAN[0], ("keywords", "woman female adult")]),
            obj("motion", "walking", None, &[("category", "locomotion"), ("keywords", "walk walking gait cycle")]),
        ],
    };
    (entry, b.finish())
}

pub fn andy_standing() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [2.0, 1.4, 3.6], [0.0, 0.9, 0.0], "Andy");
    human(&mut b, "Andy", &ANDY, [0.0; 3]);
    let entry = SceneEntry {
        name: "Andy_standing".into(),
        meta: meta(&[("category", "character"), ("keywords", "man standing")]),
        objects: vec![obj("model", "Andy", None, &[HUMAN[0], ("keywords", "man male adult")])],
    };
    (entry, b.finish())
}

pub fn maggie_on_sofa() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [-1.5, 1.2, 2.3], [-0.25, 0.5, 0.05], "Maggie on the sofa");
    let sofa = props::sofa(&mut b, "sofa", [0.0; 3]);
    b.top(sofa);
    // Her dog's cushion, beside the sofa's end.
    let cushion = props::cushion(&mut b, "dog_bed", [-0.45, 0.0, 0.45]);
    b.top(cushion);
    // She stands clear of the seat's front edge (z = 0.425) and sits back onto it.
    let f = human(&mut b, "Maggie", &MAGGIE, [0.0, 0.0, 0.55]);
    moving(&mut b, &f, motions::sitting(&MAGGIE, 0.45, 0.4), Floor::AsMade);
    let entry = SceneEntry {
        name: "Maggie_on_sofa".into(),
        meta: meta(&[("category", "interior"), ("keywords", "woman sitting sofa living room")]),
        objects: vec![
            obj("model", "Maggie", None, &[HUMAN[0], ("keywords", "woman female adult")]),
            obj("model", "sofa", None, &[("category", "furniture"), ("keywords", "sofa couch seat")]),
            obj("model", "dog_bed", None, &[("category", "furniture"), ("keywords", "dog bed cushion pet")]),
            obj("motion", "sitting", None, &[("category", "posture"), ("keywords", "sit sitting down rest")]),
        ],
    };
    (entry, b.finish())
}

pub fn barmaid_wiping_table() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [2.6, 1.6, 2.6], [0.0, 0.9, 0.4], "The barmaid wiping the table");
    let table = props::table(&mut b, "table", [0.0, 0.0, 0.6]);
    b.top(table);
    let f = human(&mut b, "Barmaid", &BARMAID, [0.0; 3]);
    moving(&mut b, &f, motions::wiping(), Floor::AsMade);
    let entry = SceneEntry {
        name: "Barmaid_wiping_table".into(),
        meta: meta(&[("category", "interior"), ("keywords", "woman wiping table bar")]),
        objects: vec![
            obj("model", "Barmaid", None, &[HUMAN[0], ("keywords", "woman female waitress barmaid")]),
            obj("model", "table", None, &[("category", "furniture"), ("keywords", "table desk")]),
            obj("motion", "wiping", None, &[("category", "gesture"), ("keywords", "wipe wiping clean arm circles")]),
        ],
    };
    (entry, b.finish())
}

/// A dog scene; the dog stands at `at`, turned by `yaw` about the vertical.
fn dog_scene(
    scene: &str,
    m: MotionSpec,
    what: &str,
    mmeta: &[(&str, &str)],
    at: [f64; 3],
    yaw: f64,
) -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    let (dx, dz) = (1.6 * yaw.cos() + 1.6 * yaw.sin(), 1.6 * yaw.cos() - 1.6 * yaw.sin());
    stage(&mut b, [at[0] + dx, 1.0, at[2] + dz], [at[0], 0.35, at[2]], what);
    let f = figure::dog(&mut b, "dog", DOG_COAT);
    // The dog is placed by a Transform of the scene's own, so that it stays the same model as in the
    // other dog scenes.
    if at != [0.0; 3] || yaw != 0.0 {
        let place = b.node(
            "Transform",
            Some("dog_place"),
            vec![
                ("translation", v::vec3(at[0], at[1], at[2])),
                ("rotation", v::rot(0.0, 1.0, 0.0, yaw)),
                ("children", v::nodes(vec![f.root])),
            ],
        );
        b.top(place);
    } else {
        b.top(f.root);
    }
    let name = m.name;
    // A gallop leaves the floor; the other motions of the dog stand on it.
    let floor = if name == "running" { Floor::Above } else { Floor::Stands };
    moving(&mut b, &f, m, floor);
    let entry = SceneEntry {
        name: scene.into(),
        meta: meta(&[("category", "animal"), ("keywords", what)]),
        objects: vec![
            obj("model", "dog", None, &[("category", "animal"), ("keywords", "dog pet quadruped")]),
            obj("motion", name, None, mmeta),
        ],
    };
    (entry, b.finish())
}

pub fn dog_wagging() -> (SceneEntry, Scene) {
    dog_scene(
        "Dog_Wagging",
        motions::wagging(),
        "dog wagging its tail",
        &[("category", "gesture"), ("keywords", "tail wag wagging happy")],
        // By the end of a sofa, facing away from it (where Table 3 of the paper wants it).
        [-0.75, 0.0, 0.5],
        std::f64::consts::PI,
    )
}

pub fn dog_kicking() -> (SceneEntry, Scene) {
    dog_scene(
        "Dog_kicking",
        motions::kicking(),
        "dog kicking",
        &[("category", "gesture"), ("keywords", "kick kicking leg paw")],
        [0.0; 3],
        0.0,
    )
}

pub fn dog_running() -> (SceneEntry, Scene) {
    dog_scene(
        "Dog_running",
        motions::running(),
        "dog running",
        &[("category", "locomotion"), ("keywords", "run running gallop")],
        [0.0; 3],
        0.0,
    )
}

pub fn croquet() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [2.0, 1.2, 2.4], [0.0, 0.0, -0.8], "Croquet");
    let lawn = props::lawn(&mut b, "lawn");
    b.top(lawn);
    let r = 0.046;
    let b1 = props::ball(&mut b, "ball1", r, [0.1, 0.6, 0.15], [-0.5, r, -0.15]);
    b.top(b1);
    let b2 = props::ball(&mut b, "ball2", r, [0.75, 0.1, 0.1], [-0.4, r, -0.6]);
    b.top(b2);
    let entry = SceneEntry {
        name: "Croquet".into(),
        meta: meta(&[("category", "sport"), ("keywords", "croquet lawn game")]),
        objects: vec![
            obj("model", "ball1", None, &[("category", "ball"), ("keywords", "croquet ball green")]),
            obj("model", "ball2", None, &[("category", "ball"), ("keywords", "croquet ball red")]),
            obj("model", "lawn", None, &[("category", "environment"), ("keywords", "lawn grass hoops")]),
        ],
    };
    (entry, b.finish())
}

pub fn tennis() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [1.8, 1.2, 2.6], [0.5, 0.6, 0.5], "A tennis ball falling");
    let court = props::court(&mut b, "court");
    b.top(court);
    let r = 0.033;
    let at = [0.5, 1.5, 0.5];
    let ball = props::ball(&mut b, "ball", r, [0.85, 0.95, 0.2], at);
    b.top(ball);
    let m = motions::falling(1.5, r, at);
    let nodes = add_motion_to(&mut b, &m, &|_| ball);
    place_motion(&mut b, nodes, m.name);
    let entry = SceneEntry {
        name: "Tennis".into(),
        meta: meta(&[("category", "sport"), ("keywords", "tennis court ball bounce")]),
        objects: vec![
            obj("model", "ball", Some("tennis_ball"), &[("category", "ball"), ("keywords", "tennis ball yellow")]),
            obj("model", "court", None, &[("category", "environment"), ("keywords", "tennis court net")]),
            obj("motion", "falling", None, &[("category", "physics"), ("keywords", "fall falling drop bounce")]),
        ],
    };
    (entry, b.finish())
}

pub fn bowling_alley() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [1.6, 1.4, 2.5], [0.0, 0.2, -6.0], "A bowling ball rolling");
    let lane = props::lane(&mut b, "lane");
    b.top(lane);
    let r = 0.11;
    let ball = props::ball(&mut b, "ball", r, [0.1, 0.1, 0.45], [0.0, r, 0.0]);
    b.top(ball);
    let m = motions::rolling(5.0, r, 3.0, r);
    let nodes = add_motion_to(&mut b, &m, &|_| ball);
    place_motion(&mut b, nodes, m.name);
    let entry = SceneEntry {
        name: "Bowling_Alley".into(),
        meta: meta(&[("category", "sport"), ("keywords", "bowling alley lane pins")]),
        objects: vec![
            obj("model", "ball", Some("bowling_ball"), &[("category", "ball"), ("keywords", "bowling ball heavy")]),
            obj("model", "lane", None, &[("category", "environment"), ("keywords", "bowling lane pins")]),
            obj("motion", "rolling", None, &[("category", "physics"), ("keywords", "roll rolling")]),
        ],
    };
    (entry, b.finish())
}

pub fn scene_with_room() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [0.0, 1.7, 6.5], [0.0, 1.0, 0.0], "An empty room");
    let room = props::room(&mut b, "room");
    b.top(room);
    let entry = SceneEntry {
        name: "Scene".into(),
        meta: meta(&[("category", "interior"), ("keywords", "empty room")]),
        objects: vec![obj(
            "model",
            "room",
            None,
            &[("category", "architecture"), ("keywords", "room interior walls floor")],
        )],
    };
    (entry, b.finish())
}

pub fn bedroom() -> (SceneEntry, Scene) {
    let mut b = Builder::with_hanim();
    stage(&mut b, [3.2, 1.8, 2.7], [0.85, 0.4, -0.33], "A bed");
    let bed = props::bed(&mut b, "bed", [0.0; 3]);
    b.top(bed);
    let entry = SceneEntry {
        name: "Bedroom".into(),
        meta: meta(&[("category", "interior"), ("keywords", "bedroom bed")]),
        objects: vec![obj("model", "bed", None, &[("category", "furniture"), ("keywords", "bed double mattress")])],
    };
    (entry, b.finish())
}

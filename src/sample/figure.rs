//! The sample figures: H-Anim humanoids (Nancy, Andy, Maggie, Barmaid) and a quadruped (the dog), built
//! joint by joint with a simple solid per segment.

use crate::scene::build::{Builder, v};
use crate::scene::mesh::{Mesh, cuboid, limb};
use crate::scene::{FieldValue, NodeId};

/// A joint of a figure: name, parent, rest position (figure coordinates, metres).
pub struct JointSpec {
    pub name: &'static str,
    pub parent: Option<&'static str>,
    pub at: [f64; 3],
}

/// How a figure looks.
pub struct Looks {
    pub height: f64,
    pub skin: [f64; 3],
    pub shirt: [f64; 3],
    pub pants: [f64; 3],
    pub shoes: [f64; 3],
    pub hair: [f64; 3],
    /// Broader shoulders, narrower hips.
    pub build: f64,
}

/// The H-Anim 1.1 joints the sample humanoids have (those of the LOA-1 body), for a 1.7 m figure.
pub fn humanoid_joints(l: &Looks) -> Vec<JointSpec> {
    let s = l.height / 1.7;
    let w = l.build;
    let j = |name, parent, x: f64, y: f64, z: f64| JointSpec { name, parent, at: [x * s, y * s, z * s] };
    vec![
        j("HumanoidRoot", None, 0.0, 0.92, 0.0),
        j("sacroiliac", Some("HumanoidRoot"), 0.0, 0.95, 0.0),
        j("l_hip", Some("sacroiliac"), 0.095 / w, 0.9, 0.0),
        j("l_knee", Some("l_hip"), 0.095 / w, 0.5, 0.01),
        j("l_ankle", Some("l_knee"), 0.095 / w, 0.08, -0.01),
        j("r_hip", Some("sacroiliac"), -0.095 / w, 0.9, 0.0),
        j("r_knee", Some("r_hip"), -0.095 / w, 0.5, 0.01),
        j("r_ankle", Some("r_knee"), -0.095 / w, 0.08, -0.01),
        j("vl1", Some("HumanoidRoot"), 0.0, 1.05, 0.0),
        j("l_shoulder", Some("vl1"), 0.185 * w, 1.42, 0.0),
        j("l_elbow", Some("l_shoulder"), 0.2 * w, 1.13, -0.01),
        j("l_wrist", Some("l_elbow"), 0.21 * w, 0.87, 0.01),
        j("r_shoulder", Some("vl1"), -0.185 * w, 1.42, 0.0),
        j("r_elbow", Some("r_shoulder"), -0.2 * w, 1.13, -0.01),
        j("r_wrist", Some("r_elbow"), -0.21 * w, 0.87, 0.01),
        j("vc4", Some("vl1"), 0.0, 1.47, 0.0),
        j("skullbase", Some("vc4"), 0.0, 1.57, 0.0),
    ]
}

/// The segment of each humanoid joint: its H-Anim name, its solid, its colour.
fn humanoid_segment(joint: &str, l: &Looks, at: &dyn Fn(&str) -> [f64; 3]) -> (&'static str, Mesh, [f64; 3]) {
    let s = l.height / 1.7;
    let down = |p: [f64; 3], d: f64| [p[0], p[1] - d * s, p[2]];
    let side = |name: &str| if name.starts_with('l') { 1.0 } else { -1.0 };
    match joint {
        "HumanoidRoot" => ("sacrum", Mesh::default(), l.pants),
        "sacroiliac" => {
            let p = at("sacroiliac");
            ("pelvis", cuboid([0.0, p[1] - 0.02 * s, 0.0], [0.3 * s / l.build, 0.16 * s, 0.18 * s]), l.pants)
        }
        "l_hip" | "r_hip" => (
            if joint == "l_hip" { "l_thigh" } else { "r_thigh" },
            limb(at(joint), at(if joint == "l_hip" { "l_knee" } else { "r_knee" }), 0.065 * s),
            l.pants,
        ),
        "l_knee" | "r_knee" => (
            if joint == "l_knee" { "l_calf" } else { "r_calf" },
            limb(at(joint), at(if joint == "l_knee" { "l_ankle" } else { "r_ankle" }), 0.05 * s),
            l.pants,
        ),
        "l_ankle" | "r_ankle" => {
            let a = at(joint);
            (
                if joint == "l_ankle" { "l_hindfoot" } else { "r_hindfoot" },
                cuboid([a[0], a[1] - 0.045 * s, a[2] + 0.05 * s], [0.09 * s, 0.07 * s, 0.24 * s]),
                l.shoes,
            )
        }
        "vl1" => {
            let b = at("vl1");
            let mut m = cuboid([0.0, (b[1] + 1.45 * s) / 2.0, 0.0], [0.36 * s * l.build, 1.45 * s - b[1], 0.2 * s]);
            m.append(&cuboid([0.0, b[1] - 0.02 * s, 0.0], [0.3 * s, 0.1 * s, 0.17 * s]));
            ("c7", m, l.shirt)
        }
        "l_shoulder" | "r_shoulder" => {
            let e = if joint == "l_shoulder" { "l_elbow" } else { "r_elbow" };
            (
                if joint == "l_shoulder" { "l_upperarm" } else { "r_upperarm" },
                limb(at(joint), at(e), 0.045 * s),
                l.shirt,
            )
        }
        "l_elbow" | "r_elbow" => {
            let w = if joint == "l_elbow" { "l_wrist" } else { "r_wrist" };
            (if joint == "l_elbow" { "l_forearm" } else { "r_forearm" }, limb(at(joint), at(w), 0.036 * s), l.skin)
        }
        "l_wrist" | "r_wrist" => {
            let a = at(joint);
            let _ = side(joint);
            (if joint == "l_wrist" { "l_hand" } else { "r_hand" }, limb(a, down(a, 0.17), 0.03 * s), l.skin)
        }
        "vc4" => ("c4", limb(at("vc4"), at("skullbase"), 0.045 * s), l.skin),
        _ => {
            let b = at("skullbase");
            let mut m = cuboid([0.0, b[1] + 0.11 * s, 0.01 * s], [0.17 * s, 0.22 * s, 0.2 * s]);
            m.append(&cuboid([0.0, b[1] + 0.2 * s, -0.02 * s], [0.18 * s, 0.06 * s, 0.19 * s]));
            ("skull", m, l.skin)
        }
    }
}

/// A figure built: its root node and its joints by name.
pub struct Figure {
    pub root: NodeId,
    pub joints: Vec<(String, NodeId, [f64; 3])>,
}

impl Figure {
    pub fn joint(&self, name: &str) -> NodeId {
        self.joints
            .iter()
            .find(|j| j.0 == name)
            .map(|j| j.1)
            .unwrap_or_else(|| panic!("the figure has no joint {name}"))
    }
    pub fn at(&self, name: &str) -> [f64; 3] {
        self.joints.iter().find(|j| j.0 == name).map(|j| j.2).unwrap_or([0.0; 3])
    }
}

fn build_joints(
    b: &mut Builder,
    specs: &[JointSpec],
    def_prefix: &str,
    segment: &dyn Fn(&mut Builder, &str) -> Option<NodeId>,
) -> Vec<(String, NodeId, [f64; 3])> {
    let mut out: Vec<(String, NodeId, [f64; 3])> = Vec::new();
    for spec in specs {
        let def = format!("{def_prefix}{}", spec.name);
        let id = b.node(
            "Joint",
            Some(&def),
            vec![("name", v::string(spec.name)), ("center", v::vec3(spec.at[0], spec.at[1], spec.at[2]))],
        );
        if let Some(seg) = segment(b, spec.name) {
            b.push_child(id, "children", seg);
        }
        if let Some(p) = spec.parent {
            let parent = out.iter().find(|j| j.0 == p).map(|j| j.1).expect("parents come first");
            b.push_child(parent, "children", id);
        }
        out.push((spec.name.to_string(), id, spec.at));
    }
    out
}

/// An H-Anim Humanoid named `name` (DEF and name field), standing at the origin facing +z.
pub fn humanoid(b: &mut Builder, name: &str, l: &Looks) -> Figure {
    let specs = humanoid_joints(l);
    let at = |n: &str| specs.iter().find(|j| j.name == n).map(|j| j.at).unwrap_or([0.0; 3]);
    let seg = |b: &mut Builder, joint: &str| {
        let (seg_name, mesh, color) = humanoid_segment(joint, l, &at);
        let mut kids = Vec::new();
        if !mesh.points.is_empty() {
            kids.push(mesh.shape(b, color));
        }
        if joint == "skullbase" {
            // Hair, as a cap over the skull.
            let s = l.height / 1.7;
            let base = at("skullbase");
            let hair = cuboid([0.0, base[1] + 0.235 * s, -0.03 * s], [0.19 * s, 0.04 * s, 0.2 * s]);
            kids.push(hair.shape(b, l.hair));
        }
        Some(b.node(
            "Segment",
            Some(&format!("{name}_{seg_name}")),
            vec![("name", v::string(seg_name)), ("children", v::nodes(kids))],
        ))
    };
    let joints = build_joints(b, &specs, &format!("{name}_"), &seg);
    let all: Vec<NodeId> = joints.iter().map(|j| j.1).collect();
    let root = b.node(
        "Humanoid",
        Some(name),
        vec![
            ("name", v::string(name)),
            ("version", v::string("1.1")),
            ("info", FieldValue::MString(vec![format!("{name}: a sample figure of animdb")])),
            ("humanoidBody", v::nodes(vec![all[0]])),
            ("joints", v::nodes(all)),
        ],
    );
    Figure { root, joints }
}

/// The dog's joints: a quadruped facing +z, 0.55 m at the shoulder.
pub fn dog_joints() -> Vec<JointSpec> {
    let j = |name, parent, x: f64, y: f64, z: f64| JointSpec { name, parent, at: [x, y, z] };
    vec![
        j("root", None, 0.0, 0.46, 0.0),
        j("spine", Some("root"), 0.0, 0.47, 0.12),
        j("neck", Some("spine"), 0.0, 0.5, 0.3),
        j("head", Some("neck"), 0.0, 0.62, 0.38),
        j("tail_base", Some("root"), 0.0, 0.5, -0.27),
        j("tail_tip", Some("tail_base"), 0.0, 0.56, -0.4),
        j("fl_shoulder", Some("spine"), 0.09, 0.44, 0.26),
        j("fl_elbow", Some("fl_shoulder"), 0.09, 0.26, 0.25),
        j("fl_wrist", Some("fl_elbow"), 0.09, 0.07, 0.27),
        j("fr_shoulder", Some("spine"), -0.09, 0.44, 0.26),
        j("fr_elbow", Some("fr_shoulder"), -0.09, 0.26, 0.25),
        j("fr_wrist", Some("fr_elbow"), -0.09, 0.07, 0.27),
        j("hl_hip", Some("root"), 0.09, 0.44, -0.22),
        j("hl_knee", Some("hl_hip"), 0.09, 0.27, -0.16),
        j("hl_hock", Some("hl_knee"), 0.09, 0.12, -0.24),
        j("hr_hip", Some("root"), -0.09, 0.44, -0.22),
        j("hr_knee", Some("hr_hip"), -0.09, 0.27, -0.16),
        j("hr_hock", Some("hr_knee"), -0.09, 0.12, -0.24),
    ]
}

/// The dog: a Transform DEF `name` holding a skeleton of H-Anim Joints.
pub fn dog(b: &mut Builder, name: &str, coat: [f64; 3]) -> Figure {
    let specs = dog_joints();
    let at = |n: &str| specs.iter().find(|j| j.name == n).map(|j| j.at).unwrap_or([0.0; 3]);
    let child_of = |n: &str| specs.iter().find(|j| j.parent == Some(n)).map(|j| j.at);
    let seg = |b: &mut Builder, joint: &str| {
        let a = at(joint);
        let mesh = match joint {
            "root" => limb([0.0, 0.47, -0.27], [0.0, 0.48, 0.05], 0.11),
            "spine" => limb([0.0, 0.48, 0.05], [0.0, 0.49, 0.3], 0.12),
            "neck" => limb(a, at("head"), 0.06),
            "head" => {
                let mut m = cuboid([0.0, a[1] + 0.02, a[2] + 0.04], [0.14, 0.13, 0.16]);
                m.append(&cuboid([0.0, a[1] - 0.01, a[2] + 0.15], [0.08, 0.07, 0.1]));
                m.append(&cuboid([0.055, a[1] + 0.1, a[2]], [0.03, 0.07, 0.04]));
                m.append(&cuboid([-0.055, a[1] + 0.1, a[2]], [0.03, 0.07, 0.04]));
                m
            }
            "tail_base" => limb(a, at("tail_tip"), 0.022),
            "tail_tip" => limb(a, [a[0], a[1] + 0.04, a[2] - 0.1], 0.016),
            "fl_wrist" | "fr_wrist" | "hl_hock" | "hr_hock" => {
                let mut m = limb(a, [a[0], 0.02, a[2] + 0.02], 0.024);
                m.append(&cuboid([a[0], 0.02, a[2] + 0.03], [0.055, 0.04, 0.08]));
                m
            }
            _ => child_of(joint).map(|c| limb(a, c, 0.03)).unwrap_or_default(),
        };
        let shape = mesh.shape(b, coat);
        Some(b.node(
            "Segment",
            Some(&format!("{name}_{joint}_segment")),
            vec![("name", v::string(&format!("{joint}_segment"))), ("children", v::nodes(vec![shape]))],
        ))
    };
    let joints = build_joints(b, &specs, &format!("{name}_"), &seg);
    let root = b.node("Transform", Some(name), vec![("children", v::nodes(vec![joints[0].1]))]);
    Figure { root, joints }
}

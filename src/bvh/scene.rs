//! A BVH file as an H-Anim scene graph: each BVH joint a Joint (center at its rest position, so its
//! rotation is the BVH rotation as written), each End Site a Site, a bone shape per Segment, and the motion
//! as one OrientationInterpolator per rotating joint plus a PositionInterpolator for each translating one,
//! all on one TimeSensor.

use std::collections::HashSet;

use nalgebra::Vector3;

use super::read::Bvh;
use crate::scene::build::{Builder, v};
use crate::scene::math;
use crate::scene::mesh::{Mesh, bone};
use crate::scene::{FieldValue, NodeId, Scene};

/// How to convert.
#[derive(Debug, Clone, Default)]
pub struct ToScene {
    /// The model's name (a DEF of the Humanoid).
    pub name: String,
    /// File units to metres; detected from the skeleton's height when not given.
    pub scale: Option<f64>,
}

#[derive(Debug, Clone)]
pub struct Converted {
    pub scene: Scene,
    pub scale: f64,
    /// Height of the rest pose, in metres.
    pub height: f64,
    /// The motion's name (the TimeSensor is `<name>_Time`).
    pub motion: String,
    pub duration: f64,
}

/// Units to metres from the rest pose's height: metres, centimetres and millimetres are recognised by
/// the height a person has in them; other units are taken to describe a person 1.7 m tall.
pub fn detect_scale(height: f64) -> f64 {
    if !(height.is_finite() && height > 0.0) || (0.5..3.0).contains(&height) {
        1.0
    } else if (50.0..300.0).contains(&height) {
        0.01
    } else if (500.0..3000.0).contains(&height) {
        0.001
    } else {
        1.7 / height
    }
}

/// A VRML97 name from any text: characters a name may not hold become `_`.
pub fn vrml_name(s: &str) -> String {
    let mut out: String =
        s.bytes().map(|b| if crate::vrml::lex::is_id_rest(b) && b.is_ascii() { b as char } else { '_' }).collect();
    if !out.bytes().next().is_some_and(crate::vrml::lex::is_id_first) {
        out.insert(0, '_');
    }
    out
}

pub fn to_scene(bvh: &Bvh, opts: &ToScene) -> Converted {
    let rest = bvh.rest_positions();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (j, joint) in bvh.joints.iter().enumerate() {
        lo = lo.min(rest[j].y);
        hi = hi.max(rest[j].y);
        for e in &joint.end_sites {
            let p = rest[j] + Vector3::from(*e);
            lo = lo.min(p.y);
            hi = hi.max(p.y);
        }
    }
    let height_units = if hi > lo { hi - lo } else { 0.0 };
    let scale = opts.scale.unwrap_or_else(|| detect_scale(height_units));
    let s = |p: Vector3<f64>| [p.x * scale, p.y * scale, p.z * scale];

    let mut b = Builder::with_hanim();
    let mut used = HashSet::new();
    let mut unique = |base: String| {
        let mut name = base.clone();
        let mut k = 2;
        while !used.insert(name.clone()) {
            name = format!("{base}_{k}");
            k += 1;
        }
        name
    };
    let model = unique(vrml_name(if opts.name.is_empty() { "bvh" } else { &opts.name }));
    let defs: Vec<String> = bvh.joints.iter().map(|j| unique(vrml_name(&j.name))).collect();
    let radius = (height_units * scale * 0.025).max(0.005);

    // Each joint's children, found once: a scan of every joint for each cost their square.
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); bvh.joints.len()];
    for (k, joint) in bvh.joints.iter().enumerate() {
        if let Some(p) = joint.parent.filter(|p| *p < children.len()) {
            children[p].push(k);
        }
    }
    let mut joint_ids: Vec<NodeId> = Vec::with_capacity(bvh.joints.len());
    for (j, joint) in bvh.joints.iter().enumerate() {
        let c = s(rest[j]);
        let id = b.node(
            "Joint",
            Some(&defs[j]),
            vec![("name", v::string(&joint.name)), ("center", v::vec3(c[0], c[1], c[2]))],
        );
        // The segment's bones run to each child joint and End Site.
        let mut mesh = Mesh::default();
        let mut ends: Vec<[f64; 3]> = children[j].iter().map(|k| s(rest[*k])).collect();
        let sites: Vec<[f64; 3]> = joint.end_sites.iter().map(|e| s(rest[j] + Vector3::from(*e))).collect();
        ends.extend(sites.iter().copied());
        for e in &ends {
            mesh.append(&bone(c, *e, radius));
        }
        let mut seg_children = Vec::new();
        if !mesh.points.is_empty() {
            seg_children.push(mesh.shape(&mut b, [0.75, 0.7, 0.6]));
        }
        for (k, p) in sites.iter().enumerate() {
            let suffix = if sites.len() > 1 { format!("_end{}", k + 1) } else { "_end".into() };
            let site = b.node(
                "Site",
                Some(&unique(format!("{}{suffix}", defs[j]))),
                vec![
                    ("name", v::string(&format!("{}{suffix}", joint.name))),
                    ("translation", v::vec3(p[0], p[1], p[2])),
                ],
            );
            seg_children.push(site);
        }
        let seg = b.node(
            "Segment",
            Some(&unique(format!("{}_segment", defs[j]))),
            vec![("name", v::string(&format!("{}_segment", joint.name))), ("children", v::nodes(seg_children))],
        );
        b.push_child(id, "children", seg);
        if let Some(p) = joint.parent {
            b.push_child(joint_ids[p], "children", id);
        }
        joint_ids.push(id);
    }
    let roots: Vec<NodeId> =
        bvh.joints.iter().enumerate().filter(|(_, j)| j.parent.is_none()).map(|(k, _)| joint_ids[k]).collect();
    let humanoid = b.node(
        "Humanoid",
        Some(&model),
        vec![
            ("name", v::string(&opts.name)),
            ("info", FieldValue::MString(vec![format!("converted from BVH by animdb; scale {scale} m per unit")])),
            ("humanoidBody", v::nodes(roots)),
            ("joints", v::nodes(joint_ids.clone())),
        ],
    );
    let h = height_units * scale;
    let view = b.node(
        "Viewpoint",
        None,
        vec![("position", v::vec3(0.0, h * 0.55, h * 2.6)), ("description", v::string("Front"))],
    );
    b.top(view);
    b.top(humanoid);

    // The motion.
    let frames = bvh.frames();
    let motion = model.clone();
    let duration = if frames > 1 { (frames - 1) as f64 * bvh.frame_time } else { bvh.frame_time };
    let keys: Vec<f32> =
        (0..frames.max(1)).map(|f| if frames > 1 { f as f32 / (frames - 1) as f32 } else { 0.0 }).collect();
    let clock = b.node(
        "TimeSensor",
        Some(&unique(format!("{motion}_Time"))),
        vec![("cycleInterval", v::time(duration)), ("loop", v::boolean(true))],
    );
    let mut anim = vec![clock];
    let mut routes = Vec::new();
    for (j, joint) in bvh.joints.iter().enumerate() {
        if frames == 0 {
            break;
        }
        if joint.channels.iter().any(|c| c.is_rotation()) {
            let values = (0..frames).map(|f| math::rotation(&bvh.local(f, j).0)).collect();
            let oi = b.node(
                "OrientationInterpolator",
                Some(&unique(format!("{}XOI", defs[j]))),
                vec![("key", FieldValue::MFloat(keys.clone())), ("keyValue", FieldValue::MRotation(values))],
            );
            anim.push(oi);
            routes.push((oi, "set_rotation", joint_ids[j]));
        }
        if joint.channels.iter().any(|c| !c.is_rotation()) {
            let values = (0..frames)
                .map(|f| {
                    let t = bvh.local(f, j).1 * scale;
                    [t.x as f32, t.y as f32, t.z as f32]
                })
                .collect();
            let pi = b.node(
                "PositionInterpolator",
                Some(&unique(format!("{}XPI", defs[j]))),
                vec![("key", FieldValue::MFloat(keys.clone())), ("keyValue", FieldValue::MVec3f(values))],
            );
            anim.push(pi);
            routes.push((pi, "set_translation", joint_ids[j]));
        }
    }
    let group = b.node("Group", Some(&unique(format!("{motion}_Animation"))), vec![("children", v::nodes(anim))]);
    b.top(group);
    for (interp, field, joint) in routes {
        b.route(clock, "fraction_changed", interp, "set_fraction");
        b.route(interp, "value_changed", joint, field);
    }
    Converted { scene: b.finish(), scale, height: h, motion, duration }
}

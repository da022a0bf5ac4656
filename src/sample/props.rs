//! The sample props: furniture, rooms, balls and the places the balls are in.

use crate::scene::NodeId;
use crate::scene::build::{Builder, v};
use crate::scene::mesh::{Mesh, cuboid};

/// A Transform DEF `name` at `at` holding one solid per (mesh, colour).
fn prop(b: &mut Builder, name: &str, at: [f64; 3], parts: Vec<(Mesh, [f64; 3])>) -> NodeId {
    let shapes = parts.into_iter().map(|(m, c)| m.shape(b, c)).collect();
    b.node("Transform", Some(name), vec![("translation", v::vec3(at[0], at[1], at[2])), ("children", v::nodes(shapes))])
}

const WOOD: [f64; 3] = [0.55, 0.35, 0.18];
const DARK_WOOD: [f64; 3] = [0.35, 0.2, 0.1];

/// A sofa 1.9 m wide whose seat top is 0.45 m high, its front toward +z.
pub fn sofa(b: &mut Builder, name: &str, at: [f64; 3]) -> NodeId {
    let fabric = [0.25, 0.35, 0.55];
    prop(
        b,
        name,
        at,
        vec![
            (cuboid([0.0, 0.22, 0.0], [1.9, 0.2, 0.85]), fabric),
            (cuboid([0.0, 0.38, 0.05], [1.6, 0.14, 0.7]), [0.3, 0.42, 0.62]),
            (cuboid([0.0, 0.62, -0.34], [1.9, 0.6, 0.18]), fabric),
            (cuboid([0.88, 0.5, 0.0], [0.16, 0.36, 0.85]), fabric),
            (cuboid([-0.88, 0.5, 0.0], [0.16, 0.36, 0.85]), fabric),
            (cuboid([0.0, 0.06, 0.0], [1.8, 0.12, 0.75]), DARK_WOOD),
        ],
    )
}

/// A double bed 2.1 m long along x and 1.5 m wide, mattress top 0.45 m high: its foot end is at
/// x = −0.2 and its long side along z = 0.42, so that someone who sat at the origin's sofa sits on its
/// corner; the headboard is at +x.
pub fn bed(b: &mut Builder, name: &str, at: [f64; 3]) -> NodeId {
    let (cx, cz) = (0.85, -0.33);
    prop(
        b,
        name,
        at,
        vec![
            (cuboid([cx, 0.15, cz], [2.1, 0.14, 1.5]), WOOD),
            (cuboid([cx - 0.02, 0.33, cz], [2.0, 0.24, 1.4]), [0.92, 0.92, 0.88]),
            (cuboid([cx + 0.78, 0.48, cz], [0.35, 0.08, 1.1]), [0.95, 0.95, 0.95]),
            (cuboid([cx - 0.3, 0.46, cz + 0.02], [1.3, 0.04, 1.45]), [0.6, 0.2, 0.25]),
            (cuboid([cx + 1.07, 0.55, cz], [0.06, 1.1, 1.5]), DARK_WOOD),
            (cuboid([cx - 1.0, 0.04, cz + 0.7], [0.08, 0.08, 0.08]), DARK_WOOD),
            (cuboid([cx - 1.0, 0.04, cz - 0.7], [0.08, 0.08, 0.08]), DARK_WOOD),
        ],
    )
}

/// A dog's cushion 0.45 × 0.65 m, 0.1 m high.
pub fn cushion(b: &mut Builder, name: &str, at: [f64; 3]) -> NodeId {
    prop(
        b,
        name,
        at,
        vec![
            (cuboid([0.0, 0.04, 0.0], [0.45, 0.08, 0.65]), [0.55, 0.3, 0.3]),
            (cuboid([0.0, 0.09, 0.0], [0.4, 0.02, 0.6]), [0.75, 0.55, 0.5]),
        ],
    )
}

/// A table 1.4 × 0.8 m, 0.75 m high.
pub fn table(b: &mut Builder, name: &str, at: [f64; 3]) -> NodeId {
    let mut parts = vec![(cuboid([0.0, 0.73, 0.0], [1.4, 0.04, 0.8]), WOOD)];
    for (x, z) in [(0.62, 0.32), (-0.62, 0.32), (0.62, -0.32), (-0.62, -0.32)] {
        parts.push((cuboid([x, 0.355, z], [0.06, 0.71, 0.06]), DARK_WOOD));
    }
    prop(b, name, at, parts)
}

/// A room 6 × 6 m, 2.6 m high, open toward +z (the viewer's side).
pub fn room(b: &mut Builder, name: &str) -> NodeId {
    let wall = [0.85, 0.82, 0.74];
    prop(
        b,
        name,
        [0.0; 3],
        vec![
            (cuboid([0.0, -0.02, 0.0], [6.0, 0.04, 6.0]), [0.6, 0.45, 0.3]),
            (cuboid([0.0, 1.3, -3.0], [6.0, 2.6, 0.08]), wall),
            (cuboid([-3.0, 1.3, 0.0], [0.08, 2.6, 6.0]), wall),
            (cuboid([3.0, 1.3, 0.0], [0.08, 2.6, 6.0]), wall),
        ],
    )
}

/// A ball of radius `r` (a Sphere in a Transform DEF `name`).
pub fn ball(b: &mut Builder, name: &str, r: f64, color: [f64; 3], at: [f64; 3]) -> NodeId {
    let mat = b.node(
        "Material",
        None,
        vec![("diffuseColor", v::color(color[0], color[1], color[2])), ("shininess", v::float(0.6))],
    );
    let app = b.node("Appearance", None, vec![("material", v::node(mat))]);
    let sphere = b.node("Sphere", None, vec![("radius", v::float(r))]);
    let shape = b.node("Shape", None, vec![("appearance", v::node(app)), ("geometry", v::node(sphere))]);
    b.node(
        "Transform",
        Some(name),
        vec![("translation", v::vec3(at[0], at[1], at[2])), ("children", v::nodes(vec![shape]))],
    )
}

/// A flat ground of `w` × `d` metres.
pub fn ground(b: &mut Builder, name: &str, w: f64, d: f64, color: [f64; 3], at: [f64; 3]) -> NodeId {
    prop(b, name, at, vec![(cuboid([0.0, -0.01, 0.0], [w, 0.02, d]), color)])
}

/// A bowling lane along −z with ten pins at its end.
pub fn lane(b: &mut Builder, name: &str) -> NodeId {
    let mut parts = vec![
        (cuboid([0.0, -0.02, -9.0], [1.06, 0.04, 19.0]), [0.85, 0.7, 0.45]),
        (cuboid([0.68, -0.05, -9.0], [0.3, 0.02, 19.0]), [0.2, 0.2, 0.22]),
        (cuboid([-0.68, -0.05, -9.0], [0.3, 0.02, 19.0]), [0.2, 0.2, 0.22]),
    ];
    for row in 0..4 {
        for k in 0..=row {
            let x = (k as f64 - row as f64 / 2.0) * 0.3;
            let z = -17.0 - row as f64 * 0.26;
            parts.push((cuboid([x, 0.19, z], [0.1, 0.38, 0.1]), [0.95, 0.95, 0.95]));
            parts.push((cuboid([x, 0.3, z], [0.105, 0.03, 0.105]), [0.8, 0.1, 0.1]));
        }
    }
    prop(b, name, [0.0; 3], parts)
}

/// A tennis court's end with its net.
pub fn court(b: &mut Builder, name: &str) -> NodeId {
    prop(
        b,
        name,
        [0.0; 3],
        vec![
            (cuboid([0.0, -0.01, -2.0], [8.2, 0.02, 12.0]), [0.2, 0.45, 0.3]),
            (cuboid([0.0, 0.0, 0.0], [8.2, 0.005, 0.05]), [0.95, 0.95, 0.95]),
            (cuboid([0.0, 0.46, -3.0], [9.0, 0.9, 0.02]), [0.15, 0.15, 0.15]),
        ],
    )
}

/// A croquet lawn with two hoops.
pub fn lawn(b: &mut Builder, name: &str) -> NodeId {
    let white = [0.95, 0.95, 0.95];
    let mut parts = vec![(cuboid([0.0, -0.01, -2.0], [8.0, 0.02, 10.0]), [0.25, 0.6, 0.2])];
    for z in [-1.5, -4.0] {
        parts.push((cuboid([-0.06, 0.15, z], [0.015, 0.3, 0.015]), white));
        parts.push((cuboid([0.06, 0.15, z], [0.015, 0.3, 0.015]), white));
        parts.push((cuboid([0.0, 0.3, z], [0.135, 0.015, 0.015]), white));
    }
    prop(b, name, [0.0; 3], parts)
}

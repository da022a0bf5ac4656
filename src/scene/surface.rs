//! The surfaces of what a scene shows, as world triangles at the time of an evaluation: what a hand
//! placed on an object rests on, what a figure must not sink into. Every geometry animdb draws comes
//! out as triangles: IndexedFaceSet (each face a fan), Box, Sphere, Cylinder, Cone (tessellated),
//! ElevationGrid and Extrusion (each cell two).

use super::eval::{Evaluation, Placement};
use super::math::{self, Vec3};
use super::{Builtin, FieldValue, NodeId};

/// A triangle in world coordinates.
pub type Triangle = [Vec3; 3];

/// Around a round primitive, so many segments: finer than the preview's circles, coarser than a
/// millimetre matters for a ball.
const ROUND: usize = 24;

/// Most triangles one geometry gives (a file may claim any size; what is past it is left out).
const MAX_TRIANGLES: usize = 2_000_000;

fn ring(r: f64, y: f64, k: usize) -> Vec3 {
    let a = k as f64 / ROUND as f64 * std::f64::consts::TAU;
    Vec3::new(r * a.cos(), y, r * a.sin())
}

/// A primitive's or a grid's triangles in its own coordinates.
fn local(ev: &Evaluation, id: NodeId, inst: &[NodeId]) -> Vec<Triangle> {
    let f = |n: &str| ev.resolved(id, n, inst);
    let num = |n: &str, d: f64| f(n).and_then(|v| v.as_f64()).unwrap_or(d);
    let mut out = Vec::new();
    match ev.scene.node(id).builtin() {
        Some(Builtin::Box) => {
            let h = math::vec3(f("size").and_then(|v| v.as_vec3()).unwrap_or([2.0; 3])) / 2.0;
            let c = |x: f64, y: f64, z: f64| Vec3::new(x * h.x, y * h.y, z * h.z);
            for axis in 0..3 {
                for side in [-1.0, 1.0] {
                    let corner = |u: f64, v: f64| match axis {
                        0 => c(side, u, v),
                        1 => c(u, side, v),
                        _ => c(u, v, side),
                    };
                    let q = [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)];
                    out.push([q[0], q[1], q[2]]);
                    out.push([q[0], q[2], q[3]]);
                }
            }
        }
        Some(Builtin::Sphere) => {
            let r = num("radius", 1.0);
            let rows = ROUND / 2;
            let at = |i: usize, k: usize| {
                let lat = std::f64::consts::PI * i as f64 / rows as f64;
                ring(r * lat.sin(), -r * lat.cos(), k)
            };
            for i in 0..rows {
                for k in 0..ROUND {
                    let (a, b, c, d) = (at(i, k), at(i, k + 1), at(i + 1, k + 1), at(i + 1, k));
                    out.push([a, b, c]);
                    out.push([a, c, d]);
                }
            }
        }
        Some(Builtin::Cylinder) => {
            let (r, h) = (num("radius", 1.0), num("height", 2.0) / 2.0);
            for k in 0..ROUND {
                let (a, b) = (ring(r, -h, k), ring(r, -h, k + 1));
                let (c, d) = (ring(r, h, k + 1), ring(r, h, k));
                out.push([a, b, c]);
                out.push([a, c, d]);
                out.push([Vec3::new(0.0, h, 0.0), d, c]);
                out.push([Vec3::new(0.0, -h, 0.0), b, a]);
            }
        }
        Some(Builtin::Cone) => {
            let (r, h) = (num("bottomRadius", 1.0), num("height", 2.0) / 2.0);
            for k in 0..ROUND {
                let (a, b) = (ring(r, -h, k), ring(r, -h, k + 1));
                out.push([a, b, Vec3::new(0.0, h, 0.0)]);
                out.push([Vec3::new(0.0, -h, 0.0), b, a]);
            }
        }
        Some(Builtin::ElevationGrid | Builtin::Extrusion) => {
            let get = |n: &str| ev.resolved(id, n, inst).map(|v| v.into_owned());
            let Some(g) = super::grids::of(ev.scene, id, &get) else { return out };
            let (rows, cols) = (g.rows(), g.columns);
            for r in 0..rows.saturating_sub(1) {
                for c in 0..cols.saturating_sub(1) {
                    let p = |rr: usize, cc: usize| g.points[rr * cols + cc];
                    out.push([p(r, c), p(r, c + 1), p(r + 1, c + 1)]);
                    out.push([p(r, c), p(r + 1, c + 1), p(r + 1, c)]);
                    if out.len() >= MAX_TRIANGLES {
                        return out;
                    }
                }
            }
        }
        Some(Builtin::IndexedFaceSet) => {
            let Some(coord) = f("coord").and_then(|v| v.child_nodes().first().copied()) else { return out };
            let points = match ev.resolved(coord, "point", inst).as_deref() {
                Some(FieldValue::MVec3f(p)) => p.clone(),
                _ => return out,
            };
            let index = match f("coordIndex").as_deref() {
                Some(FieldValue::MInt32(ix)) => ix.clone(),
                _ => return out,
            };
            for poly in index.split(|i| *i < 0) {
                let corners: Option<Vec<Vec3>> =
                    poly.iter().map(|&i| points.get(i as usize).map(|p| math::vec3(*p))).collect();
                let Some(corners) = corners else { continue };
                for k in 1..corners.len().saturating_sub(1) {
                    out.push([corners[0], corners[k], corners[k + 1]]);
                }
                if out.len() >= MAX_TRIANGLES {
                    return out;
                }
            }
        }
        _ => {}
    }
    out
}

/// The world triangles of every geometry placed under the placement `root` (an index into
/// `placements`), or of the whole world when `root` is `None`.
pub fn triangles(ev: &Evaluation, placements: &[Placement], root: Option<usize>) -> Vec<Triangle> {
    let range = super::bounds::under(placements, root);
    let mut out = Vec::new();
    for p in &placements[range] {
        out.extend(local(ev, p.node, &p.instances).into_iter().map(|t| t.map(|q| math::apply(&p.world, q))));
    }
    out
}

/// The heights at which the vertical line through (`x`, `z`) crosses the triangles, lowest first.
pub fn crossings(tris: &[Triangle], x: f64, z: f64) -> Vec<f64> {
    let mut out: Vec<f64> = tris
        .iter()
        .filter_map(|[a, b, c]| {
            // Barycentric coordinates of (x, z) in the triangle seen from above.
            let d = (b.z - c.z) * (a.x - c.x) + (c.x - b.x) * (a.z - c.z);
            if d.abs() < 1e-15 {
                return None;
            }
            let u = ((b.z - c.z) * (x - c.x) + (c.x - b.x) * (z - c.z)) / d;
            let v = ((c.z - a.z) * (x - c.x) + (a.x - c.x) * (z - c.z)) / d;
            let w = 1.0 - u - v;
            (u >= -1e-12 && v >= -1e-12 && w >= -1e-12).then(|| u * a.y + v * b.y + w * c.y)
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out
}

/// Where something coming along `way` (a direction, at time `t`) first meets object `id`: the point
/// of the object's surface hit by the line along `way` through the centre of its box, from outside.
/// A kick meets a ball there. `None` when the object has no geometry the line meets.
pub fn struck(scene: &super::Scene, id: NodeId, way: Vec3, t: f64) -> Option<Vec3> {
    let dir = way.try_normalize(1e-12)?;
    let ev = super::eval::evaluate(scene, t, &Default::default());
    let placements = ev.placements();
    let k = placements.iter().position(|p| p.node == id)?;
    let b = super::bounds::bounds(&ev, &placements, Some(k))?;
    let from = b.center() - dir * (b.size().norm() + 1.0);
    triangles(&ev, &placements, Some(k))
        .iter()
        .filter_map(|tri| hit(from, dir, tri))
        .min_by(f64::total_cmp)
        .map(|d| from + dir * d)
}

/// How far along `dir` from `from` the line meets the triangle (Möller–Trumbore), if ahead.
fn hit(from: Vec3, dir: Vec3, [a, b, c]: &Triangle) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-15 {
        return None;
    }
    let s = from - a;
    let u = s.dot(&p) / det;
    let q = s.cross(&e1);
    let v = dir.dot(&q) / det;
    let d = e2.dot(&q) / det;
    (u >= -1e-12 && v >= -1e-12 && u + v <= 1.0 + 1e-12 && d > 0.0).then_some(d)
}

/// The place on object `id` that `offset` (from the object's origin, at time `t`) names, where a hand
/// or a paw sent to it touches it. Over or in the object's body (its geometry under the point, seen
/// from above) it is the top of the body there: a hand comes to rest on what it is put on (`TO dog
/// (0.1, 0.3, 0)` is the dog's back, not its flank). Beside the body it is where the line from the
/// point to the centre of the object's box enters the box (`TO green_ball (0.1, 0.3, 0)` is the top
/// of the ball, not a point 30 cm above it), and for an offset upward, the top of the body under
/// that, or nearest it where that is over nothing or on a side. Below the body, and inside its box where no geometry is
/// over or under it, it is the point itself.
pub fn touching(scene: &super::Scene, id: NodeId, offset: Vec3, t: f64) -> Vec3 {
    let ev = super::eval::evaluate(scene, t, &Default::default());
    let placements = ev.placements();
    let Some(k) = placements.iter().position(|p| p.node == id) else { return offset };
    let p = ev.position(&placements[k]) + offset;
    let tris = triangles(&ev, &placements, Some(k));
    let heights = crossings(&tris, p.x, p.z);
    if let (Some(low), Some(top)) = (heights.first(), heights.last())
        && p.y >= low - 1e-9
    {
        return Vec3::new(p.x, *top, p.z);
    }
    let Some(b) = super::bounds::bounds(&ev, &placements, Some(k)) else { return p };
    let (c, half) = (b.center(), b.size() / 2.0);
    let d = p - c;
    // The largest share of the half-size along any axis: above 1, the point is outside.
    let reach = (0..3)
        .map(|i| {
            if half[i] > 1e-9 {
                d[i].abs() / half[i]
            } else if d[i].abs() > 1e-9 {
                f64::INFINITY
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max);
    if reach <= 1.0 || !reach.is_finite() {
        return p;
    }
    let on_box = c + d / reach;
    // A point above the object's middle is put on its top: a hand sent there comes down on the body,
    // on the top of the body under where the line enters the box, or, where that is over nothing or
    // on a side (beside a dog's back, between its legs and its head), on the top of the part of the
    // body nearest it: the dog's back, not its flank.
    if offset.y <= 0.0 {
        return on_box;
    }
    if let Some(top) = crossings(&tris, on_box.x, on_box.z).last() {
        return Vec3::new(on_box.x, *top, on_box.z);
    }
    let level = |q: &Vec3| (q.x - on_box.x).powi(2) + (q.z - on_box.z).powi(2);
    tris.iter()
        .filter(|[a, b, c]| (b - a).cross(&(c - a)).try_normalize(1e-15).is_some_and(|n| n.y.abs() > 0.5))
        .map(|[a, b, c]| (a + b + c) / 3.0)
        .min_by(|x, y| level(x).total_cmp(&level(y)))
        .and_then(|q| crossings(&tris, q.x, q.z).last().map(|top| Vec3::new(q.x, *top, q.z)))
        .unwrap_or(on_box)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::eval::{EvalOptions, evaluate};

    fn scene(text: &str) -> crate::scene::Scene {
        crate::vrml::read_str(&format!("#VRML V2.0 utf8\n{text}")).unwrap().scene
    }

    #[test]
    fn a_box_and_a_sphere_are_crossed_at_their_top_and_bottom() {
        let s = scene(
            "Transform { translation 0 1 0 children Shape { geometry Box { size 2 0.5 2 } } }\n\
             Transform { translation 5 0 0 children Shape { geometry Sphere { radius 0.5 } } }",
        );
        let ev = evaluate(&s, 0.0, &EvalOptions::default());
        let pl = ev.placements();
        let tris = triangles(&ev, &pl, None);
        let on_box = crossings(&tris, 0.3, -0.2);
        assert!((on_box[0] - 0.75).abs() < 1e-9 && (on_box.last().unwrap() - 1.25).abs() < 1e-9, "{on_box:?}");
        let on_ball = crossings(&tris, 5.0, 0.0);
        // The tessellation's pole is the sphere's own.
        assert!((on_ball.last().unwrap() - 0.5).abs() < 1e-9, "{on_ball:?}");
        assert!(crossings(&tris, 3.0, 0.0).is_empty());
    }

    #[test]
    fn faces_of_an_indexed_face_set_are_fans() {
        let s = scene(
            "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 1 0.5 1, 0 0.5 1] } \
             coordIndex [0 1 2 3 -1] } }",
        );
        let ev = evaluate(&s, 0.0, &EvalOptions::default());
        let pl = ev.placements();
        let tris = triangles(&ev, &pl, None);
        assert_eq!(tris.len(), 2);
        let y = crossings(&tris, 0.5, 0.5);
        assert!((y[0] - 0.25).abs() < 1e-9, "{y:?}");
    }
}

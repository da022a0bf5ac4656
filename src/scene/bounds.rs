//! Bounding boxes of what a scene shows, in world coordinates, at the time of an evaluation.

use super::eval::{Evaluation, Placement};
use super::math::{self, Vec3};
use super::{Builtin, FieldValue, NodeId};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: Vec3,
    pub max: Vec3,
}

impl Bounds {
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
    pub fn center(&self) -> Vec3 {
        (self.max + self.min) / 2.0
    }
    /// The box around both.
    pub fn join(&self, other: &Bounds) -> Bounds {
        Bounds { min: self.min.inf(&other.min), max: self.max.sup(&other.max) }
    }
    fn add(this: &mut Option<Bounds>, p: Vec3) {
        if !p.iter().all(|x| x.is_finite()) {
            return;
        }
        match this {
            None => *this = Some(Bounds { min: p, max: p }),
            Some(b) => {
                b.min = b.min.inf(&p);
                b.max = b.max.sup(&p);
            }
        }
    }
}

/// The corners of a primitive's local box, and the points of a point-based geometry, each given to
/// `visit` (a mesh's points are read in place, not copied).
fn local_points(ev: &Evaluation, id: NodeId, inst: &[NodeId], visit: &mut impl FnMut(Vec3)) {
    let node = ev.scene.node(id);
    let f = |n: &str| ev.resolved(id, n, inst);
    let mut corners = |h: Vec3| {
        for k in 0..8 {
            visit(Vec3::new(
                if k & 1 == 0 { -h.x } else { h.x },
                if k & 2 == 0 { -h.y } else { h.y },
                if k & 4 == 0 { -h.z } else { h.z },
            ));
        }
    };
    match node.builtin() {
        Some(Builtin::Box) => corners(math::vec3(f("size").and_then(|v| v.as_vec3()).unwrap_or([2.0; 3])) / 2.0),
        Some(Builtin::Sphere) => {
            let r = f("radius").and_then(|v| v.as_f64()).unwrap_or(1.0);
            corners(Vec3::new(r, r, r))
        }
        Some(Builtin::Cylinder) => {
            let r = f("radius").and_then(|v| v.as_f64()).unwrap_or(1.0);
            let h = f("height").and_then(|v| v.as_f64()).unwrap_or(2.0);
            corners(Vec3::new(r, h / 2.0, r))
        }
        Some(Builtin::Cone) => {
            let r = f("bottomRadius").and_then(|v| v.as_f64()).unwrap_or(1.0);
            let h = f("height").and_then(|v| v.as_f64()).unwrap_or(2.0);
            corners(Vec3::new(r, h / 2.0, r))
        }
        Some(Builtin::ElevationGrid | Builtin::Extrusion) => {
            let get = |n: &str| ev.resolved(id, n, inst).map(|v| v.into_owned());
            for p in super::grids::of(ev.scene, id, &get).map(|g| g.points).unwrap_or_default() {
                visit(p);
            }
        }
        Some(Builtin::IndexedFaceSet | Builtin::IndexedLineSet | Builtin::PointSet) => {
            let Some(coord) = f("coord").and_then(|v| v.child_nodes().first().copied()) else { return };
            if let Some(FieldValue::MVec3f(p)) = ev.resolved(coord, "point", inst).as_deref() {
                for p in p {
                    visit(math::vec3(*p));
                }
            }
        }
        _ => {}
    }
}

/// The placements under the placement `root` (itself included), or all of them for `None`.
/// Placements are in depth-first order: what is under `root` is the run after it whose parents are
/// `root` or later. Only that run is looked at, so what is worked out for each of many models costs
/// its own size, not the scene's.
pub fn under(placements: &[Placement], root: Option<usize>) -> std::ops::Range<usize> {
    match root {
        None => 0..placements.len(),
        Some(r) => {
            let mut end = r + 1;
            while end < placements.len() && placements[end].parent.is_some_and(|p| p >= r) {
                end += 1;
            }
            r..end
        }
    }
}

/// The box around every geometry placed under the placement `root` (an index into `placements`), or
/// around the whole world when `root` is `None`.
pub fn bounds(ev: &Evaluation, placements: &[Placement], root: Option<usize>) -> Option<Bounds> {
    let mut out = None;
    for q in world_points(ev, placements, root) {
        Bounds::add(&mut out, q);
    }
    out
}

/// The world positions of the points that outline every geometry placed under the placement `root`
/// (vertices of meshes, corners of primitives' boxes), or of the whole world when `root` is `None`.
pub fn world_points(ev: &Evaluation, placements: &[Placement], root: Option<usize>) -> Vec<Vec3> {
    let mut out = Vec::new();
    for p in &placements[under(placements, root)] {
        local_points(ev, p.node, &p.instances, &mut |q| out.push(math::apply(&p.world, q)));
    }
    out
}

/// The height of the lowest of [`world_points`], or `None` where nothing under `root` has a shape:
/// asked of every foot of a figure at every instant it is played, so only the height is worked out.
pub fn lowest(ev: &Evaluation, placements: &[Placement], root: Option<usize>) -> Option<f64> {
    let mut low = f64::INFINITY;
    for p in &placements[under(placements, root)] {
        let row = p.world.fixed_view::<1, 4>(1, 0).into_owned();
        local_points(ev, p.node, &p.instances, &mut |q| {
            low = low.min(row[0] * q.x + row[1] * q.y + row[2] * q.z + row[3]);
        });
    }
    low.is_finite().then_some(low)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lowest_point_is_the_lowest_of_the_world_points() {
        let (_, scene) = crate::sample::scenes::dog_kicking();
        let ev = crate::scene::eval::evaluate(&scene, 0.7, &Default::default());
        let pl = ev.placements();
        let mut shaped = 0;
        for k in 0..pl.len() {
            let all = world_points(&ev, &pl, Some(k));
            let low = all.iter().map(|p| p.y).reduce(f64::min);
            if let (Some(a), Some(b)) = (low, lowest(&ev, &pl, Some(k))) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
                shaped += 1;
            } else {
                assert_eq!(low, lowest(&ev, &pl, Some(k)));
            }
        }
        assert!(shaped > 10, "the dog has shapes: {shaped}");
    }
}

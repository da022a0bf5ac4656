//! What the preview draws, in world coordinates: the edges of every shape, the bones and joints of
//! skeletons, a ground grid and axes, IK targets. Each line carries the ink the theme colours it with.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

use crate::scene::bounds::Bounds;
use crate::scene::eval::{Evaluation, Placement};
use crate::scene::hanim::HAnim;
use crate::scene::math::{self, Vec3};
use crate::scene::{Builtin, FieldValue, NodeId, Scene};

/// What a line is, which decides its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Ink {
    Grid,
    AxisX,
    AxisY,
    AxisZ,
    Ghost,
    Geometry,
    Bone,
    Joint,
    Selected,
    Target,
}

impl Ink {
    /// In drawing order: later inks are drawn over earlier ones.
    pub const ALL: [Ink; 10] = [
        Ink::Grid,
        Ink::AxisX,
        Ink::AxisY,
        Ink::AxisZ,
        Ink::Ghost,
        Ink::Geometry,
        Ink::Bone,
        Ink::Joint,
        Ink::Selected,
        Ink::Target,
    ];
}

/// Points and the lines and dots between them, in world coordinates. Lines index points, so that a
/// point shared by many edges is projected once.
#[derive(Debug, Clone, Default)]
pub struct Wire {
    pub points: Vec<Vec3>,
    pub lines: Vec<(u32, u32, Ink)>,
    /// Points drawn as dots (joints, point sets).
    pub dots: Vec<(u32, Ink)>,
}

impl Wire {
    fn point(&mut self, p: Vec3) -> u32 {
        self.points.push(p);
        (self.points.len() - 1) as u32
    }

    pub fn line(&mut self, a: Vec3, b: Vec3, ink: Ink) {
        let (i, j) = (self.point(a), self.point(b));
        self.lines.push((i, j, ink));
    }

    pub fn dot(&mut self, p: Vec3, ink: Ink) {
        let i = self.point(p);
        self.dots.push((i, ink));
    }

    /// Another wire's lines and dots added to this one's.
    pub fn extend(&mut self, other: &Wire) {
        let base = self.points.len() as u32;
        self.points.extend_from_slice(&other.points);
        self.lines.extend(other.lines.iter().map(|(a, b, k)| (a + base, b + base, *k)));
        self.dots.extend(other.dots.iter().map(|(a, k)| (a + base, *k)));
    }

    /// Every line and dot in the ghost's ink: the original motion drawn beside the edited one.
    pub fn ghosted(mut self) -> Wire {
        self.lines.iter_mut().for_each(|l| l.2 = Ink::Ghost);
        self.dots.iter_mut().for_each(|d| d.1 = Ink::Ghost);
        self
    }

    /// The box around every point (`None` for an empty wire).
    pub fn bounds(&self) -> Option<Bounds> {
        let mut it = self.points.iter().filter(|p| p.iter().all(|x| x.is_finite()));
        let first = *it.next()?;
        let (min, max) = it.fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
        Some(Bounds { min, max })
    }

    /// The box around the lines and dots of one ink (the selection, say).
    pub fn bounds_of(&self, ink: Ink) -> Option<Bounds> {
        let ends = self.lines.iter().filter(|l| l.2 == ink).flat_map(|l| [l.0, l.1]);
        let dots = self.dots.iter().filter(|d| d.1 == ink).map(|d| d.0);
        let pts = ends.chain(dots).map(|i| self.points[i as usize]).filter(|p| p.iter().all(|x| x.is_finite()));
        pts.fold(None, |b: Option<Bounds>, p| match b {
            None => Some(Bounds { min: p, max: p }),
            Some(b) => Some(Bounds { min: b.min.inf(&p), max: b.max.sup(&p) }),
        })
    }

    /// A ground grid on y = 0 covering `around` (with a margin), in steps of a round length (1, 2 or 5
    /// times a power of ten): at most 16 steps across, however large the scene.
    pub fn grid(&mut self, around: &Bounds) {
        let size = around.size();
        let extent = size.x.max(size.z).max(1.0);
        let c = around.center();
        if !(extent.is_finite() && c.x.is_finite() && c.z.is_finite()) || extent > 1e12 {
            return;
        }
        let rough = extent / 16.0;
        let decade = 10f64.powf(rough.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * decade).find(|s| *s >= rough).unwrap_or(10.0 * decade);
        let half = (extent / 2.0 / step).ceil() as i64 + 1;
        let (cx, cz) = ((c.x / step).round(), (c.z / step).round());
        for k in -half..=half {
            let x = (cx + k as f64) * step;
            let z = (cz + k as f64) * step;
            let (z0, z1) = ((cz - half as f64) * step, (cz + half as f64) * step);
            let (x0, x1) = ((cx - half as f64) * step, (cx + half as f64) * step);
            self.line(Vec3::new(x, 0.0, z0), Vec3::new(x, 0.0, z1), Ink::Grid);
            self.line(Vec3::new(x0, 0.0, z), Vec3::new(x1, 0.0, z), Ink::Grid);
        }
    }

    /// The world axes from the origin, `length` long.
    pub fn axes(&mut self, length: f64) {
        let o = Vec3::zeros();
        self.line(o, Vec3::x() * length, Ink::AxisX);
        self.line(o, Vec3::y() * length, Ink::AxisY);
        self.line(o, Vec3::z() * length, Ink::AxisZ);
    }

    /// An IK target: a cross of three lines `size` long and a dot at its centre.
    pub fn target(&mut self, at: Vec3, size: f64) {
        let h = size / 2.0;
        for axis in [Vec3::x(), Vec3::y(), Vec3::z()] {
            self.line(at - axis * h, at + axis * h, Ink::Target);
        }
        self.dot(at, Ink::Target);
    }
}

/// A geometry's edges in its own coordinates: indices into its coordinates (which may be animated),
/// or fixed segments of a primitive or grid.
#[derive(Debug)]
enum Edges {
    Indexed { pairs: Vec<(u32, u32)>, dots: bool },
    Local(Vec<(Vec3, Vec3)>),
}

/// Segments around a circle of radius `r` in the plane y = `y`.
fn circle(r: f64, y: f64, n: usize, out: &mut Vec<(Vec3, Vec3)>) {
    let at = |k: usize| {
        let a = k as f64 / n as f64 * std::f64::consts::TAU;
        Vec3::new(r * a.cos(), y, r * a.sin())
    };
    out.extend((0..n).map(|k| (at(k), at(k + 1))));
}

/// The edges of a polygon mesh (faces closed) or of polylines, each edge once. With `points`, an edge
/// between two faces of one plane is left out: the diagonal a triangulated quad has is not an edge of
/// the object, and a box drawn with it looks like no box.
fn index_pairs(index: &[i32], closed: bool, count: usize, points: Option<&[[f32; 3]]>) -> Vec<(u32, u32)> {
    // Each edge with the face it came from.
    let mut pairs: Vec<(u32, u32, u32)> = Vec::with_capacity(index.len());
    let mut normals: Vec<Option<Vec3>> = Vec::new();
    for poly in index.split(|i| *i < 0) {
        let ok = |i: i32| (i as usize) < count;
        if poly.len() < 2 || !poly.iter().all(|i| ok(*i)) {
            continue;
        }
        let face = normals.len() as u32;
        normals.push(points.and_then(|p| newell(poly, p)));
        for w in poly.windows(2) {
            pairs.push((w[0] as u32, w[1] as u32, face));
        }
        if closed && poly.len() > 2 {
            pairs.push((poly[poly.len() - 1] as u32, poly[0] as u32, face));
        }
    }
    for p in &mut pairs {
        if p.0 > p.1 {
            (p.0, p.1) = (p.1, p.0);
        }
    }
    pairs.retain(|(a, b, _)| a != b);
    pairs.sort_unstable();
    let mut out = Vec::with_capacity(pairs.len());
    for same in pairs.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        let flat = closed
            && same.len() == 2
            && matches!((normals[same[0].2 as usize], normals[same[1].2 as usize]), (Some(n), Some(m)) if n.dot(&m) > 0.9999);
        if !flat {
            out.push((same[0].0, same[0].1));
        }
    }
    out
}

/// A polygon's unit normal by Newell's method (any winding, any number of corners); `None` if it has
/// no area.
fn newell(poly: &[i32], p: &[[f32; 3]]) -> Option<Vec3> {
    let mut n = Vec3::zeros();
    for (k, &i) in poly.iter().enumerate() {
        let a = math::vec3(p[i as usize]);
        let b = math::vec3(p[poly[(k + 1) % poly.len()] as usize]);
        n += Vec3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
    }
    n.try_normalize(1e-12)
}

/// The scene's shapes as wires, with each geometry's edges found once and kept for every later frame.
/// Made for one scene: a changed scene needs a new one.
pub struct Shapes<'s> {
    scene: &'s Scene,
    edges: RefCell<HashMap<NodeId, Option<Rc<Edges>>>>,
}

impl<'s> Shapes<'s> {
    pub fn new(scene: &'s Scene) -> Shapes<'s> {
        Shapes { scene, edges: RefCell::new(HashMap::new()) }
    }

    fn edges(&self, ev: &Evaluation, id: NodeId, inst: &[NodeId]) -> Option<Rc<Edges>> {
        // A geometry whose fields events set this frame (an ElevationGrid's heights, say) is worked out
        // afresh; an indexed one reads its animated coordinates anyway, so its edges still hold.
        let indexed = matches!(
            self.scene.node(id).builtin(),
            Some(Builtin::IndexedFaceSet | Builtin::IndexedLineSet | Builtin::PointSet)
        );
        if ev.is_changed(id) && !indexed {
            return self.make_edges(ev, id, inst).map(Rc::new);
        }
        if let Some(e) = self.edges.borrow().get(&id) {
            return e.clone();
        }
        let e = self.make_edges(ev, id, inst).map(Rc::new);
        self.edges.borrow_mut().insert(id, e.clone());
        e
    }

    fn make_edges(&self, ev: &Evaluation, id: NodeId, inst: &[NodeId]) -> Option<Edges> {
        let f = |n: &str| ev.resolved(id, n, inst);
        let num = |n: &str, d: f64| f(n).and_then(|v| v.as_f64()).unwrap_or(d);
        let b = self.scene.node(id).builtin()?;
        let mut segs = Vec::new();
        match b {
            Builtin::Box => {
                let s = math::vec3(f("size").and_then(|v| v.as_vec3()).unwrap_or([2.0; 3])) / 2.0;
                let corner = |k: usize| {
                    Vec3::new(
                        if k & 1 == 0 { -s.x } else { s.x },
                        if k & 2 == 0 { -s.y } else { s.y },
                        if k & 4 == 0 { -s.z } else { s.z },
                    )
                };
                for k in 0..8usize {
                    for bit in [1, 2, 4] {
                        if k & bit == 0 {
                            segs.push((corner(k), corner(k | bit)));
                        }
                    }
                }
            }
            Builtin::Sphere => {
                let r = num("radius", 1.0);
                circle(r, 0.0, 32, &mut segs);
                let n = segs.len();
                // The same circle turned upright twice: three great circles.
                for k in 0..n {
                    let (a, b) = segs[k];
                    segs.push((Vec3::new(a.x, a.z, 0.0), Vec3::new(b.x, b.z, 0.0)));
                    segs.push((Vec3::new(0.0, a.z, a.x), Vec3::new(0.0, b.z, b.x)));
                }
            }
            Builtin::Cylinder => {
                let (r, h) = (num("radius", 1.0), num("height", 2.0));
                circle(r, h / 2.0, 24, &mut segs);
                circle(r, -h / 2.0, 24, &mut segs);
                for k in 0..8 {
                    let a = k as f64 / 8.0 * std::f64::consts::TAU;
                    let (x, z) = (r * a.cos(), r * a.sin());
                    segs.push((Vec3::new(x, -h / 2.0, z), Vec3::new(x, h / 2.0, z)));
                }
            }
            Builtin::Cone => {
                let (r, h) = (num("bottomRadius", 1.0), num("height", 2.0));
                circle(r, -h / 2.0, 24, &mut segs);
                for k in 0..8 {
                    let a = k as f64 / 8.0 * std::f64::consts::TAU;
                    segs.push((Vec3::new(r * a.cos(), -h / 2.0, r * a.sin()), Vec3::new(0.0, h / 2.0, 0.0)));
                }
            }
            Builtin::ElevationGrid | Builtin::Extrusion => {
                let get = |n: &str| ev.resolved(id, n, inst).map(|v| v.into_owned());
                let g = crate::scene::grids::of(self.scene, id, &get)?;
                segs.extend(g.edges().into_iter().map(|(a, b)| (g.points[a as usize], g.points[b as usize])));
            }
            Builtin::IndexedFaceSet | Builtin::IndexedLineSet | Builtin::PointSet => {
                let points = self.points(ev, id, inst);
                if b == Builtin::PointSet {
                    return Some(Edges::Indexed { pairs: Vec::new(), dots: true });
                }
                let index = match f("coordIndex").as_deref() {
                    Some(FieldValue::MInt32(ix)) => ix.clone(),
                    _ => Vec::new(),
                };
                let closed = b == Builtin::IndexedFaceSet;
                let count = points.as_ref().map(|p| p.len()).unwrap_or(0);
                let pairs = index_pairs(&index, closed, count, points.as_deref());
                return Some(Edges::Indexed { pairs, dots: false });
            }
            _ => return None,
        }
        Some(Edges::Local(segs))
    }

    /// A point-based geometry's coordinates at this time.
    fn points<'e>(&self, ev: &'e Evaluation, id: NodeId, inst: &[NodeId]) -> Option<std::borrow::Cow<'e, [[f32; 3]]>> {
        let coord = ev.resolved(id, "coord", inst)?.child_nodes().first().copied()?;
        match ev.resolved(coord, "point", inst)? {
            std::borrow::Cow::Borrowed(FieldValue::MVec3f(p)) => Some(std::borrow::Cow::Borrowed(p.as_slice())),
            std::borrow::Cow::Owned(FieldValue::MVec3f(p)) => Some(std::borrow::Cow::Owned(p)),
            _ => None,
        }
    }

    /// The wire of everything placed: shapes' edges, skeletons' bones and joints. What is at or below
    /// `selected` is drawn in the selection's ink.
    pub fn wire(&self, ev: &Evaluation, placements: &[Placement], selected: Option<NodeId>) -> Wire {
        let mut w = Wire::default();
        // Placements come parents first, so one pass carries the selection down.
        let mut in_selection = vec![false; placements.len()];
        // The world position of each placement's nearest joint (itself if it is one), for bones.
        let mut joint_at: Vec<Option<u32>> = vec![None; placements.len()];
        for (k, p) in placements.iter().enumerate() {
            let parent = p.parent;
            in_selection[k] = Some(p.node) == selected || parent.is_some_and(|q| in_selection[q]);
            joint_at[k] = parent.and_then(|q| joint_at[q]);
            let node = self.scene.node(p.node);
            if node.hanim() == Some(HAnim::Joint) {
                let c = ev.resolved(p.node, "center", &p.instances).and_then(|v| v.as_vec3()).unwrap_or([0.0; 3]);
                let here = w.point(math::apply(&p.world, math::vec3(c)));
                let ink = if in_selection[k] { Ink::Selected } else { Ink::Bone };
                if let Some(up) = joint_at[k] {
                    w.lines.push((up, here, ink));
                }
                w.dots.push((here, if in_selection[k] { Ink::Selected } else { Ink::Joint }));
                joint_at[k] = Some(here);
                continue;
            }
            let Some(edges) = self.edges(ev, p.node, &p.instances) else { continue };
            let ink = if in_selection[k] { Ink::Selected } else { Ink::Geometry };
            match edges.as_ref() {
                Edges::Local(segs) => {
                    for (a, b) in segs {
                        w.line(math::apply(&p.world, *a), math::apply(&p.world, *b), ink);
                    }
                }
                Edges::Indexed { pairs, dots } => {
                    let Some(pts) = self.points(ev, p.node, &p.instances) else { continue };
                    let base = w.points.len() as u32;
                    w.points.extend(pts.iter().map(|q| math::apply(&p.world, math::vec3(*q))));
                    let n = pts.len() as u32;
                    // Coordinates animated to fewer points than the edges were found for: the edges
                    // beyond them are left out.
                    w.lines
                        .extend(pairs.iter().filter(|(a, b)| *a < n && *b < n).map(|(a, b)| (a + base, b + base, ink)));
                    if *dots {
                        w.dots.extend((0..n).map(|i| (base + i, ink)));
                    }
                }
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_has_round_steps_and_few_lines_whatever_the_size() {
        for (extent, step) in [(1.0, 0.1), (3.0, 0.2), (20.0, 2.0), (70.0, 5.0), (1e9, 1e8)] {
            let mut w = Wire::default();
            w.grid(&Bounds { min: Vec3::new(-extent / 2.0, 0.0, 0.0), max: Vec3::new(extent / 2.0, 1.0, 1.0) });
            let (a, b) = (w.points[0], w.points[4]);
            assert!(((b.x - a.x) - step).abs() < step * 1e-9, "{extent}: step {}", b.x - a.x);
            assert!(w.lines.len() <= 2 * 21, "{extent}: {} lines", w.lines.len());
        }
        let mut w = Wire::default();
        w.grid(&Bounds { min: Vec3::new(-1e300, 0.0, 0.0), max: Vec3::new(f64::INFINITY, 0.0, 0.0) });
        assert!(w.lines.is_empty());
    }

    #[test]
    fn an_extrusion_whose_spine_events_set_is_drawn_where_it_is_now() {
        // A CoordinateInterpolator bends the spine from straight up to leaning over +x.
        let p = crate::vrml::read_str(
            "#VRML V2.0 utf8\nDEF T TimeSensor { cycleInterval 2 }\n\
             DEF C CoordinateInterpolator { key [0 1] keyValue [0 0 0, 0 1 0, 0 0 0, 3 1 0] }\n\
             Shape { geometry DEF E Extrusion { crossSection [0.1 0, -0.1 0] } }\n\
             ROUTE T.fraction_changed TO C.set_fraction\nROUTE C.value_changed TO E.set_spine",
        )
        .unwrap();
        let s = &p.scene;
        let shapes = Shapes::new(s);
        let reach = |t: f64| {
            let ev = crate::scene::eval::evaluate(s, t, &Default::default());
            shapes.wire(&ev, &ev.placements(), None).bounds().unwrap().max.x
        };
        assert!(reach(0.0) < 0.2);
        assert!((reach(2.0) - 3.0).abs() < 0.2, "leaning over, not the cached first spine: {}", reach(2.0));
    }

    #[test]
    fn a_quad_mesh_has_each_edge_once() {
        // Two squares sharing an edge: 7 edges, not 8.
        let pairs = index_pairs(&[0, 1, 2, 3, -1, 1, 4, 5, 2, -1], true, 6, None);
        assert_eq!(pairs.len(), 7);
        // A line set is not closed; a bad index drops its polyline.
        assert_eq!(index_pairs(&[0, 1, 2], false, 3, None), vec![(0, 1), (1, 2)]);
        assert!(index_pairs(&[0, 9, 2], true, 3, None).is_empty());
    }

    #[test]
    fn a_flat_quad_in_two_triangles_has_no_diagonal() {
        let square = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let pairs = index_pairs(&[0, 1, 2, -1, 0, 2, 3, -1], true, 4, Some(&square));
        assert_eq!(pairs, vec![(0, 1), (0, 3), (1, 2), (2, 3)]);
        // Folded along the diagonal, it is an edge.
        let folded = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.5]];
        assert_eq!(index_pairs(&[0, 1, 2, -1, 0, 2, 3, -1], true, 4, Some(&folded)).len(), 5);
    }

    #[test]
    fn the_box_of_a_box_shape_is_its_size() {
        let p = crate::vrml::read_str(
            "#VRML V2.0 utf8\nTransform { translation 1 0 0 children Shape { geometry Box { size 2 4 6 } } }",
        )
        .unwrap();
        let ev = crate::scene::eval::evaluate(&p.scene, 0.0, &Default::default());
        let w = Shapes::new(&p.scene).wire(&ev, &ev.placements(), None);
        assert_eq!(w.lines.len(), 12);
        let b = w.bounds().unwrap();
        assert!((b.min - Vec3::new(0.0, -2.0, -3.0)).norm() < 1e-9 && (b.max - Vec3::new(2.0, 2.0, 3.0)).norm() < 1e-9);
    }
}

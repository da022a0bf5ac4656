//! The two VRML97 geometries made of a grid of points rather than listed faces: ElevationGrid (heights
//! over a regular grid) and Extrusion (a cross-section swept along a spine, VRML97 6.18). Both come out
//! as rows of points, whose neighbours along and across the rows are the edges.

use super::math::{self, Vec3};
use super::{FieldValue, Scene};

/// Points in rows: `points[r * columns + c]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub points: Vec<Vec3>,
    pub columns: usize,
}

impl Grid {
    pub fn rows(&self) -> usize {
        self.points.len().checked_div(self.columns).unwrap_or(0)
    }

    /// Each point with its right and lower neighbour, as index pairs.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let (rows, cols) = (self.rows(), self.columns);
        let mut out = Vec::with_capacity(rows * cols * 2);
        for r in 0..rows {
            for c in 0..cols {
                let k = (r * cols + c) as u32;
                if c + 1 < cols {
                    out.push((k, k + 1));
                }
                if r + 1 < rows {
                    out.push((k, k + cols as u32));
                }
            }
        }
        out
    }
}

/// Grids bigger than this are not drawn point by point (a file may claim any dimensions).
const MAX_POINTS: usize = 4_000_000;

/// An ElevationGrid's points: x and z on the grid, y its height (0 where the list is short).
pub fn elevation(get: &dyn Fn(&str) -> Option<FieldValue>) -> Option<Grid> {
    let int = |n: &str| get(n).and_then(|v| v.as_i32()).unwrap_or(0).max(0) as usize;
    let num = |n: &str| get(n).and_then(|v| v.as_f64()).unwrap_or(1.0);
    let (xd, zd) = (int("xDimension"), int("zDimension"));
    if xd == 0 || zd == 0 || xd.saturating_mul(zd) > MAX_POINTS {
        return None;
    }
    let (xs, zs) = (num("xSpacing"), num("zSpacing"));
    let heights = get("height").and_then(|v| v.as_floats()).unwrap_or_default();
    let points = (0..zd)
        .flat_map(|z| (0..xd).map(move |x| (x, z)))
        .map(|(x, z)| Vec3::new(x as f64 * xs, heights.get(z * xd + x).copied().unwrap_or(0.0) as f64, z as f64 * zs))
        .collect();
    Some(Grid { points, columns: xd })
}

/// An Extrusion's points: a row per spine point, the cross-section placed in the spine-aligned plane
/// there, scaled and turned by that point's scale and orientation (the last one given holding on).
pub fn extrusion(get: &dyn Fn(&str) -> Option<FieldValue>) -> Option<Grid> {
    let cross: Vec<[f32; 2]> = match get("crossSection") {
        Some(FieldValue::MVec2f(v)) => v,
        _ => vec![[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]],
    };
    let spine: Vec<Vec3> = match get("spine") {
        Some(FieldValue::MVec3f(v)) => v.iter().map(|p| math::vec3(*p)).collect(),
        _ => vec![Vec3::zeros(), Vec3::y()],
    };
    let scale: Vec<[f32; 2]> = match get("scale") {
        Some(FieldValue::MVec2f(v)) if !v.is_empty() => v,
        _ => vec![[1.0, 1.0]],
    };
    let orientation: Vec<[f32; 4]> = match get("orientation") {
        Some(FieldValue::MRotation(v)) if !v.is_empty() => v,
        _ => vec![[0.0, 0.0, 1.0, 0.0]],
    };
    if cross.is_empty() || spine.len() < 2 || cross.len().saturating_mul(spine.len()) > MAX_POINTS {
        return None;
    }
    let n = spine.len();
    let closed = (spine[0] - spine[n - 1]).norm() < 1e-9;
    // The spine's neighbours of point i, wrapping round on a closed spine.
    let around = |i: usize| -> (Vec3, Vec3) {
        let prev = if i > 0 {
            spine[i - 1]
        } else if closed {
            spine[n - 2]
        } else {
            spine[0]
        };
        let next = if i + 1 < n {
            spine[i + 1]
        } else if closed {
            spine[1]
        } else {
            spine[n - 1]
        };
        (prev, next)
    };
    let ys: Vec<Vec3> = (0..n)
        .map(|i| {
            let (prev, next) = around(i);
            (next - prev).try_normalize(1e-12).unwrap_or_else(Vec3::y)
        })
        .collect();
    let mut zs: Vec<Option<Vec3>> = (0..n)
        .map(|i| {
            let (prev, next) = around(i);
            (next - spine[i]).cross(&(prev - spine[i])).try_normalize(1e-12)
        })
        .collect();
    // Where the spine is straight the plane is undefined: the first defined one serves the points
    // before it, and each later one the points after it (VRML97 6.18.2); a spine straight throughout
    // takes the plane that turns +y onto it.
    let first = zs.iter().flatten().next().copied().unwrap_or_else(|| {
        let turn = nalgebra::UnitQuaternion::rotation_between(&Vec3::y(), &ys[0])
            .unwrap_or_else(nalgebra::UnitQuaternion::identity);
        turn * Vec3::z()
    });
    let mut last = first;
    for z in zs.iter_mut() {
        let mut here = z.unwrap_or(last);
        // Consecutive planes more than a right angle apart are the same plane seen from behind.
        if here.dot(&last) < 0.0 {
            here = -here;
        }
        *z = Some(here);
        last = here;
    }
    let mut points = Vec::with_capacity(n * cross.len());
    for i in 0..n {
        let (y, z) = (ys[i], zs[i].unwrap_or(first));
        let x = y.cross(&z);
        let s = scale[i.min(scale.len() - 1)];
        let turn = math::quat(orientation[i.min(orientation.len() - 1)]);
        for c in &cross {
            let local = turn * Vec3::new(c[0] as f64 * s[0] as f64, 0.0, c[1] as f64 * s[1] as f64);
            points.push(spine[i] + x * local.x + y * local.y + z * local.z);
        }
    }
    Some(Grid { points, columns: cross.len() })
}

/// The grid of a geometry node of either kind, its fields read through `get`.
pub fn of(scene: &Scene, id: super::NodeId, get: &dyn Fn(&str) -> Option<FieldValue>) -> Option<Grid> {
    match scene.node(id).builtin()? {
        super::Builtin::ElevationGrid => elevation(get),
        super::Builtin::Extrusion => extrusion(get),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fields(text: &str) -> (Scene, super::super::NodeId) {
        let p = crate::vrml::read_str(&format!("#VRML V2.0 utf8\nShape {{ geometry DEF G {text} }}")).unwrap();
        let id = p.scene.find_def("G").unwrap();
        (p.scene, id)
    }

    fn grid(text: &str) -> Grid {
        let (scene, id) = fields(text);
        of(&scene, id, &|n| scene.field_value(id, n).map(|v| v.into_owned())).unwrap()
    }

    #[test]
    fn an_elevation_grid_stands_on_its_heights() {
        let g = grid("ElevationGrid { xDimension 3 zDimension 2 xSpacing 0.5 zSpacing 2 height [0 1 2 3 4 5] }");
        assert_eq!((g.rows(), g.columns), (2, 3));
        assert_eq!(g.points[5], Vec3::new(1.0, 5.0, 2.0));
        // 2 × 2 across the rows, 3 along the columns.
        assert_eq!(g.edges().len(), 7);
    }

    #[test]
    fn the_default_extrusion_is_a_unit_box_along_y() {
        let g = grid("Extrusion { }");
        assert_eq!((g.rows(), g.columns), (2, 5));
        for p in &g.points {
            assert!((p.x.abs() - 1.0).abs() < 1e-9 && (p.z.abs() - 1.0).abs() < 1e-9, "{p:?}");
        }
        assert_eq!(g.points[5].y, 1.0);
    }

    #[test]
    fn a_bent_spine_turns_the_cross_section_with_it() {
        // Up, then along +x: at the end the section stands across x.
        let g = grid("Extrusion { spine [0 0 0, 0 1 0, 1 1 0] crossSection [0.1 0, -0.1 0] scale [1 1, 1 1, 2 2] }");
        let (a, b) = (g.points[4], g.points[5]);
        assert!((a.x - 1.0).abs() < 1e-9 && (b.x - 1.0).abs() < 1e-9, "{a:?} {b:?}");
        assert!(((a - b).norm() - 0.4).abs() < 1e-6, "scaled twice: {}", (a - b).norm());
    }

    #[test]
    fn claimed_dimensions_beyond_reason_draw_nothing() {
        let (scene, id) = fields("ElevationGrid { xDimension 100000 zDimension 100000 }");
        assert!(of(&scene, id, &|n| scene.field_value(id, n).map(|v| v.into_owned())).is_none());
    }
}

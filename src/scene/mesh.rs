//! Small meshes made in code: bones of skeletons and the shapes of the sample library.

use super::build::{Builder, v};
use super::{FieldValue, NodeId};

/// An indexed triangle mesh.
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    pub points: Vec<[f32; 3]>,
    pub faces: Vec<[i32; 3]>,
}

impl Mesh {
    pub fn append(&mut self, other: &Mesh) {
        let base = self.points.len() as i32;
        self.points.extend_from_slice(&other.points);
        self.faces.extend(other.faces.iter().map(|f| [f[0] + base, f[1] + base, f[2] + base]));
    }

    /// A `Shape` holding this mesh as an IndexedFaceSet, with a diffuse colour.
    pub fn shape(&self, b: &mut Builder, color: [f64; 3]) -> NodeId {
        let coord = b.node("Coordinate", None, vec![("point", FieldValue::MVec3f(self.points.clone()))]);
        let index: Vec<i32> = self.faces.iter().flat_map(|f| [f[0], f[1], f[2], -1]).collect();
        let ifs = b.node(
            "IndexedFaceSet",
            None,
            vec![("coord", v::node(coord)), ("coordIndex", FieldValue::MInt32(index)), ("creaseAngle", v::float(0.5))],
        );
        let mat = b.node("Material", None, vec![("diffuseColor", v::color(color[0], color[1], color[2]))]);
        let app = b.node("Appearance", None, vec![("material", v::node(mat))]);
        b.node("Shape", None, vec![("appearance", v::node(app)), ("geometry", v::node(ifs))])
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Two unit vectors perpendicular to `d` and to each other.
fn basis(d: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let n = norm(d).max(1e-12);
    let d = [d[0] / n, d[1] / n, d[2] / n];
    let helper = if d[1].abs() < 0.9 { [0.0, 1.0, 0.0] } else { [1.0, 0.0, 0.0] };
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let u = cross(d, helper);
    let un = norm(u);
    let u = [u[0] / un, u[1] / un, u[2] / un];
    (u, cross(d, u))
}

/// A bone from `a` to `b`: an elongated octahedron, widest a fifth of the way along.
pub fn bone(a: [f64; 3], b: [f64; 3], radius: f64) -> Mesh {
    let d = sub(b, a);
    if norm(d) < 1e-9 {
        return Mesh::default();
    }
    let (u, w) = basis(d);
    let m = [a[0] + d[0] * 0.2, a[1] + d[1] * 0.2, a[2] + d[2] * 0.2];
    let ring = |k: usize| {
        let (s, c) = (k as f64 * std::f64::consts::FRAC_PI_2).sin_cos();
        let p = [
            m[0] + (u[0] * c + w[0] * s) * radius,
            m[1] + (u[1] * c + w[1] * s) * radius,
            m[2] + (u[2] * c + w[2] * s) * radius,
        ];
        [p[0] as f32, p[1] as f32, p[2] as f32]
    };
    let f = |p: [f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
    Mesh {
        points: vec![f(a), f(b), ring(0), ring(1), ring(2), ring(3)],
        faces: vec![[0, 3, 2], [0, 4, 3], [0, 5, 4], [0, 2, 5], [1, 2, 3], [1, 3, 4], [1, 4, 5], [1, 5, 2]],
    }
}

/// An axis-aligned box centred at `c` with full sizes `s`.
pub fn cuboid(c: [f64; 3], s: [f64; 3]) -> Mesh {
    let h = [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0];
    let mut points = Vec::new();
    for k in 0..8 {
        let sx = if k & 1 == 0 { -1.0 } else { 1.0 };
        let sy = if k & 2 == 0 { -1.0 } else { 1.0 };
        let sz = if k & 4 == 0 { -1.0 } else { 1.0 };
        points.push([(c[0] + sx * h[0]) as f32, (c[1] + sy * h[1]) as f32, (c[2] + sz * h[2]) as f32]);
    }
    let faces = vec![
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    Mesh { points, faces }
}

/// A limb segment between two points: a box-ish prism of half-width `r` (for the sample figures).
pub fn limb(a: [f64; 3], b: [f64; 3], r: f64) -> Mesh {
    let d = sub(b, a);
    if norm(d) < 1e-9 {
        return Mesh::default();
    }
    let (u, w) = basis(d);
    let mut points = Vec::new();
    for end in [a, b] {
        for k in 0..6 {
            let (s, c) = (k as f64 * std::f64::consts::PI / 3.0).sin_cos();
            points.push([
                (end[0] + (u[0] * c + w[0] * s) * r) as f32,
                (end[1] + (u[1] * c + w[1] * s) * r) as f32,
                (end[2] + (u[2] * c + w[2] * s) * r) as f32,
            ]);
        }
    }
    let mut faces = Vec::new();
    for k in 0..6 {
        let n = (k + 1) % 6;
        faces.push([k, n, 6 + n]);
        faces.push([k, 6 + n, 6 + k]);
    }
    for k in 1..5 {
        faces.push([0, k + 1, k]);
        faces.push([6, 6 + k, 6 + k + 1]);
    }
    Mesh { points, faces }
}

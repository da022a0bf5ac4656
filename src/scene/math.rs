//! Rotations and transforms as VRML97 defines them, on nalgebra, in f64.

use nalgebra::{Matrix4, Quaternion, Unit, UnitQuaternion, Vector3};

pub type Mat4 = Matrix4<f64>;
pub type Vec3 = Vector3<f64>;

pub fn vec3(a: [f32; 3]) -> Vec3 {
    Vec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// An SFRotation as a unit quaternion; a zero axis is no rotation (as browsers read it).
pub fn quat(r: [f32; 4]) -> UnitQuaternion<f64> {
    let axis = vec3([r[0], r[1], r[2]]);
    let n = axis.norm();
    if n < 1e-12 || !n.is_finite() || !r[3].is_finite() {
        return UnitQuaternion::identity();
    }
    UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis / n), r[3] as f64)
}

/// A unit quaternion as an SFRotation (axis, angle in [0, π]); no rotation is `0 0 1 0`.
pub fn rotation(q: &UnitQuaternion<f64>) -> [f32; 4] {
    match q.axis_angle() {
        Some((axis, angle)) => [axis.x as f32, axis.y as f32, axis.z as f32, angle as f32],
        None => [0.0, 0.0, 1.0, 0.0],
    }
}

/// Spherical interpolation along the shortest arc (VRML97 6.32). Unlike nalgebra's `slerp` it is defined
/// for opposite rotations too, so it never panics.
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    let qa = a.quaternion();
    let mut qb = *b.quaternion();
    let mut dot = qa.dot(&qb);
    if dot < 0.0 {
        qb = -qb;
        dot = -dot;
    }
    let q: Quaternion<f64> = if dot > 0.9995 {
        qa * (1.0 - t) + qb * t
    } else {
        let theta = dot.clamp(-1.0, 1.0).acos();
        let s = theta.sin();
        qa * (((1.0 - t) * theta).sin() / s) + qb * ((t * theta).sin() / s)
    };
    if q.norm() < 1e-12 { *a } else { UnitQuaternion::new_normalize(q) }
}

pub fn translation(v: Vec3) -> Mat4 {
    Mat4::new_translation(&v)
}

/// The matrix of a Transform: T × C × R × SR × S × −SR × −C (VRML97 6.52).
///
/// Made as its linear part L = R × SR × S × −SR and its translation T + C − L·C rather than as seven
/// products of 4 × 4 matrices: every node of a model is placed so each frame, and a Transform that
/// does not scale (nearly all) needs its rotation alone.
pub fn transform_matrix(t: [f32; 3], c: [f32; 3], r: [f32; 4], s: [f32; 3], so: [f32; 4]) -> Mat4 {
    let c = vec3(c);
    let mut linear = quat(r).to_rotation_matrix().into_inner();
    if s != [1.0; 3] {
        let sr = quat(so).to_rotation_matrix().into_inner();
        linear = linear * sr * nalgebra::Matrix3::from_diagonal(&vec3(s)) * sr.transpose();
    }
    let mut m = linear.to_homogeneous();
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&(vec3(t) + c - linear * c));
    m
}

/// Where the affine map `m` takes point `p` (the transforms here have no projective part, so none is
/// divided out).
pub fn apply(m: &Mat4, p: Vec3) -> Vec3 {
    m.fixed_view::<3, 3>(0, 0) * p + m.fixed_view::<3, 1>(0, 3)
}

/// The fields of a Transform (translation, rotation, scale, scaleOrientation; no center) whose matrix
/// is `m`, an affine map without reflection: the polar decomposition L = R·P of its linear part, with
/// P = SO·S·SOᵀ. `None` for a map that flattens or mirrors space, which no Transform makes.
#[allow(clippy::type_complexity)]
pub fn decompose(m: &Mat4) -> Option<([f32; 3], [f32; 4], [f32; 3], [f32; 4])> {
    let l: nalgebra::Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    // Not finite, nalgebra's SVD would iterate for ever.
    if !l.iter().all(|v| v.is_finite()) || l.determinant() <= 1e-12 {
        return None;
    }
    let svd = l.try_svd(true, true, f64::EPSILON, 10_000)?;
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut v = vt.transpose();
    let r = u * vt;
    // P = V Σ Vᵀ is the same with a column of V negated: make V a rotation.
    if v.determinant() < 0.0 {
        v.column_mut(0).neg_mut();
    }
    let to_q = |x: nalgebra::Matrix3<f64>| {
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(x))
    };
    let s = svd.singular_values;
    let t = m.fixed_view::<3, 1>(0, 3);
    Some((
        [t[0] as f32, t[1] as f32, t[2] as f32],
        rotation(&to_q(r)),
        [s[0] as f32, s[1] as f32, s[2] as f32],
        rotation(&to_q(v)),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decomposed_transform_makes_the_same_matrix() {
        // A rotated, non-uniformly scaled frame inside another rotated one: a sheared matrix, which
        // only a scaleOrientation can give back.
        let inner =
            transform_matrix([0.5, 0.0, -1.0], [0.0; 3], [1.0, 0.0, 0.0, 0.7], [2.0, 0.5, 1.0], [0.0, 0.0, 1.0, 0.0]);
        let outer = transform_matrix([-0.75, 0.0, 0.5], [0.0; 3], [0.0, 1.0, 0.0, 2.5], [0.6; 3], [0.0, 0.0, 1.0, 0.0]);
        for m in [Mat4::identity(), outer, outer * inner] {
            let (t, r, s, so) = decompose(&m).unwrap();
            let back = transform_matrix(t, [0.0; 3], r, s, so);
            assert!((back - m).norm() < 1e-5, "{m} vs {back}");
        }
        let mirror = Mat4::new_nonuniform_scaling(&Vec3::new(-1.0, 1.0, 1.0));
        assert!(decompose(&mirror).is_none());
    }

    #[test]
    fn slerp_is_total_and_shortest() {
        let a = quat([0.0, 1.0, 0.0, 0.0]);
        let b = quat([0.0, 1.0, 0.0, std::f32::consts::PI]);
        let m = slerp(&a, &b, 0.5);
        assert!((m.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
        // 350° is reached the short way, through 355°, not through 175°.
        let c = quat([0.0, 1.0, 0.0, 350f32.to_radians()]);
        let h = slerp(&a, &c, 0.5);
        assert!((h.angle() - 5f64.to_radians()).abs() < 1e-5);
    }

    #[test]
    fn a_transform_is_the_product_vrml97_defines() {
        // T × C × R × SR × S × −SR × −C, multiplied out as the specification writes it.
        let product = |t: [f32; 3], c: [f32; 3], r: [f32; 4], s: [f32; 3], so: [f32; 4]| {
            let c = vec3(c);
            translation(vec3(t))
                * translation(c)
                * quat(r).to_homogeneous()
                * quat(so).to_homogeneous()
                * Mat4::new_nonuniform_scaling(&vec3(s))
                * quat(so).inverse().to_homogeneous()
                * translation(-c)
        };
        let cases = [
            ([0.0; 3], [0.0; 3], [0.0, 0.0, 1.0, 0.0], [1.0; 3], [0.0, 0.0, 1.0, 0.0]),
            ([1.0, -2.0, 0.5], [0.3, 0.9, -0.1], [0.2, 1.0, -0.4, 1.3], [1.0; 3], [1.0, 0.0, 0.0, 0.4]),
            ([0.1, 0.2, 0.3], [0.5, 0.0, -0.5], [1.0, 1.0, 0.0, -2.2], [2.0, 0.5, 0.75], [0.0, 1.0, 1.0, 0.9]),
            ([0.0; 3], [1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 1.0], [0.6, 0.6, 0.6], [0.0, 0.0, 0.0, 0.0]),
        ];
        for (t, c, r, sc, so) in cases {
            let (fast, slow) = (transform_matrix(t, c, r, sc, so), product(t, c, r, sc, so));
            assert!((fast - slow).norm() < 1e-12, "{fast} vs {slow}");
            let p = Vec3::new(0.7, -1.1, 2.3);
            let q = slow.transform_point(&nalgebra::Point3::from(p)).coords;
            assert!((apply(&fast, p) - q).norm() < 1e-12);
        }
    }

    #[test]
    fn transform_order() {
        let m = transform_matrix(
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0, std::f32::consts::FRAC_PI_2],
            [1.0; 3],
            [0.0, 0.0, 1.0, 0.0],
        );
        // The point (1,1,0) is 1 right of the centre (0,1,0); a quarter turn about z puts it 1 above it.
        let p = apply(&m, Vec3::new(1.0, 1.0, 0.0));
        assert!((p - Vec3::new(1.0, 2.0, 0.0)).norm() < 1e-6, "{p}");
    }
}

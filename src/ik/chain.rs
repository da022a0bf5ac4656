//! A kinematic chain: the joints from a root to an end effector, each with rotational degrees of freedom
//! about its parent frame's axes, with forward kinematics and the analytic Jacobian.

use nalgebra::{DMatrix, Matrix4, Point3, Unit, UnitQuaternion, Vector3};

use crate::scene::eval::{Evaluation, Placement};
use crate::scene::hanim::HAnim;
use crate::scene::math;
use crate::scene::{Builtin, NodeId};

/// One joint of a chain. Its frame is `parent frame × pre × R × post`: `pre` holds every fixed transform
/// from the previous joint (translation, center), `R` is the joint's own rotation, `post` what follows
/// the rotation (scale, the inverse center).
#[derive(Debug, Clone)]
pub struct Link {
    pub node: NodeId,
    pub name: String,
    pub pre: Matrix4<f64>,
    pub rotation: UnitQuaternion<f64>,
    pub post: Matrix4<f64>,
    /// Which of the parent frame's axes x, y, z the joint may turn about.
    pub axes: [bool; 3],
    /// Lower and upper limits of the rotation, as angles about x, y, z (H-Anim llimit / ulimit).
    pub limits: Option<([f64; 3], [f64; 3])>,
}

impl Link {
    pub fn dof(&self) -> usize {
        self.axes.iter().filter(|a| **a).count()
    }
}

#[derive(Debug, Clone)]
pub struct Chain {
    /// The world transform of the chain root's parent.
    pub base: Matrix4<f64>,
    pub links: Vec<Link>,
    /// The end effector, in the last link's frame.
    pub effector: Vector3<f64>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    #[error("{end} is not below {root} in the scene graph")]
    NotBelow { root: String, end: String },
    #[error("no joint named {name}{}", suggestion.as_ref().map(|s| format!("; did you mean {s}?")).unwrap_or_default())]
    NoJoint { name: String, suggestion: Option<String> },
    #[error("the chain from {root} to {end} has no joint that can turn")]
    Rigid { root: String, end: String },
}

fn is_joint(ev: &Evaluation, id: NodeId) -> bool {
    let n = ev.scene.node(id);
    n.hanim() == Some(HAnim::Joint) || n.builtin() == Some(Builtin::Transform)
}

impl Chain {
    pub fn dof(&self) -> usize {
        self.links.iter().map(Link::dof).sum()
    }

    /// The chain from `root` down to `end` (both joints or Transforms), as placed in `placements`, with
    /// the effector at the end joint's center (plus `tip`, in its frame).
    pub fn between(
        ev: &Evaluation,
        placements: &[Placement],
        root: NodeId,
        end: NodeId,
        tip: Vector3<f64>,
    ) -> Result<Chain, ChainError> {
        let name = |id: NodeId| ev.scene.node(id).label().unwrap_or("?").to_string();
        let end_k = placements
            .iter()
            .position(|p| p.node == end)
            .ok_or_else(|| ChainError::NotBelow { root: name(root), end: name(end) })?;
        // Walk up from the end to the root, collecting the placements on the way.
        let mut path = vec![end_k];
        let mut k = end_k;
        while placements[k].node != root {
            k = placements[k].parent.ok_or_else(|| ChainError::NotBelow { root: name(root), end: name(end) })?;
            path.push(k);
        }
        path.reverse();
        let root_k = path[0];
        let base = placements[root_k].parent.map(|p| placements[p].world).unwrap_or_else(Matrix4::identity);
        let mut links: Vec<Link> = Vec::new();
        let mut pending: Matrix4<f64> = Matrix4::identity();
        for &k in &path {
            let p = &placements[k];
            let id = p.node;
            if !is_joint(ev, id) {
                // Grouping nodes between joints: their transform is fixed.
                let parent_world = p.parent.map(|q| placements[q].world).unwrap_or_else(Matrix4::identity);
                pending *= parent_world.try_inverse().unwrap_or_else(Matrix4::identity) * p.world;
                continue;
            }
            let get3 = |n: &str, d: [f32; 3]| ev.resolved(id, n, &p.instances).and_then(|v| v.as_vec3()).unwrap_or(d);
            let get_r = |n: &str| {
                ev.resolved(id, n, &p.instances).and_then(|v| v.as_rotation()).unwrap_or([0.0, 0.0, 1.0, 0.0])
            };
            let t = math::vec3(get3("translation", [0.0; 3]));
            let c = math::vec3(get3("center", [0.0; 3]));
            let so = math::quat(get_r("scaleOrientation"));
            let s = math::vec3(get3("scale", [1.0; 3]));
            let pre = pending * math::translation(t) * math::translation(c);
            let post = so.to_homogeneous()
                * Matrix4::new_nonuniform_scaling(&s)
                * so.inverse().to_homogeneous()
                * math::translation(-c);
            let floats = |n: &str| ev.resolved(id, n, &p.instances).and_then(|v| v.as_floats()).unwrap_or_default();
            let (lo, hi) = (floats("llimit"), floats("ulimit"));
            let limits = (lo.len() == 3 && hi.len() == 3)
                .then(|| ([lo[0] as f64, lo[1] as f64, lo[2] as f64], [hi[0] as f64, hi[1] as f64, hi[2] as f64]));
            // An axis whose lower and upper limits meet is fixed.
            let axes = match limits {
                Some((l, u)) => [l[0] < u[0], l[1] < u[1], l[2] < u[2]],
                None => [true; 3],
            };
            links.push(Link {
                node: id,
                name: ev
                    .scene
                    .node(id)
                    .field("name")
                    .and_then(|v| v.as_str())
                    .map(str::to_string)
                    .unwrap_or_else(|| name(id)),
                pre,
                rotation: math::quat(get_r("rotation")),
                post,
                axes,
                limits,
            });
            pending = Matrix4::identity();
        }
        // The end is a joint; its center is where the effector sits.
        let end_center = math::vec3(
            ev.resolved(end, "center", &placements[end_k].instances).and_then(|v| v.as_vec3()).unwrap_or([0.0; 3]),
        );
        let effector = end_center + tip;
        // An effector at the end joint's own pivot is not moved by that joint's turning.
        if tip == Vector3::zeros()
            && let Some(last) = links.last_mut()
        {
            last.axes = [false; 3];
        }
        let chain = Chain { base, links, effector };
        if chain.dof() == 0 {
            return Err(ChainError::Rigid { root: name(root), end: name(end) });
        }
        Ok(chain)
    }

    /// World frames of the links (each after its rotation) and the effector's world position.
    pub fn forward(&self) -> (Vec<Matrix4<f64>>, Vector3<f64>) {
        let mut frames = Vec::with_capacity(self.links.len());
        let mut m = self.base;
        for l in &self.links {
            m = m * l.pre * l.rotation.to_homogeneous() * l.post;
            frames.push(m);
        }
        let e = m.transform_point(&Point3::from(self.effector)).coords;
        (frames, e)
    }

    /// Each link's pivot (world position of its center) and the world directions of its parent frame's
    /// axes, about which its degrees of freedom turn.
    pub fn pivots(&self) -> Vec<(Vector3<f64>, [Vector3<f64>; 3])> {
        let mut out = Vec::with_capacity(self.links.len());
        let mut m = self.base;
        for l in &self.links {
            let before = m * l.pre;
            let pivot = before.transform_point(&Point3::origin()).coords;
            let r = before.fixed_view::<3, 3>(0, 0).into_owned();
            let axes = [0, 1, 2].map(|k| {
                let a: Vector3<f64> = r.column(k).into_owned();
                a.try_normalize(1e-12).unwrap_or(a)
            });
            out.push((pivot, axes));
            m = before * l.rotation.to_homogeneous() * l.post;
        }
        out
    }

    /// The analytic position Jacobian (3 × dof) of the point `at` carried by link `upto` (or the
    /// effector): column (a × (p − pivot)) for each free axis a.
    pub fn jacobian_of(&self, upto: usize, point: Vector3<f64>) -> DMatrix<f64> {
        let mut j = DMatrix::zeros(3, self.dof());
        let mut col = 0;
        for (k, (l, (pivot, axes))) in self.links.iter().zip(self.pivots()).enumerate() {
            for (a, free) in axes.iter().zip(l.axes) {
                if !free {
                    continue;
                }
                if k <= upto {
                    let c = a.cross(&(point - pivot));
                    j.set_column(col, &c);
                }
                col += 1;
            }
        }
        j
    }

    pub fn jacobian(&self) -> DMatrix<f64> {
        self.effector_and_jacobian().1
    }

    /// The effector's world position and its Jacobian, from one pass down the chain (the solver's hot
    /// path).
    pub fn effector_and_jacobian(&self) -> (Vector3<f64>, DMatrix<f64>) {
        let mut pivots: Vec<(Vector3<f64>, nalgebra::Matrix3<f64>)> = Vec::with_capacity(self.links.len());
        let mut m = self.base;
        for l in &self.links {
            let before = m * l.pre;
            pivots.push((before.fixed_view::<3, 1>(0, 3).into_owned(), before.fixed_view::<3, 3>(0, 0).into_owned()));
            m = before * l.rotation.to_homogeneous() * l.post;
        }
        let e = m.transform_point(&Point3::from(self.effector)).coords;
        let mut j = DMatrix::zeros(3, self.dof());
        let mut col = 0;
        for (l, (pivot, r)) in self.links.iter().zip(&pivots) {
            let arm = e - pivot;
            for (k, free) in l.axes.iter().enumerate() {
                if *free {
                    let a: Vector3<f64> = r.column(k).into_owned();
                    let a = a.try_normalize(1e-12).unwrap_or(a);
                    j.fixed_view_mut::<3, 1>(0, col).copy_from(&a.cross(&arm));
                    col += 1;
                }
            }
        }
        (e, j)
    }

    /// The effector frame's world orientation.
    pub fn effector_rotation(&self) -> UnitQuaternion<f64> {
        let (frames, _) = self.forward();
        let m = frames.last().copied().unwrap_or(self.base);
        let r: nalgebra::Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        UnitQuaternion::from_matrix(&r)
    }

    /// The full Jacobian (6 × dof): the position rows, then the orientation rows (each free axis turns
    /// the effector frame about itself), for tasks that also aim the end effector.
    pub fn jacobian_with_orientation(&self) -> DMatrix<f64> {
        let (_, jp) = self.effector_and_jacobian();
        let mut j = DMatrix::zeros(6, self.dof());
        j.view_mut((0, 0), (3, self.dof())).copy_from(&jp);
        let mut col = 0;
        for (l, (_, axes)) in self.links.iter().zip(self.pivots()) {
            for (a, free) in axes.iter().zip(l.axes) {
                if free {
                    j.fixed_view_mut::<3, 1>(3, col).copy_from(a);
                    col += 1;
                }
            }
        }
        j
    }

    /// How far the chain reaches: from its first pivot through each next one to the effector.
    pub fn length(&self) -> f64 {
        let pivots = self.pivots();
        let mut points: Vec<Vector3<f64>> = pivots.iter().map(|p| p.0).collect();
        points.push(self.forward().1);
        points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// World position of link `k`'s pivot.
    pub fn pivot(&self, k: usize) -> Vector3<f64> {
        self.pivots()[k].0
    }

    /// Turns the links by `dtheta` (one angle per free axis, in the order of [`Chain::jacobian`]).
    pub fn apply(&mut self, dtheta: &[f64]) {
        let mut col = 0;
        for l in &mut self.links {
            let mut q = UnitQuaternion::identity();
            for (k, free) in l.axes.iter().enumerate() {
                if !*free {
                    continue;
                }
                let axis = Unit::new_unchecked(match k {
                    0 => Vector3::x(),
                    1 => Vector3::y(),
                    _ => Vector3::z(),
                });
                q = UnitQuaternion::from_axis_angle(&axis, dtheta.get(col).copied().unwrap_or(0.0)) * q;
                col += 1;
            }
            // The axes are the parent frame's: the turn comes before the joint's own rotation.
            l.rotation = q * l.rotation;
        }
    }

    pub fn rotations(&self) -> Vec<UnitQuaternion<f64>> {
        self.links.iter().map(|l| l.rotation).collect()
    }

    pub fn set_rotations(&mut self, r: &[UnitQuaternion<f64>]) {
        for (l, q) in self.links.iter_mut().zip(r) {
            l.rotation = *q;
        }
    }
}

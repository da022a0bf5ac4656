//! A motion of one skeleton played by another (refs [11, 12] of the paper): each mapped joint is turned so
//! that its bone points where the source bone points (which also makes up for a different rest pose, a
//! T-pose against arms down), and the root's path is scaled by the ratio of leg lengths.

use std::collections::HashMap;

use nalgebra::{UnitQuaternion, Vector3};

use super::Mapping;
use crate::scene::attach::{def_names, unique_name};
use crate::scene::eval::{EvalOptions, evaluate};
use crate::scene::hanim::{self, JointRef};
use crate::scene::math;
use crate::scene::motion::Motion;
use crate::scene::{Builtin, Field, FieldValue, Node, NodeId, NodeKind, Scene, Statement};

struct Skeleton {
    joints: Vec<JointRef>,
    rest: Vec<Vector3<f64>>,
}

impl Skeleton {
    fn of(scene: &Scene) -> Skeleton {
        let root = hanim::humanoids(scene).into_iter().next();
        let joints: Vec<JointRef> = match root {
            Some(h) => hanim::joints_under(scene, h),
            None => scene.roots().into_iter().flat_map(|r| hanim::joints_under(scene, r)).collect(),
        };
        let rest = joints
            .iter()
            .map(|j| math::vec3(scene.field_value(j.node, "center").and_then(|v| v.as_vec3()).unwrap_or([0.0; 3])))
            .collect();
        Skeleton { joints, rest }
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The rest direction of joint k's bone: toward its first child, else away from its parent.
    fn bone(&self, k: usize) -> Option<Vector3<f64>> {
        let child = self.joints.iter().position(|j| j.parent == Some(k));
        let d = match (child, self.joints[k].parent) {
            (Some(c), _) => self.rest[c] - self.rest[k],
            (None, Some(p)) => self.rest[k] - self.rest[p],
            _ => return None,
        };
        d.try_normalize(1e-9)
    }

    fn length(&self, names: &[&str]) -> Option<f64> {
        let ks: Vec<usize> = names.iter().map(|n| self.index(n)).collect::<Option<_>>()?;
        Some(ks.windows(2).map(|w| (self.rest[w[1]] - self.rest[w[0]]).norm()).sum())
    }
}

/// What came of a transfer.
#[derive(Debug, Clone)]
pub struct Transferred {
    pub scene: Scene,
    /// The new TimeSensor in the target scene.
    pub sensor: NodeId,
    /// Target leg length over source leg length, applied to the root's path.
    pub scale: f64,
}

fn leg(s: &Skeleton, mapping: &Mapping, source_side: bool) -> Option<f64> {
    // The target's names are H-Anim-like; the source's are found through the mapping.
    let names = ["l_hip", "l_knee", "l_ankle"];
    if source_side {
        let src: Vec<String> = names
            .iter()
            .map(|t| mapping.pairs.iter().find(|p| p.target == *t).map(|p| p.source.clone()))
            .collect::<Option<_>>()?;
        s.length(&src.iter().map(String::as_str).collect::<Vec<_>>())
    } else {
        s.length(&names)
    }
}

/// Plays motion `m` of `source` on the skeleton of `target` through `mapping`, sampled at the motion's
/// keys and `fps`; returns `target` with the new motion's nodes and ROUTEs.
pub fn transfer(source: &Scene, m: &Motion, target: &Scene, mapping: &Mapping, fps: f64) -> Transferred {
    let s = Skeleton::of(source);
    let t = Skeleton::of(target);
    // Rest alignment of each mapped target joint: turning its bone onto the source bone.
    let mut align: HashMap<usize, (usize, UnitQuaternion<f64>)> = HashMap::new();
    for p in &mapping.pairs {
        let (Some(si), Some(ti)) = (s.index(&p.source), t.index(&p.target)) else { continue };
        let a = match (t.joints[ti].parent, t.bone(ti), s.bone(si)) {
            (Some(_), Some(bt), Some(bs)) => UnitQuaternion::rotation_between(&bt, &bs).unwrap_or_else(|| {
                // Opposite bones: half a turn about any axis across them.
                let axis = if bt.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
                UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(bt.cross(&axis)), std::f64::consts::PI)
            }),
            _ => UnitQuaternion::identity(),
        };
        align.insert(ti, (si, a));
    }
    let scale = match (leg(&t, mapping, false), leg(&s, mapping, true)) {
        (Some(lt), Some(ls)) if ls > 1e-9 => lt / ls,
        _ => 1.0,
    };
    let n = ((m.duration * fps).ceil() as usize).clamp(2, 10_000);
    let mut fr: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
    fr.extend(m.key_fractions(source).iter().map(|k| *k as f64).filter(|k| (0.0..=1.0).contains(k)));
    fr.sort_by(f64::total_cmp);
    fr.dedup_by(|a, b| (*a - *b).abs() < 1e-6);

    // Heights are carried hip to hip and foot to foot: skeletons put their roots in different places.
    let src_of = |t_name: &str| mapping.pairs.iter().find(|p| p.target == t_name).and_then(|p| s.index(&p.source));
    let src_hips: Vec<usize> = ["l_hip", "r_hip"].iter().filter_map(|n| src_of(n)).collect();
    let src_feet: Vec<usize> = ["l_ankle", "r_ankle"].iter().filter_map(|n| src_of(n)).collect();
    let tgt_hips: Vec<usize> = ["l_hip", "r_hip"].iter().filter_map(|n| t.index(n)).collect();
    let tgt_feet: Vec<usize> = ["l_ankle", "r_ankle"].iter().filter_map(|n| t.index(n)).collect();
    let by_height = !(src_hips.is_empty() || src_feet.is_empty() || tgt_hips.is_empty() || tgt_feet.is_empty());

    // Per frame: the source's world rotations, root position and hip height; the lowest its feet go.
    let mut frames: Vec<(Vec<UnitQuaternion<f64>>, Vector3<f64>, f64)> = Vec::with_capacity(fr.len());
    let mut floor_s = f64::INFINITY;
    for f in &fr {
        let ev = evaluate(source, f * m.duration, &EvalOptions { solo: Some(m.sensor), ..Default::default() });
        let mut world: Vec<UnitQuaternion<f64>> = Vec::with_capacity(s.joints.len());
        for j in &s.joints {
            let local =
                math::quat(ev.value(j.node, "rotation").and_then(|v| v.as_rotation()).unwrap_or([0.0, 0.0, 1.0, 0.0]));
            world.push(j.parent.map(|p| world[p] * local).unwrap_or(local));
        }
        let root_t =
            math::vec3(ev.value(s.joints[0].node, "translation").and_then(|v| v.as_vec3()).unwrap_or([0.0; 3]));
        let root = root_t + s.rest[0];
        let mut pos: HashMap<usize, Vector3<f64>> = HashMap::new();
        for p in ev.placements() {
            if let Some(k) = s.joints.iter().position(|j| j.node == p.node) {
                pos.entry(k).or_insert_with(|| math::apply(&p.world, s.rest[k]));
            }
        }
        let feet = if by_height { &src_feet } else { &(0..s.joints.len()).collect::<Vec<_>>() };
        for k in feet {
            if let Some(p) = pos.get(k) {
                floor_s = floor_s.min(p.y);
            }
        }
        let hip = if by_height {
            src_hips.iter().filter_map(|k| pos.get(k)).map(|p| p.y).sum::<f64>() / src_hips.len() as f64
        } else {
            root.y
        };
        frames.push((world, root, hip));
    }
    let mean_y = |ks: &[usize]| ks.iter().map(|k| t.rest[*k].y).sum::<f64>() / ks.len().max(1) as f64;
    let (floor_t, hip_above_root) = if by_height {
        (tgt_feet.iter().map(|k| t.rest[*k].y).fold(f64::INFINITY, f64::min), mean_y(&tgt_hips) - t.rest[0].y)
    } else {
        (t.rest.iter().map(|r| r.y).fold(f64::INFINITY, f64::min), 0.0)
    };

    let mut out = target.clone();
    let mut taken = def_names(&out);
    let keys = FieldValue::MFloat(fr.iter().map(|f| *f as f32).collect());
    let mut clock = Node::new("TimeSensor", NodeKind::Builtin(Builtin::TimeSensor));
    clock.def = Some((unique_name(&format!("{}_Time", m.name), &mut taken)).into());
    clock.fields = vec![
        Field { name: "cycleInterval".into(), value: FieldValue::Time(m.duration) },
        Field { name: "loop".into(), value: FieldValue::Bool(m.looping) },
    ]
    .into();
    let clock = out.add_node(clock);
    let mut group = vec![clock];
    let mut routes: Vec<(NodeId, NodeId, &str)> = Vec::new();
    // Target world rotations per frame, parents first.
    let mut values: Vec<Vec<[f32; 4]>> = vec![Vec::new(); t.joints.len()];
    for (world_s, _, _) in &frames {
        let mut world_t: Vec<UnitQuaternion<f64>> = Vec::with_capacity(t.joints.len());
        for (ti, j) in t.joints.iter().enumerate() {
            let parent = j.parent.map(|p| world_t[p]).unwrap_or_else(UnitQuaternion::identity);
            let w = match align.get(&ti) {
                Some((si, a)) => world_s[*si] * a,
                None => parent,
            };
            world_t.push(w);
            values[ti].push(math::rotation(&(parent.inverse() * w)));
        }
    }
    for (ti, j) in t.joints.iter().enumerate() {
        if !align.contains_key(&ti) {
            continue;
        }
        let mut oi = Node::new("OrientationInterpolator", NodeKind::Builtin(Builtin::OrientationInterpolator));
        oi.def = Some((unique_name(&format!("{}XOI", j.name), &mut taken)).into());
        oi.fields = vec![
            Field { name: "key".into(), value: keys.clone() },
            Field { name: "keyValue".into(), value: FieldValue::MRotation(std::mem::take(&mut values[ti])) },
        ]
        .into();
        let id = out.add_node(oi);
        group.push(id);
        routes.push((id, j.node, "set_rotation"));
    }
    // The root's path, scaled, standing on the target's floor.
    let root_values: Vec<[f32; 3]> = frames
        .iter()
        .map(|(_, p, hip)| {
            let mut q = *p * scale;
            q.y = floor_t + (hip - floor_s) * scale - hip_above_root;
            let tr = q - t.rest[0];
            [tr.x as f32, tr.y as f32, tr.z as f32]
        })
        .collect();
    let mut pi = Node::new("PositionInterpolator", NodeKind::Builtin(Builtin::PositionInterpolator));
    pi.def = Some((unique_name(&format!("{}XPI", t.joints[0].name), &mut taken)).into());
    pi.fields = vec![
        Field { name: "key".into(), value: keys },
        Field { name: "keyValue".into(), value: FieldValue::MVec3f(root_values) },
    ]
    .into();
    let pi = out.add_node(pi);
    group.push(pi);
    routes.push((pi, t.joints[0].node, "set_translation"));
    let mut g = Node::new("Group", NodeKind::Builtin(Builtin::Group));
    g.def = Some((unique_name(&format!("{}_Animation", m.name), &mut taken)).into());
    g.fields = vec![Field { name: "children".into(), value: FieldValue::MNode(group.into()) }].into();
    let g = out.add_node(g);
    out.statements.push(Statement::Node(g));
    for (i, node, field) in routes {
        out.route_channel(clock, i, node, field);
    }
    Transferred { scene: out, sensor: clock, scale }
}

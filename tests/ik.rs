//! The IK solver of eq. (1) on a real skeleton (the sample humanoid Andy): the Jacobian is the derivative
//! of forward kinematics, targets are reached, the null space leaves the effector alone, secondary tasks
//! shape the posture (Fig. 1), and impossible targets end at the closest pose without NaN.

use animdb::ik::solve::{null_projector, pinv};
use animdb::ik::{Chain, Secondary, SolveOptions, solve};
use animdb::scene::eval::{EvalOptions, evaluate};
use animdb::scene::{NodeId, Scene};
use nalgebra::{DVector, Vector3};

fn andy() -> Scene {
    animdb::sample::scenes::andy_standing().1
}

fn joint(s: &Scene, name: &str) -> NodeId {
    animdb::scene::attach::find_target(s, None, name).unwrap_or_else(|| panic!("no joint {name}"))
}

/// The right arm from the shoulder to the wrist, effector at the wrist: shoulder and elbow turn (6 DOF).
fn arm(s: &Scene) -> Chain {
    let ev = evaluate(s, 0.0, &EvalOptions::default());
    let pl = ev.placements();
    Chain::between(&ev, &pl, joint(s, "r_shoulder"), joint(s, "r_wrist"), Vector3::zeros()).unwrap()
}

#[test]
fn the_jacobian_is_the_derivative_of_forward_kinematics() {
    let s = andy();
    let mut c = arm(&s);
    assert_eq!(c.dof(), 6, "shoulder and elbow; the wrist does not move its own pivot");
    c.apply(&[0.3, -0.2, 0.1, -0.5, 0.2, 0.1]);
    let j = c.jacobian();
    let e0 = c.forward().1;
    let h = 1e-6;
    for col in 0..c.dof() {
        let mut d = vec![0.0; c.dof()];
        d[col] = h;
        let mut c2 = c.clone();
        c2.apply(&d);
        let fd = (c2.forward().1 - e0) / h;
        let an = Vector3::new(j[(0, col)], j[(1, col)], j[(2, col)]);
        assert!((fd - an).norm() < 1e-5, "column {col}: finite difference {fd} vs analytic {an}");
    }
}

#[test]
fn a_reachable_target_is_reached_within_a_millimetre() {
    let s = andy();
    let mut c = arm(&s);
    let start = c.forward().1;
    let target = start + Vector3::new(-0.1, 0.25, 0.3);
    let sol = solve(&mut c, target, &[], &SolveOptions::default());
    assert!(sol.reached, "{sol:?}");
    assert!((c.forward().1 - target).norm() < 1e-3);
}

#[test]
fn a_null_space_step_moves_the_posture_but_not_the_effector() {
    let s = andy();
    let mut c = arm(&s);
    c.apply(&[0.2, 0.1, 0.0, -0.6, 0.0, 0.0]);
    let j = c.jacobian();
    let n = null_projector(&j);
    let dz = DVector::from_vec(vec![0.3, -0.2, 0.5, 0.1, 0.4, -0.3]);
    let step = &n * &dz;
    assert!(step.norm() > 1e-3, "the arm has redundant freedom");
    // To first order the effector does not move: J (I − J⁺J) Δz = 0.
    assert!((&j * &step).norm() < 1e-9 * dz.norm(), "{}", (&j * &step).norm());
    // And J⁺ is a true pseudo-inverse: J J⁺ J = J.
    assert!((&j * pinv(&j, 1e-12) * &j - &j).norm() < 1e-9);
    // A small step along it changes the posture and leaves the hand within second order.
    let before = c.forward().1;
    let small: Vec<f64> = (&step * 1e-3).iter().copied().collect();
    c.apply(&small);
    assert!((c.forward().1 - before).norm() < 1e-5);
}

#[test]
fn the_elbow_kept_low_still_reaches_the_target() {
    // Fig. 1: the same reach from a posture with the elbow raised to the side: unconstrained, the elbow
    // stays high; with a height limit on it as a secondary task, it comes down and the hand still reaches.
    let s = andy();
    let mut raised = arm(&s);
    raised.apply(&[0.0, 0.0, -1.3, 0.0, 0.0, 0.0]);
    let shoulder = raised.pivot(0);
    let target = shoulder + Vector3::new(0.05, 0.05, 0.36);
    let opts = SolveOptions::default();
    let mut free = raised.clone();
    assert!(solve(&mut free, target, &[], &opts).reached);
    let elbow_free = free.pivot(1).y;
    assert!(elbow_free > shoulder.y - 0.12, "the elbow hangs high without the constraint ({elbow_free})");
    let limit = shoulder.y - 0.18;
    let mut low = raised.clone();
    let tasks = [Secondary::Height { link: 1, below: true, y: limit, weight: 4.0 }];
    let sol = solve(&mut low, target, &tasks, &opts);
    assert!(sol.reached, "{sol:?}");
    assert!((low.forward().1 - target).norm() < 1e-3);
    assert!(low.pivot(1).y < limit, "elbow at {} with the limit {limit} (free: {elbow_free})", low.pivot(1).y);
}

#[test]
fn an_unreachable_target_ends_at_the_closest_pose_without_nan() {
    let s = andy();
    let mut c = arm(&s);
    let shoulder = c.pivot(0);
    let far = shoulder + Vector3::new(0.0, 0.0, 5.0);
    let sol = solve(&mut c, far, &[], &SolveOptions::default());
    assert!(!sol.reached);
    let e = c.forward().1;
    assert!(e.iter().all(|x| x.is_finite()));
    // Fully stretched toward it: the hand is as far along the line as the arm is long.
    let reach = (e - shoulder).norm();
    let arm_len = 0.29 * 1.8 / 1.7 + 0.26 * 1.8 / 1.7;
    assert!((reach - arm_len).abs() < 0.02, "reach {reach}, arm {arm_len}");
    assert!((e - shoulder).normalize().dot(&Vector3::z()) > 0.99);
    // Starting from the singular, stretched pose, a reachable target is still found.
    let target = shoulder + Vector3::new(0.0, -0.2, 0.3);
    let sol = solve(&mut c, target, &[], &SolveOptions::default());
    assert!(sol.reached, "{sol:?}");
}

mod retargeting {
    use animdb::ik::retarget::{Keep, Measured, RetargetOptions, Retargeted, measure, retarget};
    use animdb::scene::eval::{EvalOptions, evaluate};
    use animdb::scene::motion::{Motion, motions};
    use animdb::scene::{NodeId, Scene};
    use nalgebra::{UnitQuaternion, Vector3};

    fn joint_pos(s: &Scene, m: &Motion, joint: NodeId, t: f64) -> Vector3<f64> {
        let ev = evaluate(s, t, &EvalOptions { solo: Some(m.sensor), ..Default::default() });
        let p = ev.placements().into_iter().find(|p| p.node == joint).unwrap();
        let c = ev.resolved(joint, "center", &p.instances).and_then(|v| v.as_vec3()).unwrap();
        animdb::scene::math::apply(&p.world, animdb::scene::math::vec3(c))
    }

    fn rotation(s: &Scene, m: &Motion, joint: NodeId, t: f64) -> UnitQuaternion<f64> {
        let ev = evaluate(s, t, &EvalOptions { solo: Some(m.sensor), ..Default::default() });
        animdb::scene::math::quat(ev.value(joint, "rotation").and_then(|v| v.as_rotation()).unwrap())
    }

    /// The barmaid's wiping as one reach: played once (a loop is retargeted whole, every cycle), the
    /// contact at its end.
    fn barmaid() -> (Scene, Motion) {
        let mut s = animdb::sample::scenes::barmaid_wiping_table().1;
        let m = motions(&s).into_iter().next().unwrap();
        animdb::scene::edit::set_field(&mut s, m.sensor, "loop", animdb::scene::FieldValue::Bool(false));
        let m = motions(&s).into_iter().next().unwrap();
        (s, m)
    }

    /// What the result does, written and read back.
    fn measured(r: &Retargeted, m: &Motion, target: Vector3<f64>, keep: &[Keep]) -> Measured {
        let back = animdb::vrml::read_str(&animdb::vrml::write(&r.scene)).unwrap().scene;
        measure(&back, &m.name, (&r.end_effector, r.tip), target, r.contact * m.duration, keep, 30.0, None).unwrap()
    }

    fn largest_step(s: &Scene, m: &Motion, joints: &[NodeId], n: usize) -> f64 {
        let mut worst: f64 = 0.0;
        for j in joints {
            for k in 0..n {
                let a = rotation(s, m, *j, m.duration * k as f64 / n as f64);
                let b = rotation(s, m, *j, m.duration * (k + 1) as f64 / n as f64);
                worst = worst.max(a.angle_to(&b));
            }
        }
        worst
    }

    #[test]
    fn the_wiping_hand_reaches_a_new_target_smoothly() {
        let (s, m) = barmaid();
        let wrist = animdb::scene::attach::find_target(&s, None, "r_wrist").unwrap();
        let target = Vector3::new(-0.25, 1.1, 0.45);
        let opts =
            RetargetOptions { target, end_effector: Some("r_wrist".into()), contact: Some(1.0), ..Default::default() };
        let r = retarget(&s, &m, &opts).unwrap();
        assert!(measured(&r, &m, target, &[]).miss < 1e-3);
        assert_eq!(r.chain, ["r_shoulder", "r_elbow", "r_wrist"]);
        let m2 = motions(&r.scene).into_iter().next().unwrap();
        // At the last frame the hand is on the target, within a millimetre.
        let end = joint_pos(&r.scene, &m2, wrist, m2.duration);
        assert!((end - target).norm() < 1e-3, "{end} vs {target}");
        // Played again (the written file's clock loops it), it starts where it ended: the hand leaves
        // the target over the start.
        for j in ["r_shoulder", "r_elbow"] {
            let id = animdb::scene::attach::find_target(&s, None, j).unwrap();
            let (first, last) = (rotation(&r.scene, &m2, id, 0.0), rotation(&r.scene, &m2, id, m2.duration));
            assert!(first.angle_to(&last) < 1e-3, "{j} jumps {} rad where it starts again", first.angle_to(&last));
        }
        // No jump larger than the original's largest.
        let ids: Vec<NodeId> = ["r_shoulder", "r_elbow"]
            .iter()
            .map(|j| animdb::scene::attach::find_target(&s, None, j).unwrap())
            .collect();
        let (before, after) = (largest_step(&s, &m, &ids, 60), largest_step(&r.scene, &m2, &ids, 60));
        assert!(after <= before + 0.05, "largest frame-to-frame turn {after} rad, originally {before}");
        // The result is still VRML97 that reads back.
        animdb::vrml::read_str(&animdb::vrml::write(&r.scene)).unwrap();
    }

    fn elbow_heights(s: &Scene, elbow: NodeId, fractions: &[f64]) -> Vec<f64> {
        let m = motions(s).into_iter().next().unwrap();
        fractions.iter().map(|f| joint_pos(s, &m, elbow, f * m.duration).y).collect()
    }

    #[test]
    fn the_elbow_stays_below_its_limit_in_every_frame() {
        // Fig. 1: first a reach with the elbow held high (kept above a height), then the same reach from
        // that motion with the elbow kept low: below its limit in every frame, the hand still on target.
        let (s, m) = barmaid();
        let elbow = animdb::scene::attach::find_target(&s, None, "r_elbow").unwrap();
        let wrist = animdb::scene::attach::find_target(&s, None, "r_wrist").unwrap();
        let target = Vector3::new(-0.35, 1.2, 0.4);
        let high = 1.22;
        let keep = |below, height| vec![Keep { joint: "r_elbow".into(), below, height }];
        let opts = |k| RetargetOptions {
            target,
            end_effector: Some("r_wrist".into()),
            keep: k,
            contact: Some(1.0),
            ..Default::default()
        };
        let raised = retarget(&s, &m, &opts(keep(false, high))).unwrap();
        let fr: Vec<f64> = raised.frames.iter().map(|f| f.fraction).collect();
        let hs = elbow_heights(&raised.scene, elbow, &fr);
        let held = hs.iter().filter(|y| **y > high - 0.005).count();
        assert!(held * 10 >= hs.len() * 8, "the elbow is held high in most frames: {hs:?}");
        let m_raised = motions(&raised.scene).into_iter().next().unwrap();
        let low = high - 0.03;
        let lowered = retarget(&raised.scene, &m_raised, &opts(keep(true, low))).unwrap();
        let held = measured(&lowered, &m_raised, target, &keep(true, low));
        assert!(held.keep.is_empty() && held.miss < 1e-3, "{held:?}");
        let ys = elbow_heights(&lowered.scene, elbow, &fr);
        for (y, f) in ys.iter().zip(&fr) {
            assert!(*y < low + 1e-3, "elbow at {y} at fraction {f} (limit {low})");
        }
        let m2 = motions(&lowered.scene).into_iter().next().unwrap();
        assert!((joint_pos(&lowered.scene, &m2, wrist, m2.duration) - target).norm() < 1e-3);
    }

    #[test]
    fn the_kicking_paw_is_found_and_retargeted_to_the_ball() {
        let s = animdb::sample::scenes::dog_kicking().1;
        let m = motions(&s).into_iter().next().unwrap();
        let paw = animdb::ik::retarget::infer_end_effector(&s, &m).unwrap();
        assert_eq!(s.node(paw).field("name").unwrap().as_str(), Some("fl_wrist"));
        let target = Vector3::new(0.1, 0.3, 0.55);
        let r = retarget(&s, &m, &RetargetOptions { target, contact: Some(0.4), ..Default::default() }).unwrap();
        let m2 = motions(&r.scene).into_iter().next().unwrap();
        // The end effector found by itself is the paw's tip, below the wrist joint: it is the tip that
        // reaches, measured on the file.
        assert!(r.tip.norm() > 0.01, "{}", r.tip);
        assert!(measured(&r, &m, target, &[]).miss < 1e-3);
        let at = joint_pos(&r.scene, &m2, paw, m2.duration * r.contact);
        assert!((at - target).norm() > 0.01, "the wrist itself is on the target: {at}");
    }

    #[test]
    fn keep_parses_and_names_outside_the_chain_are_refused() {
        assert_eq!(Keep::parse("r_elbow:below:1.2"), Some(Keep { joint: "r_elbow".into(), below: true, height: 1.2 }));
        assert_eq!(Keep::parse("r_elbow:under:1.2"), None);
        let (s, m) = barmaid();
        let opts = RetargetOptions {
            target: Vector3::new(0.0, 1.0, 0.5),
            end_effector: Some("r_wrist".into()),
            keep: vec![Keep { joint: "l_elbow".into(), below: true, height: 1.0 }],
            ..Default::default()
        };
        let e = retarget(&s, &m, &opts).unwrap_err();
        assert_eq!(e.to_string(), "--keep names l_elbow, which is not in the chain (r_shoulder, r_elbow, r_wrist)");
        let e = retarget(&s, &m, &RetargetOptions { end_effector: Some("r_wirst".into()), ..Default::default() })
            .unwrap_err();
        assert_eq!(e.to_string(), "no joint named r_wirst; did you mean r_wrist?");
    }
}

#[test]
fn the_orientation_rows_are_the_effector_frames_turning() {
    let s = andy();
    let ev = evaluate(&s, 0.0, &EvalOptions::default());
    let pl = ev.placements();
    // With a tip beyond the wrist, the wrist's turning counts too.
    let mut c =
        Chain::between(&ev, &pl, joint(&s, "r_shoulder"), joint(&s, "r_wrist"), Vector3::new(0.0, -0.1, 0.0)).unwrap();
    assert_eq!(c.dof(), 9);
    c.apply(&[0.2, -0.3, 0.1, -0.6, 0.1, 0.0, 0.2, 0.1, -0.1]);
    let j = c.jacobian_with_orientation();
    let r0 = c.effector_rotation();
    let h = 1e-6;
    for col in 0..c.dof() {
        let mut d = vec![0.0; c.dof()];
        d[col] = h;
        let mut c2 = c.clone();
        c2.apply(&d);
        let w = (c2.effector_rotation() * r0.inverse()).scaled_axis() / h;
        let an = Vector3::new(j[(3, col)], j[(4, col)], j[(5, col)]);
        assert!((w - an).norm() < 1e-5, "column {col}: {w} vs {an}");
    }
}

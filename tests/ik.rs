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

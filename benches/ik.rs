//! Inverse kinematics: one solve on a 7-DOF arm (cold, from the rest pose, and warm, from the previous
//! frame's solution) and a 120-frame retarget, against the `k` crate's JacobianIkSolver on the same arm and
//! targets (position only, the same 0.1 mm tolerance).

use std::hint::black_box;

use animdb::ik::{Chain, Link, SolveOptions, solve};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix4, UnitQuaternion, Vector3};

const UPPER: f64 = 0.30;
const FORE: f64 = 0.26;
const HAND: f64 = 0.10;

/// The arm in animdb's form: a 3-DOF shoulder, a 1-DOF elbow (about x), a 3-DOF wrist, the effector at the
/// hand's tip; hanging down along −y.
fn ours() -> Chain {
    let link = |pre: Matrix4<f64>, axes| Link {
        node: animdb::scene::NodeId(0),
        name: String::new(),
        pre,
        rotation: UnitQuaternion::identity(),
        post: Matrix4::identity(),
        axes,
        limits: None,
    };
    let down = |d: f64| Matrix4::new_translation(&Vector3::new(0.0, -d, 0.0));
    Chain {
        base: Matrix4::identity(),
        links: vec![
            link(Matrix4::identity(), [true; 3]),
            link(down(UPPER), [true, false, false]),
            link(down(FORE), [true; 3]),
        ],
        effector: Vector3::new(0.0, -HAND, 0.0),
    }
}

/// The same arm in `k`'s form: seven single-axis joints.
fn theirs() -> k::SerialChain<f64> {
    use k::nalgebra::{Translation3, Vector3 as V};
    use k::{JointType, NodeBuilder};
    let joint = |name: &str, axis: k::nalgebra::Unit<V<f64>>, down: f64| -> k::Node<f64> {
        NodeBuilder::new()
            .name(name)
            .joint_type(JointType::Rotational { axis })
            .translation(Translation3::new(0.0, -down, 0.0))
            .finalize()
            .into()
    };
    let s0 = joint("s0", V::x_axis(), 0.0);
    let s1 = joint("s1", V::y_axis(), 0.0);
    let s2 = joint("s2", V::z_axis(), 0.0);
    let e = joint("e", V::x_axis(), UPPER);
    let w0 = joint("w0", V::x_axis(), FORE);
    let w1 = joint("w1", V::y_axis(), 0.0);
    let w2 = joint("w2", V::z_axis(), 0.0);
    let tip: k::Node<f64> = NodeBuilder::new()
        .name("tip")
        .joint_type(JointType::Fixed)
        .translation(Translation3::new(0.0, -HAND, 0.0))
        .finalize()
        .into();
    k::connect![s0 => s1 => s2 => e => w0 => w1 => w2 => tip];
    k::SerialChain::new_unchecked(k::Chain::from_root(s0))
}

/// Reachable targets: the tip's positions for a spread of joint angles (well inside the workspace).
fn targets(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|k| {
            let a = k as f64 * 0.37;
            let mut c = ours();
            c.apply(&[
                -0.6 - 0.4 * a.sin(),
                0.3 * a.cos(),
                0.2 * (2.0 * a).sin(),
                -0.8 - 0.3 * a.cos(),
                0.2,
                0.1 * a.sin(),
                0.0,
            ]);
            c.forward().1
        })
        .collect()
}

fn solve_k(arm: &k::SerialChain<f64>, solver: &k::JacobianIkSolver<f64>, t: &Vector3<f64>) -> bool {
    use k::InverseKinematicsSolver;
    use k::nalgebra::{Isometry3, Translation3, UnitQuaternion as Q};
    let pose = Isometry3::from_parts(Translation3::new(t.x, t.y, t.z), Q::identity());
    let c = k::Constraints { rotation_x: false, rotation_y: false, rotation_z: false, ..Default::default() };
    solver.solve_with_constraints(arm, &pose, &c).is_ok()
}

fn k_error(arm: &k::SerialChain<f64>, t: &Vector3<f64>) -> f64 {
    arm.update_transforms();
    let e = arm.end_transform().translation.vector;
    ((e.x - t.x).powi(2) + (e.y - t.y).powi(2) + (e.z - t.z).powi(2)).sqrt()
}

fn ik(c: &mut Criterion) {
    let ts = targets(64);
    let opts = SolveOptions { tolerance: 1e-4, accept: 1e-4, ..Default::default() };
    let solver = k::JacobianIkSolver::new(1e-4, 1e-2, 0.5, 1000);
    // Both reach every target; and their iteration counts, for BENCHMARKS.md.
    let (mut ours_it, mut k_ok) = (0, 0);
    for t in &ts {
        let mut ch = ours();
        let s = solve(&mut ch, *t, &[], &opts);
        assert!(s.reached, "animdb misses {t}: {s:?}");
        ours_it += s.iterations;
        let arm = theirs();
        if solve_k(&arm, &solver, t) && k_error(&arm, t) < 1e-4 {
            k_ok += 1;
        }
    }
    println!(
        "cold: animdb {:.1} iterations per solve, all {} reached; k reached {k_ok}",
        ours_it as f64 / ts.len() as f64,
        ts.len()
    );

    let mut g = c.benchmark_group("ik_7dof");
    g.bench_function("cold/animdb", |b| {
        let mut k = 0;
        b.iter(|| {
            let mut ch = ours();
            k = (k + 1) % ts.len();
            solve(&mut ch, black_box(ts[k]), &[], &opts)
        })
    });
    g.bench_function("cold/k", |b| {
        let mut i = 0;
        b.iter(|| {
            let arm = theirs();
            i = (i + 1) % ts.len();
            solve_k(&arm, &solver, black_box(&ts[i]))
        })
    });
    // Warm: a target path in small steps, each solve starting from the last.
    let path: Vec<Vector3<f64>> =
        (0..120).map(|k| ts[0] + Vector3::new(0.0, 0.001 * k as f64, 0.0005 * k as f64)).collect();
    g.bench_function("warm/animdb", |b| {
        let mut ch = ours();
        solve(&mut ch, path[0], &[], &opts);
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % path.len();
            solve(&mut ch, black_box(path[k]), &[], &opts)
        })
    });
    g.bench_function("warm/k", |b| {
        let arm = theirs();
        solve_k(&arm, &solver, &path[0]);
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % path.len();
            solve_k(&arm, &solver, black_box(&path[i]))
        })
    });
    g.finish();

    // A 120-frame retarget of the sample Barmaid's wiping (evaluation, solve and key writing per frame).
    let scene = animdb::sample::scenes::barmaid_wiping_table().1;
    let m = animdb::scene::motion::motions(&scene).into_iter().next().unwrap();
    let ropts = animdb::ik::retarget::RetargetOptions {
        target: Vector3::new(-0.25, 1.1, 0.45),
        end_effector: Some("r_wrist".into()),
        fps: 60.0,
        ..Default::default()
    };
    let frames = animdb::ik::retarget::retarget(&scene, &m, &ropts).unwrap().frames.len();
    println!("retarget: {frames} frames");
    let mut g = c.benchmark_group("retarget");
    g.sample_size(20);
    g.bench_function("wiping_120_frames/animdb", |b| {
        b.iter(|| animdb::ik::retarget::retarget(&scene, &m, &ropts).unwrap())
    });
    g.finish();
}

criterion_group!(benches, ik);
criterion_main!(benches);

//! Eq. (1) of the paper: Δθ = J⁺Δx + (I − J⁺J)Δz. The main task (reach a target) uses damped least
//! squares, which stays finite near singularities; the null-space projector uses the true pseudo-inverse
//! from the SVD, so the secondary tasks (gradients of costs) never disturb the main task to first order.

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};

use super::chain::Chain;

/// A secondary task, as a cost whose gradient is followed in the null space of the main task.
#[derive(Debug, Clone)]
pub enum Secondary {
    /// Stay close to these link rotations (the original posture).
    Posture { reference: Vec<UnitQuaternion<f64>>, weight: f64 },
    /// Keep link `link`'s pivot below (or above) the height `y` (Fig. 1b: the elbow kept low).
    Height { link: usize, below: bool, y: f64, weight: f64 },
    /// Stay inside the links' H-Anim joint limits.
    Limits { weight: f64 },
}

#[derive(Debug, Clone)]
pub struct SolveOptions {
    /// Stop when the effector is this close to the target (metres).
    pub tolerance: f64,
    /// A pose this close when the iterations run out still counts as reaching (metres).
    pub accept: f64,
    pub max_iterations: usize,
    /// Damping of the least-squares step near singularities.
    pub damping: f64,
    /// Longest step toward the target taken in one iteration (metres).
    pub max_step: f64,
    /// The most the secondary tasks may turn any link from where the solve starts (radians), beyond
    /// what the main task itself turns it: a frame of a motion solved from the one before keeps to its
    /// branch, and a task that cannot be held without a jump gives way, to be taken up again by the
    /// frames after. `None`: no bound.
    pub trust: Option<f64>,
    /// The same bound for the soft costs alone (the posture, the limits): a preference is followed
    /// no faster than this from where the solve starts, while the main task and the heights move as
    /// they must.
    pub soft_trust: Option<f64>,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            tolerance: 1e-4,
            accept: 1e-3,
            max_iterations: 200,
            damping: 0.05,
            max_step: 0.1,
            trust: None,
            soft_trust: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub iterations: usize,
    /// Distance left between effector and target.
    pub error: f64,
    pub reached: bool,
}

/// The SVD of `j`, or None: nalgebra's iterates until it converges, which with a NaN or an infinity
/// in the matrix is never; so a matrix that is not finite is refused and the iterations are bounded.
fn svd(j: &DMatrix<f64>) -> Option<nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>> {
    const MAX_SWEEPS: usize = 10_000;
    if !j.iter().all(|v| v.is_finite()) {
        return None;
    }
    j.clone().try_svd(true, true, f64::EPSILON, MAX_SWEEPS)
}

/// The true pseudo-inverse by SVD (singular values below `eps` count as zero); zero (no step) where
/// there is none.
pub fn pinv(j: &DMatrix<f64>, eps: f64) -> DMatrix<f64> {
    svd(j).and_then(|svd| svd.pseudo_inverse(eps).ok()).unwrap_or_else(|| DMatrix::zeros(j.ncols(), j.nrows()))
}

/// The damped least-squares inverse: Σ σ/(σ² + λ²) v uᵀ, with λ growing only as σ_min nears zero.
pub fn dls(j: &DMatrix<f64>, damping: f64) -> DMatrix<f64> {
    let Some(svd) = svd(j) else { return DMatrix::zeros(j.ncols(), j.nrows()) };
    let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else { return DMatrix::zeros(j.ncols(), j.nrows()) };
    let s = &svd.singular_values;
    let smin = s.iter().copied().fold(f64::INFINITY, f64::min);
    let eps = damping.max(1e-9);
    let lambda2 = if smin < eps { damping * damping * (1.0 - (smin / eps).powi(2)) } else { 0.0 };
    let mut out = DMatrix::zeros(j.ncols(), j.nrows());
    for i in 0..s.len() {
        let f = s[i] / (s[i] * s[i] + lambda2).max(1e-300);
        if !f.is_finite() || s[i] < 1e-12 {
            continue;
        }
        out += vt.row(i).transpose() * u.column(i).transpose() * f;
    }
    out
}

/// The smallest eigenvalue of a symmetric 3 × 3 matrix, in closed form (Smith, 1961): the solver asks
/// for it on every iteration, where an iterative decomposition would cost more than the step itself.
fn smallest_eigenvalue(a: &Matrix3<f64>) -> f64 {
    let p1 = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    if p1 == 0.0 {
        return a[(0, 0)].min(a[(1, 1)]).min(a[(2, 2)]);
    }
    let q = a.trace() / 3.0;
    let p2 = (a[(0, 0)] - q).powi(2) + (a[(1, 1)] - q).powi(2) + (a[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = (a - Matrix3::identity() * q) / p;
    let phi = (b.determinant() / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos()
}

/// JJᵀ of a 3-row Jacobian and its smallest eigenvalue (σ²_min of J): what both the damped step and the
/// null-space projector are built from.
pub struct Gram {
    jjt: Matrix3<f64>,
    smin2: f64,
}

impl Gram {
    pub fn of(j: &DMatrix<f64>) -> Gram {
        let jjt: Matrix3<f64> = (j * j.transpose()).fixed_view::<3, 3>(0, 0).into_owned();
        let smin2 = smallest_eigenvalue(&jjt).max(0.0);
        Gram { jjt, smin2 }
    }
}

/// The damped least-squares step Jᵀ(JJᵀ + λ²I)⁻¹ e for a 3-row Jacobian, through a 3 × 3 solve; λ grows
/// only as the smallest singular value of J nears zero (the same rule as [`dls`]).
pub fn dls_step(j: &DMatrix<f64>, e: &Vector3<f64>, damping: f64) -> DVector<f64> {
    dls_step_with(j, &Gram::of(j), e, damping)
}

fn dls_step_with(j: &DMatrix<f64>, g: &Gram, e: &Vector3<f64>, damping: f64) -> DVector<f64> {
    let eps = damping.max(1e-9);
    let lambda2 = if g.smin2 < eps * eps { damping * damping * (1.0 - g.smin2 / (eps * eps)) } else { 0.0 };
    let a = g.jjt + Matrix3::identity() * lambda2.max(1e-12);
    match a.cholesky() {
        Some(ch) => j.transpose() * DVector::from_column_slice(ch.solve(e).as_slice()),
        None => dls(j, damping) * DVector::from_column_slice(e.as_slice()),
    }
}

/// The null-space projector I − J⁺J.
pub fn null_projector(j: &DMatrix<f64>) -> DMatrix<f64> {
    null_projector_with(j, &Gram::of(j))
}

/// With J of full row rank J⁺ = Jᵀ(JJᵀ)⁻¹, a 3 × 3 solve; only a Jacobian close to losing a rank needs
/// the SVD, whose cut-off decides which directions count as lost.
fn null_projector_with(j: &DMatrix<f64>, g: &Gram) -> DMatrix<f64> {
    let n = j.ncols();
    if g.smin2 > 1e-10
        && let Some(ch) = g.jjt.cholesky()
    {
        let mut x = j.clone();
        for mut c in x.column_iter_mut() {
            let v = ch.solve(&Vector3::new(c[0], c[1], c[2]));
            c.copy_from(&v);
        }
        // x = (JJᵀ)⁻¹J, so Jᵀx = J⁺J.
        return DMatrix::identity(n, n) - j.transpose() * x;
    }
    DMatrix::identity(n, n) - pinv(j, 1e-9) * j
}

fn rotation_gradient(chain: &Chain, reference: &[UnitQuaternion<f64>], out: &mut DVector<f64>, weight: f64) {
    let mut col = 0;
    for (l, r) in chain.links.iter().zip(reference) {
        // The rotation vector from the reference to the current rotation, in the parent frame: turning
        // by its negative goes back.
        let d = (l.rotation * r.inverse()).scaled_axis();
        for (k, free) in l.axes.iter().enumerate() {
            if *free {
                out[col] += weight * d[k];
                col += 1;
            }
        }
    }
}

fn limits_gradient(chain: &Chain, out: &mut DVector<f64>, weight: f64) {
    let mut col = 0;
    for l in &chain.links {
        let (rx, ry, rz) = l.rotation.euler_angles();
        let angles = [rx, ry, rz];
        for (k, free) in l.axes.iter().enumerate() {
            if !*free {
                continue;
            }
            if let Some((lo, hi)) = l.limits {
                if angles[k] < lo[k] {
                    out[col] += weight * (angles[k] - lo[k]);
                } else if angles[k] > hi[k] {
                    out[col] += weight * (angles[k] - hi[k]);
                }
            }
            col += 1;
        }
    }
}

/// The sum of the soft costs' weights: the curvature of their sum, each being about a unit quadratic in
/// the angles near its minimum.
fn soft_weight(tasks: &[Secondary]) -> f64 {
    tasks
        .iter()
        .map(|t| match t {
            Secondary::Posture { weight, .. } | Secondary::Limits { weight } => *weight,
            Secondary::Height { .. } => 0.0,
        })
        .sum()
}

/// Counts the iterations since the error last fell by a micrometre: a target out of reach stops the
/// error falling long before the iterations run out.
struct Stall {
    best: f64,
    since: usize,
}

impl Stall {
    const STEPS: usize = 20;

    fn new() -> Stall {
        Stall { best: f64::INFINITY, since: 0 }
    }

    fn stalled(&mut self, err: f64) -> bool {
        if err < self.best - 1e-6 {
            self.best = err;
            self.since = 0;
        } else {
            self.since += 1;
        }
        self.since >= Self::STEPS
    }
}

/// The gradient of the soft secondary costs (posture, limits) with respect to the chain's angles.
pub fn secondary_gradient(chain: &Chain, tasks: &[Secondary]) -> DVector<f64> {
    let mut g = DVector::zeros(chain.dof());
    for t in tasks {
        match t {
            Secondary::Posture { reference, weight } => rotation_gradient(chain, reference, &mut g, *weight),
            Secondary::Limits { weight } => limits_gradient(chain, &mut g, *weight),
            Secondary::Height { .. } => {}
        }
    }
    g
}

/// A soft cost whose step is smaller than this (radians) has settled: what is left of it is a few
/// hundredths of a degree.
const SETTLED: f64 = 1e-4;

/// Height margin: a kept joint is pushed this far past its limit, so the limit holds between keys too.
const MARGIN: f64 = 0.005;

/// The height tasks now active: a row of the pivot's vertical Jacobian each, and the vertical move wanted.
fn height_rows(chain: &Chain, tasks: &[Secondary]) -> Option<(DMatrix<f64>, DVector<f64>)> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut want = Vec::new();
    for t in tasks {
        if let Secondary::Height { link, below, y, weight } = t {
            let p = chain.pivot(*link);
            let excess = if *below { p.y - y } else { y - p.y };
            if excess > -MARGIN {
                let jp = chain.jacobian_of(link.saturating_sub(1), p);
                rows.push(jp.row(1).iter().map(|v| v * weight.max(1e-6)).collect());
                let dy = (excess + MARGIN).min(0.05);
                want.push(weight.max(1e-6) * if *below { -dy } else { dy });
            }
        }
    }
    if rows.is_empty() {
        return None;
    }
    let n = rows[0].len();
    Some((DMatrix::from_row_iterator(rows.len(), n, rows.into_iter().flatten()), DVector::from_vec(want)))
}

/// Applies one step of the solver, no longer than half a radian; false (and nothing done) if it is not
/// finite, which ends the solve with the best pose so far.
fn turn(chain: &mut Chain, mut dtheta: DVector<f64>) -> bool {
    let len = dtheta.norm();
    if !len.is_finite() {
        return false;
    }
    if len > 0.5 {
        dtheta *= 0.5 / len;
    }
    chain.apply(dtheta.as_slice());
    true
}

/// How far the chain has turned from `origin`: the largest angle of any link (radians).
pub fn deviation(chain: &Chain, origin: &[UnitQuaternion<f64>]) -> f64 {
    chain.links.iter().zip(origin).map(|(l, o)| l.rotation.angle_to(o)).fold(0.0, f64::max)
}

/// Applies the main task's step and as much of the secondary tasks' step as keeps every link within
/// `trust` of `origin` (or within what the main step alone turned it, when that is more): halved
/// until it fits, or left out. The share of the secondary step taken, or `None` (and nothing done)
/// when a step is not finite.
fn turn_within(
    chain: &mut Chain,
    main: &DVector<f64>,
    extra: &DVector<f64>,
    origin: &[UnitQuaternion<f64>],
    trust: Option<f64>,
) -> Option<f64> {
    let Some(trust) = trust else { return turn(chain, main + extra).then_some(1.0) };
    let before = chain.rotations();
    if !turn(chain, main.clone()) {
        return None;
    }
    let bound = trust.max(deviation(chain, origin));
    let mut s = 1.0;
    for _ in 0..8 {
        chain.set_rotations(&before);
        if !turn(chain, main + extra * s) {
            chain.set_rotations(&before);
            return None;
        }
        if deviation(chain, origin) <= bound {
            return Some(s);
        }
        s *= 0.5;
    }
    chain.set_rotations(&before);
    turn(chain, main.clone()).then_some(0.0)
}

/// Moves the chain's effector to `target` by eq. (1), following the secondary tasks in the null space.
/// A target out of reach ends at the closest pose found; nothing becomes NaN.
pub fn solve(chain: &mut Chain, target: Vector3<f64>, tasks: &[Secondary], opts: &SolveOptions) -> Solution {
    let origin = chain.rotations();
    let mut gain = 1.0;
    let mut kicks = 0;
    let mut last_error = f64::INFINITY;
    let mut best = (f64::INFINITY, chain.rotations());
    let n_dof = chain.dof();
    // The soft costs take Newton steps in the null space (their gradient over their curvature), so the
    // posture settles in a few iterations whatever its weight; the weights only share the step out.
    // Height tasks are held to first order only, and steps that long would carry a kept joint past its
    // margin at the second: with them the soft costs keep their plain gradient steps.
    let has_heights = tasks.iter().any(|t| matches!(t, Secondary::Height { .. }));
    let curvature = if has_heights { 1.0 } else { soft_weight(tasks).max(1e-9) };
    let mut stall = Stall::new();
    let mut used = 0;
    for it in 0..opts.max_iterations {
        used = it + 1;
        let (effector, j) = chain.effector_and_jacobian();
        let e = target - effector;
        let err = e.norm();
        if tasks.is_empty() {
            // The main task alone: the fast path, with no projector to build.
            if err < best.0 {
                best = (err, chain.rotations());
            }
            if err <= opts.tolerance {
                return Solution { iterations: it, error: err, reached: true };
            }
            if stall.stalled(err) {
                break;
            }
            let step = if err > opts.max_step { e * (opts.max_step / err) } else { e };
            if !turn(chain, dls_step(&j, &step, opts.damping)) {
                break;
            }
            continue;
        }
        let heights = height_rows(chain, tasks);
        if err < best.0 && heights.as_ref().is_none_or(|(_, want)| want.amax() < 1e-5) {
            best = (err, chain.rotations());
        }
        let step = if err > opts.max_step { e * (opts.max_step / err) } else { e };
        let gram = Gram::of(&j);
        let main = dls_step_with(&j, &gram, &step, opts.damping);
        let n = null_projector_with(&j, &gram);
        // Δz of eq. (1): first the height tasks, solved exactly within the null space of the main one
        // (the Δz minimising their error), then the soft costs in what null space is left.
        let mut dz = DVector::zeros(n_dof);
        let mut rest = n.clone();
        if let Some((j2, want)) = &heights {
            let a = j2 * &n;
            let a_pinv = dls(&a, 0.01);
            let mut d2 = &a_pinv * (want - j2 * &main);
            if d2.norm() < 1e-9 && kicks < 8 {
                // No slope at all: a stationary point (an elbow at the very bottom of the circle it can
                // swing on). A small turn within the null space leaves it.
                kicks += 1;
                let (k, _) = n.diagonal().argmax();
                d2 = n.column(k) * (0.05 / n.column(k).norm().max(1e-12));
            }
            dz += d2;
            rest = &n - pinv(&a, 1e-9) * &a;
        }
        let soft = &rest * (-secondary_gradient(chain, tasks) * (gain / curvature));
        // A height task held within a hundredth of a millimetre of its margin has nothing left to do.
        let heights_done = heights.as_ref().is_none_or(|(_, want)| want.amax() < 1e-5);
        let idle = heights_done && soft.norm() < SETTLED;
        if err <= opts.tolerance && idle {
            return Solution { iterations: it, error: err, reached: true };
        }
        // A soft task that keeps the error from falling is weakened; at the target it regains its
        // strength, since there the null space is all it moves.
        let stalled = it > 60 && err > last_error * 0.995;
        if err > opts.tolerance && (err > last_error || stalled) {
            gain *= 0.5;
        } else if err <= opts.tolerance {
            gain = (gain * 1.5).min(1.0);
        }
        last_error = err;
        // Out of reach, with nothing left for the soft costs to do: more iterations change nothing.
        if stall.stalled(err) && err > opts.tolerance && soft.norm() < SETTLED && heights_done {
            break;
        }
        let taken = match (opts.trust, opts.soft_trust) {
            (None, Some(soft_trust)) => turn_within(chain, &(main + dz), &soft, &origin, Some(soft_trust)),
            (trust, _) => turn_within(chain, &main, &(dz + soft), &origin, trust),
        };
        match taken {
            None => break,
            // At the target with the secondary tasks held back by the trust region: they can do no more.
            Some(0.0) if err <= opts.tolerance => {
                return Solution { iterations: it + 1, error: err, reached: true };
            }
            Some(_) => {}
        }
    }
    // Out of iterations with the target missed: the main task comes first, so finish it alone.
    if !tasks.is_empty() && (target - chain.forward().1).norm() > opts.accept {
        let alone = solve(chain, target, &[], opts);
        used += alone.iterations;
    } else if (target - chain.forward().1).norm() > opts.accept && best.0.is_finite() {
        // Keep the pose if it reaches, else the closest one seen.
        chain.set_rotations(&best.1);
    }
    if has_heights {
        used += settle_heights(chain, target, tasks, opts, &origin);
    }
    let err = (target - chain.forward().1).norm();
    Solution { iterations: used, error: err, reached: err <= opts.accept }
}

/// How far the height tasks are from holding (metres past their limits, the worst of them; 0 when all
/// hold).
fn height_excess(chain: &Chain, tasks: &[Secondary]) -> f64 {
    tasks
        .iter()
        .filter_map(|t| match t {
            Secondary::Height { link, below, y, .. } => {
                let h = chain.pivot(*link).y;
                Some(if *below { h - y } else { y - h }.max(0.0))
            }
            _ => None,
        })
        .fold(0.0, f64::max)
}

/// Where the main loop left a kept joint past its limit (the posture pulling it back, or the iterations
/// spent), brings it down (or up) within the null space of the main task alone: Gauss-Newton steps on
/// the heights, each followed by the main task's own correction, until the limits hold with their
/// margin or the heights stop improving, where the main task allows no lower (higher) joint. Returns
/// the iterations used. The reach is never given up for a height: a step that loses it is not taken.
fn settle_heights(
    chain: &mut Chain,
    target: Vector3<f64>,
    tasks: &[Secondary],
    opts: &SolveOptions,
    origin: &[UnitQuaternion<f64>],
) -> usize {
    let reach = |c: &Chain| (target - c.forward().1).norm();
    let start_err = reach(chain).max(opts.tolerance);
    let mut excess = height_excess(chain, tasks);
    if excess <= 0.0 {
        return 0;
    }
    let mut since = 0;
    for it in 0..400 {
        let Some((j2, want)) = height_rows(chain, tasks) else { return it };
        let (effector, j) = chain.effector_and_jacobian();
        let gram = Gram::of(&j);
        let main = dls_step_with(&j, &gram, &(target - effector), opts.damping);
        let n = null_projector_with(&j, &gram);
        let a = &j2 * &n;
        let d2 = dls(&a, 1e-3) * (want - &j2 * &main);
        let before = chain.rotations();
        let extra = &n * d2;
        // A step too long for the first-order model is halved until it helps (or is given up).
        let mut taken = None;
        for k in 0..8 {
            chain.set_rotations(&before);
            let h = 0.5f64.powi(k);
            if turn_within(chain, &(&main * h), &(&extra * h), origin, opts.trust).is_none() {
                break;
            }
            let now = height_excess(chain, tasks);
            if reach(chain) <= start_err.max(opts.accept) && now <= excess + 1e-9 {
                taken = Some(now);
                break;
            }
        }
        let Some(now) = taken else {
            chain.set_rotations(&before);
            return it;
        };
        since = if now < excess - 1e-6 { 0 } else { since + 1 };
        excess = now;
        if excess <= 0.0 && height_rows(chain, tasks).is_none_or(|(_, w)| w.amax() < 1e-5) || since >= 20 {
            return it + 1;
        }
    }
    400
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_matrix_with_a_nan_or_an_infinity_gives_no_step_and_returns() {
        let mut j = DMatrix::from_element(3, 4, 0.5);
        j[(1, 2)] = f64::NAN;
        assert!(pinv(&j, 1e-9).iter().all(|v| *v == 0.0));
        j[(1, 2)] = f64::INFINITY;
        assert!(dls(&j, 0.05).iter().all(|v| *v == 0.0));
    }

    fn jacobians() -> Vec<DMatrix<f64>> {
        // Full rank, nearly singular (a stretched arm) and rank-deficient Jacobians.
        let mut out = Vec::new();
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for n in [3, 4, 6, 7] {
            for _ in 0..20 {
                out.push(DMatrix::from_fn(3, n, |_, _| rnd()));
            }
        }
        let mut flat = DMatrix::from_fn(3, 6, |_, _| rnd());
        let r0 = flat.row(0).into_owned();
        flat.set_row(2, &(r0 * 2.0));
        out.push(flat.clone());
        flat[(2, 0)] += 1e-4;
        out.push(flat);
        out
    }

    #[test]
    fn the_closed_form_smallest_eigenvalue_is_the_decomposition_s() {
        for j in jacobians() {
            let jjt: Matrix3<f64> = (&j * j.transpose()).fixed_view::<3, 3>(0, 0).into_owned();
            let want = jjt.symmetric_eigenvalues().iter().copied().fold(f64::INFINITY, f64::min);
            let got = smallest_eigenvalue(&jjt);
            assert!((got - want).abs() < 1e-9 * jjt.norm().max(1.0), "{got} vs {want}");
        }
        assert_eq!(smallest_eigenvalue(&Matrix3::from_diagonal(&Vector3::new(3.0, 0.5, 2.0))), 0.5);
    }

    #[test]
    fn the_projector_from_the_3_by_3_solve_is_the_svd_s() {
        for j in jacobians() {
            let n = j.ncols();
            let want = DMatrix::identity(n, n) - pinv(&j, 1e-9) * &j;
            let got = null_projector(&j);
            assert!((&got - &want).norm() < 1e-6, "{}", (&got - &want).norm());
            // It projects: P² = P, and J P = 0.
            assert!((&got * &got - &got).norm() < 1e-6);
            assert!((&j * &got).norm() < 1e-6);
        }
    }
}

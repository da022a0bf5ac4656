//! Eq. (1) of the paper: Δθ = J⁺Δx + (I − J⁺J)Δz. The main task (reach a target) uses damped least
//! squares, which stays finite near singularities; the null-space projector uses the true pseudo-inverse
//! from the SVD, so the secondary tasks (gradients of costs) never disturb the main task to first order.

use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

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
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions { tolerance: 1e-4, accept: 1e-3, max_iterations: 200, damping: 0.05, max_step: 0.1 }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub iterations: usize,
    /// Distance left between effector and target.
    pub error: f64,
    pub reached: bool,
}

/// The true pseudo-inverse by SVD (singular values below `eps` count as zero).
pub fn pinv(j: &DMatrix<f64>, eps: f64) -> DMatrix<f64> {
    let svd = j.clone().svd(true, true);
    svd.pseudo_inverse(eps).unwrap_or_else(|_| DMatrix::zeros(j.ncols(), j.nrows()))
}

/// The damped least-squares inverse: Σ σ/(σ² + λ²) v uᵀ, with λ growing only as σ_min nears zero.
pub fn dls(j: &DMatrix<f64>, damping: f64) -> DMatrix<f64> {
    let svd = j.clone().svd(true, true);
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

/// The damped least-squares step Jᵀ(JJᵀ + λ²I)⁻¹ e for a 3-row Jacobian, through a 3 × 3 solve; λ grows
/// only as the smallest singular value of J nears zero (the same rule as [`dls`]).
pub fn dls_step(j: &DMatrix<f64>, e: &Vector3<f64>, damping: f64) -> DVector<f64> {
    let jjt: nalgebra::Matrix3<f64> = (j * j.transpose()).fixed_view::<3, 3>(0, 0).into_owned();
    let smin2 = jjt.symmetric_eigenvalues().iter().copied().fold(f64::INFINITY, f64::min).max(0.0);
    let eps = damping.max(1e-9);
    let lambda2 = if smin2 < eps * eps { damping * damping * (1.0 - smin2 / (eps * eps)) } else { 0.0 };
    let a = jjt + nalgebra::Matrix3::identity() * lambda2.max(1e-12);
    match a.cholesky() {
        Some(ch) => j.transpose() * DVector::from_column_slice(ch.solve(e).as_slice()),
        None => dls(j, damping) * DVector::from_column_slice(e.as_slice()),
    }
}

/// The null-space projector I − J⁺J.
pub fn null_projector(j: &DMatrix<f64>) -> DMatrix<f64> {
    let n = j.ncols();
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

/// Moves the chain's effector to `target` by eq. (1), following the secondary tasks in the null space.
/// A target out of reach ends at the closest pose found; nothing becomes NaN.
pub fn solve(chain: &mut Chain, target: Vector3<f64>, tasks: &[Secondary], opts: &SolveOptions) -> Solution {
    let mut gain = 1.0;
    let mut kicks = 0;
    let mut last_error = f64::INFINITY;
    let mut best = (f64::INFINITY, chain.rotations());
    let n_dof = chain.dof();
    for it in 0..opts.max_iterations {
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
        let main = dls_step(&j, &step, opts.damping);
        let n = null_projector(&j);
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
        let soft = &rest * (-secondary_gradient(chain, tasks) * gain);
        // A height task held within a hundredth of a millimetre of its margin has nothing left to do.
        let heights_done = heights.as_ref().is_none_or(|(_, want)| want.amax() < 1e-5);
        let idle = heights_done && soft.norm() < 1e-6;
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
        if !turn(chain, main + dz + soft) {
            break;
        }
    }
    // Out of iterations with the target missed: the main task comes first, so finish it alone.
    if !tasks.is_empty() && (target - chain.forward().1).norm() > opts.accept {
        return solve(chain, target, &[], opts);
    }
    // Keep the pose if it reaches, else the closest one seen.
    if (target - chain.forward().1).norm() > opts.accept && best.0.is_finite() {
        chain.set_rotations(&best.1);
    }
    let err = (target - chain.forward().1).norm();
    Solution { iterations: opts.max_iterations, error: err, reached: err <= opts.accept }
}

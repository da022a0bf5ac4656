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
    pub max_iterations: usize,
    /// Damping of the least-squares step near singularities.
    pub damping: f64,
    /// Longest step toward the target taken in one iteration (metres).
    pub max_step: f64,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions { tolerance: 1e-4, max_iterations: 200, damping: 0.05, max_step: 0.1 }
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

/// The gradient of the secondary costs with respect to the chain's angles.
pub fn secondary_gradient(chain: &Chain, tasks: &[Secondary]) -> DVector<f64> {
    let mut g = DVector::zeros(chain.dof());
    for t in tasks {
        match t {
            Secondary::Posture { reference, weight } => rotation_gradient(chain, reference, &mut g, *weight),
            Secondary::Limits { weight } => limits_gradient(chain, &mut g, *weight),
            Secondary::Height { link, below, y, weight } => {
                let p = chain.pivot(*link);
                let excess = if *below { p.y - y } else { y - p.y };
                if excess > -0.01 {
                    // Push a centimetre past the limit, so the constraint holds with a margin.
                    let jp = chain.jacobian_of(link.saturating_sub(1), p);
                    let dy: Vec<f64> = jp.row(1).iter().copied().collect();
                    let sign = if *below { 1.0 } else { -1.0 };
                    for (gk, d) in g.iter_mut().zip(dy) {
                        *gk += weight * sign * (excess + 0.01) * d;
                    }
                }
            }
        }
    }
    g
}

/// Moves the chain's effector to `target` by eq. (1), following the secondary tasks in the null space.
/// A target out of reach ends at the closest pose found; nothing becomes NaN.
pub fn solve(chain: &mut Chain, target: Vector3<f64>, tasks: &[Secondary], opts: &SolveOptions) -> Solution {
    let mut gain = 1.0;
    let mut kicks = 0;
    let mut last_error = f64::INFINITY;
    let mut best = (f64::INFINITY, chain.rotations());
    for it in 0..opts.max_iterations {
        let e = target - chain.forward().1;
        let err = e.norm();
        if err < best.0 {
            best = (err, chain.rotations());
        }
        let j = chain.jacobian();
        // The secondary tasks, in the null space of the main one; done when they have nothing left to do.
        let secondary = if tasks.is_empty() || gain < 1e-6 {
            None
        } else {
            let g = secondary_gradient(chain, tasks);
            let n = null_projector(&j);
            let mut s = &n * (-&g * gain);
            // A cost left but no slope in the null space: a stationary point of the posture (an elbow
            // at the very top of the circle it can swing on). A small turn within the null space leaves it.
            if g.norm() > 1e-6 && s.norm() < 1e-6 && kicks < 8 {
                kicks += 1;
                let (k, _) = n.diagonal().argmax();
                s = n.column(k) * (0.05 / n.column(k).norm().max(1e-12));
            }
            Some(s)
        };
        let idle = secondary.as_ref().is_none_or(|s| s.norm() < 1e-6);
        if err <= opts.tolerance && idle {
            return Solution { iterations: it, error: err, reached: true };
        }
        // A secondary task that keeps the error from falling is weakened; at the target it regains its
        // strength, since there the null space is all it moves.
        if err > opts.tolerance && err > last_error {
            gain *= 0.5;
        } else if err <= opts.tolerance {
            gain = (gain * 1.5).min(1.0);
        }
        last_error = err;
        let step = if err > opts.max_step { e * (opts.max_step / err) } else { e };
        let mut dtheta = dls(&j, opts.damping) * DVector::from_column_slice(step.as_slice());
        if let Some(s) = secondary {
            dtheta += s;
        }
        if dtheta.iter().any(|x| !x.is_finite()) {
            break;
        }
        chain.apply(dtheta.as_slice());
    }
    // Out of iterations: keep the pose if it reaches, else the closest one seen.
    if (target - chain.forward().1).norm() > opts.tolerance {
        chain.set_rotations(&best.1);
    }
    let err = (target - chain.forward().1).norm();
    Solution { iterations: opts.max_iterations, error: err, reached: err <= opts.tolerance }
}

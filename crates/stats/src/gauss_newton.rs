//! The Gauss–Newton iteration shared by every mean estimate of the crate
//! (thesis §2.5.2, eqs. 2.39–2.45).
//!
//! Each estimate — the weighted mean of data (MLE), the product of Gaussians,
//! conditioning and the GMR output mean — maximises a log-likelihood of the
//! form (2.39), f(μ) = −½ ε(μ)ᵀ W ε(μ). Its Gauss–Newton update (2.44) is a
//! tangent vector Δ at the current estimate (Table 2.3 lists Δ for each case),
//! and the estimate moves along the geodesic, μ ← Exp_μ(Δ) (2.45). The loop
//! here owns that move and the stopping rule; the caller supplies Δ.

use riepbd_manifold_core::InputError;
use riepbd_manifold_core::Manifold;
use riepbd_manifold_core::numeric::scratch;
use serde::{Deserialize, Serialize};

use crate::error::{Result, StatsError};

/// Stopping rule of a Gauss–Newton mean estimate.
///
/// The iteration stops when ‖Δ‖ ≤ `tol` · (1 + s), where s is the spread the
/// step reports (the RMS length of the tangent residuals): the test is
/// relative for widely spread data and absolute for concentrated data. It fails
/// with [`StatsError::NotConverged`] after `max_iter` evaluations of Δ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct GaussNewton {
    /// Tolerance on the update length.
    pub tol: f64,
    /// Cap on the number of updates.
    pub max_iter: usize,
}

impl Default for GaussNewton {
    fn default() -> Self {
        GaussNewton {
            tol: 1e-10,
            max_iter: 100,
        }
    }
}

riepbd_manifold_core::option_setters!(GaussNewton {
    tol: f64,
    max_iter: usize
});

impl GaussNewton {
    /// Checks the options.
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`] for a non-positive tolerance or a zero cap.
    pub fn validate(&self) -> Result<()> {
        if !(self.tol > 0.0 && self.tol.is_finite()) {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "GaussNewton::tol",
                value: self.tol.to_string(),
                reason: "must be positive and finite",
            }));
        }
        if self.max_iter == 0 {
            return Err(StatsError::Input(InputError::InvalidParameter {
                name: "GaussNewton::max_iter",
                value: "0".into(),
                reason: "at least one iteration is needed",
            }));
        }
        Ok(())
    }

    /// The checked form of these options: `self` if
    /// [`validate`](Self::validate) accepts it, so that
    /// `Options::new().field(value).check()?` fails early, where the options
    /// are written.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }
}

/// What a Gauss–Newton estimate did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GnReport {
    /// Number of evaluations of Δ (the last one found Δ below tolerance).
    pub iterations: usize,
    /// ‖Δ‖ at the last evaluation.
    pub last_step: f64,
}

/// Runs the iteration from `mean`, which holds the estimate on return.
///
/// `step(mean, delta)` writes Δ at `mean` into `delta` and returns the spread
/// s of the stopping rule. The estimate returned is the last point at which Δ
/// was evaluated (the final, sub-tolerance Δ is not applied), so whatever the
/// step computed at that point — e.g. residuals for a covariance — belongs to
/// the returned mean.
///
/// # Errors
/// Errors of `step` or of the exponential map, and [`StatsError::NotConverged`]
/// (naming `what`) at the iteration cap.
pub(crate) fn iterate(
    manifold: &dyn Manifold,
    opts: &GaussNewton,
    what: &dyn Fn() -> String,
    mean: &mut [f64],
    step: impl FnMut(&[f64], &mut [f64]) -> Result<f64>,
) -> Result<GnReport> {
    iterate_with(manifold, opts, what, mean, None, step)
}

/// As [`iterate`], with the moves extrapolated by Anderson acceleration
/// (see [`Anderson`]); the stopping rule still tests the plain
/// Gauss–Newton step, so the estimate returned is the same fixed point.
pub(crate) fn iterate_accelerated(
    manifold: &dyn Manifold,
    opts: &GaussNewton,
    what: &dyn Fn() -> String,
    mean: &mut [f64],
    step: impl FnMut(&[f64], &mut [f64]) -> Result<f64>,
) -> Result<GnReport> {
    let mut anderson = Anderson::new(manifold.dim());
    iterate_with(manifold, opts, what, mean, Some(&mut anderson), step)
}

fn iterate_with(
    manifold: &dyn Manifold,
    opts: &GaussNewton,
    what: &dyn Fn() -> String,
    mean: &mut [f64],
    mut anderson: Option<&mut Anderson>,
    mut step: impl FnMut(&[f64], &mut [f64]) -> Result<f64>,
) -> Result<GnReport> {
    opts.validate()?;
    // Stack buffers for the usual sizes: a query of a batch allocates nothing.
    let (mut delta_stack, mut delta_heap) = ([0.0; 32], Vec::new());
    let (mut next_stack, mut next_heap) = ([0.0; 32], Vec::new());
    let delta = scratch(&mut delta_stack, &mut delta_heap, manifold.dim());
    let next = scratch(&mut next_stack, &mut next_heap, manifold.ambient_dim());
    let mut last_step = f64::INFINITY;
    for iteration in 1..=opts.max_iter {
        let spread = step(mean, delta)?;
        last_step = riepbd_manifold_core::numeric::norm(delta);
        if !last_step.is_finite() {
            return Err(StatsError::Input(InputError::NonFinite {
                what: format!("Gauss-Newton update of the {}", what()),
                index: delta.iter().position(|v| !v.is_finite()).unwrap_or(0),
                value: last_step,
            }));
        }
        if last_step <= opts.tol * (1.0 + spread) {
            return Ok(GnReport {
                iterations: iteration,
                last_step,
            });
        }
        if let Some(a) = anderson.as_deref_mut() {
            a.extrapolate(delta);
        }
        manifold
            .exp_into(mean, delta, next)
            .map_err(|e| StatsError::at(format!("Gauss-Newton update of the {}", what()), e))?;
        mean.copy_from_slice(next);
    }
    Err(StatsError::NotConverged {
        what: format!("Gauss-Newton estimate of the {}", what()),
        iterations: opts.max_iter,
        last_step,
        tol: opts.tol,
    })
}

/// Anderson acceleration of the fixed-point map μ ↦ Exp_μ(Δ(μ)).
///
/// Gauss–Newton converges only linearly on curved spaces (the residuals'
/// Jacobian is −I only at zero distance, and the transported weights move
/// with the estimate): each step shrinks by a roughly constant factor along a
/// few dominant directions. Anderson acceleration keeps the differences of
/// the last m plain steps, ΔG = [g_k − g_{k−1}, …], and of the moves, ΔX, and
/// moves by
///
/// s = g − (ΔX + ΔG) γ,  γ = argmin ‖g − ΔG γ‖,
///
/// which for a linear map g(x) = A (x* − x) lands on x* once the history
/// spans the error. Moves are taken in successive tangent spaces whose
/// coordinates differ by O(‖s‖²), which the acceleration absorbs. A move that
/// is not finite or more than `MAX_GAIN` times the plain step is replaced by
/// the plain step, and the history restarts.
#[derive(Debug, Clone)]
pub(crate) struct Anderson {
    dim: usize,
    /// One allocation for all the vectors of `dim` numbers (see [`Parts`]).
    buf: Vec<f64>,
    primed: bool,
    /// Columns of ΔG and ΔX in use, ≤ `DEPTH`.
    len: usize,
}

/// The vectors of an [`Anderson`] state.
struct Parts<'a> {
    /// The last plain step and move.
    last_step: &'a mut [f64],
    last_move: &'a mut [f64],
    /// Columns of ΔG and ΔX, `dim` numbers each, oldest first.
    dg: &'a mut [f64],
    dx: &'a mut [f64],
    /// The extrapolated move.
    next: &'a mut [f64],
}

impl Anderson {
    /// Largest ratio ‖s‖ / ‖g‖ accepted.
    const MAX_GAIN: f64 = 10.0;
    /// History length m.
    const DEPTH: usize = 3;

    pub(crate) fn new(dim: usize) -> Self {
        Anderson {
            dim,
            buf: vec![0.0; (3 + 2 * Self::DEPTH) * dim],
            primed: false,
            len: 0,
        }
    }

    fn parts(buf: &mut [f64], n: usize) -> Parts<'_> {
        let (last_step, rest) = buf.split_at_mut(n);
        let (last_move, rest) = rest.split_at_mut(n);
        let (dg, rest) = rest.split_at_mut(Self::DEPTH * n);
        let (dx, next) = rest.split_at_mut(Self::DEPTH * n);
        Parts {
            last_step,
            last_move,
            dg,
            dx,
            next,
        }
    }

    fn restart(&mut self, delta: &[f64]) {
        let p = Self::parts(&mut self.buf, self.dim);
        p.last_step.copy_from_slice(delta);
        p.last_move.copy_from_slice(delta);
        self.len = 0;
        self.primed = true;
    }

    /// Column `c` of a history.
    fn col(h: &[f64], dim: usize, c: usize) -> &[f64] {
        &h[c * dim..(c + 1) * dim]
    }

    /// Turns the plain step `delta` into the move to take, in place.
    pub(crate) fn extrapolate(&mut self, delta: &mut [f64]) {
        if !self.primed {
            self.restart(delta);
            return;
        }
        let n = self.dim;
        let Parts {
            last_step,
            last_move,
            dg,
            dx,
            next,
        } = Self::parts(&mut self.buf, n);
        if self.len == Self::DEPTH {
            // Drop the oldest column.
            dg.copy_within(n.., 0);
            dx.copy_within(n.., 0);
            self.len -= 1;
        }
        let c = self.len;
        for i in 0..n {
            dg[c * n + i] = delta[i] - last_step[i];
            dx[c * n + i] = last_move[i];
        }
        self.len += 1;
        // Normal equations (ΔGᵀ ΔG) γ = ΔGᵀ g, solved by Cholesky with a
        // relative ridge so that nearly dependent columns do not blow up.
        let m = self.len;
        let mut gram = [[0.0; Self::DEPTH]; Self::DEPTH];
        let mut rhs = [0.0; Self::DEPTH];
        for a in 0..m {
            let ga = Self::col(dg, n, a);
            for b in 0..=a {
                let v: f64 = ga.iter().zip(Self::col(dg, n, b)).map(|(x, y)| x * y).sum();
                gram[a][b] = v;
                gram[b][a] = v;
            }
            rhs[a] = ga.iter().zip(delta.iter()).map(|(x, y)| x * y).sum();
        }
        let gamma = solve_ridge(&mut gram, &mut rhs, m);
        let plain_norm = riepbd_manifold_core::numeric::norm(delta);
        next.copy_from_slice(delta);
        if let Some(gamma) = gamma {
            for (c, &gc) in gamma.iter().enumerate().take(m) {
                let (dxc, dgc) = (Self::col(dx, n, c), Self::col(dg, n, c));
                for i in 0..n {
                    next[i] -= gc * (dxc[i] + dgc[i]);
                }
            }
        }
        let norm = riepbd_manifold_core::numeric::norm(next);
        if gamma.is_none() || !norm.is_finite() || norm > Self::MAX_GAIN * plain_norm {
            self.restart(delta);
            return;
        }
        last_step.copy_from_slice(delta);
        last_move.copy_from_slice(next);
        delta.copy_from_slice(next);
    }
}

/// Solves the m × m SPD system `gram` γ = `rhs` (m ≤ 3) after adding
/// 1e-12 · trace to the diagonal; `None` when it is still not positive definite.
fn solve_ridge(
    gram: &mut [[f64; Anderson::DEPTH]; Anderson::DEPTH],
    rhs: &mut [f64; Anderson::DEPTH],
    m: usize,
) -> Option<[f64; Anderson::DEPTH]> {
    let trace: f64 = (0..m).map(|i| gram[i][i]).sum();
    if !(trace > 0.0 && trace.is_finite()) {
        return None;
    }
    for i in 0..m {
        gram[i][i] += 1e-12 * trace;
    }
    // Cholesky in place (lower), then forward and back substitution.
    for j in 0..m {
        let mut d = gram[j][j];
        for k in 0..j {
            d -= gram[j][k] * gram[j][k];
        }
        if d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        gram[j][j] = d;
        for i in j + 1..m {
            let mut v = gram[i][j];
            for k in 0..j {
                v -= gram[i][k] * gram[j][k];
            }
            gram[i][j] = v / d;
        }
    }
    let mut y = *rhs;
    for i in 0..m {
        for k in 0..i {
            y[i] -= gram[i][k] * y[k];
        }
        y[i] /= gram[i][i];
    }
    for i in (0..m).rev() {
        for k in i + 1..m {
            y[i] -= gram[k][i] * y[k];
        }
        y[i] /= gram[i][i];
    }
    Some(y)
}

#[cfg(test)]
mod anderson_tests {
    use super::Anderson;

    #[test]
    fn a_linear_contraction_is_solved_once_the_history_spans_it() {
        // x ↦ x + g(x), g(x) = A (x* − x) with A = diag(0.3, 0.8): plain
        // iteration contracts by 0.7 and 0.2 per step; with two differences
        // in the history Anderson lands on x*.
        let target = [1.0, -2.0];
        let g = |x: &[f64; 2]| [0.3 * (target[0] - x[0]), 0.8 * (target[1] - x[1])];
        let mut a = Anderson::new(2);
        let mut x = [0.0, 0.0];
        for _ in 0..3 {
            let mut d = g(&x);
            a.extrapolate(&mut d);
            x = [x[0] + d[0], x[1] + d[1]];
        }
        // Exact but for the 1e-12 relative ridge of the normal equations,
        // amplified by their conditioning (the two columns are 0.5 apart).
        assert!(
            (x[0] - 1.0).abs() < 1e-8 && (x[1] + 2.0).abs() < 1e-8,
            "{x:?}"
        );
        let mut d = g(&x);
        a.extrapolate(&mut d);
        assert!(
            d[0].abs() < 1e-8 && d[1].abs() < 1e-8,
            "at x* the move is ~0: {d:?}"
        );
    }

    #[test]
    fn a_wild_extrapolation_falls_back_to_the_plain_step() {
        let mut a = Anderson::new(1);
        let mut d = [1.0];
        a.extrapolate(&mut d);
        // Almost the same step again: γ is huge, the move is rejected.
        let mut d = [0.999_999];
        a.extrapolate(&mut d);
        assert_eq!(d, [0.999_999]);
    }
}

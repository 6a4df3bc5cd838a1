//! The matrix sign function by Newton's iteration, the core of the CARE
//! solver and of its closed-loop certificate.
//!
//! Z₀ = Z, Z ← (Z/c + c Z⁻¹)/2 converges quadratically to sign(Z) for a Z
//! without eigenvalues on the imaginary axis. The scaling factor is
//! c = (‖Z‖_F/‖Z⁻¹‖_F)^{1/2} (Frobenius-norm scaling) here; the Lyapunov
//! solver uses determinant scaling c = |det Z|^{1/n} (Byers 1987). The
//! inverses are Gauss–Jordan eliminations
//! ([`invert_in_place`](riepbd_manifold_core::linalg::invert_in_place)) on a
//! row-major copy, which at the sizes of (3.2) (2n = 48) cost far less than a
//! general dense library call.
//!
//! [`SignStop`] is the scaling switch and stopping rule that both sign
//! iterations share.

use faer::Mat;
use riepbd_manifold_core::linalg::invert_in_place;

use super::RiccatiOptions;
use crate::error::{ControlError, Result};

/// The scaling switch and stopping rule shared by the sign iterations:
/// scaling is dropped once the relative change is below 10⁻² (it would spoil
/// the quadratic convergence of the plain Newton iteration), and the
/// iteration stops at `tol` or when the change stagnates below 10⁻⁸.
pub(super) struct SignStop {
    /// Whether the next step is scaled.
    pub(super) scale: bool,
    last: f64,
}

impl SignStop {
    pub(super) fn new() -> Self {
        SignStop {
            scale: true,
            last: f64::INFINITY,
        }
    }

    /// Records a step's relative change; true when the iteration has converged.
    pub(super) fn converged(&mut self, change: f64, tol: f64) -> bool {
        if change < 1e-2 {
            self.scale = false;
        }
        let done = change <= tol || (change < 1e-8 && change >= self.last);
        self.last = change;
        done
    }

    /// The error of an iteration that ran out of steps.
    pub(super) fn error(&self, what: impl Into<String>, iterations: usize) -> ControlError {
        ControlError::NotConverged {
            what: what.into(),
            iterations,
            last_change: self.last,
        }
    }
}

/// The matrix sign iteration on a square matrix; returns sign(Z) and the
/// iteration count.
///
/// # Errors
/// A singular iterate (an eigenvalue on the imaginary axis) or no
/// convergence within `opts.max_iter`.
pub(super) fn sign_iteration(
    z: Mat<f64>,
    opts: &RiccatiOptions,
    what: &str,
) -> Result<(Mat<f64>, usize)> {
    let n = z.nrows();
    let mut cur: Vec<f64> = (0..n * n).map(|k| z[(k / n, k % n)]).collect();
    let mut inv = cur.clone();
    let mut perm = vec![0; n];
    let mut stop = SignStop::new();
    for it in 1..=opts.max_iter {
        inv.copy_from_slice(&cur);
        let log_det = invert_in_place(&mut inv, n, &mut perm).ok_or_else(|| {
            ControlError::NotStabilisable {
                equation: "CARE",
                reason: format!(
                    "{what} became singular at iteration {it}: an eigenvalue on the imaginary axis"
                ),
            }
        })?;
        // Frobenius-norm scaling c = (‖Z‖_F/‖Z⁻¹‖_F)^{1/2} (one iteration fewer
        // than determinant scaling on the bimanual Hamiltonian); the
        // determinant still flags a singular iterate.
        let c = if stop.scale && log_det.is_finite() {
            let nz: f64 = cur.iter().map(|v| v * v).sum::<f64>().sqrt();
            let ni: f64 = inv.iter().map(|v| v * v).sum::<f64>().sqrt();
            (nz / ni).sqrt()
        } else {
            1.0
        };
        let (a, b) = (0.5 / c, 0.5 * c);
        let (mut diff, mut norm) = (0.0, 0.0);
        for (x, y) in cur.iter_mut().zip(&inv) {
            let next = a * *x + b * y;
            diff += (next - *x) * (next - *x);
            norm += next * next;
            *x = next;
        }
        let change = (diff / norm.max(f64::MIN_POSITIVE)).sqrt();
        if stop.converged(change, opts.tol) {
            return Ok((Mat::from_fn(n, n, |i, j| cur[i * n + j]), it));
        }
    }
    Err(stop.error(what, opts.max_iter))
}

//! The linear matrix equations of the Newton refinement steps: the
//! continuous Lyapunov equation Fᵀ Y + Y F + W = 0 (Newton–Kleinman step of
//! the CARE) and the Stein equation Fᵀ Y F − Y + W = 0 (Hewer step of the
//! DARE).

use faer::{Mat, MatRef};

use super::RiccatiOptions;
use super::checks::check_matrix;
use super::sign::SignStop;
use crate::dense::{Dense, all_finite, sym_in_place};
use crate::error::{ControlError, Result};

/// An LU-based inverse with ln|det|; `None` for a singular or non-finite
/// result.
fn inverse_and_log_det(z: &Mat<f64>, dense: Dense) -> Option<(Mat<f64>, f64)> {
    let lu = dense.lu(z);
    let u = lu.u();
    let mut log_det = 0.0;
    for i in 0..u.nrows() {
        let p = u[(i, i)].abs();
        if !(p > 0.0) || !p.is_finite() {
            return None;
        }
        log_det += p.ln();
    }
    let inv = lu.inverse();
    all_finite(&inv).then_some((inv, log_det))
}

/// Solves the Lyapunov equation Fᵀ Y + Y F + W = 0 for a Hurwitz F by the
/// sign function of [[F, 0], [W, −Fᵀ]], written as the coupled iteration
/// E ← (E/c + c E⁻¹)/2, V ← (V/c + c E⁻ᵀ V E⁻¹)/2 from (F, W) with
/// determinant scaling c = |det E|^{1/n} (Byers 1987); Y = V_∞/2.
///
/// # Errors
/// A singular iterate (F has an eigenvalue on the imaginary axis) or no
/// convergence.
pub fn lyapunov(f: MatRef<'_, f64>, w: MatRef<'_, f64>, opts: &RiccatiOptions) -> Result<Mat<f64>> {
    let n = f.nrows();
    check_matrix(f, "Lyapunov F", n, n)?;
    check_matrix(w, "Lyapunov W", n, n)?;
    let dense = Dense::new(opts.par);
    let mut e = f.to_owned();
    let mut v = w.to_owned();
    let mut stop = SignStop::new();
    for _ in 0..opts.max_iter {
        let (inv, log_det) =
            inverse_and_log_det(&e, dense).ok_or_else(|| ControlError::NotStabilisable {
                equation: "CARE",
                reason:
                    "the closed loop of the Newton step has an eigenvalue on the imaginary axis"
                        .into(),
            })?;
        let c = if stop.scale {
            (log_det / n as f64).exp()
        } else {
            1.0
        };
        let e_next = faer::Scale(0.5 / c) * &e + faer::Scale(0.5 * c) * &inv;
        let v_next = faer::Scale(0.5 / c) * &v
            + faer::Scale(0.5 * c) * dense.mul3(inv.transpose(), &v, &inv);
        let change = (&e_next - &e).norm_l2() / e_next.norm_l2().max(f64::MIN_POSITIVE);
        e = e_next;
        v = v_next;
        if stop.converged(change, opts.tol) {
            // sign(F) = −I when F is Hurwitz.
            let defect = (0..n).map(|i| (e[(i, i)] + 1.0).abs()).fold(0.0, f64::max);
            if defect > 1e-6 {
                return Err(ControlError::NotStabilisable {
                    equation: "CARE",
                    reason: format!(
                        "the closed loop of the Newton step is not Hurwitz (sign defect {defect:e})"
                    ),
                });
            }
            let mut y = faer::Scale(0.5) * &v;
            sym_in_place(&mut y);
            return Ok(y);
        }
    }
    Err(stop.error("Lyapunov sign iteration", opts.max_iter))
}

/// Solves the Stein equation Fᵀ Y F − Y + W = 0 for a Schur-stable F by
/// Smith's doubling: Y ← Y + Tᵀ Y T, T ← T² from (W, F).
///
/// # Errors
/// No convergence (F is not Schur stable).
pub fn stein(f: MatRef<'_, f64>, w: MatRef<'_, f64>, opts: &RiccatiOptions) -> Result<Mat<f64>> {
    let n = f.nrows();
    check_matrix(f, "Stein F", n, n)?;
    check_matrix(w, "Stein W", n, n)?;
    let dense = Dense::new(opts.par);
    let mut t = f.to_owned();
    let mut y = w.to_owned();
    let mut last = f64::INFINITY;
    for _ in 0..opts.max_iter {
        let add = dense.mul3(t.transpose(), &y, &t);
        y = &y + &add;
        t = dense.mul(&t, &t);
        let change = add.norm_l2() / y.norm_l2().max(f64::MIN_POSITIVE);
        if !change.is_finite() {
            break;
        }
        if change <= 1e-16 || t.norm_l2() < 1e-300 {
            sym_in_place(&mut y);
            return Ok(y);
        }
        last = change;
    }
    Err(ControlError::NotStabilisable {
        equation: "DARE",
        reason: format!(
            "Smith's doubling of the Stein equation diverged (last change {last:e}): the closed \
             loop is not Schur stable"
        ),
    })
}

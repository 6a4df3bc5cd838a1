//! The continuous algebraic Riccati equation (thesis eq. 3.6)
//! Aᵀ X + X A − X G X + Q = 0, G = B R⁻¹ Bᵀ, K = R⁻¹ Bᵀ X.
//!
//! 1. Balance: with X = s X̃ the equation becomes
//!    Aᵀ X̃ + X̃ A − X̃ (s G) X̃ + Q/s = 0; s = √(‖Q‖/‖G‖) equalises ‖sG‖ and
//!    ‖Q/s‖.
//! 2. W = sign H of the Hamiltonian H = [[A, −sG], [−Q/s, −Aᵀ]]; its stable
//!    invariant subspace ker(W + I) is the graph of X̃:
//!    [W₁₂; W₂₂ + I] X̃ = −[W₁₁ + I; W₂₁], solved by least squares (QR).
//! 3. Newton–Kleinman refinement on the correction: Fᵀ Δ + Δ F = −Res(X),
//!    F = A − G X, while the residual decreases.
//! 4. Certificate of A − BK as [`RiccatiOptions::stability`] says.

use faer::{Mat, MatRef};

use super::checks::{Checked, accept_residual, check_inputs};
use super::lyapunov::lyapunov;
use super::sign::sign_iteration;
use super::spectrum::spectral_abscissa;
use super::{RiccatiOptions, RiccatiSolution};
use crate::dense::{Dense, all_finite, sym_in_place};
use crate::error::{ControlError, Result};

/// The CARE residual Aᵀ X + X A − X G X + Q and its relative size.
fn care_residual(c: &Checked, x: &Mat<f64>, dense: Dense) -> (Mat<f64>, f64) {
    let ax = dense.mul(c.a.transpose(), x);
    let xa = ax.transpose().to_owned();
    let xgx = dense.mul3(x, &c.g, x);
    let res = &ax + &xa - &xgx + &c.q;
    let scale = ax.norm_l2() + xa.norm_l2() + xgx.norm_l2() + c.q.norm_l2();
    let rel = res.norm_l2() / scale.max(f64::MIN_POSITIVE);
    (res, rel)
}

/// Solves the CARE Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0 (thesis eq. 3.6) for its
/// stabilising solution.
///
/// # Errors
/// [`ControlError::Dimension`], [`ControlError::NonFinite`],
/// [`ControlError::Input`] (invalid options, a non-symmetric Q or R), R not
/// positive definite, Q not positive semi-definite,
/// [`ControlError::NotStabilisable`], [`ControlError::NotConverged`] or
/// [`ControlError::Residual`].
pub fn care(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    opts.validate()?;
    let dense = Dense::new(opts.par);
    let c = check_inputs(a, b, q, r, dense)?;
    let n = c.a.nrows();
    let (gn, qn) = (c.g.norm_l2(), c.q.norm_l2());
    let s = if gn > 0.0 && qn > 0.0 {
        (qn / gn).sqrt()
    } else {
        1.0
    };
    let h = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => c.a[(i, j)],
        (true, false) => -s * c.g[(i, j - n)],
        (false, true) => -c.q[(i - n, j)] / s,
        (false, false) => -c.a[(j - n, i - n)],
    });
    let (w, iterations) = sign_iteration(h, opts, "CARE sign iteration")?;
    // [W12; W22 + I] X = −[W11 + I; W21]
    let lhs = Mat::from_fn(2 * n, n, |i, j| {
        let v = w[(i, n + j)];
        if i >= n && i - n == j { v + 1.0 } else { v }
    });
    let rhs = Mat::from_fn(2 * n, n, |i, j| {
        let v = w[(i, j)];
        -(if i == j { v + 1.0 } else { v })
    });
    let qr = dense.qr(&lhs);
    let rfac = qr.r();
    let (rmax, rmin) = (0..n).fold((0.0_f64, f64::INFINITY), |(mx, mn), i| {
        let d = rfac[(i, i)].abs();
        (mx.max(d), mn.min(d))
    });
    if !(rmin > 1e-13 * rmax) {
        return Err(ControlError::NotStabilisable {
            equation: "CARE",
            reason: format!(
                "the stable invariant subspace of the Hamiltonian is not the graph of a matrix \
                 (conditioning {:e})",
                rmin / rmax
            ),
        });
    }
    let mut x = faer::Scale(s) * qr.solve_lstsq(&rhs);
    sym_in_place(&mut x);
    if !all_finite(&x) {
        return Err(ControlError::NotStabilisable {
            equation: "CARE",
            reason: "the sign function gave a non-finite solution".into(),
        });
    }
    let (mut res, mut rel) = care_residual(&c, &x, dense);
    let mut refinements = 0;
    while refinements < opts.max_refine && rel > opts.refine_below {
        let f = &c.a - dense.mul(&c.g, &x);
        let Ok(delta) = lyapunov(f.as_ref(), res.as_ref(), opts) else {
            break;
        };
        let x_next = &x + &delta;
        let (res_next, rel_next) = care_residual(&c, &x_next, dense);
        if !(rel_next < rel) {
            break;
        }
        x = x_next;
        res = res_next;
        rel = rel_next;
        refinements += 1;
    }
    let gain = dense.mul(&c.rinv_bt, &x);
    let f = &c.a - dense.mul(&c.b, &gain);
    if opts.stability.certifies() {
        let (sign, _) = sign_iteration(f.clone(), opts, "sign of the closed loop A − BK")?;
        let defect = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| (sign[(i, j)] + if i == j { 1.0 } else { 0.0 }).abs())
            .fold(0.0, f64::max);
        if !(defect < 1e-6) {
            return Err(ControlError::NotStabilisable {
                equation: "CARE",
                reason: format!(
                    "the closed loop A − BK is not Hurwitz (its sign function differs from −I by {defect:e})"
                ),
            });
        }
    }
    let closed_loop = if opts.stability.wants_spectrum() {
        let abscissa = spectral_abscissa(&f, "CARE", dense)?;
        if !(abscissa < 0.0) {
            return Err(ControlError::NotStabilisable {
                equation: "CARE",
                reason: format!(
                    "the closed loop A − BK has an eigenvalue with Re λ = {abscissa:e}"
                ),
            });
        }
        Some(abscissa)
    } else {
        None
    };
    accept_residual("CARE", rel, opts)?;
    Ok(RiccatiSolution {
        x,
        gain,
        residual: rel,
        iterations,
        refinements,
        closed_loop,
    })
}

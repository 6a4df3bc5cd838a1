//! The discrete algebraic Riccati equation
//! Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0,
//! K = (R + Bᵀ X B)⁻¹ Bᵀ X A.
//!
//! 1. The structured doubling algorithm from (A₀, G₀, H₀) = (A, B R⁻¹ Bᵀ, Q):
//!    W = I + G H, A ← A W⁻¹ A, G ← G + A W⁻¹ G Aᵀ, H ← H + Aᵀ H W⁻¹ A;
//!    H converges quadratically to X.
//! 2. Hewer refinement on the correction: Fᵀ Δ F − Δ = −Res(X),
//!    F = A − B K, while the residual decreases.
//! 3. Certificate of A − BK by its spectral radius, unless
//!    [`StabilityCheck::Skip`](super::StabilityCheck::Skip).

use faer::{Mat, MatRef};

use super::checks::{Checked, accept_residual, check_inputs};
use super::lyapunov::stein;
use super::spectrum::spectral_radius;
use super::{RiccatiOptions, RiccatiSolution};
use crate::dense::{Dense, all_finite, sym_in_place};
use crate::error::{ControlError, Result};

/// The DARE terms: residual, relative residual and gain K.
fn dare_residual(c: &Checked, x: &Mat<f64>, dense: Dense) -> Result<(Mat<f64>, f64, Mat<f64>)> {
    let xa = dense.mul(x, &c.a);
    let atxa = dense.mul(c.a.transpose(), &xa);
    let btxa = dense.mul(c.b.transpose(), &xa);
    let s = &c.r + dense.mul3(c.b.transpose(), x, &c.b);
    let llt = dense
        .llt(&s)
        .ok_or_else(|| ControlError::NotPositiveDefinite {
            what: "R + Bᵀ X B".into(),
            min_eigenvalue: 0.0,
        })?;
    let k = llt.solve(&btxa);
    let corr = dense.mul(btxa.transpose(), &k);
    let res = &atxa - x - &corr + &c.q;
    let scale = atxa.norm_l2() + x.norm_l2() + corr.norm_l2() + c.q.norm_l2();
    let rel = res.norm_l2() / scale.max(f64::MIN_POSITIVE);
    Ok((res, rel, k))
}

/// Solves the DARE Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0 for its
/// stabilising solution.
///
/// # Errors
/// As [`care`](super::care).
pub fn dare(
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
    let eye = Mat::<f64>::identity(n, n);
    let (mut ak, mut gk, mut hk) = (c.a.clone(), c.g.clone(), c.q.clone());
    let mut iterations = 0;
    let mut last = f64::INFINITY;
    loop {
        iterations += 1;
        if iterations > opts.max_iter {
            return Err(ControlError::NotConverged {
                what: "DARE doubling".into(),
                iterations: opts.max_iter,
                last_change: last,
            });
        }
        let w = &eye + dense.mul(&gk, &hk);
        let lu = dense.lu(&w);
        let winv_a = lu.solve(&ak);
        let winv_g = lu.solve(&gk);
        let h_next = &hk + dense.mul3(ak.transpose(), &hk, &winv_a);
        let g_next = &gk + dense.mul3(&ak, &winv_g, ak.transpose());
        let a_next = dense.mul(&ak, &winv_a);
        if !all_finite(&h_next) || !all_finite(&a_next) {
            return Err(ControlError::NotStabilisable {
                equation: "DARE",
                reason: format!("the doubling iteration diverged at step {iterations}"),
            });
        }
        let change = (&h_next - &hk).norm_l2() / h_next.norm_l2().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        sym_in_place(&mut gk);
        sym_in_place(&mut hk);
        if change <= opts.tol || ak.norm_l2() <= opts.tol * 1e-3 {
            break;
        }
        last = change;
    }
    let mut x = hk;
    let (mut res, mut rel, mut k) = dare_residual(&c, &x, dense)?;
    let mut refinements = 0;
    while refinements < opts.max_refine && rel > opts.refine_below {
        let f = &c.a - dense.mul(&c.b, &k);
        let Ok(delta) = stein(f.as_ref(), res.as_ref(), opts) else {
            break;
        };
        let x_next = &x + &delta;
        let Ok((res_next, rel_next, k_next)) = dare_residual(&c, &x_next, dense) else {
            break;
        };
        if !(rel_next < rel) {
            break;
        }
        x = x_next;
        res = res_next;
        rel = rel_next;
        k = k_next;
        refinements += 1;
    }
    let closed_loop = if opts.stability.certifies() {
        let f = &c.a - dense.mul(&c.b, &k);
        let radius = spectral_radius(&f, "DARE", dense)?;
        if !(radius < 1.0) {
            return Err(ControlError::NotStabilisable {
                equation: "DARE",
                reason: format!("the closed loop A − BK has spectral radius {radius:e} ≥ 1"),
            });
        }
        Some(radius)
    } else {
        None
    };
    accept_residual("DARE", rel, opts)?;
    Ok(RiccatiSolution {
        x,
        gain: k,
        residual: rel,
        iterations,
        refinements,
        closed_loop,
    })
}

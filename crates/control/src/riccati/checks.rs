//! Validation of the solvers' inputs, also used by the LQR layer and by
//! [`Weight`](crate::Weight): shapes and finiteness of a matrix, symmetry,
//! positive (semi-)definiteness, and the checked system (A, B, Q, R) with
//! G = B R⁻¹ Bᵀ and R⁻¹ Bᵀ formed once for both equations.
//!
//! Definiteness is decided by a Cholesky factorisation
//! ([`factor_kernel`](riepbd_manifold_core::linalg::factor_kernel), n³/6
//! operations); the smallest eigenvalue is computed only for the message of a
//! failing check.

use faer::{Mat, MatRef};
use riepbd_manifold_core::InputError;
use riepbd_manifold_core::linalg::factor_kernel;
use riepbd_stats::Par;

use super::RiccatiOptions;
use crate::dense::{Dense, sym_in_place};
use crate::error::{ControlError, Result};

/// Checks shape and finiteness of one matrix.
pub(crate) fn check_matrix(m: MatRef<'_, f64>, what: &str, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(ControlError::Dimension {
            what: what.into(),
            expected_rows: rows,
            expected_cols: cols,
            got_rows: m.nrows(),
            got_cols: m.ncols(),
        });
    }
    for j in 0..cols {
        for i in 0..rows {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(ControlError::NonFinite {
                    what: what.into(),
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// The symmetric part of a nearly symmetric matrix; an error if the
/// asymmetry exceeds 1e-9 relative.
pub(crate) fn symmetric(m: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    let n = m.nrows();
    let scale = m.norm_max().max(f64::MIN_POSITIVE);
    let (mut worst, mut at) = (0.0, (0, 0));
    for j in 0..n {
        for i in 0..j {
            let d = (m[(i, j)] - m[(j, i)]).abs();
            if d > worst {
                worst = d;
                at = (i, j);
            }
        }
    }
    if worst > 1e-9 * scale {
        return Err(InputError::NotSymmetric {
            what: what.into(),
            row: at.0,
            col: at.1,
            difference: worst,
        }
        .into());
    }
    Ok(Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)])))
}

/// Smallest eigenvalue of a symmetric matrix, for the message of a failed
/// definiteness check (on the calling thread: one small matrix, once).
fn min_eigenvalue(m: MatRef<'_, f64>, what: &str) -> Result<f64> {
    if m.nrows() == 0 {
        return Ok(f64::INFINITY);
    }
    let ev = Dense::new(Par::Seq)
        .symmetric_eigenvalues(m)
        .ok_or_else(|| ControlError::NotConverged {
            what: format!("eigenvalues of {what}"),
            iterations: 0,
            last_change: f64::INFINITY,
        })?;
    Ok(ev.iter().copied().fold(f64::INFINITY, f64::min))
}

/// Whether the Cholesky factorisation of `m + shift·I` succeeds with every
/// pivot above `floor`.
fn factors(m: &Mat<f64>, shift: f64, floor: f64) -> bool {
    let n = m.nrows();
    let shifted: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            m[(i, j)] + if i == j { shift } else { 0.0 }
        })
        .collect();
    let mut l = vec![0.0; n * n];
    factor_kernel(&shifted, n, &mut l, floor).is_ok()
}

/// Validates a symmetric positive-definite matrix (a cost R, an inertia M)
/// and returns its symmetric part.
pub(crate) fn check_pd(r: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    let r = symmetric(r, what)?;
    let scale = r.norm_max();
    if !(scale > 0.0) || !factors(&r, 0.0, 1e-14 * scale) {
        return Err(ControlError::NotPositiveDefinite {
            what: what.into(),
            min_eigenvalue: min_eigenvalue(r.as_ref(), what)?,
        });
    }
    Ok(r)
}

/// Validates a symmetric positive-semi-definite matrix (a cost Q, a damping
/// C) and returns its symmetric part: Q + δ I must factor with
/// δ = 10⁻¹² max(‖Q‖_max, 1), i.e. no eigenvalue below −δ.
pub(crate) fn check_psd(q: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    let q = symmetric(q, what)?;
    let delta = 1e-12 * q.norm_max().max(1.0);
    if !factors(&q, 2.0 * delta, 0.0) {
        let min = min_eigenvalue(q.as_ref(), what)?;
        if min < -delta {
            return Err(ControlError::NotPositiveSemiDefinite {
                what: what.into(),
                min_eigenvalue: min,
            });
        }
    }
    Ok(q)
}

/// The inputs of both equations after validation: A, B, Q, R, G = B R⁻¹ Bᵀ
/// and R⁻¹ Bᵀ.
pub(super) struct Checked {
    pub(super) a: Mat<f64>,
    pub(super) b: Mat<f64>,
    pub(super) q: Mat<f64>,
    pub(super) r: Mat<f64>,
    pub(super) g: Mat<f64>,
    pub(super) rinv_bt: Mat<f64>,
}

/// Checks (A, B, Q, R): shapes n×n, n×m, n×n, m×m with n, m ≥ 1, finite
/// entries, Q symmetric positive semi-definite and R symmetric positive
/// definite.
pub(super) fn check_inputs(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    dense: Dense,
) -> Result<Checked> {
    let (n, m) = (a.nrows(), b.ncols());
    check_matrix(a, "A", n, n)?;
    check_matrix(b, "B", n, m)?;
    check_matrix(q, "Q", n, n)?;
    check_matrix(r, "R", m, m)?;
    if n == 0 || m == 0 {
        return Err(ControlError::Dimension {
            what: "B (a system needs at least one state and one input)".into(),
            expected_rows: n.max(1),
            expected_cols: m.max(1),
            got_rows: n,
            got_cols: m,
        });
    }
    let q = check_psd(q, "Q")?;
    let r = check_pd(r, "R")?;
    let llt = dense
        .llt(&r)
        .ok_or_else(|| ControlError::NotPositiveDefinite {
            what: "R".into(),
            min_eigenvalue: 0.0,
        })?;
    let rinv_bt = llt.solve(b.transpose());
    let mut g = dense.mul(b, &rinv_bt);
    sym_in_place(&mut g);
    Ok(Checked {
        a: a.to_owned(),
        b: b.to_owned(),
        q,
        r,
        g,
        rinv_bt,
    })
}

/// The relative residual `rel` of `equation` is at most
/// [`RiccatiOptions::accept_residual`].
pub(super) fn accept_residual(
    equation: &'static str,
    rel: f64,
    opts: &RiccatiOptions,
) -> Result<()> {
    if rel <= opts.accept_residual {
        Ok(())
    } else {
        Err(ControlError::Residual {
            equation,
            residual: rel,
            bound: opts.accept_residual,
        })
    }
}

//! Sampling of the continuous system (3.2): the zero-order-hold
//! discretisation used by the closed-loop simulation, the tracking LQR and
//! the DARE, and the matrix exponential it is computed with.
//!
//! Over a step dt with the input held, ẋ = A x + B u gives
//! x_{k+1} = A_d x_k + B_d u_k with A_d = e^{A dt} and
//! B_d = ∫₀^dt e^{Aτ} dτ B, both read from one exponential:
//! exp([[A, B], [0, 0]] dt) = [[A_d, B_d], [0, I]].

use faer::{Mat, MatRef};
use riepbd_manifold_core::InputError;
use riepbd_stats::Par;

use crate::dense::Dense;
use crate::error::Result;
use crate::riccati::checks::check_matrix;

/// Zero-order-hold discretisation of ẋ = A x + B u over a step `dt`:
/// A_d = e^{A dt}, B_d = ∫₀^dt e^{Aτ} dτ B, both read from the exponential of
/// the block matrix [[A, B], [0, 0]] dt, computed where `par` says.
///
/// # Errors
/// Wrong shapes, non-finite entries or a non-positive `dt`.
pub fn discretize(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    dt: f64,
    par: Par,
) -> Result<(Mat<f64>, Mat<f64>)> {
    let (n, m) = (a.nrows(), b.ncols());
    check_matrix(a, "A", n, n)?;
    check_matrix(b, "B", n, m)?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(
            InputError::invalid("dt", dt, "the time step must be positive and finite").into(),
        );
    }
    let big = Mat::from_fn(n + m, n + m, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)] * dt,
        (true, false) => b[(i, j - n)] * dt,
        _ => 0.0,
    });
    let e = expm(&big, par);
    let ad = Mat::from_fn(n, n, |i, j| e[(i, j)]);
    let bd = Mat::from_fn(n, m, |i, j| e[(i, n + j)]);
    Ok((ad, bd))
}

/// The matrix exponential by scaling and squaring of a degree-18 Taylor
/// polynomial, with the scaled matrix of 1-norm ≤ 1/2 (truncation error below
/// 2⁻¹⁹/19! relative, far below round-off); the products run where `par`
/// says.
#[must_use]
pub fn expm(m: &Mat<f64>, par: Par) -> Mat<f64> {
    let dense = Dense::new(par);
    let n = m.nrows();
    let norm1 = (0..n)
        .map(|j| (0..n).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = if norm1 > 0.5 {
        (norm1 / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scaled = faer::Scale(0.5_f64.powi(squarings)) * m;
    // Horner: I + X (I + X/2 (I + X/3 (…)))
    let eye = Mat::<f64>::identity(n, n);
    let mut acc = eye.clone();
    for k in (1..=18).rev() {
        acc = &eye + faer::Scale(1.0 / k as f64) * dense.mul(&scaled, &acc);
    }
    for _ in 0..squarings {
        acc = dense.mul(&acc, &acc);
    }
    acc
}

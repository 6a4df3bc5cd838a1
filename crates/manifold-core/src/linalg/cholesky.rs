//! Cholesky factorisation A = L Lᵀ and the triangular solves built on it, on
//! row-major n×n slices.
//!
//! The factor is computed row by row: for i > j,
//! L_ij = (A_ij − Σ_{k<j} L_ik L_jk) / L_jj and L_ii = √(A_ii − Σ_{k<i} L_ik²),
//! with the sums in increasing k and the division done as a multiplication by
//! the pivot's reciprocal. Every function here runs the same operations in the
//! same order whatever its size dispatch, so a factor is the same bit for bit
//! whether it was computed by [`factor_into`], by [`factor_kernel`] inlined
//! with a constant n, or row by row.

use super::Buf;
use crate::numeric::scratch;

/// Relative size below which a Cholesky pivot counts as zero: a covariance
/// whose condition number exceeds ~1e14 is singular in double precision.
pub const PIVOT_RATIO: f64 = 1e-14;

/// The pivot floor of [`factor_into`]: [`PIVOT_RATIO`] × the largest
/// diagonal entry of `a` in absolute value.
#[inline(always)]
#[must_use]
pub fn pivot_floor(a: &[f64], n: usize) -> f64 {
    PIVOT_RATIO * (0..n).map(|i| a[i * n + i].abs()).fold(0.0, f64::max)
}

/// Writes the Cholesky factor of the SPD n×n matrix `a` (only its lower
/// triangle is read) into `l` (zeros above the diagonal); a pivot at or below
/// [`pivot_floor`] fails.
///
/// # Errors
/// `(pivot, value)` of the first pivot at or below the floor (or NaN).
pub fn factor_into(a: &[f64], n: usize, l: &mut [f64]) -> Result<(), (usize, f64)> {
    crate::with_const_dim!(n, N => factor_kernel(a, N, l, pivot_floor(a, N)),
        _ => factor_kernel(a, n, l, pivot_floor(a, n)))
}

/// The kernel of [`factor_into`] with an explicit pivot floor (`0.0`
/// accepts every positive pivot), inlined where the caller's n is a constant.
///
/// # Errors
/// `(pivot, value)` of the first pivot at or below `floor` (or NaN).
#[inline(always)]
pub fn factor_kernel(a: &[f64], n: usize, l: &mut [f64], floor: f64) -> Result<(), (usize, f64)> {
    let (a, l) = (&a[..n * n], &mut l[..n * n]);
    // The reciprocals of the pivots: a multiplication per entry instead of a
    // division (the pivots are bounded below by `floor`, so they are finite).
    let (mut stack, mut heap) = ([0.0; 32], Vec::new());
    let recip = scratch(&mut stack, &mut heap, n);
    for i in 0..n {
        // Row i from the rows above it: the inner products run over slices.
        let (above, rest) = l.split_at_mut(i * n);
        let row = &mut rest[..n];
        for j in 0..i {
            let (done, lij) = row.split_at_mut(j);
            let s = done
                .iter()
                .zip(&above[j * n..j * n + j])
                .fold(a[i * n + j], |s, (x, y)| s - x * y);
            lij[0] = s * recip[j];
        }
        let s = row[..i].iter().fold(a[i * n + i], |s, x| s - x * x);
        if s.is_nan() || s <= floor {
            return Err((i, s));
        }
        let p = s.sqrt();
        row[i] = p;
        recip[i] = 1.0 / p;
        row[i + 1..].fill(0.0);
    }
    Ok(())
}

/// Solves L Lᵀ x = b in place (forward, then back substitution); sizes up to
/// 8 run kernels compiled for their constant size.
pub fn solve_in_place(l: &[f64], n: usize, b: &mut [f64]) {
    crate::with_const_dim!(n, N => solve_kernel(l, N, b), _ => solve_kernel(l, n, b));
}

/// The kernel of [`solve_in_place`], inlined where n is a constant.
#[inline(always)]
pub fn solve_kernel(l: &[f64], n: usize, b: &mut [f64]) {
    let (l, b) = (&l[..n * n], &mut b[..n]);
    forward_substitute(l, n, b);
    back_substitute(l, n, b);
}

/// Solves Lᵀ x = y in place for lower-triangular row-major L.
#[inline(always)]
pub fn back_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Solves L y = b in place for lower-triangular row-major L.
#[inline(always)]
pub fn forward_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + i];
        let s: f64 = row.iter().zip(&b[..i]).map(|(a, x)| a * x).sum();
        b[i] = (b[i] - s) / l[i * n + i];
    }
}

/// X = L⁻¹ B for lower-triangular L and n×n B, by forward substitution on
/// every column (row-major; `x` must not alias `b`).
#[inline(always)]
pub fn solve_lower_matrix(l: &[f64], b: &[f64], n: usize, x: &mut [f64]) {
    let (l, b, x) = (&l[..n * n], &b[..n * n], &mut x[..n * n]);
    for i in 0..n {
        let r = 1.0 / l[i * n + i];
        for j in 0..n {
            let mut s = b[i * n + j];
            for k in 0..i {
                s -= l[i * n + k] * x[k * n + j];
            }
            x[i * n + j] = s * r;
        }
    }
}

/// X = L⁻ᵀ B for lower-triangular L and n×n B, by back substitution on every
/// column (row-major; `x` must not alias `b`).
#[inline(always)]
pub fn solve_upper_transposed_matrix(l: &[f64], b: &[f64], n: usize, x: &mut [f64]) {
    let (l, b, x) = (&l[..n * n], &b[..n * n], &mut x[..n * n]);
    for i in (0..n).rev() {
        let r = 1.0 / l[i * n + i];
        for j in 0..n {
            let mut s = b[i * n + j];
            for k in i + 1..n {
                s -= l[k * n + i] * x[k * n + j];
            }
            x[i * n + j] = s * r;
        }
    }
}

/// Writes C = L⁻¹ T L⁻ᵀ (exactly symmetric) for lower-triangular L and
/// symmetric T: Y = L⁻¹ T by forward substitution, then C = L⁻¹ Yᵀ (Yᵀ = T L⁻ᵀ).
#[inline(always)]
pub fn congruence_by_inverse(l: &[f64], t: &[f64], n: usize, c: &mut [f64]) {
    let mut y = Buf::zeros(n * n);
    solve_lower_matrix(l, t, n, &mut y);
    // Transpose in place, then solve again; only the upper triangle is kept.
    let mut yt = Buf::zeros(n * n);
    for i in 0..n {
        for j in 0..n {
            yt[i * n + j] = y[j * n + i];
        }
    }
    solve_lower_matrix(l, &yt, n, c);
    for i in 0..n {
        for j in i + 1..n {
            c[j * n + i] = c[i * n + j];
        }
    }
}

/// L⁻¹ (lower triangular, row-major): the whitening map u ↦ L⁻¹u, whose
/// squared norm is the Mahalanobis distance uᵀA⁻¹u for A = L Lᵀ.
#[must_use]
pub fn inverse_lower(l: &[f64], n: usize) -> Vec<f64> {
    let mut p = vec![0.0; n * n];
    // Row i of P from L P = I: P_ii = 1/L_ii, P_ij = −(Σ_{j≤k<i} L_ik P_kj)/L_ii.
    for i in 0..n {
        let inv = 1.0 / l[i * n + i];
        for j in 0..i {
            let s: f64 = (j..i).map(|k| l[i * n + k] * p[k * n + j]).sum();
            p[i * n + j] = -s * inv;
        }
        p[i * n + i] = inv;
    }
    p
}

/// A⁻¹ = Pᵀ P from the whitening map P = L⁻¹ (lower triangular, row-major),
/// exactly symmetric.
#[must_use]
pub fn inverse_from_whitening(p: &[f64], n: usize) -> Vec<f64> {
    let mut inv = vec![0.0; n * n];
    inverse_from_whitening_into(p, n, &mut inv);
    inv
}

/// [`inverse_from_whitening`] into `inv` (n × n).
pub fn inverse_from_whitening_into(p: &[f64], n: usize, inv: &mut [f64]) {
    for i in 0..n {
        for j in 0..=i {
            // (PᵀP)_ij = Σ_k P_ki P_kj, with P_ki = 0 for k < i.
            let v: f64 = (i..n).map(|k| p[k * n + i] * p[k * n + j]).sum();
            inv[i * n + j] = v;
            inv[j * n + i] = v;
        }
    }
}

/// ln det A = 2 Σ ln L_ii for A = L Lᵀ.
#[must_use]
pub fn log_det(l: &[f64], n: usize) -> f64 {
    (0..n).map(|i| l[i * n + i].ln()).sum::<f64>() * 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd3() -> Vec<f64> {
        vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0]
    }

    #[test]
    fn the_factor_reconstructs_solves_and_inverts() {
        let a = spd3();
        let mut l = vec![0.0; 9];
        factor_into(&a, 3, &mut l).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let llt: f64 = (0..3).map(|k| l[i * 3 + k] * l[j * 3 + k]).sum();
                assert!((llt - a[i * 3 + j]).abs() < 1e-14);
            }
        }
        // det by cofactors: 4(15-1) - 2(6-0.6) + 0.6(2-3) = 44.6.
        assert!((log_det(&l, 3) - 44.6_f64.ln()).abs() < 1e-14);
        let b = [1.0, -2.0, 0.5];
        let mut x = b;
        solve_in_place(&l, 3, &mut x);
        for i in 0..3 {
            let ax: f64 = (0..3).map(|j| a[i * 3 + j] * x[j]).sum();
            assert!((ax - b[i]).abs() < 1e-14);
        }
        let inv = inverse_from_whitening(&inverse_lower(&l, 3), 3);
        for i in 0..3 {
            let e: f64 = (0..3).map(|k| inv[i * 3 + k] * b[k]).sum();
            assert!((e - x[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn a_singular_matrix_names_its_pivot_and_every_size_agrees() {
        // Rank 2: the third row is the sum of the first two.
        let a = [1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 2.0];
        let mut l = [0.0; 9];
        assert_eq!(factor_into(&a, 3, &mut l).unwrap_err().0, 2);
        assert!(factor_into(&[f64::NAN, 0.0, 0.0, 1.0], 2, &mut l).is_err());
        // The constant-size and run-time paths give the same bits.
        for n in [1, 3, 8, 9, 12] {
            let g: Vec<f64> = (0..n * n)
                .map(|i| ((i * 7919) % 23) as f64 / 23.0 - 0.5)
                .collect();
            let mut spd = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    spd[i * n + j] = (0..n).map(|k| g[i * n + k] * g[j * n + k]).sum::<f64>();
                }
                spd[i * n + i] += 1.0;
            }
            let (mut l1, mut l2) = (vec![0.0; n * n], vec![0.0; n * n]);
            factor_into(&spd, n, &mut l1).unwrap();
            factor_kernel(&spd, n, &mut l2, pivot_floor(&spd, n)).unwrap();
            assert_eq!(l1, l2, "n = {n}");
            // Matrix right-hand sides: L⁻ᵀ (L⁻¹ A) = I for A = L Lᵀ.
            let (mut y, mut x) = (vec![0.0; n * n], vec![0.0; n * n]);
            solve_lower_matrix(&l1, &spd, n, &mut y);
            solve_upper_transposed_matrix(&l1, &y, n, &mut x);
            for i in 0..n {
                for j in 0..n {
                    let e = if i == j { 1.0 } else { 0.0 };
                    assert!((x[i * n + j] - e).abs() < 1e-12, "n = {n}");
                }
            }
        }
    }
}

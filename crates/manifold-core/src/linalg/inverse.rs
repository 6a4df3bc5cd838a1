//! General (not necessarily symmetric) square matrices: the inverse by
//! Gauss–Jordan elimination with partial pivoting, for the dense iterations of
//! the Riccati solvers (matrix sign function) and small affine maps, and the
//! determinant.

/// The determinant of the n×n row-major matrix `a`: by cofactors for n ≤ 3
/// (det [[a, b], [c, d]] = ad − cb; the 3×3 expansion along the first row),
/// by LU factorisation with partial pivoting beyond (the product of the
/// pivots, with the sign of the row exchanges). 1 for n = 0.
#[must_use]
pub fn determinant(a: &[f64], n: usize) -> f64 {
    let a = &a[..n * n];
    match n {
        0 => 1.0,
        1 => a[0],
        2 => a[0] * a[3] - a[2] * a[1],
        3 => {
            let minor_12_23 = a[4] * a[8] - a[7] * a[5];
            let minor_11_23 = a[3] * a[8] - a[6] * a[5];
            let minor_11_22 = a[3] * a[7] - a[6] * a[4];
            a[0] * minor_12_23 - a[1] * minor_11_23 + a[2] * minor_11_22
        }
        _ => {
            let mut lu = a.to_vec();
            let mut det = 1.0;
            for k in 0..n {
                let p = (k..n)
                    .max_by(|&i, &j| lu[i * n + k].abs().total_cmp(&lu[j * n + k].abs()))
                    .unwrap_or(k);
                if lu[p * n + k] == 0.0 {
                    return 0.0;
                }
                if p != k {
                    for j in 0..n {
                        lu.swap(k * n + j, p * n + j);
                    }
                    det = -det;
                }
                let pivot = lu[k * n + k];
                det *= pivot;
                for i in k + 1..n {
                    let f = lu[i * n + k] / pivot;
                    for j in k + 1..n {
                        lu[i * n + j] -= f * lu[k * n + j];
                    }
                }
            }
            det
        }
    }
}

/// Inverts the n×n row-major matrix `a` in place by Gauss–Jordan elimination
/// with partial pivoting and returns ln|det a|; `None` (with `a` spoiled) for
/// a singular or non-finite matrix. `perm` is scratch of n entries.
///
/// One elimination costs n³ multiply–adds on contiguous rows, which for the
/// 2n ≤ 100 Hamiltonians of robotics beats a general LU + inverse.
pub fn invert_in_place(a: &mut [f64], n: usize, perm: &mut [usize]) -> Option<f64> {
    if a.len() != n * n || perm.len() < n {
        return None;
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { invert_avx2(a, n, perm) };
        }
    }
    invert_kernel::<false>(a, n, perm)
}

/// [`invert_kernel`] compiled for AVX2 + FMA (4-wide fused row updates).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn invert_avx2(a: &mut [f64], n: usize, perm: &mut [usize]) -> Option<f64> {
    invert_kernel::<true>(a, n, perm)
}

/// The body of [`invert_in_place`], inlined into each feature-specific copy;
/// `FUSED` uses fused multiply–adds (only where the CPU has them: a software
/// `mul_add` would be slow).
#[inline(always)]
fn invert_kernel<const FUSED: bool>(a: &mut [f64], n: usize, perm: &mut [usize]) -> Option<f64> {
    let mut log_det = 0.0;
    for k in 0..n {
        let (mut p, mut best) = (k, a[k * n + k].abs());
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > best {
                (p, best) = (i, v);
            }
        }
        if !best.is_finite() || best <= 0.0 {
            return None;
        }
        perm[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let pivot = a[k * n + k];
        log_det += pivot.abs().ln();
        let inv = 1.0 / pivot;
        a[k * n + k] = 1.0;
        for v in &mut a[k * n..(k + 1) * n] {
            *v *= inv;
        }
        let (before, rest) = a.split_at_mut(k * n);
        let (row_k, after) = rest.split_at_mut(n);
        for row in before.chunks_exact_mut(n).chain(after.chunks_exact_mut(n)) {
            let f = row[k];
            if f != 0.0 {
                row[k] = 0.0;
                if FUSED {
                    for (x, y) in row.iter_mut().zip(row_k.iter()) {
                        *x = (-f).mul_add(*y, *x);
                    }
                } else {
                    for (x, y) in row.iter_mut().zip(row_k.iter()) {
                        *x -= f * y;
                    }
                }
            }
        }
    }
    for k in (0..n).rev() {
        let p = perm[k];
        if p != k {
            for i in 0..n {
                a.swap(i * n + k, i * n + p);
            }
        }
    }
    a.iter().all(|v| v.is_finite()).then_some(log_det)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverts_with_pivoting_and_reports_the_log_determinant() {
        // A zero leading entry forces a row exchange.
        let a = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let mut inv = a;
        let mut perm = [0; 3];
        let log_det = invert_in_place(&mut inv, 3, &mut perm).unwrap();
        // det = 0(1) - 2(1 - 0) + 1(0 - 3) = -5.
        assert!((log_det - 5.0_f64.ln()).abs() < 1e-14);
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| a[i * 3 + k] * inv[k * 3 + j]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((p - e).abs() < 1e-14, "({i}, {j}): {p}");
            }
        }
        let mut singular = [1.0, 2.0, 2.0, 4.0];
        assert!(invert_in_place(&mut singular, 2, &mut perm).is_none());
        assert!(invert_in_place(&mut [1.0, 2.0], 2, &mut perm).is_none());
        assert!(invert_in_place(&mut [f64::NAN], 1, &mut perm).is_none());
    }

    #[test]
    fn determinants_by_cofactors_and_by_lu_agree_with_closed_forms() {
        assert_eq!(determinant(&[], 0), 1.0);
        assert_eq!(determinant(&[-2.5], 1), -2.5);
        assert_eq!(determinant(&[1.0, 2.0, 3.0, 4.0], 2), -2.0);
        let a = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        assert_eq!(determinant(&a, 3), -5.0);
        // A 4×4 block-triangular matrix: det = det(A) det(B).
        let m = [
            0.0, 2.0, 7.0, -1.0, //
            1.0, 1.0, 3.0, 5.0, //
            0.0, 0.0, 2.0, 1.0, //
            0.0, 0.0, 4.0, 3.0,
        ];
        assert!((determinant(&m, 4) - (-2.0 * 2.0)).abs() < 1e-14);
        // A row exchange flips the sign; a repeated row gives 0.
        let swapped = [
            1.0, 1.0, 3.0, 5.0, //
            0.0, 2.0, 7.0, -1.0, //
            0.0, 0.0, 2.0, 1.0, //
            0.0, 0.0, 4.0, 3.0,
        ];
        assert!((determinant(&swapped, 4) - 4.0).abs() < 1e-14);
        let singular = [
            1.0, 2.0, 3.0, 4.0, //
            1.0, 2.0, 3.0, 4.0, //
            0.0, 1.0, 0.0, 1.0, //
            2.0, 0.0, 1.0, 0.0,
        ];
        assert_eq!(determinant(&singular, 4), 0.0);
    }
}

//! Matrix products on row-major slices: A B, the congruences T S Tᵀ and
//! R T R, symmetrisation, sub-matrices and a Newton–Schulz step towards
//! orthogonality.
//!
//! Every product accumulates Σ_k a_ik b_kj from 0 in increasing k, whichever
//! kernel computes it, so the constant-size kernels, the run-time fallback and
//! the zero-skipping product give the same bits.

use super::Buf;

/// out = A B for A (m×k) and B (k×n), row-major. Zero entries of A are
/// skipped, so block-diagonal and identity blocks (the transport matrices of
/// product manifolds) cost only their non-zeros; skipping an exact zero
/// leaves every sum unchanged.
pub fn mat_mul(a: &[f64], b: &[f64], m: usize, k: usize, n: usize, out: &mut [f64]) {
    for i in 0..m {
        let row = &mut out[i * n..(i + 1) * n];
        row.iter_mut().for_each(|o| *o = 0.0);
        for p in 0..k {
            let aip = a[i * k + p];
            if aip == 0.0 {
                continue;
            }
            for (o, bpj) in row.iter_mut().zip(&b[p * n..(p + 1) * n]) {
                *o += aip * bpj;
            }
        }
    }
}

/// out = L B for a lower-triangular m×m L and an m×n B, row-major: entry
/// (i, j) is Σ_{k ≤ i} l_ik b_kj, so the upper triangle of L is never read
/// (the whitening r = L⁻¹ u of a residual, or of a Jacobian, by the inverse
/// Cholesky factor). Half the work of [`mat_mul`], and the same bits when the
/// upper triangle is zero.
#[inline]
pub fn lower_mul(l: &[f64], b: &[f64], m: usize, n: usize, out: &mut [f64]) {
    let (l, b, out) = (&l[..m * m], &b[..m * n], &mut out[..m * n]);
    for i in 0..m {
        for j in 0..n {
            let mut acc = 0.0;
            for k in 0..=i {
                acc += l[i * m + k] * b[k * n + j];
            }
            out[i * n + j] = acc;
        }
    }
}

/// out = A B for n×n matrices, row-major. Sizes up to 8 (every manifold
/// dimension of robotics data) run [`matmul_kernel`] compiled for their
/// constant size; larger ones [`mat_mul`].
pub fn square_mul(a: &[f64], b: &[f64], n: usize, out: &mut [f64]) {
    crate::with_const_dim!(n, N => matmul_kernel(a, b, N, out), _ => mat_mul(a, b, n, n, n, out));
}

/// out = A B for n×n row-major matrices, inlined where n is a constant.
#[inline(always)]
pub fn matmul_kernel(a: &[f64], b: &[f64], n: usize, out: &mut [f64]) {
    let (a, b, out) = (&a[..n * n], &b[..n * n], &mut out[..n * n]);
    for i in 0..n {
        for j in 0..n {
            let mut acc = 0.0;
            for k in 0..n {
                acc += a[i * n + k] * b[k * n + j];
            }
            out[i * n + j] = acc;
        }
    }
}

/// out = T S Tᵀ for n×n T and symmetric S (the covariance of T u when u has
/// covariance S), using `scratch` (n·n numbers). The result is exactly
/// symmetric.
pub fn congruence(t: &[f64], s: &[f64], n: usize, scratch: &mut [f64], out: &mut [f64]) {
    crate::with_const_dim!(n, N => {
        matmul_kernel(t, s, N, scratch);
        times_transpose_symmetric(scratch, t, N, out);
    }, _ => {
        // Larger T are mostly block diagonal (the task-parameter matrices A
        // of product manifolds; transports go through `BlockTransport`):
        // both products visit only the non-zeros of T, listed once by row.
        // Skipping exact zeros leaves every sum unchanged.
        let mut nz: Vec<(usize, f64)> = Vec::with_capacity(n * n);
        let mut start: Vec<usize> = Vec::with_capacity(n + 1);
        for i in 0..n {
            start.push(nz.len());
            nz.extend((0..n).map(|k| (k, t[i * n + k])).filter(|&(_, v)| v != 0.0));
        }
        start.push(nz.len());
        for i in 0..n {
            let row = &mut scratch[i * n..(i + 1) * n];
            row.iter_mut().for_each(|v| *v = 0.0);
            for &(k, tik) in &nz[start[i]..start[i + 1]] {
                for (r, &skj) in row.iter_mut().zip(&s[k * n..(k + 1) * n]) {
                    *r += tik * skj;
                }
            }
        }
        for j in 0..n {
            let tj = &nz[start[j]..start[j + 1]];
            for i in j..n {
                let row = &scratch[i * n..(i + 1) * n];
                let v: f64 = tj.iter().map(|&(k, tjk)| row[k] * tjk).sum();
                out[i * n + j] = v;
                out[j * n + i] = v;
            }
        }
    })
}

/// out = M Tᵀ where the result is known to be symmetric: the lower triangle
/// is computed and mirrored. Inlined where n is a constant.
#[inline(always)]
pub fn times_transpose_symmetric(m: &[f64], t: &[f64], n: usize, out: &mut [f64]) {
    let (m, t, out) = (&m[..n * n], &t[..n * n], &mut out[..n * n]);
    for i in 0..n {
        for j in 0..=i {
            let mut v = 0.0;
            for k in 0..n {
                v += m[i * n + k] * t[j * n + k];
            }
            out[i * n + j] = v;
            out[j * n + i] = v;
        }
    }
}

/// Writes R T R into `out` for symmetric n×n R and T, exactly symmetric (the
/// upper triangle is computed and mirrored). Inlined where n is a constant.
#[inline(always)]
pub fn sandwich(r: &[f64], t: &[f64], n: usize, out: &mut [f64]) {
    let mut tr = Buf::zeros(n * n);
    matmul_kernel(t, r, n, &mut tr);
    let (r, out) = (&r[..n * n], &mut out[..n * n]);
    for i in 0..n {
        for j in i..n {
            let mut acc = 0.0;
            for k in 0..n {
                acc += r[i * n + k] * tr[k * n + j];
            }
            out[i * n + j] = acc;
            out[j * n + i] = acc;
        }
    }
}

/// One Newton–Schulz step towards the orthogonal polar factor,
/// M ← M (3I − MᵀM)/2: an M orthogonal up to δ comes out orthogonal up to
/// ~δ² + ε, and moves by O(δ) only. Inlined where n is a constant.
#[inline(always)]
pub fn newton_schulz(m: &mut [f64], n: usize) {
    let mut mtm = Buf::zeros(n * n);
    for i in 0..n {
        for j in i..n {
            let mut acc = 0.0;
            for k in 0..n {
                acc += m[k * n + i] * m[k * n + j];
            }
            mtm[i * n + j] = acc;
            mtm[j * n + i] = acc;
        }
    }
    let mut prod = Buf::zeros(n * n);
    matmul_kernel(m, &mtm, n, &mut prod);
    for (x, p) in m.iter_mut().zip(prod.iter()) {
        *x = 1.5 * *x - 0.5 * p;
    }
}

/// Replaces A by (A + Aᵀ)/2.
pub fn symmetrize(a: &mut [f64], n: usize) {
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (a[i * n + j] + a[j * n + i]);
            a[i * n + j] = v;
            a[j * n + i] = v;
        }
    }
}

/// The sub-matrix A[rows, cols] of the n×n matrix A, row-major.
#[must_use]
pub fn sub_matrix(a: &[f64], n: usize, rows: &[usize], cols: &[usize]) -> Vec<f64> {
    let mut out = Vec::with_capacity(rows.len() * cols.len());
    for &i in rows {
        for &j in cols {
            out.push(a[i * n + j]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spd3() -> Vec<f64> {
        vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0]
    }

    /// Σ_k a_ik b_kj by plain loops.
    fn naive(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                out[i * n + j] = (0..n).map(|k| a[i * n + k] * b[k * n + j]).sum();
            }
        }
        out
    }

    #[test]
    fn the_lower_triangular_product_reads_only_the_lower_triangle() {
        let (m, n) = (4, 3);
        let b: Vec<f64> = (0..m * n).map(|i| (i as f64 * 0.61).cos()).collect();
        let lower: Vec<f64> = (0..m * m)
            .map(|i| {
                if i % m <= i / m {
                    (i as f64 * 0.29).sin() + 1.0
                } else {
                    0.0
                }
            })
            .collect();
        // The same L with garbage above the diagonal.
        let noisy: Vec<f64> = lower
            .iter()
            .enumerate()
            .map(|(i, &v)| if i % m > i / m { 1e3 * i as f64 } else { v })
            .collect();
        let (mut want, mut got) = (vec![0.0; m * n], vec![0.0; m * n]);
        mat_mul(&lower, &b, m, m, n, &mut want);
        lower_mul(&noisy, &b, m, n, &mut got);
        assert_eq!(got, want);
        // A column: the whitening of one residual.
        let mut col = vec![0.0; m];
        lower_mul(&noisy, &b[..m], m, 1, &mut col);
        let mut col_want = vec![0.0; m];
        mat_mul(&lower, &b[..m], m, m, 1, &mut col_want);
        assert_eq!(col, col_want);
    }

    #[test]
    fn every_size_path_gives_the_same_bits() {
        for n in [1, 2, 5, 8, 9, 12] {
            let a: Vec<f64> = (0..n * n)
                .map(|i| {
                    if i % 3 == 1 {
                        0.0
                    } else {
                        ((i * 7919) % 23) as f64 / 23.0 - 0.5
                    }
                })
                .collect();
            let b: Vec<f64> = (0..n * n).map(|i| (i as f64 * 0.37).sin()).collect();
            let (mut x, mut y, mut z) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
            square_mul(&a, &b, n, &mut x);
            mat_mul(&a, &b, n, n, n, &mut y);
            matmul_kernel(&a, &b, n, &mut z);
            assert_eq!(x, y, "n = {n}");
            assert_eq!(x, z, "n = {n}");
            let want = naive(&a, &b, n);
            assert!(x.iter().zip(&want).all(|(p, q)| (p - q).abs() < 1e-13));
            // T S Tᵀ against explicit products, exactly symmetric.
            let mut s = naive(
                &b,
                &b.iter()
                    .enumerate()
                    .map(|(k, _)| b[(k % n) * n + k / n])
                    .collect::<Vec<_>>(),
                n,
            );
            for i in 0..n {
                s[i * n + i] += 1.0;
            }
            symmetrize(&mut s, n);
            let (mut scratch, mut out) = (vec![0.0; n * n], vec![0.0; n * n]);
            congruence(&a, &s, n, &mut scratch, &mut out);
            for i in 0..n {
                for j in 0..n {
                    let v: f64 = (0..n)
                        .flat_map(|p| (0..n).map(move |q| (p, q)))
                        .map(|(p, q)| a[i * n + p] * s[p * n + q] * a[j * n + q])
                        .sum();
                    assert!((out[i * n + j] - v).abs() < 1e-12, "n = {n}");
                    assert_eq!(out[i * n + j], out[j * n + i]);
                }
            }
        }
    }

    #[test]
    fn congruence_by_a_signed_permutation_moves_entries() {
        let t = [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let s = spd3();
        let (mut scratch, mut out) = (vec![0.0; 9], vec![0.0; 9]);
        congruence(&t, &s, 3, &mut scratch, &mut out);
        // T swaps the first two axes (with a sign): (T S Tᵀ)_00 = S_11.
        assert_eq!([out[0], out[4], out[1], out[8]], [5.0, 4.0, -2.0, 3.0]);
        // R T R with R = I is T; a sub-matrix picks rows and columns.
        let id = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        sandwich(&id, &s, 3, &mut out);
        assert_eq!(out, s);
        assert_eq!(sub_matrix(&s, 3, &[2, 0], &[1]), vec![1.0, 2.0]);
    }

    #[test]
    fn newton_schulz_squares_the_orthogonality_defect() {
        let (c, s) = (0.6_f64, 0.8_f64);
        let mut m = [c * (1.0 + 1e-4), -s, s, c];
        let defect = |m: &[f64]| {
            let g = naive(&[m[0], m[2], m[1], m[3]], m, 2);
            (g[0] - 1.0).abs().max(g[1].abs()).max((g[3] - 1.0).abs())
        };
        let before = defect(&m);
        newton_schulz(&mut m, 2);
        assert!(
            defect(&m) < 10.0 * before * before + 1e-15,
            "{before:e} -> {:e}",
            defect(&m)
        );
    }
}

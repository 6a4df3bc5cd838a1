//! Small dense linear algebra on n×n row-major slices, all `#[inline(always)]`
//! so that each is compiled for the constant n of the calling operation: the
//! symmetric part, the LDLᵀ well-conditioning certificate, Cholesky
//! factorisation and triangular solves, the congruences L⁻¹ T L⁻ᵀ and R T R,
//! the matrix product and a Newton–Schulz step towards orthogonality.

use riepbd_manifold_core::tol::SPD_MIN_EIGENVALUE_RATIO;

use crate::eigen::Buf;

/// Margin of the LDLᵀ shortcut of the positive-definiteness test (see
/// [`certainly_well_conditioned`]).
const LDL_MARGIN: f64 = 1e3;

/// Writes the symmetric part (X + Xᵀ)/2 of an n×n matrix into `a`; returns
/// max|Xᵢⱼ − Xⱼᵢ|/2 and max|Xᵢⱼ| (computed in halves, so no overflow).
#[inline(always)]
pub(crate) fn symmetrize(x: &[f64], n: usize, a: &mut [f64]) -> (f64, f64) {
    let (x, a) = (&x[..n * n], &mut a[..n * n]);
    let (mut half_asym, mut scale) = (0.0_f64, 0.0_f64);
    for i in 0..n {
        let d = x[i * n + i];
        a[i * n + i] = d;
        scale = scale.max(d.abs());
        for j in i + 1..n {
            let (p, q) = (x[i * n + j], x[j * n + i]);
            scale = scale.max(p.abs()).max(q.abs());
            half_asym = half_asym.max((0.5 * p - 0.5 * q).abs());
            let s = 0.5 * p + 0.5 * q;
            a[i * n + j] = s;
            a[j * n + i] = s;
        }
    }
    (half_asym, scale)
}

/// A sufficient test of λ_min > ratio·λ_max without an eigendecomposition.
///
/// For the symmetric A with τ = tr A > 0, the eigenvalues νᵢ = λᵢ/τ of A/τ are
/// positive (if the LDLᵀ factorisation of A/τ has positive pivots) and sum to
/// 1, so ν_max ≤ 1 and det(A/τ) = Πνᵢ ≤ ν_min: λ_min/λ_max ≥ det(A/τ), the
/// product of the pivots. Accepting only det(A/τ) > 1e3·ratio leaves three
/// orders of magnitude for the rounding of the pivots (relative error
/// ~n²·ε·cond ≤ 1e-4 at the condition numbers ≤ 1e10 that can pass), so a
/// matrix accepted here passes the eigenvalue test too. A `false` is not a
/// verdict: the caller then runs the eigenvalue test.
#[inline(always)]
pub(crate) fn certainly_well_conditioned(a: &[f64], n: usize) -> bool {
    let a = &a[..n * n];
    let tr: f64 = (0..n).map(|i| a[i * n + i]).sum();
    let inv = 1.0 / tr;
    if !(tr > 0.0 && inv.is_finite()) {
        return false;
    }
    // Unit lower-triangular L (strict part in `l`) and pivots D of A/τ = L D Lᵀ.
    let mut l = Buf::zeros(n * n);
    let mut piv = Buf::zeros(n);
    let (l, piv) = (&mut l[..n * n], &mut piv[..n]);
    let mut det = 1.0;
    for j in 0..n {
        let mut dj = a[j * n + j] * inv;
        for k in 0..j {
            dj -= l[j * n + k] * l[j * n + k] * piv[k];
        }
        // A non-positive or NaN pivot: not clearly positive definite.
        if dj.is_nan() || dj <= 0.0 {
            return false;
        }
        det *= dj;
        piv[j] = dj;
        let r = 1.0 / dj;
        for i in j + 1..n {
            let mut s = a[i * n + j] * inv;
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k] * piv[k];
            }
            l[i * n + j] = s * r;
        }
    }
    det > LDL_MARGIN * SPD_MIN_EIGENVALUE_RATIO
}

/// The Cholesky factor A = LLᵀ (lower triangular, row-major, zeros above the
/// diagonal) into `l`; false if a pivot is not positive.
#[inline(always)]
pub(crate) fn cholesky(a: &[f64], n: usize, l: &mut [f64]) -> bool {
    let (a, l) = (&a[..n * n], &mut l[..n * n]);
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let ljj = d.sqrt();
        l[j * n + j] = ljj;
        let r = 1.0 / ljj;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s * r;
        }
    }
    true
}

/// Writes C = L⁻¹ T L⁻ᵀ (exactly symmetric) for lower-triangular L and
/// symmetric T: Y = L⁻¹ T by forward substitution, then C = L⁻¹ Yᵀ (Yᵀ = T L⁻ᵀ).
#[inline(always)]
pub(crate) fn congruence_inverse(l: &[f64], t: &[f64], n: usize, c: &mut [f64]) {
    let mut y = Buf::zeros(n * n);
    solve_lower(l, t, n, &mut y);
    // Transpose in place, then solve again; only the upper triangle is kept.
    let mut yt = Buf::zeros(n * n);
    for i in 0..n {
        for j in 0..n {
            yt[i * n + j] = y[j * n + i];
        }
    }
    solve_lower(l, &yt, n, c);
    for i in 0..n {
        for j in i + 1..n {
            c[j * n + i] = c[i * n + j];
        }
    }
}

/// X = L⁻¹ B for lower-triangular L, by forward substitution on every column.
#[inline(always)]
fn solve_lower(l: &[f64], b: &[f64], n: usize, x: &mut [f64]) {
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

/// X = L⁻ᵀ B for lower-triangular L, by back substitution on every column.
#[inline(always)]
pub(crate) fn solve_upper_transposed(l: &[f64], b: &[f64], n: usize, x: &mut [f64]) {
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

/// One Newton–Schulz step towards the orthogonal polar factor,
/// M ← M (3I − MᵀM)/2: an M orthogonal up to δ (rounding of the three-factor
/// product, ~ε·√(cond S·cond T)) comes out orthogonal up to ~δ² + ε, so the
/// transport matrix is an isometry to rounding. The step moves M by O(δ) only.
#[inline(always)]
pub(crate) fn newton_schulz(m: &mut [f64], n: usize) {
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
    matmul(m, &mtm, n, &mut prod);
    for (x, p) in m.iter_mut().zip(prod.iter()) {
        *x = 1.5 * *x - 0.5 * p;
    }
}

/// out = a·b for n×n row-major matrices.
#[inline(always)]
pub(crate) fn matmul(a: &[f64], b: &[f64], n: usize, out: &mut [f64]) {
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

/// Writes R T R into `out` for symmetric R and T, exactly symmetric (upper
/// triangle mirrored).
#[inline(always)]
pub(crate) fn sandwich(r: &[f64], t: &[f64], n: usize, out: &mut [f64]) {
    let mut tr = Buf::zeros(n * n);
    matmul(t, r, n, &mut tr);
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

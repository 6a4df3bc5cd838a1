//! The two matrix tests of SPD validation, `#[inline(always)]` so that each is
//! compiled for the constant n of the calling operation: the symmetric part
//! with its asymmetry, and the LDLᵀ well-conditioning certificate. The dense
//! kernels themselves (Cholesky, products, Jacobi) are
//! [`riepbd_manifold_core::linalg`]'s.

use riepbd_manifold_core::tol::SPD_MIN_EIGENVALUE_RATIO;

use riepbd_manifold_core::linalg::Buf;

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

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

use rand::Rng;
use riepbd_manifold_core::numeric::{self, atan2_upper};
use riepbd_manifold_core::rotation::{
    QUAT_IDENTITY, Quat, quat_conj_mul, quat_exp, quat_log_off_cut_locus, quat_mul, quat_rotate,
    quat_to_matrix, random_unit_quaternion,
};
use riepbd_manifold_core::{
    Arg, Batch, BatchMut, Kind, Manifold, ManifoldError, for_each_row, for_each_row3, tol, validate,
};
use serde::{Deserialize, Serialize};

pub use riepbd_manifold_core::rotation::{
    closest_quaternion, quat_conj, quat_from_matrix, quat_from_rotation_vector,
    quat_to_rotation_vector,
};

/// The unit quaternions as orientations (S³ with q ≡ −q).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Quaternion;

/// The body-frame angular velocity (rotation vector) ω = 2β of a tangent
/// vector β (thesis eq. 2.24).
#[must_use]
pub fn angular_velocity_from_tangent(beta: &[f64; 3]) -> [f64; 3] {
    beta.map(|b| 2.0 * b)
}

/// The tangent vector β = ω/2 of a body-frame angular velocity ω (eq. 2.24).
#[must_use]
pub fn tangent_from_angular_velocity(omega: &[f64; 3]) -> [f64; 3] {
    omega.map(|w| 0.5 * w)
}

/// `| ‖q‖² − 1 |` bound equivalent to `| ‖q‖ − 1 | ≤ tol::POINT`.
const UNIT_SQ_TOL: f64 = tol::POINT * (2.0 + tol::POINT);

/// What made an operation fail, found on the hot path; the full
/// [`ManifoldError`] is built afterwards by [`Quaternion::explain`].
#[derive(Debug, Clone, Copy)]
enum Fault {
    Base,
    Target,
    Tangent,
    CutLocus,
}

/// The first `N` numbers of a slice whose length has been checked.
#[inline(always)]
fn array<const N: usize>(x: &[f64], fault: Fault) -> Result<&[f64; N], Fault> {
    x.first_chunk::<N>().ok_or(fault)
}

/// A unit quaternion within [`tol::POINT`] (NaN and infinities fail the test).
#[inline(always)]
fn unit(x: &[f64], fault: Fault) -> Result<Quat, Fault> {
    let q = *array::<4>(x, fault)?;
    let sq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if (sq - 1.0).abs() <= UNIT_SQ_TOL {
        Ok(q)
    } else {
        Err(fault)
    }
}

/// A finite tangent vector.
#[inline(always)]
fn tangent(v: &[f64]) -> Result<[f64; 3], Fault> {
    let u = *array::<3>(v, Fault::Tangent)?;
    if (u[0] * 0.0 + u[1] * 0.0 + u[2] * 0.0).is_nan() {
        Err(Fault::Tangent)
    } else {
        Ok(u)
    }
}

#[inline(always)]
fn normalised(q: Quat) -> Quat {
    let r = 1.0 / (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    q.map(|c| c * r)
}

/// The relative rotation d = g⁻¹ h on the hemisphere d_w ≥ 0, refusing targets
/// within [`tol::CUT_LOCUS`] of the cut locus (d_w = 0).
#[inline(always)]
fn relative(g: &Quat, h: &Quat) -> Result<Quat, Fault> {
    let d = quat_conj_mul(g, h);
    // The hemisphere of g by a sign factor, not a branch (random signs in a
    // batch would be mispredicted half the time).
    let sign = if d[0] < 0.0 { -1.0 } else { 1.0 };
    let d = d.map(|c| sign * c);
    let n_sq = d[1] * d[1] + d[2] * d[2] + d[3] * d[3];
    // π/2 − ‖Log‖ = atan2(d_w, ‖d_v‖) is the geodesic distance to the cut
    // locus; below 1e-9 it equals d_w / ‖d_v‖ to 1e-18, so no atan2 is needed,
    // and as d_w ≥ 0 the test d_w < tol ‖d_v‖ needs no square root.
    if d[0] * d[0] < tol::CUT_LOCUS * tol::CUT_LOCUS * n_sq {
        Err(Fault::CutLocus)
    } else {
        Ok(d)
    }
}

/// r = Exp_e(−ξ/2) = conj(√d) for the relative rotation d = Exp_e(ξ), d_w ≥ 0.
#[inline(always)]
fn half_way_back(d: &Quat) -> Quat {
    normalised([1.0 + d[0], -d[1], -d[2], -d[3]])
}

/// Exp_g(u) = g ∗ Exp_e(u), renormalised.
#[inline(always)]
fn exp_kernel(x: &[f64], v: &[f64]) -> Result<Quat, Fault> {
    let g = unit(x, Fault::Base)?;
    let u = tangent(v)?;
    Ok(normalised(quat_mul(&g, &quat_exp(&u))))
}

/// Log_g(h) = Log_e(g⁻¹ ∗ h) with arccos*.
#[inline(always)]
fn log_kernel(x: &[f64], y: &[f64]) -> Result<[f64; 3], Fault> {
    let g = unit(x, Fault::Base)?;
    let h = unit(y, Fault::Target)?;
    quat_log_off_cut_locus(&quat_conj_mul(&g, &h), tol::CUT_LOCUS).ok_or(Fault::CutLocus)
}

/// The transport rotation r = Exp_e(−ξ/2), ξ = Log_g(h).
#[inline(always)]
fn transport_rotation(x: &[f64], y: &[f64]) -> Result<Quat, Fault> {
    let g = unit(x, Fault::Base)?;
    let h = unit(y, Fault::Target)?;
    Ok(half_way_back(&relative(&g, &h)?))
}

#[inline(always)]
fn transport_kernel(x: &[f64], y: &[f64], v: &[f64]) -> Result<[f64; 3], Fault> {
    let r = transport_rotation(x, y)?;
    Ok(quat_rotate(&r, &tangent(v)?))
}

/// Rows per block of the vectorised batch kernels.
const LANES: usize = 16;

/// Blocks of fewer rows than this go row by row: the block kernels evaluate
/// all their lanes whatever the number of rows. Blocks of at most
/// `LANES / 2` rows (the last block of a batch, or the few components of a
/// GMR query) use kernels of `LANES / 2` lanes.
const MIN_BLOCK: usize = 5;

/// Runs the block kernel of `LANES / 2` lanes or of `LANES` on a block of
/// `len` rows; false for blocks shorter than [`MIN_BLOCK`].
macro_rules! by_block_size {
    ($len:expr, $kernel:ident($($arg:expr),*)) => {
        match $len {
            l if l < MIN_BLOCK => false,
            l if l <= LANES / 2 => $kernel::<{ LANES / 2 }>($($arg),*),
            _ => $kernel::<LANES>($($arg),*),
        }
    };
}

/// Defines `$best`, which runs the block kernel `$kernel` compiled for AVX2
/// where the CPU has it: its stages then run 4 lanes per instruction instead
/// of SSE2's 2. No fused multiply–adds are enabled, so every result is the
/// same to the bit on either path.
macro_rules! widest_block_kernel {
    ($best:ident, $avx2:ident, $kernel:ident, $b:ident) => {
        fn $best<const L: usize>(x: &Batch<'_>, $b: &Batch<'_>, out: &mut BatchMut<'_>) -> bool {
            #[cfg(target_arch = "x86_64")]
            {
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports the feature the copy is compiled for.
                    return unsafe { $avx2::<L>(x, $b, out) };
                }
            }
            $kernel::<L>(x, $b, out)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn $avx2<const L: usize>(
            x: &Batch<'_>,
            $b: &Batch<'_>,
            out: &mut BatchMut<'_>,
        ) -> bool {
            $kernel::<L>(x, $b, out)
        }
    };
}

widest_block_kernel!(log_block_best, log_block_avx2, log_block, y);
widest_block_kernel!(exp_block_best, exp_block_avx2, exp_block, v);

/// Log over a block of at most `L` rows, computed stage by stage on
/// structure-of-arrays buffers. Each stage is a short loop of independent
/// iterations, so the processor overlaps the square roots, divisions and
/// polynomials of different rows instead of waiting on one row's chain of them
/// (and the compiler may vectorise the stages). Returns false, leaving `out`
/// partly written, if some row is not a unit quaternion or is on the cut locus;
/// the caller then names it with the scalar kernel.
#[inline(always)]
fn log_block<const L: usize>(x: &Batch<'_>, y: &Batch<'_>, out: &mut BatchMut<'_>) -> bool {
    use numeric::{atan_ratio_reduce, atan_reduced};
    // Relative rotations d = g⁻¹h; unused lanes hold the identity.
    let mut d = [[0.0; L]; 4];
    d[0] = [1.0; L];
    let mut bad = 0u32;
    for (i, (a, b)) in x.rows().zip(y.rows()).enumerate().take(L) {
        let (Some(a), Some(b)) = (a.first_chunk::<4>(), b.first_chunk::<4>()) else {
            return false;
        };
        let sa = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3];
        let sb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3];
        bad += u32::from(!((sa - 1.0).abs() <= UNIT_SQ_TOL && (sb - 1.0).abs() <= UNIT_SQ_TOL));
        let q = quat_conj_mul(a, b);
        for c in 0..4 {
            d[c][i] = q[c];
        }
    }
    // Hemisphere, ‖d_v‖ and the cut locus.
    let (mut w, mut n, mut sign) = ([0.0; L], [0.0; L], [0.0; L]);
    for i in 0..L {
        sign[i] = if d[0][i] < 0.0 { -1.0 } else { 1.0 };
        w[i] = sign[i] * d[0][i];
        n[i] = (d[1][i] * d[1][i] + d[2][i] * d[2][i] + d[3][i] * d[3][i]).sqrt();
        bad += u32::from(w[i] < tol::CUT_LOCUS * n[i]);
    }
    if bad > 0 {
        return false;
    }
    // θ = atan2(n, w) ∈ [0, π/2]: the ratio min/max, its reduction, the polynomial.
    let (mut u, mut base, mut swap) = ([0.0; L], [0.0; L], [false; L]);
    for i in 0..L {
        swap[i] = n[i] > w[i];
        let (num, den) = if swap[i] { (w[i], n[i]) } else { (n[i], w[i]) };
        (u[i], base[i]) = atan_ratio_reduce(num, den);
    }
    let mut theta = [0.0; L];
    for i in 0..L {
        let a = base[i] + atan_reduced(u[i]);
        theta[i] = if swap[i] {
            std::f64::consts::FRAC_PI_2 - a
        } else {
            a
        };
    }
    for (i, o) in out.rows_mut().enumerate().take(L) {
        let f = if n[i] > 0.0 {
            sign[i] * theta[i] / n[i]
        } else {
            0.0
        };
        for c in 0..3 {
            o[c] = f * d[c + 1][i];
        }
    }
    true
}

/// Exp over a block of at most `L` rows, stage by stage on
/// structure-of-arrays buffers like [`log_block`]: the norms, the reductions
/// of the angles, the sine and cosine polynomials and the products with the
/// bases each run over all rows before the next stage starts. Computes exactly
/// what [`exp_kernel`] computes row by row. Returns false, leaving `out` partly
/// written, if some row is not a unit quaternion, has a non-finite tangent or an
/// angle beyond the polynomial range ([`numeric::SIN_COS_MAX`]); the caller then
/// redoes the block with the scalar kernel.
#[inline(always)]
fn exp_block<const L: usize>(x: &Batch<'_>, v: &Batch<'_>, out: &mut BatchMut<'_>) -> bool {
    use numeric::{SIN_COS_MAX, sin_cos_poly, sin_cos_quadrant, sin_cos_reduce};
    // Bases and tangents; unused lanes hold the identity and zero.
    let mut g = [[0.0; L]; 4];
    g[0] = [1.0; L];
    let mut u = [[0.0; L]; 3];
    let mut bad = 0u32;
    for (i, (a, b)) in x.rows().zip(v.rows()).enumerate().take(L) {
        let (Some(a), Some(b)) = (a.first_chunk::<4>(), b.first_chunk::<3>()) else {
            return false;
        };
        let sa = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3];
        // Written as "not within" so that NaN counts as bad.
        let unit = (sa - 1.0).abs() <= UNIT_SQ_TOL;
        bad += u32::from(!unit);
        bad += u32::from((b[0] * 0.0 + b[1] * 0.0 + b[2] * 0.0).is_nan());
        for c in 0..4 {
            g[c][i] = a[c];
        }
        for c in 0..3 {
            u[c][i] = b[c];
        }
    }
    // θ = ‖u‖ and its reduction θ = k π/2 + r.
    let (mut theta, mut r, mut q) = ([0.0; L], [0.0; L], [0u64; L]);
    for i in 0..L {
        theta[i] = (u[0][i] * u[0][i] + u[1][i] * u[1][i] + u[2][i] * u[2][i]).sqrt();
        let in_range = theta[i] <= SIN_COS_MAX;
        bad += u32::from(!in_range);
        (r[i], q[i]) = sin_cos_reduce(theta[i]);
    }
    if bad > 0 {
        return false;
    }
    // sin θ / θ and cos θ, as numeric::sinc_cos computes them.
    let (mut sinc, mut cos) = ([0.0; L], [0.0; L]);
    for i in 0..L {
        let (s, c, sinc_r) = sin_cos_poly(r[i]);
        let (s, c) = sin_cos_quadrant(s, c, q[i]);
        sinc[i] = if r[i] == theta[i] {
            sinc_r
        } else {
            s / theta[i]
        };
        cos[i] = c;
    }
    // g ∗ Exp_e(u), renormalised.
    let mut p = [[0.0; L]; 4];
    for i in 0..L {
        let e = [
            cos[i],
            sinc[i] * u[0][i],
            sinc[i] * u[1][i],
            sinc[i] * u[2][i],
        ];
        let gi = [g[0][i], g[1][i], g[2][i], g[3][i]];
        let pi = normalised(quat_mul(&gi, &e));
        for c in 0..4 {
            p[c][i] = pi[c];
        }
    }
    for (i, o) in out.rows_mut().enumerate().take(L) {
        for c in 0..4 {
            o[c] = p[c][i];
        }
    }
    true
}

impl Quaternion {
    #[inline(always)]
    fn lengths(
        &self,
        points: &[(Arg, &[f64])],
        v: Option<&[f64]>,
        out: usize,
        out_len: usize,
    ) -> Result<(), ManifoldError> {
        for (arg, p) in points {
            validate::length(self, *arg, 4, p.len())?;
        }
        if let Some(v) = v {
            validate::length(self, Arg::Tangent, 3, v.len())?;
        }
        validate::length(self, Arg::Output, out, out_len)
    }

    /// The full error of a fault found on the hot path: re-validates the
    /// arguments with the shared helpers, which name the value and the residual.
    #[cold]
    #[inline(never)]
    fn explain(&self, fault: Fault, x: &[f64], y: &[f64], v: &[f64]) -> ManifoldError {
        let found = match fault {
            Fault::Base => validate::unit_vector(self, Arg::Base, x, tol::POINT),
            Fault::Target => validate::unit_vector(self, Arg::Target, y, tol::POINT),
            Fault::Tangent => validate::tangent(self, v),
            Fault::CutLocus => Ok(()),
        };
        found.err().unwrap_or_else(|| {
            // Both points are valid here: only the cut locus is left.
            let quat = |p: &[f64]| p.first_chunk::<4>().copied().unwrap_or_default();
            let d = quat_conj_mul(&quat(x), &quat(y));
            let n = (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
            ManifoldError::CutLocus {
                manifold: self.label(),
                distance: atan2_upper(n, d[0].abs()),
                limit: std::f64::consts::FRAC_PI_2,
                tol: tol::CUT_LOCUS,
            }
        })
    }
}

/// The unit quaternions for the spec token `Quat`.
fn spec_quaternion() -> riepbd_manifold_core::SharedManifold {
    std::sync::Arc::new(Quaternion)
}
riepbd_manifold_core::register_spec_token!(riepbd_manifold_core::spec::SpecToken::fixed(
    "Quat",
    "unit quaternions (w, x, y, z), q and -q one orientation",
    spec_quaternion
));

#[typetag::serde(name = "quaternion")]
impl Manifold for Quaternion {
    fn dim(&self) -> usize {
        3
    }

    fn ambient_dim(&self) -> usize {
        4
    }

    fn label(&self) -> String {
        "Quat".into()
    }

    fn origin(&self) -> Vec<f64> {
        QUAT_IDENTITY.to_vec()
    }

    fn kind(&self) -> Option<Kind> {
        Some(Kind::UnitQuaternion)
    }

    fn injectivity_radius(&self) -> f64 {
        std::f64::consts::FRAC_PI_2
    }

    /// Finite, four numbers, | ‖q‖ − 1 | ≤ [`tol::POINT`].
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        validate::unit_vector(self, Arg::Point, x, tol::POINT)
    }

    /// Normalisation q / ‖q‖.
    ///
    /// # Errors
    /// [`ManifoldError::CannotProject`] for the zero quaternion.
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, Arg::Point, x)?;
        validate::length(self, Arg::Output, 4, out.len())?;
        let n = validate::nonzero_norm(self, Arg::Point, x)?;
        for (o, c) in out.iter_mut().zip(x) {
            *o = c / n;
        }
        Ok(())
    }

    /// Exp_g(u) = g ∗ Exp_e(u) (eq. 2.9), renormalised.
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.lengths(&[(Arg::Base, x)], Some(v), 4, out.len())?;
        let q = exp_kernel(x, v).map_err(|f| self.explain(f, x, x, v))?;
        out.copy_from_slice(&q);
        Ok(())
    }

    /// Log_g(h) = Log_e(g⁻¹ ∗ h) with arccos* (eq. 2.10, Table 2.1).
    ///
    /// # Errors
    /// [`ManifoldError::CutLocus`] when g⁻¹h is a rotation by π (to within
    /// [`tol::CUT_LOCUS`]): the two shortest arcs to h and −h are then equally long.
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        self.lengths(&[(Arg::Base, x), (Arg::Target, y)], None, 3, out.len())?;
        let u = log_kernel(x, y).map_err(|f| self.explain(f, x, y, &[]))?;
        out.copy_from_slice(&u);
        Ok(())
    }

    /// u ↦ r u r⁻¹ with r = Exp_e(−ξ/2), ξ = Log_g(h): the Levi-Civita transport
    /// of S³ in body coordinates (Table 2.1, last row, written without the
    /// ambient rotation matrices).
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.lengths(&[(Arg::Base, x), (Arg::Target, y)], Some(v), 3, out.len())?;
        let u = transport_kernel(x, y, v).map_err(|f| self.explain(f, x, y, v))?;
        out.copy_from_slice(&u);
        Ok(())
    }

    /// The rotation matrix of r = Exp_e(−ξ/2).
    fn transport_matrix_into(
        &self,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.lengths(&[(Arg::Base, x), (Arg::Target, y)], None, 9, out.len())?;
        let r = transport_rotation(x, y).map_err(|f| self.explain(f, x, y, &[]))?;
        out.copy_from_slice(&quat_to_matrix(&r));
        Ok(())
    }

    /// atan2(‖d_v‖, |d_w|) for d = g⁻¹h: half the rotation angle between the
    /// orientations, defined on the cut locus too (where it is π/2).
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        validate::length(self, Arg::Base, 4, x.len())?;
        validate::length(self, Arg::Target, 4, y.len())?;
        let (g, h) = unit(x, Fault::Base)
            .and_then(|g| Ok((g, unit(y, Fault::Target)?)))
            .map_err(|f| self.explain(f, x, y, &[]))?;
        let d = quat_conj_mul(&g, &h);
        let n = (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]).sqrt();
        Ok(atan2_upper(n, d[0].abs()))
    }

    /// Blocks of 16 rows (8 for a short block) computed stage by stage on structure-of-arrays
    /// buffers (so the rows' chains of operations overlap), shapes checked once.
    fn exp_batch(
        &self,
        x: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), None, &out, 4)?;
        let mut start = 0;
        while start < x.len() {
            let len = LANES.min(x.len() - start);
            let (xb, vb) = (x.rows_range(start, len)?, v.rows_range(start, len)?);
            let mut ob = out.rows_range_mut(start, len)?;
            if !by_block_size!(len, exp_block_best(&xb, &vb, &mut ob)) {
                // A short block, or some row is invalid or has a huge angle:
                // (re)do the block row by row, naming the first invalid one.
                for_each_row(&xb, &vb, &mut ob, |xi, vi, oi| {
                    let q = exp_kernel(xi, vi).map_err(|f| self.explain(f, xi, xi, vi))?;
                    oi.copy_from_slice(&q);
                    Ok(())
                })
                .map_err(|e| e.offset_row(start))?;
            }
            start += len;
        }
        Ok(())
    }

    /// Blocks of 16 rows (8 for a short block) computed stage by stage on structure-of-arrays
    /// buffers (so the rows' chains of operations overlap), shapes checked once.
    fn log_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, None, Some(&y), &out, 3)?;
        let mut start = 0;
        while start < x.len() {
            let len = LANES.min(x.len() - start);
            let (xb, yb) = (x.rows_range(start, len)?, y.rows_range(start, len)?);
            let mut ob = out.rows_range_mut(start, len)?;
            if !by_block_size!(len, log_block_best(&xb, &yb, &mut ob)) {
                // A short block, or some row is invalid or on the cut locus:
                // (re)do the block row by row to name the first one.
                for_each_row(&xb, &yb, &mut ob, |xi, yi, oi| {
                    let u = log_kernel(xi, yi).map_err(|f| self.explain(f, xi, yi, &[]))?;
                    oi.copy_from_slice(&u);
                    Ok(())
                })
                .map_err(|e| e.offset_row(start))?;
            }
            start += len;
        }
        Ok(())
    }

    /// One pass over the rows with the typed kernels (shapes checked once).
    fn transport_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), Some(&y), &out, 3)?;
        for_each_row3(&x, &y, &v, &mut out, |xi, yi, vi, oi| {
            let u = transport_kernel(xi, yi, vi).map_err(|f| self.explain(f, xi, yi, vi))?;
            oi.copy_from_slice(&u);
            Ok(())
        })
    }

    /// Uniform on S³ (a normalised standard normal 4-vector), hence uniform
    /// over orientations.
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::length(self, Arg::Output, 4, out.len())?;
        out.copy_from_slice(&random_unit_quaternion(rng));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use riepbd_manifold_core::ManifoldExt;
    use riepbd_manifold_core::rotation::{mat3_vec, quat_conj};
    use std::f64::consts::{FRAC_PI_2, PI};

    use riepbd_manifold_core::numeric::max_abs_diff;

    #[test]
    fn log_is_half_the_body_rotation_vector() {
        let g = quat_from_rotation_vector(&[0.3, -0.2, 1.0]);
        let omega = [0.4, 0.1, -0.7];
        // h = g ∗ Exp(ω/2): a body-frame rotation ω after g.
        let h = quat_mul(&g, &quat_from_rotation_vector(&omega));
        let beta = Quaternion.log(&g, &h).unwrap();
        let back = angular_velocity_from_tangent(&[beta[0], beta[1], beta[2]]);
        assert!(max_abs_diff(&back, &omega) < 1e-14);
        assert!(max_abs_diff(&tangent_from_angular_velocity(&omega), &beta) < 1e-14);
        // dist is half the rotation angle.
        let angle = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
        assert!((Quaternion.dist(&g, &h).unwrap() - 0.5 * angle).abs() < 1e-14);
    }

    #[test]
    fn exp_at_identity_matches_table_2_1() {
        let u = [0.0, 0.6, 0.8];
        let q = Quaternion.exp(&QUAT_IDENTITY, &u).unwrap();
        let expected = [1f64.cos(), 0.0, 0.6 * 1f64.sin(), 0.8 * 1f64.sin()];
        assert!(max_abs_diff(&q, &expected) < 1e-15);
    }

    #[test]
    fn sign_flips_change_nothing() {
        let g = quat_from_rotation_vector(&[1.0, 2.0, -0.5]);
        let h = quat_from_rotation_vector(&[-0.3, 0.2, 0.9]);
        let neg = |q: &[f64; 4]| q.map(|c| -c);
        let v = [0.1, -0.4, 0.25];
        for (a, b) in [(g, h), (neg(&g), h), (g, neg(&h)), (neg(&g), neg(&h))] {
            assert!(
                max_abs_diff(
                    &Quaternion.log(&a, &b).unwrap(),
                    &Quaternion.log(&g, &h).unwrap()
                ) < 1e-15
            );
            assert!(
                max_abs_diff(
                    &Quaternion.transport(&a, &b, &v).unwrap(),
                    &Quaternion.transport(&g, &h, &v).unwrap()
                ) < 1e-15
            );
            assert!(
                (Quaternion.dist(&a, &b).unwrap() - Quaternion.dist(&g, &h).unwrap()).abs() < 1e-15
            );
        }
        // Antipodal quaternions are the same orientation.
        assert!(Quaternion.dist(&g, &neg(&g)).unwrap() < 1e-15);
        assert!(max_abs_diff(&Quaternion.log(&g, &neg(&g)).unwrap(), &[0.0; 3]) < 1e-15);
    }

    #[test]
    fn transport_matches_the_ambient_sphere_formula() {
        // On S³ ⊂ R⁴ the Levi-Civita transport of an ambient tangent u from g to h
        // is u − ⟨h, u⟩/(1 + ⟨g, h⟩) (g + h); in body coordinates u = g ∗ (0, v).
        let g = quat_from_rotation_vector(&[0.2, -1.0, 0.4]);
        let h = quat_from_rotation_vector(&[1.1, 0.3, -0.2]);
        let h = if g.iter().zip(&h).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
            h.map(|c| -c)
        } else {
            h
        };
        let v = [0.3, 0.5, -0.2];
        let u = quat_mul(&g, &[0.0, v[0], v[1], v[2]]);
        let gh: f64 = g.iter().zip(&h).map(|(a, b)| a * b).sum();
        let hu: f64 = h.iter().zip(&u).map(|(a, b)| a * b).sum();
        let moved: Vec<f64> = (0..4)
            .map(|i| u[i] - hu / (1.0 + gh) * (g[i] + h[i]))
            .collect();
        let body = quat_mul(&quat_conj(&h), &[moved[0], moved[1], moved[2], moved[3]]);
        assert!(body[0].abs() < 1e-15, "transported vector is tangent at h");
        let ours = Quaternion.transport(&g, &h, &v).unwrap();
        assert!(max_abs_diff(&ours, &body[1..]) < 1e-15);
        // And the matrix form is the rotation that does it.
        let m = Quaternion.transport_matrix(&g, &h).unwrap();
        let m: [f64; 9] = m.try_into().unwrap();
        assert!(max_abs_diff(&mat3_vec(&m, &v), &ours) < 1e-15);
    }

    #[test]
    fn rotations_by_pi_are_the_cut_locus() {
        let g = QUAT_IDENTITY;
        let half_turn = [0.0, 0.0, 0.0, 1.0];
        let e = Quaternion.log(&g, &half_turn).unwrap_err();
        assert!(matches!(e, ManifoldError::CutLocus { limit, .. } if limit == FRAC_PI_2));
        assert!(
            Quaternion
                .transport(&g, &half_turn, &[1.0, 0.0, 0.0])
                .is_err()
        );
        assert_eq!(Quaternion.dist(&g, &half_turn).unwrap(), FRAC_PI_2);
        // Within 1e-6 of π the log is still defined and exact.
        let near = quat_from_rotation_vector(&[0.0, 0.0, PI - 1e-6]);
        let beta = Quaternion.log(&g, &near).unwrap();
        assert!(max_abs_diff(&beta, &[0.0, 0.0, 0.5 * (PI - 1e-6)]) < 1e-15);
    }

    #[test]
    fn blocked_batches_equal_the_points_and_name_a_cut_locus_row() {
        use rand::SeedableRng;
        use riepbd_manifold_core::laws::batch_row;
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let n = 3 * LANES + 5;
        let xs: Vec<f64> = (0..n)
            .flat_map(|_| random_unit_quaternion(&mut rng))
            .collect();
        let mut ys: Vec<f64> = (0..n)
            .flat_map(|_| random_unit_quaternion(&mut rng))
            .collect();
        // Antipodal and tiny-angle rows exercise the hemisphere and the small-n branch.
        for c in 0..4 {
            ys[4 * 7 + c] = -xs[4 * 7 + c];
            ys[4 * 8 + c] = xs[4 * 8 + c];
        }
        let mut logs = vec![0.0; 3 * n];
        Quaternion
            .log_batch(
                Batch::new(&xs, 4).unwrap(),
                Batch::new(&ys, 4).unwrap(),
                BatchMut::new(&mut logs, 3).unwrap(),
            )
            .unwrap();
        for i in 0..n {
            let want = Quaternion
                .log(&xs[4 * i..4 * i + 4], &ys[4 * i..4 * i + 4])
                .unwrap();
            assert!(
                max_abs_diff(&logs[3 * i..3 * i + 3], &want) < 1e-15,
                "row {i}"
            );
        }
        // A row a half-turn away from its base (the cut locus), in a full
        // block and in the short last block, is named by its row.
        for bad in [LANES + 3, 3 * LANES + 2] {
            let mut ys = ys.clone();
            let g: [f64; 4] = xs[4 * bad..4 * bad + 4].try_into().unwrap();
            ys[4 * bad..4 * bad + 4].copy_from_slice(&quat_mul(&g, &[0.0, 0.0, 1.0, 0.0]));
            let err = Quaternion
                .log_batch(
                    Batch::new(&xs, 4).unwrap(),
                    Batch::new(&ys, 4).unwrap(),
                    BatchMut::new(&mut logs, 3).unwrap(),
                )
                .unwrap_err();
            assert_eq!(batch_row(&err), Some(bad));
            assert!(
                matches!(err.root(), ManifoldError::CutLocus { .. }),
                "{err}"
            );
        }
    }

    #[test]
    fn blocked_exp_equals_the_points_and_names_a_bad_row() {
        use rand::SeedableRng;
        use riepbd_manifold_core::laws::batch_row;
        let mut rng = rand::rngs::StdRng::seed_from_u64(10);
        let n = 3 * LANES + 7;
        let xs: Vec<f64> = (0..n)
            .flat_map(|_| random_unit_quaternion(&mut rng))
            .collect();
        // Angles over several quadrants, a zero and a tiny tangent, one beyond
        // the polynomial range (libm's path) and a negative zero.
        let mut vs: Vec<f64> = (0..3 * n)
            .map(|i| 2.5 * ((i as f64) * 0.731).sin())
            .collect();
        vs[3 * 2..3 * 3].copy_from_slice(&[0.0; 3]);
        vs[3 * 5..3 * 6].copy_from_slice(&[1e-12, -3e-13, 0.0]);
        vs[3 * 9..3 * 10].copy_from_slice(&[-0.0, 0.0, -0.0]);
        vs[3 * (LANES + 1)..3 * (LANES + 2)].copy_from_slice(&[4e6, -1e6, 2e5]);
        vs[3 * (2 * LANES)..3 * (2 * LANES + 1)].copy_from_slice(&[FRAC_PI_2, 0.0, 0.0]);
        let mut out = vec![0.0; 4 * n];
        let exp = |vs: &[f64], out: &mut [f64]| {
            Quaternion.exp_batch(
                Batch::new(&xs, 4).unwrap(),
                Batch::new(vs, 3).unwrap(),
                BatchMut::new(out, 4).unwrap(),
            )
        };
        exp(&vs, &mut out).unwrap();
        for i in 0..n {
            let want = Quaternion
                .exp(&xs[4 * i..4 * i + 4], &vs[3 * i..3 * i + 3])
                .unwrap();
            assert_eq!(&out[4 * i..4 * i + 4], &want[..], "row {i}");
            // And the point form is the closed form with libm's sine and cosine.
            let u: [f64; 3] = vs[3 * i..3 * i + 3].try_into().unwrap();
            let theta = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
            let s = if theta > 0.0 {
                theta.sin() / theta
            } else {
                1.0
            };
            let e = [theta.cos(), s * u[0], s * u[1], s * u[2]];
            let g: [f64; 4] = xs[4 * i..4 * i + 4].try_into().unwrap();
            assert!(max_abs_diff(&want, &quat_mul(&g, &e)) < 1e-15, "row {i}");
        }
        // A non-unit base in row LANES + 4 is named by its row.
        let bad = LANES + 4;
        let mut bad_xs = xs.clone();
        bad_xs[4 * bad] += 0.1;
        let err = Quaternion
            .exp_batch(
                Batch::new(&bad_xs, 4).unwrap(),
                Batch::new(&vs, 3).unwrap(),
                BatchMut::new(&mut out, 4).unwrap(),
            )
            .unwrap_err();
        assert_eq!(batch_row(&err), Some(bad));
        assert!(
            matches!(err.root(), ManifoldError::NotOnManifold { .. }),
            "{err}"
        );
        // A NaN tangent in a full block and in the short last block.
        for bad in [2 * LANES + 2, 3 * LANES + 5] {
            let mut bad_vs = vs.clone();
            bad_vs[3 * bad + 1] = f64::NAN;
            let err = exp(&bad_vs, &mut out).unwrap_err();
            assert_eq!(batch_row(&err), Some(bad));
        }
    }

    #[test]
    fn bad_points_are_named() {
        let e = Quaternion.check(&[1.1, 0.0, 0.0, 0.0]).unwrap_err();
        match e {
            ManifoldError::NotOnManifold { residual, tol, .. } => {
                assert!((residual - 0.1).abs() < 1e-12);
                assert_eq!(tol, tol::POINT);
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(Quaternion.check(&[1.0 + 1e-9, 0.0, 0.0, 0.0]).is_ok());
        assert!(matches!(
            Quaternion.projected(&[0.0; 4]),
            Err(ManifoldError::CannotProject { .. })
        ));
        let p = Quaternion.projected(&[2.0, 0.0, 0.0, 0.0]).unwrap();
        assert_eq!(p, [1.0, 0.0, 0.0, 0.0]);
    }
}

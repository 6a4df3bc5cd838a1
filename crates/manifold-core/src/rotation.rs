//! Rotations: unit quaternions (w, x, y, z), rotation matrices (row-major),
//! rotation vectors, and the closest rotation Ψ of a general 3×3 matrix.
//!
//! This module is the one audited place where the quaternion order is fixed:
//! every quaternion in riepbd is `[w, x, y, z]` with the Hamilton product
//! (i² = j² = k² = ijk = −1), and a unit quaternion q acts on a vector v as
//! q ∗ (0, v) ∗ q⁻¹. nalgebra stores `[x, y, z, w]` internally; with the
//! `nalgebra` feature, convert with `to_nalgebra` and `from_nalgebra`, nowhere
//! else.
//!
//! Rotation matrices are `[f64; 9]` in row-major order, `R[3 i + j] = Rᵢⱼ`, and
//! map body-frame vectors to world-frame vectors.
//!
//! Rotation vectors ω (angular velocity for unit time, axis × angle) relate to
//! the quaternion tangent vectors β of the thesis by ω = 2β (eq. 2.24):
//! [`quat_from_rotation_vector`]`(ω) = `[`quat_exp`]`(ω / 2)`.

use nalgebra::Matrix3;
#[cfg(any(test, feature = "nalgebra"))]
use nalgebra::{Quaternion, UnitQuaternion};

use crate::numeric::{atan2_upper, sinc_cos};
use crate::{Arg, ManifoldError};

/// A quaternion as `[w, x, y, z]`.
pub type Quat = [f64; 4];

/// A 3×3 matrix in row-major order.
pub type Mat3 = [f64; 9];

/// The identity quaternion (1, 0, 0, 0).
pub const QUAT_IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// The 3×3 identity matrix.
pub const MAT3_IDENTITY: Mat3 = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

/// The Hamilton product a ∗ b.
#[inline]
#[must_use]
pub fn quat_mul(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The conjugate (w, −x, −y, −z): the inverse of a unit quaternion.
#[inline]
#[must_use]
pub fn quat_conj(q: &Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// conj(a) ∗ b without forming the conjugate: the relative rotation a⁻¹ b.
#[inline]
#[must_use]
pub fn quat_conj_mul(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3],
        a[0] * b[1] - a[1] * b[0] - a[2] * b[3] + a[3] * b[2],
        a[0] * b[2] + a[1] * b[3] - a[2] * b[0] - a[3] * b[1],
        a[0] * b[3] - a[1] * b[2] + a[2] * b[1] - a[3] * b[0],
    ]
}

/// Rotates `v` by the unit quaternion `q`: the vector part of q ∗ (0, v) ∗ q⁻¹.
#[inline]
#[must_use]
pub fn quat_rotate(q: &Quat, v: &[f64; 3]) -> [f64; 3] {
    // v' = v + w t + q_v × t with t = 2 q_v × v (two cross products, 18 flops).
    let (w, u) = (q[0], [q[1], q[2], q[3]]);
    let t = cross(&u, v).map(|c| 2.0 * c);
    let ut = cross(&u, &t);
    [
        v[0] + w * t[0] + ut[0],
        v[1] + w * t[1] + ut[1],
        v[2] + w * t[2] + ut[2],
    ]
}

/// The exponential map of S³ at the identity (thesis Table 2.1):
/// Exp_e(u) = (cos ‖u‖, sin ‖u‖ · u / ‖u‖), exact for small ‖u‖.
#[inline]
#[must_use]
pub fn quat_exp(u: &[f64; 3]) -> Quat {
    let theta = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    // sin θ / θ and cos θ from one polynomial evaluation, exact at θ = 0.
    let (s, cos) = sinc_cos(theta);
    [cos, s * u[0], s * u[1], s * u[2]]
}

/// The logarithmic map of the unit quaternions at the identity with the
/// modified arccosine of thesis Table 2.1 (footnote 2): Log_e(q) = Log_e(−q),
/// taken on the hemisphere w ≥ 0, so ‖Log_e(q)‖ ≤ π/2.
///
/// Computed as θ/‖q_v‖ · sign(w) q_v with θ = atan2(‖q_v‖, |w|), which is
/// accurate at every angle (unlike arccos near 0 and π/2) and needs one
/// transcendental call. A slightly non-unit `q` gives the log of `q / ‖q‖`. At
/// w = 0 (a rotation by exactly π) the sign is taken as positive: q and −q are
/// then both minimisers.
#[inline]
#[must_use]
pub fn quat_log(q: &Quat) -> [f64; 3] {
    quat_log_off_cut_locus(q, 0.0).unwrap_or_default()
}

/// [`quat_log`], or `None` when q is within `margin` (radians of geodesic
/// distance) of the cut locus w = 0, where the sign of the log is arbitrary.
/// With `margin = 0` it always answers.
#[inline]
#[must_use]
pub fn quat_log_off_cut_locus(q: &Quat, margin: f64) -> Option<[f64; 3]> {
    // A select between constants, not a branch: random signs in a batch would
    // be mispredicted half the time.
    let sign = if q[0] < 0.0 { -1.0 } else { 1.0 };
    let n = (q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let w = sign * q[0];
    // π/2 − ‖Log‖ = atan2(w, n) is the distance to the cut locus; for a small
    // margin it equals w / n to a relative margin², so no atan2 is needed.
    if w < margin * n {
        return None;
    }
    // For q = ρ(cos θ, sin θ u) the log is θ u = θ q_v / n with n = ρ sin θ;
    // atan2 keeps θ / n exact down to the smallest n, and n = 0 is the identity.
    let f = if n > 0.0 {
        sign * atan2_upper(n, w) / n
    } else {
        0.0
    };
    Some([f * q[1], f * q[2], f * q[3]])
}

/// The unit quaternion of the rotation vector ω (axis × angle): Exp_e(ω / 2).
#[inline]
#[must_use]
pub fn quat_from_rotation_vector(omega: &[f64; 3]) -> Quat {
    quat_exp(&omega.map(|w| 0.5 * w))
}

/// The rotation vector ω = 2 Log_e(q) of a unit quaternion, with ‖ω‖ ≤ π.
#[inline]
#[must_use]
pub fn quat_to_rotation_vector(q: &Quat) -> [f64; 3] {
    quat_log(q).map(|b| 2.0 * b)
}

/// The rotation matrix (row-major) of a unit quaternion.
#[inline]
#[must_use]
pub fn quat_to_matrix(q: &Quat) -> Mat3 {
    let [w, x, y, z] = *q;
    [
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    ]
}

/// The unit quaternion of a rotation matrix, with w ≥ 0, by Shepperd's method:
/// the largest of 1 + tr R and the 1 + 2Rᵢᵢ − tr R picks the component that is
/// computed from a square root, so no division is ever by a small number.
///
/// A matrix that is only nearly orthogonal gives a nearly unit result, which is
/// then normalised.
#[must_use]
pub fn quat_from_matrix(r: &Mat3) -> Quat {
    let q = quat_from_matrix_unnormalised(r);
    let f = 1.0 / (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    q.map(|c| c * f)
}

/// [`quat_from_matrix`] before its normalisation: Shepperd's quaternion with
/// w ≥ 0, a unit quaternion to rounding for an orthogonal matrix and a multiple
/// of one (off by the matrix's defect) for a nearly orthogonal one. For callers
/// that normalise a quaternion derived from it anyway, or only need ratios.
#[inline]
#[must_use]
pub fn quat_from_matrix_unnormalised(r: &Mat3) -> Quat {
    let (r00, r01, r02) = (r[0], r[1], r[2]);
    let (r10, r11, r12) = (r[3], r[4], r[5]);
    let (r20, r21, r22) = (r[6], r[7], r[8]);
    let tr = r00 + r11 + r22;
    let q = if tr >= r00 && tr >= r11 && tr >= r22 {
        let s = 2.0 * (1.0 + tr).sqrt();
        [0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s]
    } else if r00 >= r11 && r00 >= r22 {
        let s = 2.0 * (1.0 + r00 - r11 - r22).sqrt();
        [(r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s]
    } else if r11 >= r22 {
        let s = 2.0 * (1.0 - r00 + r11 - r22).sqrt();
        [(r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s]
    } else {
        let s = 2.0 * (1.0 - r00 - r11 + r22).sqrt();
        [(r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s]
    };
    let sign = if q[0] < 0.0 { -1.0 } else { 1.0 };
    q.map(|c| sign * c)
}

/// The skew-symmetric matrix ω̃ of eq. (2.15), with ω̃ v = ω × v.
#[inline]
#[must_use]
pub fn hat(w: &[f64; 3]) -> Mat3 {
    [0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0]
}

/// Rodrigues' formula (eq. 2.16): the rotation matrix Exp(ω) = I + sin θ/θ ω̃ +
/// (1 − cos θ)/θ² ω̃², θ = ‖ω‖, exact for small θ (both coefficients come from
/// [`sinc_cos`] of θ/2).
#[must_use]
pub fn rotation_matrix_exp(w: &[f64; 3]) -> Mat3 {
    let theta = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    // Both coefficients from one polynomial evaluation at the half angle h:
    // sin θ / θ = sinc h · cos h and (1 − cos θ) / θ² = 2 sin² h / θ² = sinc² h / 2,
    // free of cancellation at every angle, so no series switch is needed.
    let (sinc_h, cos_h) = sinc_cos(0.5 * theta);
    let a = sinc_h * cos_h;
    let b = 0.5 * (sinc_h * sinc_h);
    let (x, y, z) = (w[0], w[1], w[2]);
    // ω̃² = ω ωᵀ − θ² I.
    [
        1.0 + b * (x * x - theta * theta),
        -a * z + b * x * y,
        a * y + b * x * z,
        a * z + b * x * y,
        1.0 + b * (y * y - theta * theta),
        -a * x + b * y * z,
        -a * y + b * x * z,
        a * x + b * y * z,
        1.0 + b * (z * z - theta * theta),
    ]
}

/// Below cos θ = this value the log of a rotation matrix reads the axis from the
/// symmetric part of R (the near-π branch) instead of from R − Rᵀ.
const NEAR_PI_COS: f64 = -0.9;

/// Below this ‖vee(R − Rᵀ)/2‖ = sin θ (and away from π), θ / sin θ is 1 in
/// double precision.
const SMALL_SIN: f64 = 1e-8;

/// The inverse of Rodrigues' formula (eqs. 2.17–2.18): the rotation vector ω with
/// ‖ω‖ = θ ∈ [0, π] and Exp(ω) = R.
///
/// θ = atan2(‖a‖, (tr R − 1)/2) with a = vee(R − Rᵀ)/2 = sin θ · n, which is
/// accurate at every angle. Away from π, ω = a · θ / ‖a‖. Near π, where a vanishes, the axis n comes from the symmetric part
/// (R + Rᵀ)/2 − cos θ I = (1 − cos θ) n nᵀ and its sign from a. At exactly π the
/// sign is arbitrary: ω and −ω are then both rotation vectors of R.
#[must_use]
pub fn rotation_matrix_log(r: &Mat3) -> [f64; 3] {
    rotation_matrix_log_angle(r).0
}

/// [`rotation_matrix_log`] with the angle θ = ‖ω‖ it computed on the way.
#[inline]
#[must_use]
pub fn rotation_matrix_log_angle(r: &Mat3) -> ([f64; 3], f64) {
    let c = (0.5 * (r[0] + r[4] + r[8] - 1.0)).clamp(-1.0, 1.0);
    let a = [
        0.5 * (r[7] - r[5]),
        0.5 * (r[2] - r[6]),
        0.5 * (r[3] - r[1]),
    ];
    let s = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    // 1/‖a‖ is computed beside the arctangent rather than after it.
    let inv_s = 1.0 / s.max(SMALL_SIN);
    let theta = atan2_upper(s, c);
    if c > NEAR_PI_COS {
        // ω = θ a / ‖a‖ with ‖a‖ = sin θ. Below ‖a‖ = 1e-8 (θ < 1e-8, since
        // c > −0.9 here) θ / sin θ = 1 + θ²/6 rounds to 1.
        let f = if s > SMALL_SIN { theta * inv_s } else { 1.0 };
        return (a.map(|ai| f * ai), theta);
    }
    // B = (R + Rᵀ)/2 − c I = (1 − c) n nᵀ: its largest column is the best-
    // conditioned multiple of n.
    let b = |i: usize, j: usize| 0.5 * (r[3 * i + j] + r[3 * j + i]) - if i == j { c } else { 0.0 };
    let k = (0..3)
        .max_by(|&i, &j| b(i, i).total_cmp(&b(j, j)))
        .unwrap_or(0);
    let col = [b(0, k), b(1, k), b(2, k)];
    let norm = (col[0] * col[0] + col[1] * col[1] + col[2] * col[2]).sqrt();
    let sign = if col[0] * a[0] + col[1] * a[1] + col[2] * a[2] < 0.0 {
        -1.0
    } else {
        1.0
    };
    let f = sign * theta / norm;
    (col.map(|ci| f * ci), theta)
}

/// The matrix product a b of two row-major 3×3 matrices.
#[inline]
#[must_use]
pub fn mat3_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        }
    }
    out
}

/// The product aᵀ b of two row-major 3×3 matrices, without forming aᵀ.
#[inline]
#[must_use]
pub fn mat3_transpose_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
        }
    }
    out
}

/// The matrix–vector product a v.
#[inline]
#[must_use]
pub fn mat3_vec(a: &Mat3, v: &[f64; 3]) -> [f64; 3] {
    [
        a[0] * v[0] + a[1] * v[1] + a[2] * v[2],
        a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
        a[6] * v[0] + a[7] * v[1] + a[8] * v[2],
    ]
}

/// The transpose of a row-major 3×3 matrix.
#[inline]
#[must_use]
pub fn mat3_transpose(a: &Mat3) -> Mat3 {
    [a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]]
}

/// The cross product a × b.
#[inline]
#[must_use]
pub fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Relative gap between singular values below which they count as equal.
const SINGULAR_GAP: f64 = 1e-12;

/// The closest rotation Ψ(Q) of thesis eq. (4.3):
/// R_Q = argmin over R ∈ SO(3) of ‖Q Rᵀ − I‖_F.
///
/// Because ‖Q Rᵀ − I‖_F = ‖(Q − R) Rᵀ‖_F = ‖Q − R‖_F, this is the rotation
/// nearest to Q in the Frobenius norm: with the SVD Q = U Σ Vᵀ it is
/// R = U diag(1, 1, d) Vᵀ, d = sign det(U Vᵀ), the sign flip going to the
/// smallest singular value. For det Q > 0 it is the orthogonal polar factor of Q;
/// for det Q < 0 (a reflection) it is the best proper rotation.
///
/// # Errors
/// [`ManifoldError::NonFinite`] for NaN/inf entries, and
/// [`ManifoldError::Degenerate`] when the minimiser is not unique: Q of rank
/// below 2, or det Q < 0 with its two smallest singular values equal (e.g.
/// Q = −I, whose nearest rotations are all the half-turns).
pub fn closest_rotation(q: &Mat3) -> Result<Mat3, ManifoldError> {
    crate::validate::finite(Arg::Matrix, q)?;
    // nalgebra's from_row_slice reads our row-major order directly.
    let m = Matrix3::from_row_slice(q);
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(degenerate(q, "its singular value decomposition failed"));
    };
    let sv = svd.singular_values;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| sv[j].total_cmp(&sv[i]));
    let (s_max, s_mid, s_min) = (sv[order[0]], sv[order[1]], sv[order[2]]);
    if s_mid <= SINGULAR_GAP * s_max || s_max == 0.0 {
        return Err(degenerate(
            q,
            "its rank is below 2, so no closest rotation is unique",
        ));
    }
    let d = (u * v_t).determinant();
    let mut flip = nalgebra::Vector3::new(1.0, 1.0, 1.0);
    if d < 0.0 {
        if s_mid - s_min <= SINGULAR_GAP * s_max {
            return Err(degenerate(
                q,
                "it reverses orientation with its two smallest singular values equal, so the \
                 closest rotation is not unique",
            ));
        }
        flip[order[2]] = -1.0;
    }
    let r = u * Matrix3::from_diagonal(&flip) * v_t;
    let mut out = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = r[(i, j)];
        }
    }
    Ok(out)
}

/// The closest unit quaternion Ψ_S³(Q) of thesis eq. (4.4): the quaternion
/// (w ≥ 0) of [`closest_rotation`]`(Q)`.
///
/// # Errors
/// As [`closest_rotation`].
pub fn closest_quaternion(q: &Mat3) -> Result<Quat, ManifoldError> {
    closest_rotation(q).map(|r| quat_from_matrix(&r))
}

fn degenerate(q: &Mat3, reason: &'static str) -> ManifoldError {
    let mut singular_values: Vec<f64> = Matrix3::from_row_slice(q)
        .singular_values()
        .iter()
        .copied()
        .collect();
    singular_values.sort_by(|a, b| b.total_cmp(a));
    ManifoldError::Degenerate {
        arg: Arg::Matrix,
        reason,
        singular_values,
    }
}

/// A uniformly distributed unit quaternion: a standard normal 4-vector,
/// normalised (redrawn in the probability-zero event that it is nearly 0). Its
/// rotation is uniform (Haar) on SO(3).
pub fn random_unit_quaternion(rng: &mut dyn rand::Rng) -> Quat {
    use rand::RngExt;
    loop {
        let q: Quat = std::array::from_fn(|_| rng.sample(rand_distr::StandardNormal));
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        if n > 1e-6 {
            return q.map(|c| c / n);
        }
    }
}

/// Our `[w, x, y, z]` as a nalgebra unit quaternion (normalising it).
#[cfg(any(test, feature = "nalgebra"))]
#[must_use]
pub fn to_nalgebra(q: &Quat) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// A nalgebra unit quaternion as our `[w, x, y, z]`.
#[cfg(any(test, feature = "nalgebra"))]
#[must_use]
pub fn from_nalgebra(q: &UnitQuaternion<f64>) -> Quat {
    [q.w, q.i, q.j, q.k]
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::numeric::max_abs_diff;

    fn is_rotation(r: &Mat3) -> bool {
        let rtr = mat3_transpose_mul(r, r);
        let det = Matrix3::from_row_slice(r).determinant();
        max_abs_diff(&rtr, &MAT3_IDENTITY) < 1e-12 && (det - 1.0).abs() < 1e-12
    }

    /// Deterministic pseudo-random numbers in [-1, 1] for table-driven tests.
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn hamilton_product_follows_ijk() {
        let i = [0.0, 1.0, 0.0, 0.0];
        let j = [0.0, 0.0, 1.0, 0.0];
        let k = [0.0, 0.0, 0.0, 1.0];
        assert_eq!(quat_mul(&i, &j), k);
        assert_eq!(quat_mul(&j, &k), i);
        assert_eq!(quat_mul(&k, &i), j);
        assert_eq!(quat_mul(&i, &i), [-1.0, 0.0, 0.0, 0.0]);
        assert_eq!(quat_mul(&quat_mul(&i, &j), &k), [-1.0, 0.0, 0.0, 0.0]);
        let a = [0.3, -0.2, 0.9, 0.1];
        let b = [-0.5, 0.4, 0.2, 0.7];
        assert!(max_abs_diff(&quat_conj_mul(&a, &b), &quat_mul(&quat_conj(&a), &b)) < 1e-15);
    }

    #[test]
    fn quaternion_rotation_matches_its_matrix_and_nalgebra() {
        let mut seed = 7;
        for _ in 0..50 {
            let w = [
                lcg(&mut seed) * 3.0,
                lcg(&mut seed) * 3.0,
                lcg(&mut seed) * 3.0,
            ];
            let q = quat_from_rotation_vector(&w);
            let v = [lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)];
            let by_quat = quat_rotate(&q, &v);
            let by_matrix = mat3_vec(&quat_to_matrix(&q), &v);
            let by_rodrigues = mat3_vec(&rotation_matrix_exp(&w), &v);
            let by_nalgebra = to_nalgebra(&q) * nalgebra::Vector3::from(v);
            assert!(max_abs_diff(&by_quat, &by_matrix) < 1e-14);
            assert!(max_abs_diff(&by_quat, &by_rodrigues) < 1e-14);
            assert!(max_abs_diff(&by_quat, by_nalgebra.as_slice()) < 1e-14);
            assert!(max_abs_diff(&from_nalgebra(&to_nalgebra(&q)), &q) < 1e-15);
        }
    }

    #[test]
    fn rotation_about_z_by_a_quarter_turn() {
        let q = quat_from_rotation_vector(&[0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(max_abs_diff(&q, &[h, 0.0, 0.0, h]) < 1e-15);
        let r = quat_to_matrix(&q);
        assert!(max_abs_diff(&r, &[0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]) < 1e-15);
        assert!(max_abs_diff(&mat3_vec(&r, &[1.0, 0.0, 0.0]), &[0.0, 1.0, 0.0]) < 1e-15);
    }

    #[test]
    fn matrix_quaternion_round_trip_in_every_shepperd_branch() {
        // Angles near 0, generic, and near π about each axis exercise all four branches.
        let pi = std::f64::consts::PI;
        let cases: [[f64; 3]; 8] = [
            [1e-11, 0.0, 0.0],
            [0.3, -0.4, 0.2],
            [pi - 1e-6, 0.0, 0.0],
            [0.0, pi - 1e-6, 0.0],
            [0.0, 0.0, pi - 1e-6],
            [2.0, 1.0, -1.5],
            [pi, 0.0, 0.0],
            [0.0, 0.0, -3.0],
        ];
        for w in cases {
            let q = quat_from_rotation_vector(&w);
            let back = quat_from_matrix(&quat_to_matrix(&q));
            let same =
                max_abs_diff(&back, &q) < 1e-14 || max_abs_diff(&back, &q.map(|c| -c)) < 1e-14;
            assert!(same, "{w:?}: {q:?} vs {back:?}");
            assert!(back[0] >= 0.0);
        }
    }

    #[test]
    fn rodrigues_matches_its_closed_form_with_libm() {
        // The half-angle coefficients against sin θ / θ and (1 − cos θ) / θ²
        // from libm, at small, generic and large angles.
        let axis = [0.48, -0.6, 0.64];
        let mut worst = 0.0_f64;
        for i in 0..=4000 {
            let theta = f64::from(i) * 2e-3;
            for theta in [theta, theta * 1e-6] {
                let w = axis.map(|a| a * theta);
                let k = hat(&w);
                let k2 = mat3_mul(&k, &k);
                let (a, b) = if theta > 0.0 {
                    (theta.sin() / theta, (1.0 - theta.cos()) / (theta * theta))
                } else {
                    (1.0, 0.5)
                };
                let closed: Mat3 = std::array::from_fn(|j| MAT3_IDENTITY[j] + a * k[j] + b * k2[j]);
                // Near θ = 0 the libm form of (1 − cos θ)/θ² cancels; compare
                // there with the series instead.
                let closed = if theta < 1e-3 {
                    let b = 0.5 - theta * theta / 24.0;
                    std::array::from_fn(|j| MAT3_IDENTITY[j] + a * k[j] + b * k2[j])
                } else {
                    closed
                };
                worst = worst.max(max_abs_diff(&rotation_matrix_exp(&w), &closed));
            }
        }
        assert!(worst < 2e-15, "{worst:e}");
        assert_eq!(rotation_matrix_exp(&[0.0; 3]), MAT3_IDENTITY);
    }

    #[test]
    fn rotation_vector_round_trips_at_all_angles() {
        let pi = std::f64::consts::PI;
        let axes = [[1.0, 0.0, 0.0], [0.0, 0.6, 0.8], [0.48, -0.6, 0.64]];
        for axis in axes {
            for theta in [0.0, 1e-11, 1e-5, 0.5, 2.0, 2.8, pi - 1e-3, pi - 1e-6] {
                let w = axis.map(|a| a * theta);
                let r = rotation_matrix_exp(&w);
                assert!(is_rotation(&r), "θ = {theta}");
                let back = rotation_matrix_log(&r);
                assert!(
                    max_abs_diff(&back, &w) < 1e-12 * (1.0 + theta),
                    "θ = {theta}: {back:?} vs {w:?}"
                );
                let via_q = quat_to_rotation_vector(&quat_from_matrix(&r));
                assert!(max_abs_diff(&via_q, &w) < 1e-12, "θ = {theta}: {via_q:?}");
            }
        }
        // At exactly π either sign is a valid answer.
        let w = [0.0, 0.0, pi];
        let back = rotation_matrix_log(&rotation_matrix_exp(&w));
        assert!(max_abs_diff(&back.map(f64::abs), &[0.0, 0.0, pi]) < 1e-12);
    }

    #[test]
    fn quaternion_log_identifies_antipodes() {
        let q = quat_from_rotation_vector(&[0.4, -1.0, 0.3]);
        let minus = q.map(|c| -c);
        assert!(max_abs_diff(&quat_log(&q), &quat_log(&minus)) < 1e-16);
        assert!(max_abs_diff(&quat_log(&q), &[0.2, -0.5, 0.15]) < 1e-15);
        // A rotation of more than π comes back as the shorter one the other way.
        let long = quat_exp(&[0.0, 0.0, 2.0]);
        assert!(max_abs_diff(&quat_log(&long), &[0.0, 0.0, 2.0 - std::f64::consts::PI]) < 1e-15);
    }

    #[test]
    fn closest_rotation_of_a_rotation_is_itself() {
        let r = rotation_matrix_exp(&[0.3, 1.2, -2.0]);
        assert!(max_abs_diff(&closest_rotation(&r).unwrap(), &r) < 1e-14);
        let scaled = r.map(|x| 3.5 * x);
        assert!(max_abs_diff(&closest_rotation(&scaled).unwrap(), &r) < 1e-14);
    }

    #[test]
    fn closest_rotation_handles_reflections() {
        // Q = diag(2, 1, −0.5): the flip goes to the smallest singular value, giving I.
        let q = [2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -0.5];
        assert!(max_abs_diff(&closest_rotation(&q).unwrap(), &MAT3_IDENTITY) < 1e-14);
        // Rotated: Ψ(R D) = R Ψ(D) because the Frobenius norm is rotation invariant.
        let r = rotation_matrix_exp(&[0.7, -0.2, 0.4]);
        let rq = mat3_mul(&r, &q);
        assert!(max_abs_diff(&closest_rotation(&rq).unwrap(), &r) < 1e-13);
    }

    #[test]
    fn closest_rotation_is_a_local_minimiser() {
        let mut seed = 11;
        for _ in 0..40 {
            let q: Mat3 = std::array::from_fn(|_| lcg(&mut seed) * 2.0);
            let Ok(r) = closest_rotation(&q) else {
                continue;
            };
            assert!(is_rotation(&r));
            let cost = |r: &Mat3| q.iter().zip(r).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
            let best = cost(&r);
            for k in 0..3 {
                for sign in [-1.0, 1.0] {
                    let mut d = [0.0; 3];
                    d[k] = sign * 1e-4;
                    let nearby = mat3_mul(&r, &rotation_matrix_exp(&d));
                    assert!(cost(&nearby) >= best - 1e-14, "not a minimum for {q:?}");
                }
            }
            // The quaternion form describes the same rotation.
            let qq = closest_quaternion(&q).unwrap();
            assert!(max_abs_diff(&quat_to_matrix(&qq), &r) < 1e-13);
        }
    }

    #[test]
    fn closest_rotation_refuses_degenerate_input() {
        let minus_identity = MAT3_IDENTITY.map(|x| -x);
        assert!(matches!(
            closest_rotation(&minus_identity),
            Err(ManifoldError::Degenerate { .. })
        ));
        let rank_one = [1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 3.0, 6.0, 9.0];
        assert!(matches!(
            closest_rotation(&rank_one),
            Err(ManifoldError::Degenerate { .. })
        ));
        let mut nan = MAT3_IDENTITY;
        nan[4] = f64::NAN;
        assert!(matches!(
            closest_rotation(&nan),
            Err(ManifoldError::NonFinite { index: 4, .. })
        ));
        // Rank 2 is still fine: the missing direction is fixed by det = +1.
        let rank_two = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        assert!(max_abs_diff(&closest_rotation(&rank_two).unwrap(), &MAT3_IDENTITY) < 1e-14);
    }
}

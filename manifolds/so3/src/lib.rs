#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use rand::Rng;
use riepbd_manifold_core::numeric::atan2_upper;
use riepbd_manifold_core::rotation::{
    MAT3_IDENTITY, Mat3, closest_rotation, cross, mat3_mul, mat3_transpose_mul,
    quat_from_matrix_unnormalised, quat_rotate, quat_to_matrix, random_unit_quaternion,
    rotation_matrix_log_angle,
};
use riepbd_manifold_core::{Arg, Constraint, Kind, Manifold, ManifoldError, tol, validate};
use serde::{Deserialize, Serialize};

pub use riepbd_manifold_core::rotation::{hat, rotation_matrix_exp, rotation_matrix_log};

/// The rotation group SO(3) as 3×3 rotation matrices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct So3;

fn mat(x: &[f64]) -> Mat3 {
    std::array::from_fn(|i| x[i])
}

/// The dot product of columns i and j of a row-major 3×3 matrix: entry
/// (i, j) of RᵀR.
#[inline(always)]
fn column_dot(r: &Mat3, i: usize, j: usize) -> f64 {
    r[i] * r[j] + r[3 + i] * r[3 + j] + r[6 + i] * r[6 + j]
}

fn det3(r: &Mat3) -> f64 {
    r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6])
        + r[2] * (r[3] * r[7] - r[4] * r[6])
}

impl So3 {
    /// Validates a rotation matrix: ‖RᵀR − I‖_F and |det R − 1| within
    /// [`tol::POINT`]. NaN and infinities fail the comparisons and are then
    /// reported as [`ManifoldError::NonFinite`].
    ///
    /// The common case is decided by a cheaper sufficient test on the
    /// columns c₀, c₁, c₂: unit c₀ and c₁, c₀ ⊥ c₁ and c₂ = c₀ × c₁, the sum
    /// e of the residuals |c₀·c₀ − 1|, |c₁·c₁ − 1|, |c₀·c₁| and ‖c₂ − c₀ × c₁‖₁
    /// ≤ [`tol::POINT`]/8. Then ‖RᵀR − I‖_F is within about 5e and
    /// det R = c₂ · (c₀ × c₁) within 3e of 1, so the full test passes; a matrix
    /// failing the cheap test gets the full test.
    #[inline(always)]
    fn point(&self, arg: Arg, x: &[f64]) -> Result<Mat3, ManifoldError> {
        validate::length(self, arg, 9, x.len())?;
        let r = mat(x);
        let col = |i: usize, j: usize| column_dot(&r, i, j);
        let c0xc1 = cross(&[r[0], r[3], r[6]], &[r[1], r[4], r[7]]);
        // A sum, not a max: f64::max would drop a NaN. The 1-norm of
        // c₂ − c₀ × c₁ bounds its 2-norm and needs no square root.
        let e = (col(0, 0) - 1.0).abs()
            + (col(1, 1) - 1.0).abs()
            + col(0, 1).abs()
            + ((r[2] - c0xc1[0]).abs() + (r[5] - c0xc1[1]).abs() + (r[8] - c0xc1[2]).abs());
        if e <= 0.125 * tol::POINT {
            Ok(r)
        } else {
            self.point_exact(arg, x, r)
        }
    }

    /// The full test of [`point`](Self::point).
    #[inline(never)]
    fn point_exact(&self, arg: Arg, x: &[f64], r: Mat3) -> Result<Mat3, ManifoldError> {
        // RᵀR is symmetric: its upper triangle (columns' dot products) suffices.
        let col = |i: usize, j: usize| column_dot(&r, i, j);
        let (d0, d1, d2) = (col(0, 0) - 1.0, col(1, 1) - 1.0, col(2, 2) - 1.0);
        let (o01, o02, o12) = (col(0, 1), col(0, 2), col(1, 2));
        let off_sq = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (o01 * o01 + o02 * o02 + o12 * o12);
        let det_err = (det3(&r) - 1.0).abs();
        if off_sq <= tol::POINT * tol::POINT && det_err <= tol::POINT {
            Ok(r)
        } else {
            Err(self.not_a_rotation(arg, x, off_sq.sqrt(), det_err))
        }
    }

    #[cold]
    #[inline(never)]
    fn not_a_rotation(&self, arg: Arg, x: &[f64], off: f64, det_err: f64) -> ManifoldError {
        if let Err(e) = validate::finite(arg, x) {
            return e;
        }
        let (constraint, residual) = if off > tol::POINT {
            (Constraint::Orthogonality, off)
        } else {
            (Constraint::Determinant, det_err)
        };
        ManifoldError::NotOnManifold {
            manifold: self.label(),
            arg,
            constraint,
            residual,
            tol: tol::POINT,
        }
    }

    #[inline(always)]
    fn vector(&self, v: &[f64]) -> Result<[f64; 3], ManifoldError> {
        validate::tangent(self, v)?;
        Ok([v[0], v[1], v[2]])
    }

    /// r = Exp(−ξ/2) as a unit quaternion for the relative rotation RᵀS =
    /// Exp(ξ), refusing relative angles within [`tol::CUT_LOCUS`] of π.
    ///
    /// With d = q/‖q‖ the unit quaternion (d_w ≥ 0) of RᵀS and q Shepperd's
    /// quaternion before normalisation, r = conj(√d) = (1 + d_w, −d_v)/‖·‖ =
    /// (‖q‖ + q_w, −q_v)/‖·‖: one normalisation instead of two, and no
    /// trigonometry.
    #[inline(always)]
    fn half_way_back(&self, r: &Mat3, s: &Mat3) -> Result<[f64; 4], ManifoldError> {
        let q = quat_from_matrix_unnormalised(&mat3_transpose_mul(r, s));
        let nv_sq = q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        let nv = nv_sq.sqrt();
        // θ = 2 atan2(‖d_v‖, d_w), so π − θ = 2 atan2(d_w, ‖d_v‖), which below
        // 1e-9 equals 2 d_w / ‖d_v‖ to 1e-18: no atan2 on the valid path (and
        // the ratio is the same for q as for d).
        if 2.0 * q[0] < tol::CUT_LOCUS * nv {
            return Err(self.cut_locus(std::f64::consts::PI - 2.0 * atan2_upper(q[0], nv)));
        }
        let h = [(q[0] * q[0] + nv_sq).sqrt() + q[0], -q[1], -q[2], -q[3]];
        let f = 1.0 / (h[0] * h[0] + h[1] * h[1] + h[2] * h[2] + h[3] * h[3]).sqrt();
        Ok(h.map(|c| c * f))
    }

    #[cold]
    #[inline(never)]
    fn cut_locus(&self, distance: f64) -> ManifoldError {
        ManifoldError::CutLocus {
            manifold: self.label(),
            distance,
            limit: std::f64::consts::PI,
            tol: tol::CUT_LOCUS,
        }
    }
}

/// SO(3) for the spec token `SO3`.
fn spec_so3() -> riepbd_manifold_core::SharedManifold {
    std::sync::Arc::new(So3)
}
riepbd_manifold_core::register_spec_token!(riepbd_manifold_core::spec::SpecToken::fixed(
    "SO3",
    "rotation matrices (9 numbers, row-major)",
    spec_so3
));

#[typetag::serde(name = "so3")]
impl Manifold for So3 {
    fn dim(&self) -> usize {
        3
    }

    fn ambient_dim(&self) -> usize {
        9
    }

    fn label(&self) -> String {
        "SO(3)".into()
    }

    fn origin(&self) -> Vec<f64> {
        MAT3_IDENTITY.to_vec()
    }

    fn kind(&self) -> Option<Kind> {
        Some(Kind::RotationMatrix)
    }

    fn injectivity_radius(&self) -> f64 {
        std::f64::consts::PI
    }

    /// Finite, nine numbers, ‖RᵀR − I‖_F ≤ [`tol::POINT`] and |det R − 1| ≤
    /// [`tol::POINT`] (a reflection has det −1 and is refused).
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError> {
        self.point(Arg::Point, x).map(|_| ())
    }

    /// The closest rotation Ψ(x) in the Frobenius norm (thesis eq. 4.3), by SVD,
    /// reflections included.
    ///
    /// # Errors
    /// [`ManifoldError::Degenerate`] when the closest rotation is not unique.
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::coordinates(self, Arg::Point, x)?;
        validate::length(self, Arg::Output, 9, out.len())?;
        out.copy_from_slice(&closest_rotation(&mat(x))?);
        Ok(())
    }

    /// Exp_R(ω) = R Exp(ω̃) (Rodrigues, eq. 2.16).
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let r = self.point(Arg::Base, x)?;
        let w = self.vector(v)?;
        validate::length(self, Arg::Output, 9, out.len())?;
        out.copy_from_slice(&mat3_mul(&r, &rotation_matrix_exp(&w)));
        Ok(())
    }

    /// Log_R(S) = log(RᵀS) (eqs. 2.17–2.18).
    ///
    /// # Errors
    /// [`ManifoldError::CutLocus`] when RᵀS is a rotation by π (to within
    /// [`tol::CUT_LOCUS`]), whose axis has no sign.
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError> {
        let r = self.point(Arg::Base, x)?;
        let s = self.point(Arg::Target, y)?;
        validate::length(self, Arg::Output, 3, out.len())?;
        let (w, theta) = rotation_matrix_log_angle(&mat3_transpose_mul(&r, &s));
        if std::f64::consts::PI - theta < tol::CUT_LOCUS {
            return Err(self.cut_locus(theta));
        }
        out.copy_from_slice(&w);
        Ok(())
    }

    /// ω ↦ Exp(−ξ/2) ω with ξ = Log_R(S).
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let r = self.point(Arg::Base, x)?;
        let s = self.point(Arg::Target, y)?;
        let w = self.vector(v)?;
        validate::length(self, Arg::Output, 3, out.len())?;
        let half = self.half_way_back(&r, &s)?;
        out.copy_from_slice(&quat_rotate(&half, &w));
        Ok(())
    }

    /// The rotation matrix Exp(−ξ/2).
    fn transport_matrix_into(
        &self,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let r = self.point(Arg::Base, x)?;
        let s = self.point(Arg::Target, y)?;
        validate::length(self, Arg::Output, 9, out.len())?;
        let half = self.half_way_back(&r, &s)?;
        out.copy_from_slice(&quat_to_matrix(&half));
        Ok(())
    }

    /// The rotation angle θ ∈ [0, π] of RᵀS, defined at π too.
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        let r = self.point(Arg::Base, x)?;
        let s = self.point(Arg::Target, y)?;
        let m = mat3_transpose_mul(&r, &s);
        let c = (0.5 * (m[0] + m[4] + m[8] - 1.0)).clamp(-1.0, 1.0);
        let a = [m[7] - m[5], m[2] - m[6], m[3] - m[1]];
        let sin = 0.5 * (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        Ok(atan2_upper(sin, c))
    }

    /// Uniform (Haar) on SO(3): the rotation of a uniform unit quaternion.
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError> {
        validate::length(self, Arg::Output, 9, out.len())?;
        out.copy_from_slice(&quat_to_matrix(&random_unit_quaternion(rng)));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use riepbd_manifold_core::ManifoldExt;
    use riepbd_manifold_core::rotation::{mat3_vec, quat_from_rotation_vector};
    use std::f64::consts::PI;

    use riepbd_manifold_core::numeric::max_abs_diff;

    /// The cheap test of `point` never accepts what the full test refuses,
    /// across perturbations from far inside to far outside the tolerance.
    #[test]
    fn the_quick_point_test_agrees_with_the_full_one() {
        let mut agree_ok = 0;
        for k in 0..400_u32 {
            let r = rotation_matrix_exp(&[0.3 + 0.01 * f64::from(k), -0.2, 1.0]);
            let scale = 10f64.powf(-10.0 + 6.0 * f64::from(k % 40) / 40.0);
            let mut x = r.to_vec();
            for (i, v) in x.iter_mut().enumerate() {
                // A fixed pseudo-random pattern of signs and sizes.
                *v += scale * (f64::from(k) * 1.7 + i as f64 * 2.3).sin();
            }
            let quick = So3.point(Arg::Point, &x).is_ok();
            let full = So3.point_exact(Arg::Point, &x, mat(&x)).is_ok();
            assert_eq!(quick, full, "scale {scale:e}");
            agree_ok += usize::from(full);
        }
        // Both outcomes occur.
        assert!(agree_ok > 50 && agree_ok < 350, "{agree_ok} accepted");
    }

    #[test]
    fn log_is_the_body_rotation_vector() {
        let r = rotation_matrix_exp(&[0.3, -0.2, 1.0]);
        let omega = [0.4, 0.1, -0.7];
        let s = mat3_mul(&r, &rotation_matrix_exp(&omega));
        assert!(max_abs_diff(&So3.log(&r, &s).unwrap(), &omega) < 1e-14);
        let angle = (0.16f64 + 0.01 + 0.49).sqrt();
        assert!((So3.dist(&r, &s).unwrap() - angle).abs() < 1e-14);
    }

    #[test]
    fn agrees_with_the_quaternion_manifold_up_to_the_factor_two() {
        // Log on SO(3) is ω; on the quaternions it is β = ω/2 (eq. 2.24). The
        // transports act on ω and β by the same rotation.
        let wr = [0.9, -0.4, 0.3];
        let ws = [-0.2, 1.3, 0.5];
        let (r, s) = (rotation_matrix_exp(&wr), rotation_matrix_exp(&ws));
        let (qr, qs) = (
            quat_from_rotation_vector(&wr),
            quat_from_rotation_vector(&ws),
        );
        let omega = So3.log(&r, &s).unwrap();
        let d = riepbd_manifold_core::rotation::quat_conj_mul(&qr, &qs);
        let beta = riepbd_manifold_core::rotation::quat_log(&d);
        assert!(max_abs_diff(&omega, &beta.map(|b| 2.0 * b)) < 1e-14);
        let v = [0.3, 0.1, -0.6];
        let moved = So3.transport(&r, &s, &v).unwrap();
        let m: [f64; 9] = So3.transport_matrix(&r, &s).unwrap().try_into().unwrap();
        assert!(max_abs_diff(&mat3_vec(&m, &v), &moved) < 1e-15);
    }

    #[test]
    fn near_pi_is_accurate_and_pi_is_the_cut_locus() {
        let axis = [0.48, 0.6, -0.64];
        for gap in [1e-3, 1e-6, 1e-8] {
            let w = axis.map(|a| a * (PI - gap));
            let r = rotation_matrix_exp(&w);
            let back = So3.log(&MAT3_IDENTITY, &r).unwrap();
            assert!(max_abs_diff(&back, &w) < 1e-12, "gap {gap}: {back:?}");
        }
        let half_turn = rotation_matrix_exp(&axis.map(|a| a * PI));
        assert!(matches!(
            So3.log(&MAT3_IDENTITY, &half_turn),
            Err(ManifoldError::CutLocus { .. })
        ));
        assert!(
            So3.transport(&MAT3_IDENTITY, &half_turn, &[1.0, 0.0, 0.0])
                .is_err()
        );
        assert!((So3.dist(&MAT3_IDENTITY, &half_turn).unwrap() - PI).abs() < 1e-12);
    }

    #[test]
    fn reflections_and_skewed_matrices_are_named() {
        let reflection = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0];
        assert!(matches!(
            So3.check(&reflection),
            Err(ManifoldError::NotOnManifold { constraint: Constraint::Determinant, residual, .. }) if (residual - 2.0).abs() < 1e-15
        ));
        let mut skewed = MAT3_IDENTITY;
        skewed[1] = 0.01;
        assert!(matches!(
            So3.check(&skewed),
            Err(ManifoldError::NotOnManifold {
                constraint: Constraint::Orthogonality,
                ..
            })
        ));
        // project is the explicit repair: the closest rotation.
        let fixed = So3.projected(&skewed).unwrap();
        assert!(So3.check(&fixed).is_ok());
        // A pure reflection has many closest rotations (all half-turns about axes
        // in its mirror plane): refused rather than picked arbitrarily.
        assert!(matches!(
            So3.projected(&reflection),
            Err(ManifoldError::Degenerate { .. })
        ));
        let scaled_reflection = [2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -0.5];
        let mirrored = So3.projected(&scaled_reflection).unwrap();
        assert!(max_abs_diff(&mirrored, &MAT3_IDENTITY) < 1e-14);
    }
}

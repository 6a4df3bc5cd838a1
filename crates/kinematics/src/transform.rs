//! Rigid transforms on plain arrays: a row-major rotation matrix and a
//! translation, composed as T_ac = T_ab T_bc.

use riepbd_manifold_core::rotation::{
    MAT3_IDENTITY, Mat3, mat3_mul, mat3_transpose, mat3_transpose_mul, mat3_vec,
};

/// A rigid transform x ↦ R x + t: the pose of a frame b in a frame a.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// The rotation R (row-major), mapping b-frame vectors to a-frame vectors.
    pub rotation: Mat3,
    /// The origin of b in a.
    pub translation: [f64; 3],
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        rotation: MAT3_IDENTITY,
        translation: [0.0; 3],
    };

    /// The URDF `<origin xyz rpy>`: translation xyz and the fixed-axis
    /// roll–pitch–yaw rotation R = R_z(yaw) R_y(pitch) R_x(roll).
    #[must_use]
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        let rotation = [
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        ];
        Self {
            rotation,
            translation: xyz,
        }
    }

    /// The composition self ∗ other (apply `other` first).
    #[inline]
    #[must_use]
    pub fn then(&self, other: &Self) -> Self {
        let t = mat3_vec(&self.rotation, &other.translation);
        Self {
            rotation: mat3_mul(&self.rotation, &other.rotation),
            translation: [
                self.translation[0] + t[0],
                self.translation[1] + t[1],
                self.translation[2] + t[2],
            ],
        }
    }

    /// The inverse transform (Rᵀ, −Rᵀ t).
    #[must_use]
    pub fn inverse(&self) -> Self {
        let rt = mat3_transpose(&self.rotation);
        let t = mat3_vec(&rt, &self.translation);
        Self {
            rotation: rt,
            translation: t.map(|c| -c),
        }
    }

    /// self⁻¹ ∗ other without forming the inverse.
    #[must_use]
    pub fn inverse_then(&self, other: &Self) -> Self {
        let d = [
            other.translation[0] - self.translation[0],
            other.translation[1] - self.translation[1],
            other.translation[2] - self.translation[2],
        ];
        Self {
            rotation: mat3_transpose_mul(&self.rotation, &other.rotation),
            translation: mat3_vec(&mat3_transpose(&self.rotation), &d),
        }
    }

    /// The image R p + t of a point.
    #[inline]
    #[must_use]
    pub fn apply(&self, p: &[f64; 3]) -> [f64; 3] {
        let r = mat3_vec(&self.rotation, p);
        [
            r[0] + self.translation[0],
            r[1] + self.translation[1],
            r[2] + self.translation[2],
        ]
    }

    /// As a nalgebra isometry (feature `nalgebra`).
    #[cfg(feature = "nalgebra")]
    #[must_use]
    pub fn to_isometry(&self) -> nalgebra::Isometry3<f64> {
        let q = riepbd_manifold_core::rotation::quat_from_matrix(&self.rotation);
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::from(nalgebra::Vector3::from(self.translation)),
            riepbd_manifold_core::rotation::to_nalgebra(&q),
        )
    }

    /// The 4×4 homogeneous matrix, row-major.
    #[must_use]
    pub fn to_homogeneous(&self) -> [f64; 16] {
        let r = &self.rotation;
        let t = &self.translation;
        [
            r[0], r[1], r[2], t[0], r[3], r[4], r[5], t[1], r[6], r[7], r[8], t[2], 0.0, 0.0, 0.0,
            1.0,
        ]
    }
}

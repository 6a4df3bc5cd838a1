//! Poses as points of R³ × Quat, and the coordinates velocities and forces are
//! written in, as types.
//!
//! Two coordinate systems meet at the end effector, and mixing them up is the
//! classic silent bug of task-space control:
//!
//! | marker | velocity coordinates (6) | dual force | Jacobian |
//! |---|---|---|---|
//! | [`BaseTwist`] | (v, ω): linear and angular velocity, base frame | [`Wrench`] (f, m), base frame, moment about the tip point | geometric |
//! | [`PoseTangent`] | (ṗ, β̇): tangent coordinates of R³ × Quat at the pose, β = ω_body / 2 (thesis eq. 2.24) | [`TangentForce`] u of a tangent-space controller (eq. 3.10) | tangent |
//!
//! The quaternion tangent follows the `quaternion` plugin: Exp_g(β) = g ∗
//! Exp_e(β), so β̇ = ½ ω_body = ½ Rᵀ ω. The two Jacobians therefore relate by
//! J_T = diag(I, ½ Rᵀ) J, and the forces by the virtual-power pairing
//! uᵀ ξ̇ = wᵀ (v, ω): f = u_p and m = ½ R u_β. A [`Jacobian`] carries its
//! coordinates as a type parameter, and [`Jacobian::transpose_mul`] takes only
//! the matching force type, so τ = Jᵀ u with the wrong pair does not compile:
//!
//! ```compile_fail
//! use riepbd_kinematics::{BaseTwist, Jacobian, TangentForce};
//! let j: Jacobian<BaseTwist> = Jacobian::zeros(6, 7);
//! let u = TangentForce::new([0.0; 3], [0.0; 3]);
//! let _ = j.transpose_mul(&[u]); // a tangent force against the geometric Jacobian
//! ```
//!
//! while the matching pairs compile:
//!
//! ```
//! use riepbd_kinematics::{BaseTwist, Jacobian, PoseTangent, TangentForce, Wrench};
//! let j: Jacobian<PoseTangent> = Jacobian::zeros(6, 7);
//! let u = TangentForce::new([0.0; 3], [0.0; 3]);
//! assert_eq!(j.transpose_mul(&[u]).unwrap().as_slice(), &[0.0; 7]);
//! let jg: Jacobian<BaseTwist> = Jacobian::zeros(6, 7);
//! let w = Wrench::new([0.0; 3], [0.0; 3]);
//! assert_eq!(jg.transpose_mul(&[w]).unwrap().as_slice(), &[0.0; 7]);
//! ```

use std::fmt::Debug;
use std::marker::PhantomData;

use riepbd_manifold_core::rotation::{
    Quat, mat3_transpose, mat3_vec, quat_conj_mul, quat_exp, quat_from_matrix, quat_log, quat_mul,
    quat_to_matrix,
};

use riepbd_manifold_core::InputError;

use crate::KinematicsError;
use crate::transform::Transform;

/// A pose as a point of R³ × Quat: position, then the orientation as a unit
/// quaternion (w, x, y, z).
///
/// q and −q are the same orientation; [`Pose::from_transform`] picks w ≥ 0,
/// and [`Pose::aligned_with`] (used by `Chain::poses_along`) keeps the sign
/// continuous along a trajectory instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position in the base frame (m).
    pub position: [f64; 3],
    /// Orientation (w, x, y, z), body to base.
    pub orientation: Quat,
}

impl Pose {
    /// The pose of a transform, with w ≥ 0.
    #[must_use]
    pub fn from_transform(t: &Transform) -> Self {
        Self {
            position: t.translation,
            orientation: quat_from_matrix(&t.rotation),
        }
    }

    /// A pose from a point of R³ × Quat, `[x, y, z, w, qx, qy, qz]`.
    ///
    /// # Errors
    /// [`KinematicsError::Input`] for a wrong length or a non-finite entry, or
    /// [`KinematicsError::NotUnitQuaternion`] when ‖q‖ differs from 1 by more
    /// than 1e-9.
    pub fn from_point(point: &[f64]) -> Result<Self, KinematicsError> {
        InputError::check_len(
            || "pose point (x, y, z, w, qx, qy, qz)".into(),
            7,
            point.len(),
        )?;
        InputError::check_finite(point, || "pose point".into())?;
        let q = [point[3], point[4], point[5], point[6]];
        let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-9 {
            return Err(KinematicsError::NotUnitQuaternion {
                what: "pose orientation",
                norm,
            });
        }
        Ok(Self {
            position: [point[0], point[1], point[2]],
            orientation: q,
        })
    }

    /// The point `[x, y, z, w, qx, qy, qz]` of R³ × Quat.
    #[must_use]
    pub fn to_point(&self) -> [f64; 7] {
        let (p, q) = (&self.position, &self.orientation);
        [p[0], p[1], p[2], q[0], q[1], q[2], q[3]]
    }

    /// The transform of this pose.
    #[must_use]
    pub fn to_transform(&self) -> Transform {
        Transform {
            rotation: quat_to_matrix(&self.orientation),
            translation: self.position,
        }
    }

    /// As a nalgebra isometry (feature `nalgebra`).
    #[cfg(feature = "nalgebra")]
    #[must_use]
    pub fn to_isometry(&self) -> nalgebra::Isometry3<f64> {
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::from(nalgebra::Vector3::from(self.position)),
            riepbd_manifold_core::rotation::to_nalgebra(&self.orientation),
        )
    }

    /// The same pose with the quaternion sign that makes ⟨q, reference⟩ ≥ 0.
    #[must_use]
    pub fn aligned_with(mut self, reference: &Quat) -> Self {
        let dot: f64 = (0..4).map(|i| self.orientation[i] * reference[i]).sum();
        if dot < 0.0 {
            self.orientation = self.orientation.map(|c| -c);
        }
        self
    }

    /// The logarithmic map of R³ × Quat at this pose: tangent coordinates
    /// (p₂ − p₁, Log_e(q₁⁻¹ q₂)) of `other`, the quaternion part in the body
    /// frame with Log_e(q) = Log_e(−q) (thesis Table 2.1).
    #[must_use]
    pub fn log(&self, other: &Self) -> [f64; 6] {
        let b = quat_log(&quat_conj_mul(&self.orientation, &other.orientation));
        let (p, o) = (&self.position, &other.position);
        [o[0] - p[0], o[1] - p[1], o[2] - p[2], b[0], b[1], b[2]]
    }

    /// The exponential map of R³ × Quat at this pose: (p + u_p, q ∗ Exp_e(u_β)).
    #[must_use]
    pub fn exp(&self, u: &[f64; 6]) -> Self {
        let p = &self.position;
        Self {
            position: [p[0] + u[0], p[1] + u[1], p[2] + u[2]],
            orientation: quat_mul(&self.orientation, &quat_exp(&[u[3], u[4], u[5]])),
        }
    }
}

mod sealed {
    pub trait Sealed {}
}

/// The coordinates of end-effector velocities a [`Jacobian`] maps into, with
/// the force type dual to them. Sealed: [`BaseTwist`] and [`PoseTangent`].
pub trait Coordinates: sealed::Sealed + Copy + Debug + Send + Sync + 'static {
    /// The force whose pairing with these velocities is power.
    type Force: AsRef<[f64; 6]> + Copy + Debug;
    /// A short description for messages and docs.
    const DESCRIPTION: &'static str;
}

/// Velocities (v, ω), both in the base frame (the geometric Jacobian).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BaseTwist;

/// Velocities (ṗ, β̇) in the tangent coordinates of R³ × Quat at the current
/// pose: ṗ in the base frame, β̇ = ω_body / 2 (thesis eq. 2.24).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PoseTangent;

impl sealed::Sealed for BaseTwist {}
impl sealed::Sealed for PoseTangent {}

impl Coordinates for BaseTwist {
    type Force = Wrench;
    const DESCRIPTION: &'static str = "base-frame twist (v, ω)";
}

impl Coordinates for PoseTangent {
    type Force = TangentForce;
    const DESCRIPTION: &'static str = "tangent coordinates of R³ × Quat (ṗ, β̇ = ω_body/2)";
}

/// A wrench (f, m) in the base frame, the moment taken about the tip point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench([f64; 6]);

impl Wrench {
    /// The wrench of force `force` and moment `moment` (base frame).
    #[must_use]
    pub fn new(force: [f64; 3], moment: [f64; 3]) -> Self {
        Self([
            force[0], force[1], force[2], moment[0], moment[1], moment[2],
        ])
    }

    /// The force f (N).
    #[must_use]
    pub fn force(&self) -> [f64; 3] {
        [self.0[0], self.0[1], self.0[2]]
    }

    /// The moment m (N·m).
    #[must_use]
    pub fn moment(&self) -> [f64; 3] {
        [self.0[3], self.0[4], self.0[5]]
    }

    /// The tangent-space force at `pose` that does the same work:
    /// u = (f, 2 Rᵀ m).
    #[must_use]
    pub fn to_tangent_force(&self, pose: &Pose) -> TangentForce {
        let rt = mat3_transpose(&quat_to_matrix(&pose.orientation));
        let m = mat3_vec(&rt, &self.moment());
        TangentForce::new(self.force(), m.map(|c| 2.0 * c))
    }
}

impl AsRef<[f64; 6]> for Wrench {
    fn as_ref(&self) -> &[f64; 6] {
        &self.0
    }
}

/// A force u = (u_p, u_β) in the tangent coordinates of R³ × Quat at a pose:
/// the output of a tangent-space controller (thesis eq. 3.10), dual to
/// (ṗ, β̇) with β = ω_body / 2.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TangentForce([f64; 6]);

impl TangentForce {
    /// The tangent force with position part `position` and quaternion part
    /// `orientation`.
    #[must_use]
    pub fn new(position: [f64; 3], orientation: [f64; 3]) -> Self {
        Self([
            position[0],
            position[1],
            position[2],
            orientation[0],
            orientation[1],
            orientation[2],
        ])
    }

    /// From the six numbers of a controller's output.
    ///
    /// # Errors
    /// [`KinematicsError::Input`] unless `u` has 6 finite numbers.
    pub fn from_slice(u: &[f64]) -> Result<Self, KinematicsError> {
        InputError::check_len(|| "tangent force".into(), 6, u.len())?;
        InputError::check_finite(u, || "tangent force".into())?;
        Ok(Self(std::array::from_fn(|i| u[i])))
    }

    /// The base-frame wrench at `pose` that does the same work:
    /// f = u_p, m = ½ R u_β.
    #[must_use]
    pub fn to_wrench(&self, pose: &Pose) -> Wrench {
        let r = quat_to_matrix(&pose.orientation);
        let m = mat3_vec(&r, &[self.0[3], self.0[4], self.0[5]]);
        Wrench::new([self.0[0], self.0[1], self.0[2]], m.map(|c| 0.5 * c))
    }
}

impl AsRef<[f64; 6]> for TangentForce {
    fn as_ref(&self) -> &[f64; 6] {
        &self.0
    }
}

/// Joint torques (N·m for revolute joints, N for prismatic ones), in chain order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointTorques(pub Vec<f64>);

impl JointTorques {
    /// The torques as a slice.
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.0
    }
}

/// A Jacobian with 6 rows per end effector and one column per joint, mapping
/// joint velocities into the velocity coordinates `C` ([`BaseTwist`] or
/// [`PoseTangent`]); linear rows first in each 6-row block. Stored row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Jacobian<C: Coordinates> {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
    coordinates: PhantomData<C>,
}

impl<C: Coordinates> Jacobian<C> {
    /// A zero Jacobian of the given size (a buffer for the `*_into` methods).
    #[must_use]
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            data: vec![0.0; rows * cols],
            coordinates: PhantomData,
        }
    }

    /// Number of rows (6 per end effector).
    #[must_use]
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns (joints).
    #[must_use]
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry (r, c).
    #[must_use]
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.cols + c]
    }

    /// The entries, row-major.
    #[must_use]
    pub fn as_row_major(&self) -> &[f64] {
        &self.data
    }

    pub(crate) fn data_mut(&mut self) -> &mut [f64] {
        &mut self.data
    }

    pub(crate) fn resize(&mut self, rows: usize, cols: usize) {
        if self.rows != rows || self.cols != cols {
            self.rows = rows;
            self.cols = cols;
            self.data.clear();
            self.data.resize(rows * cols, 0.0);
        }
    }

    /// As a nalgebra matrix (feature `nalgebra`).
    #[cfg(feature = "nalgebra")]
    #[must_use]
    pub fn to_nalgebra(&self) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_row_slice(self.rows, self.cols, &self.data)
    }

    /// The end-effector velocity J q̇, in the coordinates `C`.
    ///
    /// # Errors
    /// [`KinematicsError::Input`] unless q̇ has one entry per column.
    pub fn mul(&self, qdot: &[f64]) -> Result<Vec<f64>, KinematicsError> {
        InputError::check_len(|| "joint velocity".into(), self.cols, qdot.len())?;
        Ok((0..self.rows)
            .map(|r| {
                let row = &self.data[r * self.cols..(r + 1) * self.cols];
                row.iter().zip(qdot).map(|(a, b)| a * b).sum()
            })
            .collect())
    }

    /// The joint torques Jᵀ u of one force per end effector, the force in the
    /// type dual to `C` (a [`Wrench`] for the geometric Jacobian, a
    /// [`TangentForce`] for the tangent one).
    ///
    /// # Errors
    /// [`KinematicsError::Input`] unless there is one force per 6-row block.
    pub fn transpose_mul(&self, forces: &[C::Force]) -> Result<JointTorques, KinematicsError> {
        let mut tau = vec![0.0; self.cols];
        self.transpose_mul_add(forces, &mut tau)?;
        Ok(JointTorques(tau))
    }

    /// Adds Jᵀ u to `tau`.
    ///
    /// # Errors
    /// As [`Jacobian::transpose_mul`], and [`KinematicsError::Input`] unless
    /// `tau` has one entry per column.
    pub fn transpose_mul_add(
        &self,
        forces: &[C::Force],
        tau: &mut [f64],
    ) -> Result<(), KinematicsError> {
        InputError::check_len(
            || "forces (6 numbers per end effector)".into(),
            self.rows,
            forces.len() * 6,
        )?;
        InputError::check_len(|| "joint torques".into(), self.cols, tau.len())?;
        for (b, f) in forces.iter().enumerate() {
            for (k, &u) in f.as_ref().iter().enumerate() {
                let row = &self.data[(6 * b + k) * self.cols..(6 * b + k + 1) * self.cols];
                for (t, &j) in tau.iter_mut().zip(row) {
                    *t += j * u;
                }
            }
        }
        Ok(())
    }
}

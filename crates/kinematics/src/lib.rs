//! # riepbd-kinematics
//!
//! URDF robots as serial chains, for the last step of the thesis pipeline:
//! turning a tangent-space control command u on R³ × Quat into joint torques,
//! τ = τ_g(q) + J(q)ᵀ u (thesis §3.4, eq. 3.10).
//!
//! - [`Robot`]: an immutable description read from any URDF (file or string),
//!   validated where it enters; errors name the link or joint at fault.
//! - [`Chain`]: a serial chain selected by root and tip link. Forward
//!   kinematics of the tip or any link as a [`Transform`] or a [`Pose`] (a
//!   point of R³ × Quat, quaternions (w, x, y, z) with a continuous sign along
//!   trajectories), the geometric Jacobian, the Jacobian into the tangent
//!   coordinates of R³ × Quat (β = ω_body / 2, as the `quaternion` plugin),
//!   gravity torques from the URDF inertials and task-space torques; the
//!   controller's per-cycle terms (pose, J_T, τ_g) in one pass with
//!   [`Chain::pose_jacobian_gravity_into`].
//! - [`MultiChain`]: several chains in one joint vector, e.g. Baxter's two arms
//!   with the 12 × 14 block Jacobian on (R³ × Quat)².
//! - [`ik`]: damped least-squares inverse kinematics weighted by a precision
//!   matrix Σ⁻¹ in the tangent space, with a null-space secondary objective,
//!   for one chain or several with a coupled precision.
//! - [`robots`]: the Baxter, Barrett WAM and Schunk LWA4P models, embedded,
//!   with the chains `baxter/left`, `baxter/right`, `baxter/bimanual`, `wam`
//!   and `lwa4p`.
//!
//! Frames and the factor ½ between ω and β are types ([`BaseTwist`] /
//! [`Wrench`] versus [`PoseTangent`] / [`TangentForce`]), so a tangent force
//! cannot be multiplied by the geometric Jacobian by mistake.
//!
//! ```
//! use riepbd_kinematics::{robots, TangentForce};
//!
//! let wam = robots::chain("wam")?;
//! let q = [0.1, -0.5, 0.2, 1.2, 0.0, 0.3, -0.1];
//! let pose = wam.pose(&q)?;                       // point of R³ × Quat
//! let (_, j) = wam.tangent_jacobian(&q)?;         // 6 × 7, (ṗ, β̇)
//! assert_eq!((j.rows(), j.cols()), (6, 7));
//! let u = TangentForce::new([0.0, 0.0, 5.0], [0.0; 3]); // push up 5 N
//! let tau = wam.task_space_torques(&q, &u)?;      // τ_g + J_Tᵀ u
//! assert_eq!(tau.as_slice().len(), 7);
//! assert!((pose.orientation.iter().map(|c| c * c).sum::<f64>() - 1.0).abs() < 1e-12);
//! # Ok::<(), riepbd_kinematics::KinematicsError>(())
//! ```
#![warn(missing_docs)]

mod chain;
mod error;
pub mod ik;
mod model;
mod multi;
pub mod robots;
mod scan;
pub mod tangent;
mod transform;

pub use chain::{Chain, STANDARD_GRAVITY};
pub use error::KinematicsError;
pub use model::{Inertial, Joint, JointKind, Limits, Link, Robot};
pub use multi::MultiChain;
pub use tangent::{
    BaseTwist, Coordinates, Jacobian, JointTorques, Pose, PoseTangent, TangentForce, Wrench,
};
pub use transform::Transform;

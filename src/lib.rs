//! # riepbd
//!
//! Programming by demonstration on Riemannian manifolds: a robot learns a skill
//! from a few demonstrations of positions (R³), orientations (unit quaternions,
//! SO(3)), directions (S²), stiffness (SPD) or any product of these, with
//! statistics that respect the curvature of each space.
//!
//! This facade re-exports the workspace crates behind cargo features, so a
//! downstream crate takes only what it needs:
//!
//! | feature | crate | what |
//! |---|---|---|
//! | (always) | [`manifold`] | the `Manifold` trait, products, rotation helpers |
//! | `euclidean` | [`euclidean`] | R^n |
//! | `sphere` | [`sphere`] | S^n |
//! | `quaternion` | [`quaternion`] | unit quaternions as orientations |
//! | `so3` | [`so3`] | rotation matrices |
//! | `spd` | [`spd`] | SPD(n) with the affine-invariant metric |
//! | (always; `parallel` for rayon) | [`stats`] | Gaussians, GMM/EM, GMR, model selection, cross-validation |
//! | `tpgmm` | [`tpgmm`] | task-parameterized GMM: frames, synthesis, context inference, recognition |
//! | `kinematics` | [`kinematics`] | URDF robots (Baxter, WAM, LWA4P): FK, Jacobians on R³ × Quat, gravity and task-space torques, IK |
//! | `control` | [`control`] | Riccati solvers, tangent-space LQR, trajectory tracking, shared control |
//! | `io` | `io` | demonstration CSV, frames and context JSON (with `tpgmm`), atomic writes |
//!
//! Manifold specifications such as `R1*R3*Quat` are parsed by
//! [`manifold::spec`], from the tokens the enabled plugins register. Naming a
//! plugin crate here is also what links it, so every binary, test and example
//! that uses this facade knows the wire names and spec tokens of the enabled
//! plugins. The command line is the `riepbd-cli` crate and the thesis
//! experiments the `riepbd-experiments` crate: front ends built on this one.
//!
//! ```
//! # #[cfg(all(feature = "euclidean", feature = "quaternion"))] {
//! use riepbd::prelude::*;
//!
//! let pose = Product::new(vec![Euclidean::new(3)?.shared(), Quaternion.shared()])?;
//! assert_eq!((pose.ambient_dim(), pose.dim()), (7, 6));
//! let json = serde_json::to_string(&pose as &dyn Manifold)?;
//! let back: Box<dyn Manifold> = serde_json::from_str(&json)?;
//! assert_eq!(back.label(), "R^3 × Quat");
//! # }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "io")]
pub use riepbd_io as io;
pub use riepbd_manifold_core as manifold;
pub use riepbd_stats as stats;
#[cfg(feature = "tpgmm")]
pub use riepbd_tpgmm as tpgmm;

#[cfg(feature = "control")]
pub use riepbd_control as control;

#[cfg(feature = "euclidean")]
pub use riepbd_euclidean as euclidean;
#[cfg(feature = "kinematics")]
pub use riepbd_kinematics as kinematics;
#[cfg(feature = "quaternion")]
pub use riepbd_quaternion as quaternion;
#[cfg(feature = "so3")]
pub use riepbd_so3 as so3;
#[cfg(feature = "spd")]
pub use riepbd_spd as spd;
#[cfg(feature = "sphere")]
pub use riepbd_sphere as sphere;

/// The user guide (`docs/guide.md`): from a CSV file of demonstrations to a
/// synthesised trajectory, a context inference and joint torques. Its Rust
/// examples are compiled and run as doc tests.
#[cfg(all(feature = "euclidean", feature = "quaternion", feature = "kinematics"))]
#[doc = include_str!("../docs/guide.md")]
pub mod guide {}

/// The README's Rust example, run as a doc test.
#[cfg(all(doctest, feature = "euclidean", feature = "quaternion"))]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The types most programs use.
pub mod prelude {
    pub use riepbd_manifold_core::prelude::*;
    pub use riepbd_stats::{
        ConditionOptions, EmOptions, Gaussian, Gmm, Gmr, GmrOptions, Init, KMeansOptions,
        Regularization, StatsError,
    };

    #[cfg(feature = "euclidean")]
    pub use riepbd_euclidean::Euclidean;
    #[cfg(feature = "quaternion")]
    pub use riepbd_quaternion::Quaternion;
    #[cfg(feature = "so3")]
    pub use riepbd_so3::So3;
    #[cfg(feature = "spd")]
    pub use riepbd_spd::Spd;
    #[cfg(feature = "sphere")]
    pub use riepbd_sphere::Sphere;
}

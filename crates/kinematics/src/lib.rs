#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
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

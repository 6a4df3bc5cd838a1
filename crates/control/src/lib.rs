#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// `!(x > bound)` is the deliberate NaN-rejecting form of every check here.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod dense;
pub mod discretization;
mod error;
pub mod lqr;
pub mod riccati;
pub mod shared;
pub mod synergy;
pub mod tracking;
pub mod weight;

pub use discretization::discretize;
pub use error::{ControlError, Result};
pub use lqr::{BIMANUAL_RATE_HZ, LqrConfig, RiemannianLqr, Trajectory, simulate};
pub use riccati::{RiccatiOptions, RiccatiSolution, StabilityCheck, care, dare};
pub use tracking::TrackingLqr;
pub use weight::Weight;

/// The faer version of the Riccati API's matrices.
pub use faer;

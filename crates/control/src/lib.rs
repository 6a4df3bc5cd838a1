//! # riepbd-control
//!
//! Control on Riemannian manifolds (thesis chapters 3 and 5).
#![warn(missing_docs)]

mod error;
pub mod lqr;
pub mod riccati;
pub mod shared;
pub mod synergy;
pub mod tracking;
pub mod weight;

pub use error::{ControlError, Result};
pub use lqr::{BIMANUAL_RATE_HZ, LqrConfig, RiemannianLqr, Trajectory, simulate};
pub use riccati::{RiccatiOptions, RiccatiSolution, care, dare, discretize};
pub use tracking::TrackingLqr;
pub use weight::Weight;

//! # riepbd-control
//!
//! Control on Riemannian manifolds (thesis chapter 3, §5.3 and the remark on
//! time-dependent synergies at the end of §3.5): dense Riccati solvers, the
//! LQR in the tangent space of a Riemannian Gaussian, its closed-loop
//! simulation on the manifold, finite-horizon tracking of a GMR trajectory,
//! shared control (SSC, HSC) and synergy spectra.
//!
//! Everything above the Riccati layer is written against the
//! [`Manifold`](riepbd_manifold_core::Manifold) trait: the same code runs on
//! R^n, S², unit quaternions and their products (the S² × R² toy of Fig. 3.1
//! and the bimanual (R³ × Quat)² of §3.4 alike).
//!
//! | thesis | here |
//! |---|---|
//! | linear system (3.2) | [`lqr::mechanical_system`], [`lqr::plant`] |
//! | cost (3.4), Q of (3.9) with the prior of §3.4 | [`lqr::tracking_cost`], [`LqrConfig::regularization`] |
//! | Riccati equation (3.6) | [`care`] (and [`dare`] for sampled systems) |
//! | control law (3.5) | [`RiemannianLqr::control_into`] |
//! | bimanual M, C, R, 500 Hz (§3.4) | [`LqrConfig::bimanual`], [`BIMANUAL_RATE_HZ`] |
//! | sampled system (ZOH of 3.2) | [`discretize`] |
//! | step response (Fig. 3.4), toy (Fig. 3.1) | [`simulate`], [`RiemannianLqr::simulate`] |
//! | time-dependent synergies (§3.5) | [`TrackingLqr`] ([`TrackingLqr::from_gmr`]) |
//! | SSC, N_d = N_A N_H (§5.3.2) | [`shared::ssc`] |
//! | HSC, cost (5.3), force (5.4) | [`shared::hsc`] |
//! | variant prior (§5.4.3) | [`shared::with_variant`] |
//! | confidence structures (§5.3.3) | [`Weight`], [`shared::operator_intention`] |
//! | teleoperation experiment (§5.4) | [`shared::teleoperation`] |
//! | synergy quality (§3.4.1, Fig. 3.5) | [`synergy::spectra`] |
//!
//! The dense linear algebra runs where the options say:
//! [`RiccatiOptions::par`] (for a controller, that of
//! [`LqrConfig::riccati`]), or the `par` argument of the functions without
//! options ([`discretize`], [`shared::ssc`]). The results are the same bits
//! for either choice and any number of threads.
//!
//! ```
//! use faer::Mat;
//! use riepbd_control::{RiccatiOptions, care};
//!
//! // Double integrator, Q = I, R = 1: X = [[√3, 1], [1, √3]].
//! let a = Mat::from_fn(2, 2, |i, j| if (i, j) == (0, 1) { 1.0 } else { 0.0 });
//! let b = Mat::from_fn(2, 1, |i, _| i as f64);
//! let q = Mat::<f64>::identity(2, 2);
//! let r = Mat::from_fn(1, 1, |_, _| 1.0);
//! let sol = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &RiccatiOptions::new())?;
//! assert!((sol.x[(0, 0)] - 3f64.sqrt()).abs() < 1e-12);
//! assert!(sol.residual < 1e-14);
//! # Ok::<(), riepbd_control::ControlError>(())
//! ```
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

pub use error::{ControlError, Result};
pub use lqr::{BIMANUAL_RATE_HZ, LqrConfig, RiemannianLqr, Trajectory, simulate};
pub use discretization::discretize;
pub use riccati::{RiccatiOptions, RiccatiSolution, StabilityCheck, care, dare};
pub use tracking::TrackingLqr;
pub use weight::Weight;

/// The faer version of the Riccati API's matrices.
pub use faer;

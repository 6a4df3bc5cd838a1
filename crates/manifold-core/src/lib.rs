//! # riepbd-manifold-core
//!
//! The geometry layer of riepbd: the [`Manifold`] trait that every algorithm is
//! written against, [`Product`] manifolds, the batch views of the hot loops,
//! structured [`ManifoldError`]s, rotation helpers (quaternions, rotation
//! matrices, the closest rotation Ψ of thesis eq. 4.3), and — behind the `laws`
//! feature — the property-test suite every manifold must pass.
//!
//! Concrete manifolds live in plugin crates (`riepbd-euclidean`, `riepbd-sphere`,
//! `riepbd-quaternion`, `riepbd-so3`, `riepbd-spd`, or your own) and register
//! themselves with `typetag`, so `Box<dyn Manifold>` and every model holding one
//! serialise to JSON.
//!
//! ```
//! use riepbd_manifold_core::{Manifold, ManifoldExt, Product, rotation};
//!
//! // Rotation helpers work without any plugin: a quarter turn about z.
//! let q = rotation::quat_from_rotation_vector(&[0.0, 0.0, std::f64::consts::FRAC_PI_2]);
//! let v = rotation::quat_rotate(&q, &[1.0, 0.0, 0.0]);
//! assert!((v[1] - 1.0).abs() < 1e-15);
//! ```
#![warn(missing_docs)]

mod batch;
mod error;
mod manifold;
pub mod numeric;
pub mod product;
pub mod rotation;
pub mod tol;
pub mod transport;
pub mod validate;

#[cfg(feature = "laws")]
pub mod laws;

pub use batch::{Batch, BatchMut, Rows, RowsMut, for_each_row, for_each_row3};
pub use error::{Arg, Constraint, ManifoldError};
pub use manifold::{Manifold, ManifoldExt};
pub use product::{Product, Selection, SharedManifold};

/// The nalgebra version the rotation helpers use (the one `k` 0.32 pins).
pub use nalgebra;
/// The rand version of [`Manifold::random_point`]'s generator.
pub use rand;

/// Evaluates `$body` with `$n` bound to the value of `$size`, as a literal when
/// it is 1, 2, 3 or 4 and as the run-time value otherwise.
///
/// `#[inline(always)]` kernels called from `$body` on slices re-cut to these
/// lengths are then compiled for constant sizes: their loops unroll, their
/// bounds checks fold away and fixed scratch buffers are known to suffice. The
/// plugins use it for the small dimensions that dominate robotics data (S¹–S³,
/// SPD(2)–SPD(4)).
///
/// ```
/// fn sum_of_squares(x: &[f64]) -> f64 {
///     riepbd_manifold_core::with_small_size!(x.len(), n => x[..n].iter().map(|v| v * v).sum())
/// }
/// assert_eq!(sum_of_squares(&[3.0, 4.0]), 25.0);
/// ```
#[macro_export]
macro_rules! with_small_size {
    ($size:expr, $n:ident => $body:expr) => {
        match $size {
            1 => {
                let $n = 1;
                $body
            }
            2 => {
                let $n = 2;
                $body
            }
            3 => {
                let $n = 3;
                $body
            }
            4 => {
                let $n = 4;
                $body
            }
            other => {
                let $n = other;
                $body
            }
        }
    };
}

/// Everything a manifold user or implementer usually needs.
pub mod prelude {
    pub use crate::{
        Arg, Batch, BatchMut, Manifold, ManifoldError, ManifoldExt, Product, Selection,
        SharedManifold,
    };
}

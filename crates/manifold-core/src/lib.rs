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
mod product;
pub mod rotation;
pub mod tol;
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

/// Everything a manifold user or implementer usually needs.
pub mod prelude {
    pub use crate::{
        Arg, Batch, BatchMut, Manifold, ManifoldError, ManifoldExt, Product, Selection,
        SharedManifold,
    };
}

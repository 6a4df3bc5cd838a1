#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod batch;
mod error;
pub mod format;
pub mod linalg;
mod manifold;
#[cfg(feature = "ndarray")]
pub mod ndarray;
pub mod numeric;
pub mod options;
pub mod product;
pub mod rotation;
pub mod spec;
pub mod tol;
pub mod transport;
pub mod validate;

#[cfg(feature = "laws")]
pub mod laws;

pub use batch::{AsRows, Batch, BatchMut, Rows, RowsMut, for_each_row, for_each_row3};
pub use error::{Arg, Constraint, InputError, ManifoldError};
pub use manifold::{Kind, Manifold, ManifoldExt};
pub use product::{Product, Selection, SharedManifold};

#[doc(hidden)]
pub use inventory as __inventory;
/// The nalgebra of [`rotation::to_nalgebra`] (feature `nalgebra`).
#[cfg(feature = "nalgebra")]
pub use nalgebra;
/// The rand version of [`Manifold::random_point`]'s generator.
pub use rand;

/// Evaluates `$body` with the constant `$N` equal to the value of `$n` when it
/// is one of the listed sizes (1 to 8 when no list is given: every manifold
/// dimension of robotics data), and `$other` otherwise.
///
/// `#[inline(always)]` kernels called from `$body` with `$N` are then compiled
/// for a constant size: their loops unroll, their bounds checks fold away and
/// `[f64; N]` scratch arrays are possible. The plugins use the short list
/// `[1 2 3 4]` for S¹–S³ and SPD(2)–SPD(4); the statistics kernels use 1–8.
///
/// The third form, `with_const_dim!(n, [1 2 3 4], k => body)`, evaluates the
/// one `body` with `k` bound to a literal in the listed arms and to the
/// run-time value otherwise.
///
/// ```
/// fn sum_of_squares(x: &[f64]) -> f64 {
///     fn kernel(x: &[f64], n: usize) -> f64 {
///         x[..n].iter().map(|v| v * v).sum()
///     }
///     riepbd_manifold_core::with_const_dim!(x.len(), [1 2 3 4], N => kernel(x, N), _ => kernel(x, x.len()))
/// }
/// assert_eq!(sum_of_squares(&[3.0, 4.0]), 25.0);
/// ```
#[macro_export]
macro_rules! with_const_dim {
    ($n:expr, $N:ident => $body:expr, _ => $other:expr) => {
        $crate::with_const_dim!($n, [1 2 3 4 5 6 7 8], $N => $body, _ => $other)
    };
    ($n:expr, [$($k:literal)*], $N:ident => $body:expr, _ => $other:expr) => {
        match $n {
            $($k => {
                const $N: usize = $k;
                $body
            })*
            _ => $other,
        }
    };
    ($n:expr, [$($k:literal)*], $m:ident => $body:expr) => {
        match $n {
            $($k => {
                let $m = $k;
                $body
            })*
            other => {
                let $m = other;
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

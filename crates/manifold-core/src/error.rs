//! The error type of every manifold operation.
//!
//! Each variant carries the values that went wrong and names the argument it
//! came from, so a caller (or a user reading a message from the command line)
//! can tell which input to fix. Errors found inside a batch or inside one part
//! of a [`Product`](crate::Product) are wrapped in [`ManifoldError::InBatch`] and
//! [`ManifoldError::InPart`], which add the point index and the part.

use std::fmt;

/// Which argument of an operation a value came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Arg {
    /// The base point `x` of `exp`, `log` or `transport` (or the only point of
    /// `check` and `project`).
    Base,
    /// The second point `y`: the target of `log` and `transport`.
    Target,
    /// A tangent vector in orthonormal coordinates.
    Tangent,
    /// The caller's output buffer.
    Output,
    /// A point given on its own, e.g. to `check` or to a conversion helper.
    Point,
    /// A matrix given to a helper such as the closest-rotation map.
    Matrix,
}

impl fmt::Display for Arg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Arg::Base => "base point",
            Arg::Target => "target point",
            Arg::Tangent => "tangent vector",
            Arg::Output => "output buffer",
            Arg::Point => "point",
            Arg::Matrix => "matrix",
        })
    }
}

/// The constraint a point violates when it is not on its manifold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Constraint {
    /// `| ‖x‖ − 1 |` for unit vectors and unit quaternions.
    UnitNorm,
    /// `max |Sᵢⱼ − Sⱼᵢ| / max |Sᵢⱼ|` for symmetric matrices.
    Symmetry,
    /// `‖RᵀR − I‖_F` for rotation matrices.
    Orthogonality,
    /// `|det R − 1|` for rotation matrices.
    Determinant,
    /// A constraint defined by a plugin outside this workspace.
    Other(&'static str),
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Constraint::UnitNorm => f.write_str("| |x| - 1 |"),
            Constraint::Symmetry => f.write_str("relative asymmetry max|S - S^T| / max|S|"),
            Constraint::Orthogonality => f.write_str("|R^T R - I|_F"),
            Constraint::Determinant => f.write_str("|det R - 1|"),
            Constraint::Other(name) => f.write_str(name),
        }
    }
}

/// Everything that can go wrong in a manifold operation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ManifoldError {
    /// A slice has the wrong number of entries.
    #[error("{arg} has {got} numbers but {manifold} expects {expected}")]
    WrongLength {
        /// Label of the manifold, e.g. `S^2`.
        manifold: String,
        /// Which argument.
        arg: Arg,
        /// Expected length (`ambient_dim` for points, `dim` for tangents).
        expected: usize,
        /// Length received.
        got: usize,
    },
    /// A slice holds NaN or an infinity.
    #[error("{arg} holds the non-finite value {value} at index {index}")]
    NonFinite {
        /// Which argument.
        arg: Arg,
        /// Index of the first offending entry.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A point violates its manifold's constraint by more than the tolerance.
    #[error(
        "{arg} is not on {manifold}: {constraint} = {residual:e} exceeds the tolerance {tol:e} \
         (snap nearly valid data with `project` if that is what you want)"
    )]
    NotOnManifold {
        /// Label of the manifold.
        manifold: String,
        /// Which argument.
        arg: Arg,
        /// The violated constraint.
        constraint: Constraint,
        /// Size of the violation.
        residual: f64,
        /// The documented tolerance it exceeds.
        tol: f64,
    },
    /// A symmetric matrix that should be positive definite is not.
    #[error(
        "{arg} is not positive definite: smallest eigenvalue {min_eigenvalue:e} against largest \
         {max_eigenvalue:e} (needs min > {tol:e} * max)"
    )]
    NotPositiveDefinite {
        /// Which argument.
        arg: Arg,
        /// Smallest eigenvalue of the symmetric part.
        min_eigenvalue: f64,
        /// Largest eigenvalue of the symmetric part.
        max_eigenvalue: f64,
        /// Relative threshold below which the matrix counts as singular.
        tol: f64,
    },
    /// `log` or `transport` asked for a target on the cut locus of the base
    /// point, where no unique minimising geodesic exists.
    #[error(
        "{manifold}: the target point is on the cut locus of the base point (distance {distance} \
         is within {tol:e} of {limit}); there is no unique geodesic between them"
    )]
    CutLocus {
        /// Label of the manifold.
        manifold: String,
        /// Geodesic distance between the two points (or the best estimate of it).
        distance: f64,
        /// Distance of the cut locus (the injectivity radius).
        limit: f64,
        /// The documented tolerance.
        tol: f64,
    },
    /// The result of an operation overflowed (e.g. `exp` of a huge tangent on SPD).
    #[error("{manifold}: {operation} overflowed to a non-finite result; the input is too large")]
    Overflow {
        /// Label of the manifold.
        manifold: String,
        /// The operation, e.g. `exp`.
        operation: &'static str,
    },
    /// Two batches of one call hold different numbers of points.
    #[error("{arg} batch holds {got} rows but the base batch holds {expected}")]
    BatchLength {
        /// Which argument.
        arg: Arg,
        /// Number of rows of the base batch.
        expected: usize,
        /// Number of rows of this batch.
        got: usize,
    },
    /// An array whose memory is not rows of contiguous numbers at a fixed
    /// non-negative stride (a transposed, column-major or reversed view, or a
    /// view with gaps between its rows), which a batch cannot borrow.
    #[error(
        "an array of {rows} × {cols} numbers with strides ({row_stride}, {col_stride}) is not a \
         batch of contiguous rows; copy it into row-major (C) order first, e.g. with \
         `as_standard_layout()` (numpy: `np.ascontiguousarray`)"
    )]
    BatchLayout {
        /// Number of rows of the array.
        rows: usize,
        /// Number of columns.
        cols: usize,
        /// Distance between consecutive rows, in numbers.
        row_stride: isize,
        /// Distance between consecutive columns, in numbers.
        col_stride: isize,
    },
    /// Rows of one width where another is needed (a batch or an array of
    /// points of another manifold).
    #[error("rows of {got} numbers where rows of {expected} are needed")]
    RowWidth {
        /// The width needed.
        expected: usize,
        /// The width of the rows given.
        got: usize,
    },
    /// A batch view does not fit its buffer.
    #[error(
        "batch view of {len} rows of width {width} and stride {stride} does not fit a buffer of \
         {buffer} numbers"
    )]
    BatchShape {
        /// Number of rows.
        len: usize,
        /// Numbers per row.
        width: usize,
        /// Distance between the starts of consecutive rows.
        stride: usize,
        /// Length of the underlying buffer.
        buffer: usize,
    },
    /// An error at one point of a batch.
    #[error("at row {index} of the batch: {source}")]
    InBatch {
        /// Row index.
        index: usize,
        /// What went wrong there.
        source: Box<ManifoldError>,
    },
    /// An error inside one part of a product manifold.
    #[error("in part {part} ({manifold}) of the product: {source}")]
    InPart {
        /// Index of the part.
        part: usize,
        /// Label of the part.
        manifold: String,
        /// What went wrong there.
        source: Box<ManifoldError>,
    },
    /// A manifold was built with an invalid parameter.
    #[error("invalid {manifold} parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Manifold kind, e.g. `sphere`.
        manifold: &'static str,
        /// Parameter name.
        name: &'static str,
        /// The value, printed.
        value: String,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A selection of product parts is invalid.
    #[error("invalid part selection {parts:?} of a product with {count} parts: {reason}")]
    InvalidSelection {
        /// The requested part indices.
        parts: Vec<usize>,
        /// Number of parts of the product.
        count: usize,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A point is too degenerate to be projected onto the manifold (the zero
    /// vector onto a sphere, a matrix without positive eigenvalues onto SPD).
    #[error("{arg} cannot be projected onto {manifold}: {reason}")]
    CannotProject {
        /// Label of the manifold.
        manifold: String,
        /// Which argument.
        arg: Arg,
        /// Why no nearest point exists.
        reason: &'static str,
    },
    /// A matrix is too degenerate for the requested decomposition.
    #[error("{arg} is degenerate: {reason} (singular values {singular_values:?})")]
    Degenerate {
        /// Which argument.
        arg: Arg,
        /// What makes it unusable.
        reason: &'static str,
        /// Its singular values, largest first.
        singular_values: Vec<f64>,
    },
}

impl ManifoldError {
    /// Wraps this error with the row index of a batch.
    #[must_use]
    pub fn in_batch(self, index: usize) -> Self {
        ManifoldError::InBatch {
            index,
            source: Box::new(self),
        }
    }

    /// The row of a batched call this error is at (found through the
    /// product-part wrappers), and the error without that row, for callers
    /// that name the row in their own terms (a data point, a file line).
    #[must_use]
    pub fn split_row(self) -> (Option<usize>, Self) {
        match self {
            ManifoldError::InBatch { index, source } => (Some(index), *source),
            ManifoldError::InPart {
                part,
                manifold,
                source,
            } => {
                let (row, inner) = source.split_row();
                let e = ManifoldError::InPart {
                    part,
                    manifold,
                    source: Box::new(inner),
                };
                (row, e)
            }
            other => (None, other),
        }
    }

    /// Adds `offset` to the row index of a batch error (through product-part
    /// wrappers), for errors found in a sub-batch that starts at row `offset`.
    #[must_use]
    pub fn offset_row(self, offset: usize) -> Self {
        match self {
            ManifoldError::InBatch { index, source } => ManifoldError::InBatch {
                index: index + offset,
                source,
            },
            ManifoldError::InPart {
                part,
                manifold,
                source,
            } => ManifoldError::InPart {
                part,
                manifold,
                source: Box::new(source.offset_row(offset)),
            },
            other => other,
        }
    }

    /// Wraps this error with a part of a product.
    #[must_use]
    pub fn in_part(self, part: usize, manifold: String) -> Self {
        ManifoldError::InPart {
            part,
            manifold,
            source: Box::new(self),
        }
    }

    /// The innermost error, with batch and part wrappers removed.
    #[must_use]
    pub fn root(&self) -> &ManifoldError {
        match self {
            ManifoldError::InBatch { source, .. } | ManifoldError::InPart { source, .. } => {
                source.root()
            }
            other => other,
        }
    }
}

/// Bad values handed to an algorithm — wrong sizes, NaN or infinities, a
/// matrix that should be symmetric, a parameter out of its range: the error
/// leaves that statistics, task-parameterized models, control and kinematics
/// share. Each crate's error wraps them (`StatsError::Input`, …) with the
/// same message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// A slice or matrix has the wrong size.
    #[error("{what} has {got} numbers but {expected} are expected")]
    Shape {
        /// Which value.
        what: String,
        /// Expected length.
        expected: usize,
        /// Length received.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what} holds the non-finite value {value} at index {index}")]
    NonFinite {
        /// Which value.
        what: String,
        /// Index of the first offending entry.
        index: usize,
        /// The offending entry.
        value: f64,
    },
    /// A matrix that must be symmetric is not.
    #[error(
        "{what} is not symmetric: entries ({row}, {col}) and ({col}, {row}) differ by {difference:e}"
    )]
    NotSymmetric {
        /// Which matrix.
        what: String,
        /// Row of the worst pair.
        row: usize,
        /// Column of the worst pair.
        col: usize,
        /// |A_ij − A_ji|.
        difference: f64,
    },
    /// A parameter is out of its range.
    #[error("{name} = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// What it must satisfy.
        reason: &'static str,
    },
}

impl InputError {
    /// Checks that `got` is `expected`, naming `what` (built only on the
    /// error path).
    ///
    /// # Errors
    /// [`InputError::Shape`].
    #[inline]
    pub fn check_len(
        what: impl FnOnce() -> String,
        expected: usize,
        got: usize,
    ) -> Result<(), InputError> {
        if expected == got {
            Ok(())
        } else {
            Err(InputError::Shape {
                what: what(),
                expected,
                got,
            })
        }
    }

    /// Checks that every entry of `v` is finite, naming `what` and the first
    /// bad entry (built only on the error path).
    ///
    /// # Errors
    /// [`InputError::NonFinite`].
    #[inline]
    pub fn check_finite(v: &[f64], what: impl FnOnce() -> String) -> Result<(), InputError> {
        match v.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(index) => Err(InputError::NonFinite {
                what: what(),
                index,
                value: v[index],
            }),
        }
    }

    /// An [`InputError::InvalidParameter`].
    #[cold]
    #[must_use]
    pub fn invalid(name: &'static str, value: impl fmt::Display, reason: &'static str) -> Self {
        InputError::InvalidParameter {
            name,
            value: value.to_string(),
            reason,
        }
    }
}

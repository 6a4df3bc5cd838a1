//! The error type of every statistical operation.
//!
//! Each variant names the value that went wrong and where it came from ("data
//! point 12", "covariance of component 3", "weights"), so a message printed by
//! the command line tells the user which input to fix.

use riepbd_manifold_core::{InputError, ManifoldError};

/// Everything that can go wrong in `riepbd-stats`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StatsError {
    /// A value given to the operation is wrongly sized, not finite, not
    /// symmetric, or a parameter is out of range.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A manifold operation failed; `context` says on which value.
    #[error("{context}: {source}")]
    Manifold {
        /// The value being processed, e.g. "data point 12" or "mean of component 3".
        context: String,
        /// The manifold's own error.
        #[source]
        source: ManifoldError,
    },
    /// A matrix that must be positive definite is not (its Cholesky
    /// factorisation met a non-positive pivot).
    #[error(
        "{what} is not positive definite: Cholesky pivot {pivot} is {value:e} \
         (a direction with zero variance; add a covariance floor with `Regularization`)"
    )]
    NotPositiveDefinite {
        /// Which matrix.
        what: String,
        /// Index of the failing pivot (the first direction without variance).
        pivot: usize,
        /// The pivot's value before the square root.
        value: f64,
    },
    /// Too few data for what was asked.
    #[error("{what}: {needed} needed, {got} given")]
    TooFewPoints {
        /// What needs them, e.g. "K-means with K = 12".
        what: String,
        /// How many are needed.
        needed: usize,
        /// How many there are.
        got: usize,
    },
    /// An iterative estimate did not converge within its iteration cap.
    #[error(
        "{what} did not converge in {iterations} iterations: the last step was {last_step:e} \
         (tolerance {tol:e})"
    )]
    NotConverged {
        /// Which estimate, e.g. "Gauss-Newton mean of component 2".
        what: String,
        /// Iterations run.
        iterations: usize,
        /// Size of the last update.
        last_step: f64,
        /// The tolerance it had to reach.
        tol: f64,
    },
    /// A weight is negative or all weights are zero.
    #[error("{what}: {reason} (entry {index} is {value})")]
    InvalidWeights {
        /// Which weights.
        what: String,
        /// Index of the offending entry.
        index: usize,
        /// The entry.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// Two models or values that must live on the same manifold do not.
    #[error("{what}: {left} and {right} are different manifolds")]
    ManifoldMismatch {
        /// What was combined.
        what: String,
        /// One manifold's label.
        left: String,
        /// The other's.
        right: String,
    },
    /// An operation needs a product manifold to split into parts.
    #[error("{what} needs a product manifold to split into parts, but the model is on {manifold}")]
    NotAProduct {
        /// The operation.
        what: &'static str,
        /// The model's manifold.
        manifold: String,
    },
    /// An error at one data point: `row` is its index in the data given to
    /// the call (0-based), so a caller that read the data from a file can
    /// name the line.
    #[error("data row {row}: {source}")]
    DataPoint {
        /// Row of the data.
        row: usize,
        /// What went wrong there.
        #[source]
        source: Box<StatsError>,
    },
    /// A component of a mixture lost all its data.
    #[error(
        "component {component} of the mixture has no responsibility left ({weight:e}); \
         initialise differently or use fewer components"
    )]
    EmptyComponent {
        /// Index of the component.
        component: usize,
        /// Its total responsibility.
        weight: f64,
    },
}

impl StatsError {
    /// Wraps a manifold error with the value it concerns; call it inside
    /// `map_err` so the context is only formatted on the error path.
    #[cold]
    pub(crate) fn at(context: impl Into<String>, source: ManifoldError) -> Self {
        StatsError::Manifold {
            context: context.into(),
            source,
        }
    }
}

impl StatsError {
    /// Wraps a manifold error met on a batch of data rows (`context` names
    /// the batch): an error at one row becomes [`StatsError::DataPoint`].
    #[cold]
    pub(crate) fn at_data(context: impl Into<String>, source: ManifoldError) -> Self {
        match source.split_row() {
            (Some(row), source) => StatsError::DataPoint {
                row,
                source: Box::new(StatsError::at(context, source)),
            },
            (None, source) => StatsError::at(context, source),
        }
    }

    /// The data row this error is at, if it is at one.
    #[must_use]
    pub fn data_row(&self) -> Option<usize> {
        match self {
            StatsError::DataPoint { row, .. } => Some(*row),
            _ => None,
        }
    }

    /// The same error with its data row `r` renamed `to(r)` (the row in a
    /// larger data set a subset was taken from).
    #[must_use]
    pub(crate) fn map_row(self, to: impl Fn(usize) -> usize) -> Self {
        match self {
            StatsError::DataPoint { row, source } => StatsError::DataPoint {
                row: to(row),
                source,
            },
            e => e,
        }
    }
}

/// Shorthand for results of this crate.
pub type Result<T, E = StatsError> = std::result::Result<T, E>;

//! The error type of every control operation.
//!
//! As in `riepbd-stats`, each variant names the value that went wrong ("R",
//! "damping C", "state point") so that a message printed by the command line
//! tells the user which input to fix. Symmetry and parameter-range errors
//! are the shared [`InputError`] leaves; sizes and non-finite entries keep
//! their matrix-shaped variants here.

use riepbd_manifold_core::{InputError, ManifoldError};
use riepbd_stats::StatsError;

/// Everything that can go wrong in `riepbd-control`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A value given to the operation is not symmetric or a parameter is out
    /// of range (the leaves shared with the other riepbd crates).
    #[error(transparent)]
    Input(#[from] InputError),
    /// Two sizes that must agree do not. Kept beside [`InputError::Shape`],
    /// which has one length each, because the inputs here are matrices: the
    /// message says rows × columns expected and received.
    #[error("{what} is {got_rows}×{got_cols} but {expected_rows}×{expected_cols} is expected")]
    Dimension {
        /// Which matrix or vector.
        what: String,
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
        /// Rows received.
        got_rows: usize,
        /// Columns received.
        got_cols: usize,
    },
    /// A value is NaN or infinite. Kept beside [`InputError::NonFinite`],
    /// which has a flat index, because the inputs here are matrices: the
    /// message names the entry by (row, column).
    #[error("{what} holds the non-finite value {value} at ({row}, {col})")]
    NonFinite {
        /// Which value.
        what: String,
        /// Row of the first offending entry.
        row: usize,
        /// Column of the first offending entry.
        col: usize,
        /// The entry.
        value: f64,
    },
    /// A matrix that must be positive definite (a control cost R, an
    /// inertia M) is not.
    #[error("{what} is not positive definite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveDefinite {
        /// Which matrix.
        what: String,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// A matrix that must be positive semi-definite (a state cost Q) is not.
    #[error("{what} is not positive semi-definite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveSemiDefinite {
        /// Which matrix.
        what: String,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// The Riccati equation has no stabilising solution: (A, B) is not
    /// stabilisable or (A, Q) has an undetectable mode on the stability
    /// boundary.
    #[error(
        "{equation}: no stabilising solution ({reason}); check that every unstable or \
         marginal mode of A is reached by B and seen by Q"
    )]
    NotStabilisable {
        /// "CARE" or "DARE".
        equation: &'static str,
        /// What was detected.
        reason: String,
    },
    /// An iteration did not converge within its cap.
    #[error(
        "{what} did not converge in {iterations} iterations (last relative change {last_change:e})"
    )]
    NotConverged {
        /// Which iteration.
        what: String,
        /// Iterations run.
        iterations: usize,
        /// The last relative change.
        last_change: f64,
    },
    /// The solution was found but its residual is above the accepted bound.
    #[error("{equation}: relative residual {residual:e} exceeds the accepted {bound:e}")]
    Residual {
        /// "CARE" or "DARE".
        equation: &'static str,
        /// The relative residual reached.
        residual: f64,
        /// The bound of the options.
        bound: f64,
    },
    /// The state is on the cut locus of the set point: Log is not defined
    /// there, so no control is (see [`crate::lqr`] for the policy).
    #[error(
        "{what}: the state is on the cut locus of the set point (distance {distance}), \
         where the error Log_μ(p) and hence the control are undefined"
    )]
    CutLocus {
        /// Which state.
        what: String,
        /// The geodesic distance from the set point (the manifold's estimate).
        distance: f64,
    },
    /// A manifold operation failed; `context` says on which value.
    #[error("{context}: {source}")]
    Manifold {
        /// The value being processed.
        context: String,
        /// The manifold's own error.
        #[source]
        source: ManifoldError,
    },
    /// A statistical operation (GMR, Gaussian product) failed.
    #[error("{context}: {source}")]
    Stats {
        /// What was being computed.
        context: String,
        /// The statistics error (boxed: it is large and rare).
        #[source]
        source: Box<StatsError>,
    },
}

impl ControlError {
    /// Wraps a manifold error with the value it concerns.
    #[cold]
    pub(crate) fn at(context: impl Into<String>, source: ManifoldError) -> Self {
        let context = context.into();
        if let ManifoldError::CutLocus { distance, .. } = source.root() {
            return ControlError::CutLocus {
                what: context,
                distance: *distance,
            };
        }
        ControlError::Manifold { context, source }
    }

    /// Wraps a statistics error.
    #[cold]
    pub(crate) fn stats(context: impl Into<String>, source: StatsError) -> Self {
        ControlError::Stats {
            context: context.into(),
            source: Box::new(source),
        }
    }
}

/// Shorthand for results of this crate.
pub type Result<T, E = ControlError> = std::result::Result<T, E>;

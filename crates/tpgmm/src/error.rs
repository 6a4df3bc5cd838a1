//! The error type of the task-parameterized layer.

use riepbd_manifold_core::{InputError, ManifoldError};
use riepbd_stats::StatsError;

/// Everything that can go wrong in `riepbd-tpgmm`. Each variant names the
/// value and where it came from (which demonstration, frame or part).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TpGmmError {
    /// A statistical operation failed; `context` says on which value.
    #[error("{context}: {source}")]
    Stats {
        /// The value being processed, e.g. "frame 1 of demonstration 3".
        context: String,
        /// The statistics layer's error.
        #[source]
        source: Box<StatsError>,
    },
    /// A manifold operation failed; `context` says on which value.
    #[error("{context}: {source}")]
    Manifold {
        /// The value being processed.
        context: String,
        /// The manifold's own error.
        #[source]
        source: Box<ManifoldError>,
    },
    /// The task manifold does not fit the roles given for its parts.
    #[error("task space part {part} ({manifold}) cannot be a {role}: {reason}")]
    Role {
        /// Index of the part.
        part: usize,
        /// Its manifold's label.
        manifold: String,
        /// The role asked for.
        role: &'static str,
        /// Why not.
        reason: String,
    },
    /// A value of the wrong size, a non-finite entry or a parameter out of
    /// its range (the shared leaves of every riepbd crate).
    #[error(transparent)]
    Input(#[from] InputError),
    /// A linear map that must be invertible is (numerically) singular.
    #[error("{what} is singular (determinant {det:e}, reciprocal condition {rcond:e})")]
    Singular {
        /// Which matrix.
        what: String,
        /// Its determinant.
        det: f64,
        /// Smallest over largest singular value.
        rcond: f64,
    },
    /// A matrix that must be a rotation is not.
    #[error("{what} is not a rotation: {reason} (residual {residual:e})")]
    NotARotation {
        /// Which matrix.
        what: String,
        /// What fails: orthogonality or the determinant.
        reason: &'static str,
        /// ‖QQᵀ − I‖ or |det − 1|.
        residual: f64,
    },
    /// An error at one sample of one demonstration (0-based indices), so a
    /// caller that read them from a file can name the line.
    #[error("sample {sample} of demonstration {demo}: {source}")]
    Sample {
        /// Index of the demonstration.
        demo: usize,
        /// Index of the sample within it.
        sample: usize,
        /// What went wrong there.
        #[source]
        source: Box<TpGmmError>,
    },
    /// Demonstrations or frames that must agree do not.
    #[error("{what}: {reason}")]
    Mismatch {
        /// Which values.
        what: String,
        /// What differs.
        reason: String,
    },
}

impl TpGmmError {
    /// Wraps a statistics error with the value it concerns.
    #[cold]
    pub(crate) fn stats(context: impl Into<String>, source: StatsError) -> Self {
        TpGmmError::Stats {
            context: context.into(),
            source: Box::new(source),
        }
    }

    /// An error met on the stacked data of demonstrations of `lengths`
    /// samples (one data row per sample, in order), moved to the sample its
    /// data row came from ([`TpGmmError::Sample`]).
    #[cold]
    pub(crate) fn at_sample(self, lengths: &[usize]) -> Self {
        let row = match &self {
            TpGmmError::Stats { source, .. } => source.data_row(),
            _ => None,
        };
        let Some(mut row) = row else {
            return self;
        };
        for (demo, &n) in lengths.iter().enumerate() {
            if row < n {
                return TpGmmError::Sample {
                    demo,
                    sample: row,
                    source: Box::new(self),
                };
            }
            row -= n;
        }
        self
    }

    /// A manifold error met on the rows of demonstration `demo` while doing
    /// `what`, moved to the sample of the failing row
    /// ([`TpGmmError::Sample`]) when it names one.
    #[cold]
    pub(crate) fn in_demo(self, demo: usize, what: &str) -> Self {
        match self {
            TpGmmError::Manifold { context, source } => match (*source).split_row() {
                (Some(sample), source) => TpGmmError::Sample {
                    demo,
                    sample,
                    source: Box::new(TpGmmError::manifold(format!("{what}: {context}"), source)),
                },
                (None, source) => TpGmmError::manifold(
                    format!("{what} of demonstration {demo}: {context}"),
                    source,
                ),
            },
            e => e,
        }
    }

    /// Wraps a manifold error with the value it concerns.
    #[cold]
    pub(crate) fn manifold(context: impl Into<String>, source: ManifoldError) -> Self {
        TpGmmError::Manifold {
            context: context.into(),
            source: Box::new(source),
        }
    }
}

/// Checks that every entry of `v` is finite.
pub(crate) fn finite(v: &[f64], what: &dyn Fn() -> String) -> Result<()> {
    InputError::check_finite(v, what).map_err(TpGmmError::from)
}

/// Shorthand for results of this crate.
pub type Result<T, E = TpGmmError> = std::result::Result<T, E>;

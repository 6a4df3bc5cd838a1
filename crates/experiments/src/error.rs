//! The error type of the experiments.

/// Why an experiment stopped.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// No experiment has this name.
    #[error("no demo `{name}` (known: {known})")]
    UnknownDemo {
        /// The name asked for.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
    /// Input data (a `--data` folder or file) that cannot be used.
    #[error("{0}")]
    Data(String),
    /// Drawing a figure failed.
    #[error("plot `{figure}`: {reason}")]
    Plot {
        /// The figure's file.
        figure: String,
        /// The backend's reason.
        reason: String,
    },
    /// Files.
    #[error(transparent)]
    Io(#[from] riepbd_io::IoError),
    /// Geometry.
    #[error(transparent)]
    Manifold(#[from] riepbd_manifold_core::ManifoldError),
    /// Statistics.
    #[error(transparent)]
    Stats(#[from] riepbd_stats::StatsError),
    /// TP-GMM.
    #[error(transparent)]
    TpGmm(#[from] riepbd_tpgmm::TpGmmError),
    /// Control.
    #[error(transparent)]
    Control(#[from] riepbd_control::ControlError),
    /// Kinematics.
    #[error(transparent)]
    Kinematics(#[from] riepbd_kinematics::KinematicsError),
}

/// Result with [`ExperimentError`].
pub type Result<T, E = ExperimentError> = std::result::Result<T, E>;

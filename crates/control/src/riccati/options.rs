//! The options of the Riccati solvers and of the Lyapunov and Stein solvers
//! of their refinement steps.

use riepbd_manifold_core::InputError;
use riepbd_stats::Par;
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// How far a solver certifies the stability of its closed loop A − BK.
///
/// Each level does what the one before it does and more.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StabilityCheck {
    /// No check: the solution is returned as found, and
    /// [`RiccatiSolution::closed_loop`](super::RiccatiSolution::closed_loop)
    /// is `None`.
    Skip,
    /// Certify that the closed loop is stable, or fail with
    /// [`ControlError::NotStabilisable`](crate::ControlError::NotStabilisable):
    /// CARE by the sign function of A − BK (sign = −I exactly when it is
    /// Hurwitz; a few n×n inversions), DARE by its eigenvalues (whose spectral
    /// radius it then reports).
    #[default]
    Certify,
    /// Certify, and also compute the closed-loop eigenvalues for CARE, whose
    /// spectral abscissa is then reported (one general eigenvalue problem of
    /// size n, several times the cost of the solve for n ≈ 24) and must be
    /// negative. For DARE this is [`Certify`](Self::Certify).
    Spectrum,
}

impl StabilityCheck {
    /// Whether the closed loop is certified stable.
    pub(crate) fn certifies(self) -> bool {
        self != StabilityCheck::Skip
    }

    /// Whether the closed-loop eigenvalues are computed even where a cheaper
    /// certificate exists (CARE).
    pub(crate) fn wants_spectrum(self) -> bool {
        self == StabilityCheck::Spectrum
    }
}

/// Options of the Riccati solvers ([`care`](super::care),
/// [`dare`](super::dare)) and of [`lyapunov`](super::lyapunov) and
/// [`stein`](super::stein).
///
/// ```
/// use riepbd_control::{RiccatiOptions, StabilityCheck};
/// use riepbd_stats::Par;
///
/// let opts = RiccatiOptions::new()
///     .tol(1e-13)
///     .stability(StabilityCheck::Spectrum)
///     .par(Par::Seq)
///     .check()?;
/// assert_eq!(opts.max_iter, 100);
/// assert!(RiccatiOptions::new().tol(0.0).check().is_err());
/// # Ok::<(), riepbd_control::ControlError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct RiccatiOptions {
    /// The sign / doubling iteration stops when its relative change is below this.
    pub tol: f64,
    /// Cap on the sign / doubling iterations.
    pub max_iter: usize,
    /// Cap on the Newton refinement steps (0 turns refinement off).
    pub max_refine: usize,
    /// Refinement stops once the relative residual is below this.
    pub refine_below: f64,
    /// The solver fails with [`ControlError::Residual`](crate::ControlError::Residual)
    /// above this relative residual.
    pub accept_residual: f64,
    /// How far the stability of the closed loop A − BK is certified.
    pub stability: StabilityCheck,
    /// Where faer's dense kernels run (not saved with the options): for an
    /// [`LqrConfig`](crate::LqrConfig), every matrix operation of the
    /// controllers built from it. The results are the same bits either way.
    #[serde(skip)]
    pub par: Par,
}

impl Default for RiccatiOptions {
    fn default() -> Self {
        RiccatiOptions {
            tol: 1e-12,
            max_iter: 100,
            max_refine: 4,
            refine_below: 1e-14,
            accept_residual: 1e-8,
            stability: StabilityCheck::Certify,
            par: Par::default(),
        }
    }
}

impl RiccatiOptions {
    /// The default options (the same as [`Default::default`]).
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Checks the ranges.
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`] naming the option.
    pub fn validate(&self) -> Result<()> {
        if !(self.tol > 0.0 && self.tol < 1.0) {
            return Err(
                InputError::invalid("RiccatiOptions::tol", self.tol, "must lie in (0, 1)").into(),
            );
        }
        if self.max_iter == 0 {
            return Err(InputError::invalid(
                "RiccatiOptions::max_iter",
                0,
                "at least one iteration is needed",
            )
            .into());
        }
        if !(self.accept_residual > 0.0) || !(self.refine_below >= 0.0) {
            return Err(InputError::invalid(
                "RiccatiOptions::accept_residual",
                format_args!(
                    "{} (refine_below {})",
                    self.accept_residual, self.refine_below
                ),
                "residual bounds must be positive",
            )
            .into());
        }
        Ok(())
    }

    /// The checked form of these options: `self` if
    /// [`validate`](Self::validate) accepts it, so that
    /// `RiccatiOptions::new().field(value).check()?` fails early, where the
    /// options are written.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }
}

riepbd_manifold_core::option_setters!(setters RiccatiOptions {
    tol: f64,
    max_iter: usize,
    max_refine: usize,
    refine_below: f64,
    accept_residual: f64,
    stability: StabilityCheck,
    par: Par,
});

//! What context inference searches and how: the group of every frame's
//! context, the observed parts, the E-step regularisation λ of (4.15), the
//! initial contexts, the stopping rules and where the starts run.

use riepbd_manifold_core::InputError;
use riepbd_stats::Par;

use crate::error::Result;
use crate::transform::{Group, Transform};

/// Where inference starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Starts {
    /// The identity context in every frame (the thesis's single start).
    Identity,
    /// `rotations` rotations about z evenly spaced over a full turn, each with
    /// the translation that maps the model's mean position onto the data's;
    /// with time and a position observed and a group with translations, one
    /// more: every frame aligned with its own view of the model at the
    /// observed times (weighted Procrustes, see [`infer`](super::infer)).
    Grid {
        /// Number of rotations (8 covers ±22.5° of any true angle).
        rotations: usize,
    },
    /// Given contexts, one transform per frame each.
    Given(Vec<Vec<Transform>>),
}

/// Options of [`infer`](super::infer).
///
/// ```
/// use riepbd_tpgmm::{Group, InferenceOptions};
///
/// let opts = InferenceOptions::new(Group::Rigid).lambda(0.1).regularized_steps(3).check()?;
/// assert_eq!(opts.max_iter, 100);
/// assert!(InferenceOptions::new(Group::Rigid).prune_gap(0.0).check().is_err());
/// # Ok::<(), riepbd_tpgmm::TpGmmError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct InferenceOptions {
    /// The group every frame's context is searched in.
    pub group: Group,
    /// The task parts present in the data, in the data's column order; by
    /// default all parts.
    pub observed: Option<Vec<usize>>,
    /// λ of the E-step regularisation (4.15).
    pub lambda: f64,
    /// Number of first EM iterations that use λ.
    pub regularized_steps: usize,
    /// Initial contexts.
    pub starts: Starts,
    /// Cap on EM iterations per start.
    pub max_iter: usize,
    /// Stop when the average log-likelihood per sample changes by less.
    pub tol: f64,
    /// Gauss–Newton iterations per M-step.
    pub m_step_iterations: usize,
    /// Use the model's state order as an HMM: forward–backward posteriors
    /// in the E-step and the HMM likelihood for convergence and the result.
    pub hmm: bool,
    /// Starts whose average log-likelihood per sample falls this far below
    /// the best start's, three iterations after the regularised ones, and
    /// climb too slowly to catch up within ten iterations, are
    /// stopped (a gap of 10 is a likelihood ratio of e^(10 N)); infinity
    /// runs every start to convergence.
    pub prune_gap: f64,
    /// Where the starts (and the regularised E-step's scoring) run; the
    /// result is the same bit for bit either way.
    pub par: Par,
}

impl InferenceOptions {
    /// Plain maximum likelihood in `group` from 8 rotations, no regularisation.
    #[must_use]
    pub fn new(group: Group) -> Self {
        InferenceOptions {
            group,
            observed: None,
            lambda: 0.0,
            regularized_steps: 0,
            starts: Starts::Grid { rotations: 8 },
            max_iter: 100,
            tol: 1e-8,
            m_step_iterations: 1,
            hmm: false,
            prune_gap: 10.0,
            par: Par::default(),
        }
    }

    /// The thesis's procedure (§4.4.1): identity start, λ for the first
    /// `steps` iterations.
    #[must_use]
    pub fn thesis(group: Group, lambda: f64, steps: usize) -> Self {
        InferenceOptions {
            lambda,
            regularized_steps: steps,
            starts: Starts::Identity,
            ..InferenceOptions::new(group)
        }
    }

    /// Checks λ and the pruning gap (the observed parts and the starts are
    /// checked against the model when inference runs).
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`] naming the value.
    pub fn validate(&self) -> Result<()> {
        if self.prune_gap.is_nan() || self.prune_gap <= 0.0 {
            return Err(InputError::invalid(
                "prune_gap",
                self.prune_gap,
                "must be positive (infinity disables pruning)",
            )
            .into());
        }
        if !(self.lambda >= 0.0 && self.lambda.is_finite()) {
            return Err(InputError::invalid(
                "lambda",
                self.lambda,
                "must be finite and non-negative",
            )
            .into());
        }
        Ok(())
    }

    /// The checked form: `self` if [`validate`](Self::validate) accepts it.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }
}

riepbd_manifold_core::option_setters!(setters InferenceOptions {
    group: Group,
    observed: Option<Vec<usize>>,
    lambda: f64,
    regularized_steps: usize,
    starts: Starts,
    max_iter: usize,
    tol: f64,
    m_step_iterations: usize,
    hmm: bool,
    prune_gap: f64,
    par: Par,
});

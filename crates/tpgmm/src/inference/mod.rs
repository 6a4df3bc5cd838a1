//! Context inference (thesis §4.3.4): the context θ^c = (Q_p, v_p)_{p=1..P}
//! of an observed motion, with the model fixed, by EM.
//!
//! With Y_n(θ) the observation x_n projected into the P frames and stacked as
//! in modeling (Ψ_p⁻¹ of eq. 4.10), the density of x_n is the model density of
//! Y_n times the volume change of the projection, so the log-likelihood is
//!
//! ℓ(θ) = Σ_n ln Σ_k π_k N(Y_n(θ) | μ_k, Σ_k) − N Σ_p m ln |det Q_p|,
//!
//! m the number of position parts. This equals (4.11)–(4.13) with the
//! contextualised Gaussians of (4.5)–(4.6) whenever those are exact (rigid
//! motions, affine maps of R^n) and keeps the between-frame correlations of
//! a joint model.
//!
//! | step | module |
//! |---|---|
//! | what is searched, from where, how long | `options`: [`InferenceOptions`], [`Starts`] |
//! | the observed marginal model and the stacking of a data row (partial observation, §4.4.2) | `problem` |
//! | Y_n(θ), the volume term, the whitened residuals r_nk = L_k⁻¹ Log_{μ_k}(Y_n) | `projection` |
//! | E-step: responsibilities (4.11), HMM posteriors (§4.6), regularisation (4.15) | `e_step` |
//! | ∂Y/∂θ for positions and orientations, the differential of Log_μ | `jacobian` |
//! | M-step (4.13): Gauss–Newton with an Armijo line search | `m_step` |
//! | the initial contexts | `starts` |
//! | a start from the data: every frame aligned with its own view at the observed times | `alignment` |
//! | how well the observation determines each frame: standard errors, identifiability | `uncertainty`: [`FrameUncertainty`] |
//! | the EM loop over all starts: lockstep, merging, pruning | `multistart`: [`infer`] |

mod alignment;
mod e_step;
mod jacobian;
mod m_step;
mod multistart;
mod options;
mod problem;
mod projection;
mod starts;
mod uncertainty;

pub use multistart::{Inferred, infer};
pub use options::{InferenceOptions, Starts};
pub use uncertainty::FrameUncertainty;

/// Internal access for tests of the M-step gradient.
#[doc(hidden)]
pub mod testing {
    use super::InferenceOptions;
    use super::problem::Problem;
    use crate::error::Result;
    use crate::model::TpGmm;
    use crate::transform::Transform;

    /// Φ(θ) and its gradient for given responsibilities (N × K).
    ///
    /// # Errors
    /// As [`infer`](super::infer).
    pub fn objective_and_gradient(
        model: &TpGmm,
        data: &[f64],
        opts: &InferenceOptions,
        theta: &[Transform],
        gamma: &[f64],
    ) -> Result<(f64, Vec<f64>)> {
        let p = Problem::new(model, data, opts)?;
        let ev = p.evaluate(theta)?;
        Ok((p.objective(&ev, gamma), p.gradient(&ev, gamma)?.0))
    }
}

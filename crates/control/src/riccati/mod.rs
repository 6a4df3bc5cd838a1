//! Dense algebraic Riccati solvers: continuous (CARE) and discrete (DARE).
//!
//! CARE (the equation (3.6) of the thesis, with the transposes written out):
//!
//! Aᵀ X + X A − X G X + Q = 0,  G = B R⁻¹ Bᵀ,  gain K = R⁻¹ Bᵀ X, u = −K ξ.
//!
//! DARE:
//!
//! Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0,  K = (R + Bᵀ X B)⁻¹ Bᵀ X A.
//!
//! # Methods
//!
//! faer exposes no ordered real Schur decomposition, so the classical Laub
//! method is not available; the solvers use iterations built on LU and QR,
//! which are also robust on the marginally stable systems of eq. (3.2)
//! (double integrators: A has zero eigenvalues; only the *closed loop* has to
//! be stable):
//!
//! - **CARE** ([`care`](fn@care)): the matrix sign function of the Hamiltonian
//!   H = [[A, −G], [−Q, −Aᵀ]] by a scaled Newton iteration. The
//!   stable invariant subspace of H is ker(sign H + I), whose graph [I; X]
//!   gives X by the least-squares solve [W₁₂; W₂₂ + I] X = −[W₁₁ + I; W₂₁].
//! - **DARE** ([`dare`](fn@dare)): the structured doubling algorithm (SDA),
//!   A ← A (I + G H)⁻¹ A, G ← G + A (I + G H)⁻¹ G Aᵀ,
//!   H ← H + Aᵀ H (I + G H)⁻¹ A from (A, B R⁻¹ Bᵀ, Q); H converges
//!   quadratically to X.
//! - **Refinement** (both): Newton's method in defect-correction form. For
//!   CARE, Δ solves the Lyapunov equation Fᵀ Δ + Δ F = −Res(X) with
//!   F = A − G X (Newton–Kleinman); for DARE, Δ solves the Stein equation
//!   Fᵀ Δ F − Δ = −Res(X) with F = A − B K (Hewer), solved by
//!   [`lyapunov`](fn@lyapunov) and [`stein`]. Because only the small correction is
//!   computed, the rounding error of these inner solves scales with ‖Res‖
//!   and not with ‖X‖: one or two steps bring the residual to round-off.
//!
//! The closed loop F is checked for stability as
//! [`RiccatiOptions::stability`] says (all Re λ < 0, resp. |λ| < 1), and the
//! relative residual ‖Res(X)‖_F / Σ ‖term‖_F (the sum of the Frobenius norms
//! of the terms of the equation) is returned with the solution.
//!
//! Matrices are faer [`Mat`]s here (column-major); the LQR layer converts.
//! The dense work runs where [`RiccatiOptions::par`] says.
//!
//! | module (private) | what |
//! |---|---|
//! | `options` | [`RiccatiOptions`], [`StabilityCheck`] |
//! | `checks` | shapes, finiteness, symmetry and definiteness of the inputs |
//! | `sign` | the matrix-sign Newton iteration and its stopping rule |
//! | `lyapunov` | the Lyapunov and Stein equations of the refinement steps |
//! | `care`, `dare` | the two solvers |
//! | `spectrum` | closed-loop eigenvalues, abscissa and radius |

use faer::Mat;

mod care;
pub(crate) mod checks;
mod dare;
mod lyapunov;
mod options;
mod sign;
mod spectrum;

pub use care::care;
pub use dare::dare;
pub use lyapunov::{lyapunov, stein};
pub use options::{RiccatiOptions, StabilityCheck};
pub use spectrum::eigenvalues;

/// The zero-order-hold discretisation and the matrix exponential, which the
/// sampled-data users of the solvers need; they live in
/// [`crate::discretization`].
#[doc(no_inline)]
pub use crate::discretization::{discretize, expm};

/// A solution of a Riccati equation.
#[derive(Debug, Clone)]
pub struct RiccatiSolution {
    /// The stabilising solution X (n×n, symmetric positive semi-definite).
    pub x: Mat<f64>,
    /// The optimal feedback gain K (m×n), u = −K ξ.
    pub gain: Mat<f64>,
    /// ‖Res(X)‖_F divided by the sum of the Frobenius norms of the terms.
    pub residual: f64,
    /// Iterations of the sign function (CARE) or of the doubling (DARE).
    pub iterations: usize,
    /// Newton refinement steps applied.
    pub refinements: usize,
    /// Stability margin of the closed loop: the spectral abscissa max Re λ of
    /// A − B K (CARE, < 0) or the spectral radius of A − B K (DARE, < 1).
    /// CARE reports it under [`StabilityCheck::Spectrum`] only, DARE under
    /// [`StabilityCheck::Certify`] too (its certificate is the spectrum);
    /// `None` otherwise.
    pub closed_loop: Option<f64>,
}

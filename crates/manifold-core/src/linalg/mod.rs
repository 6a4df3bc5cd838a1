//! Small dense linear algebra on row-major `&[f64]` slices: the one kernel
//! module of riepbd for the d×d matrices of tangent-space work (covariances,
//! precisions, transport matrices, task-parameter matrices, SPD points,
//! Hamiltonians of the Riccati solvers).
//!
//! d is a manifold dimension (7 for R¹ × R³ × Quat, rarely above 30), where a
//! call into a general dense library costs more than the arithmetic, so the
//! kernels are written out here without allocation inside their loops. The
//! `#[inline(always)]` kernels are meant to be called with a constant size
//! (see [`with_const_dim!`](crate::with_const_dim)); the plain functions
//! dispatch on the size themselves.
//!
//! | what | here |
//! |---|---|
//! | Cholesky A = L Lᵀ, triangular solves, L⁻¹, A⁻¹ = L⁻ᵀL⁻¹, ln det | [`cholesky`] |
//! | A B, L B for lower-triangular L, T S Tᵀ, R T R, (A + Aᵀ)/2, sub-matrices, Newton–Schulz | [`products`] |
//! | symmetric eigendecomposition (cyclic Jacobi) | [`eigen`] |
//! | general inverse (Gauss–Jordan with partial pivoting), determinant | [`inverse`] |
//!
//! Larger dense problems (the Riccati equations' Schur-free solvers beyond
//! inversion, eigenvalues of non-symmetric matrices) use faer in the crates
//! that need it.

pub mod cholesky;
pub mod eigen;
pub mod inverse;
pub mod products;

pub use cholesky::{
    PIVOT_RATIO, back_substitute, factor_into, factor_kernel, forward_substitute,
    inverse_from_whitening, inverse_from_whitening_into, inverse_lower, log_det, solve_in_place,
};
pub use eigen::{Buf, SymEig, eigenvalues_into, jacobi_pair, symmetric_eigen, weighted_gram};
pub use inverse::{determinant, invert_in_place};
pub use products::{
    congruence, lower_mul, mat_mul, matmul_kernel, sandwich, square_mul, sub_matrix, symmetrize,
};

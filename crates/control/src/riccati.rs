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
//! - **CARE**: the matrix sign function of the Hamiltonian
//!   H = [[A, −G], [−Q, −Aᵀ]] by the Newton iteration Z ← (Z/c + c Z⁻¹)/2 with
//!   Frobenius-norm scaling c = (‖Z‖_F/‖Z⁻¹‖_F)^{1/2} (the Lyapunov solver
//!   uses determinant scaling c = |det Z|^{1/n}, Byers 1987); the inverses are
//!   Gauss–Jordan eliminations
//!   ([`invert_in_place`](riepbd_manifold_core::linalg::invert_in_place)). The stable invariant
//!   subspace of H is ker(sign H + I), whose graph [I; X] gives X by the
//!   least-squares solve [W₁₂; W₂₂ + I] X = −[W₁₁ + I; W₂₁].
//! - **DARE**: the structured doubling algorithm (SDA),
//!   A ← A (I + G H)⁻¹ A, G ← G + A (I + G H)⁻¹ G Aᵀ,
//!   H ← H + Aᵀ H (I + G H)⁻¹ A from (A, B R⁻¹ Bᵀ, Q); H converges
//!   quadratically to X.
//! - **Refinement** (both): Newton's method in defect-correction form. For
//!   CARE, Δ solves the Lyapunov equation Fᵀ Δ + Δ F = −Res(X) with
//!   F = A − G X (Newton–Kleinman), solved by the sign function of
//!   [[F, 0], [Res, −Fᵀ]]; for DARE, Δ solves the Stein equation
//!   Fᵀ Δ F − Δ = −Res(X) with F = A − B K (Hewer), solved by Smith's
//!   doubling. Because only the small correction is computed, the rounding
//!   error of these inner solves scales with ‖Res‖ and not with ‖X‖: one or
//!   two steps bring the residual to round-off.
//!
//! The closed loop F is checked for stability (all Re λ < 0, resp. |λ| < 1)
//! and the relative residual ‖Res(X)‖_F / Σ ‖term‖_F (the sum of the Frobenius
//! norms of the terms of the equation) is returned with the solution.
//!
//! Matrices are faer [`Mat`]s here (column-major); the LQR layer converts.

use faer::linalg::solvers::{DenseSolveCore, SolveLstsq};
use faer::{Mat, MatRef, Side};
use riepbd_manifold_core::linalg::invert_in_place;
use serde::{Deserialize, Serialize};

use crate::error::{ControlError, Result};

/// Options of the Riccati solvers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RiccatiOptions {
    /// The sign / doubling iteration stops when its relative change is below this.
    pub tol: f64,
    /// Cap on the sign / doubling iterations.
    pub max_iter: usize,
    /// Cap on the Newton refinement steps (0 turns refinement off).
    pub max_refine: usize,
    /// Refinement stops once the relative residual is below this.
    pub refine_below: f64,
    /// The solver fails with [`ControlError::Residual`] above this relative
    /// residual.
    pub accept_residual: f64,
    /// Certify that the closed loop A − BK is stable: for CARE by the sign
    /// function of A − BK (sign = −I exactly when it is Hurwitz; a few n×n
    /// inversions), for DARE by its eigenvalues.
    pub check_stability: bool,
    /// Also compute the closed-loop eigenvalues for
    /// [`RiccatiSolution::closed_loop`] (one general eigenvalue problem of
    /// size n, several times the cost of the solve for n ≈ 24).
    pub report_spectrum: bool,
}

impl Default for RiccatiOptions {
    fn default() -> Self {
        RiccatiOptions {
            tol: 1e-12,
            max_iter: 100,
            max_refine: 4,
            refine_below: 1e-14,
            accept_residual: 1e-8,
            check_stability: true,
            report_spectrum: false,
        }
    }
}

impl RiccatiOptions {
    fn validate(&self) -> Result<()> {
        if !(self.tol > 0.0 && self.tol < 1.0) {
            return Err(ControlError::InvalidParameter {
                name: "RiccatiOptions::tol",
                value: self.tol.to_string(),
                reason: "must lie in (0, 1)",
            });
        }
        if self.max_iter == 0 {
            return Err(ControlError::InvalidParameter {
                name: "RiccatiOptions::max_iter",
                value: "0".into(),
                reason: "at least one iteration is needed",
            });
        }
        if !(self.accept_residual > 0.0) || !(self.refine_below >= 0.0) {
            return Err(ControlError::InvalidParameter {
                name: "RiccatiOptions::accept_residual",
                value: format!(
                    "{} (refine_below {})",
                    self.accept_residual, self.refine_below
                ),
                reason: "residual bounds must be positive",
            });
        }
        Ok(())
    }
}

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
    /// A − B K (CARE, < 0) or the spectral radius of A − B K (DARE, < 1);
    /// `None` unless [`RiccatiOptions::report_spectrum`] is on.
    pub closed_loop: Option<f64>,
}

/// Checks shape and finiteness of one matrix.
pub(crate) fn check_matrix(m: MatRef<'_, f64>, what: &str, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(ControlError::Dimension {
            what: what.into(),
            expected_rows: rows,
            expected_cols: cols,
            got_rows: m.nrows(),
            got_cols: m.ncols(),
        });
    }
    for j in 0..cols {
        for i in 0..rows {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(ControlError::NonFinite {
                    what: what.into(),
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// The symmetric part of a nearly symmetric matrix; an error if the
/// asymmetry exceeds 1e-9 relative.
pub(crate) fn symmetric(m: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    let n = m.nrows();
    let scale = m.norm_max().max(f64::MIN_POSITIVE);
    let (mut worst, mut at) = (0.0, (0, 0));
    for j in 0..n {
        for i in 0..j {
            let d = (m[(i, j)] - m[(j, i)]).abs();
            if d > worst {
                worst = d;
                at = (i, j);
            }
        }
    }
    if worst > 1e-9 * scale {
        return Err(ControlError::NotSymmetric {
            what: what.into(),
            row: at.0,
            col: at.1,
            difference: worst,
        });
    }
    Ok(Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)])))
}

/// Smallest eigenvalue of a symmetric matrix.
pub(crate) fn min_eigenvalue(m: MatRef<'_, f64>, what: &str) -> Result<f64> {
    if m.nrows() == 0 {
        return Ok(f64::INFINITY);
    }
    let ev = m
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| ControlError::NotConverged {
            what: format!("eigenvalues of {what}"),
            iterations: 0,
            last_change: f64::INFINITY,
        })?;
    Ok(ev.iter().copied().fold(f64::INFINITY, f64::min))
}

/// Whether the Cholesky factorisation of `m + shift·I` succeeds with every
/// pivot above `floor` (a cheap definiteness test: n³/6 operations).
fn cholesky_succeeds(m: &Mat<f64>, shift: f64, floor: f64) -> bool {
    let n = m.nrows();
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let mut d = m[(j, j)] + shift;
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if !(d > floor) {
            return false;
        }
        let dj = d.sqrt();
        l[j * n + j] = dj;
        for i in j + 1..n {
            let mut v = m[(i, j)];
            for k in 0..j {
                v -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = v / dj;
        }
    }
    true
}

/// Validates a positive-definite cost R and returns its symmetric part.
pub(crate) fn check_pd(r: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    let r = symmetric(r, what)?;
    let scale = r.norm_max();
    if !(scale > 0.0) || !cholesky_succeeds(&r, 0.0, 1e-14 * scale) {
        return Err(ControlError::NotPositiveDefinite {
            what: what.into(),
            min_eigenvalue: min_eigenvalue(r.as_ref(), what)?,
        });
    }
    Ok(r)
}

/// Validates a positive-semi-definite cost Q and returns its symmetric part:
/// Q + δ I must factor with δ = 10⁻¹² max(‖Q‖_max, 1), i.e. no eigenvalue
/// below −δ.
pub(crate) fn check_psd(q: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>> {
    let q = symmetric(q, what)?;
    let delta = 1e-12 * q.norm_max().max(1.0);
    if !cholesky_succeeds(&q, 2.0 * delta, 0.0) {
        let min = min_eigenvalue(q.as_ref(), what)?;
        if min < -delta {
            return Err(ControlError::NotPositiveSemiDefinite {
                what: what.into(),
                min_eigenvalue: min,
            });
        }
    }
    Ok(q)
}

/// The inputs of both equations after validation: A, B, Q, R, G = B R⁻¹ Bᵀ
/// and R⁻¹ Bᵀ.
struct Checked {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    g: Mat<f64>,
    rinv_bt: Mat<f64>,
}

fn check_inputs(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
) -> Result<Checked> {
    let (n, m) = (a.nrows(), b.ncols());
    check_matrix(a, "A", n, n)?;
    check_matrix(b, "B", n, m)?;
    check_matrix(q, "Q", n, n)?;
    check_matrix(r, "R", m, m)?;
    if n == 0 || m == 0 {
        return Err(ControlError::Dimension {
            what: "B (a system needs at least one state and one input)".into(),
            expected_rows: n.max(1),
            expected_cols: m.max(1),
            got_rows: n,
            got_cols: m,
        });
    }
    let q = check_psd(q, "Q")?;
    let r = check_pd(r, "R")?;
    let llt = r
        .llt(Side::Lower)
        .map_err(|_| ControlError::NotPositiveDefinite {
            what: "R".into(),
            min_eigenvalue: 0.0,
        })?;
    let rinv_bt = faer::linalg::solvers::Solve::solve(&llt, b.transpose().to_owned());
    let mut g = b * &rinv_bt;
    sym_in_place(&mut g);
    Ok(Checked {
        a: a.to_owned(),
        b: b.to_owned(),
        q,
        r,
        g,
        rinv_bt,
    })
}

/// Replaces `m` by (m + mᵀ)/2.
pub(crate) fn sym_in_place(m: &mut Mat<f64>) {
    let n = m.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

fn all_finite(m: &Mat<f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

/// An LU-based inverse with ln|det|; `None` for a singular or non-finite
/// result.
fn inverse_and_log_det(z: &Mat<f64>) -> Option<(Mat<f64>, f64)> {
    let lu = z.partial_piv_lu();
    let u = lu.U();
    let mut log_det = 0.0;
    for i in 0..u.nrows() {
        let p = u[(i, i)].abs();
        if !(p > 0.0) || !p.is_finite() {
            return None;
        }
        log_det += p.ln();
    }
    let inv = lu.inverse();
    all_finite(&inv).then_some((inv, log_det))
}

/// The CARE residual Aᵀ X + X A − X G X + Q and its relative size.
fn care_residual(c: &Checked, x: &Mat<f64>) -> (Mat<f64>, f64) {
    let ax = c.a.transpose() * x;
    let xa = ax.transpose().to_owned();
    let xgx = x * &c.g * x;
    let res = &ax + &xa - &xgx + &c.q;
    let scale = ax.norm_l2() + xa.norm_l2() + xgx.norm_l2() + c.q.norm_l2();
    let rel = res.norm_l2() / scale.max(f64::MIN_POSITIVE);
    (res, rel)
}

/// The scaling switch and stopping rule shared by the sign iterations:
/// scaling is dropped once the relative change is below 10⁻² (it would spoil
/// the quadratic convergence of the plain Newton iteration), and the
/// iteration stops at `tol` or when the change stagnates below 10⁻⁸.
struct SignStop {
    scale: bool,
    last: f64,
}

impl SignStop {
    fn new() -> Self {
        SignStop {
            scale: true,
            last: f64::INFINITY,
        }
    }

    /// Records a step's relative change; true when the iteration has converged.
    fn converged(&mut self, change: f64, tol: f64) -> bool {
        if change < 1e-2 {
            self.scale = false;
        }
        let done = change <= tol || (change < 1e-8 && change >= self.last);
        self.last = change;
        done
    }

    fn error(&self, what: impl Into<String>, iterations: usize) -> ControlError {
        ControlError::NotConverged {
            what: what.into(),
            iterations,
            last_change: self.last,
        }
    }
}

/// The matrix sign iteration on a square matrix; returns sign(Z) and the
/// iteration count.
fn sign_iteration(z: Mat<f64>, opts: &RiccatiOptions, what: &str) -> Result<(Mat<f64>, usize)> {
    let n = z.nrows();
    let mut cur: Vec<f64> = (0..n * n).map(|k| z[(k / n, k % n)]).collect();
    let mut inv = cur.clone();
    let mut perm = vec![0; n];
    let mut stop = SignStop::new();
    for it in 1..=opts.max_iter {
        inv.copy_from_slice(&cur);
        let log_det = invert_in_place(&mut inv, n, &mut perm).ok_or_else(|| {
            ControlError::NotStabilisable {
                equation: "CARE",
                reason: format!(
                    "{what} became singular at iteration {it}: an eigenvalue on the imaginary axis"
                ),
            }
        })?;
        // Frobenius-norm scaling c = (‖Z‖_F/‖Z⁻¹‖_F)^{1/2} (one iteration fewer
        // than determinant scaling on the bimanual Hamiltonian); the
        // determinant still flags a singular iterate.
        let c = if stop.scale && log_det.is_finite() {
            let nz: f64 = cur.iter().map(|v| v * v).sum::<f64>().sqrt();
            let ni: f64 = inv.iter().map(|v| v * v).sum::<f64>().sqrt();
            (nz / ni).sqrt()
        } else {
            1.0
        };
        let (a, b) = (0.5 / c, 0.5 * c);
        let (mut diff, mut norm) = (0.0, 0.0);
        for (x, y) in cur.iter_mut().zip(&inv) {
            let next = a * *x + b * y;
            diff += (next - *x) * (next - *x);
            norm += next * next;
            *x = next;
        }
        let change = (diff / norm.max(f64::MIN_POSITIVE)).sqrt();
        if stop.converged(change, opts.tol) {
            return Ok((Mat::from_fn(n, n, |i, j| cur[i * n + j]), it));
        }
    }
    Err(stop.error(what, opts.max_iter))
}

/// Solves the Lyapunov equation Fᵀ Y + Y F + W = 0 for a Hurwitz F by the
/// sign function of [[F, 0], [W, −Fᵀ]], written as the coupled iteration
/// E ← (E/c + c E⁻¹)/2, V ← (V/c + c E⁻ᵀ V E⁻¹)/2 from (F, W); Y = V_∞/2.
///
/// # Errors
/// A singular iterate (F has an eigenvalue on the imaginary axis) or no
/// convergence.
pub fn lyapunov(f: MatRef<'_, f64>, w: MatRef<'_, f64>, opts: &RiccatiOptions) -> Result<Mat<f64>> {
    let n = f.nrows();
    check_matrix(f, "Lyapunov F", n, n)?;
    check_matrix(w, "Lyapunov W", n, n)?;
    let mut e = f.to_owned();
    let mut v = w.to_owned();
    let mut stop = SignStop::new();
    for _ in 0..opts.max_iter {
        let (inv, log_det) =
            inverse_and_log_det(&e).ok_or_else(|| ControlError::NotStabilisable {
                equation: "CARE",
                reason:
                    "the closed loop of the Newton step has an eigenvalue on the imaginary axis"
                        .into(),
            })?;
        let c = if stop.scale {
            (log_det / n as f64).exp()
        } else {
            1.0
        };
        let e_next = faer::Scale(0.5 / c) * &e + faer::Scale(0.5 * c) * &inv;
        let v_next =
            faer::Scale(0.5 / c) * &v + faer::Scale(0.5 * c) * (inv.transpose() * &v * &inv);
        let change = (&e_next - &e).norm_l2() / e_next.norm_l2().max(f64::MIN_POSITIVE);
        e = e_next;
        v = v_next;
        if stop.converged(change, opts.tol) {
            // sign(F) = −I when F is Hurwitz.
            let defect = (0..n).map(|i| (e[(i, i)] + 1.0).abs()).fold(0.0, f64::max);
            if defect > 1e-6 {
                return Err(ControlError::NotStabilisable {
                    equation: "CARE",
                    reason: format!(
                        "the closed loop of the Newton step is not Hurwitz (sign defect {defect:e})"
                    ),
                });
            }
            let mut y = faer::Scale(0.5) * &v;
            sym_in_place(&mut y);
            return Ok(y);
        }
    }
    Err(stop.error("Lyapunov sign iteration", opts.max_iter))
}

/// Solves the Stein equation Fᵀ Y F − Y + W = 0 for a Schur-stable F by
/// Smith's doubling: Y ← Y + Tᵀ Y T, T ← T² from (W, F).
///
/// # Errors
/// No convergence (F is not Schur stable).
pub fn stein(f: MatRef<'_, f64>, w: MatRef<'_, f64>, opts: &RiccatiOptions) -> Result<Mat<f64>> {
    let n = f.nrows();
    check_matrix(f, "Stein F", n, n)?;
    check_matrix(w, "Stein W", n, n)?;
    let mut t = f.to_owned();
    let mut y = w.to_owned();
    let mut last = f64::INFINITY;
    for _ in 0..opts.max_iter {
        let add = t.transpose() * &y * &t;
        y = &y + &add;
        t = &t * &t;
        let change = add.norm_l2() / y.norm_l2().max(f64::MIN_POSITIVE);
        if !change.is_finite() {
            break;
        }
        if change <= 1e-16 || t.norm_l2() < 1e-300 {
            sym_in_place(&mut y);
            return Ok(y);
        }
        last = change;
    }
    Err(ControlError::NotStabilisable {
        equation: "DARE",
        reason: format!(
            "Smith's doubling of the Stein equation diverged (last change {last:e}): the closed \
             loop is not Schur stable"
        ),
    })
}

/// Solves the CARE Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0 (thesis eq. 3.6) for its
/// stabilising solution.
///
/// # Errors
/// [`ControlError::Dimension`], [`ControlError::NonFinite`], R not positive
/// definite, Q not positive semi-definite, [`ControlError::NotStabilisable`],
/// [`ControlError::NotConverged`] or [`ControlError::Residual`].
pub fn care(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    opts.validate()?;
    let c = check_inputs(a, b, q, r)?;
    let n = c.a.nrows();
    // Balance the Hamiltonian's blocks: with X = s X̃ the equation becomes
    // Aᵀ X̃ + X̃ A − X̃ (s G) X̃ + Q/s = 0; s = √(‖Q‖/‖G‖) equalises ‖sG‖ and ‖Q/s‖.
    let (gn, qn) = (c.g.norm_l2(), c.q.norm_l2());
    let s = if gn > 0.0 && qn > 0.0 {
        (qn / gn).sqrt()
    } else {
        1.0
    };
    let h = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => c.a[(i, j)],
        (true, false) => -s * c.g[(i, j - n)],
        (false, true) => -c.q[(i - n, j)] / s,
        (false, false) => -c.a[(j - n, i - n)],
    });
    let (w, iterations) = sign_iteration(h, opts, "CARE sign iteration")?;
    // [W12; W22 + I] X = −[W11 + I; W21]
    let lhs = Mat::from_fn(2 * n, n, |i, j| {
        let v = w[(i, n + j)];
        if i >= n && i - n == j { v + 1.0 } else { v }
    });
    let rhs = Mat::from_fn(2 * n, n, |i, j| {
        let v = w[(i, j)];
        -(if i == j { v + 1.0 } else { v })
    });
    let qr = lhs.qr();
    let rfac = qr.thin_R();
    let (rmax, rmin) = (0..n).fold((0.0_f64, f64::INFINITY), |(mx, mn), i| {
        let d = rfac[(i, i)].abs();
        (mx.max(d), mn.min(d))
    });
    if !(rmin > 1e-13 * rmax) {
        return Err(ControlError::NotStabilisable {
            equation: "CARE",
            reason: format!(
                "the stable invariant subspace of the Hamiltonian is not the graph of a matrix \
                 (conditioning {:e})",
                rmin / rmax
            ),
        });
    }
    let mut x = faer::Scale(s) * qr.solve_lstsq(&rhs);
    sym_in_place(&mut x);
    if !all_finite(&x) {
        return Err(ControlError::NotStabilisable {
            equation: "CARE",
            reason: "the sign function gave a non-finite solution".into(),
        });
    }
    let (mut res, mut rel) = care_residual(&c, &x);
    let mut refinements = 0;
    while refinements < opts.max_refine && rel > opts.refine_below {
        let f = &c.a - &c.g * &x;
        let Ok(delta) = lyapunov(f.as_ref(), res.as_ref(), opts) else {
            break;
        };
        let x_next = &x + &delta;
        let (res_next, rel_next) = care_residual(&c, &x_next);
        if !(rel_next < rel) {
            break;
        }
        x = x_next;
        res = res_next;
        rel = rel_next;
        refinements += 1;
    }
    let gain = &c.rinv_bt * &x;
    let f = &c.a - &c.b * &gain;
    if opts.check_stability {
        let (sign, _) = sign_iteration(f.clone(), opts, "sign of the closed loop A − BK")?;
        let defect = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| (sign[(i, j)] + if i == j { 1.0 } else { 0.0 }).abs())
            .fold(0.0, f64::max);
        if !(defect < 1e-6) {
            return Err(ControlError::NotStabilisable {
                equation: "CARE",
                reason: format!(
                    "the closed loop A − BK is not Hurwitz (its sign function differs from −I by {defect:e})"
                ),
            });
        }
    }
    let closed_loop = if opts.report_spectrum {
        let abscissa = spectral_abscissa(&f, "CARE")?;
        if !(abscissa < 0.0) {
            return Err(ControlError::NotStabilisable {
                equation: "CARE",
                reason: format!(
                    "the closed loop A − BK has an eigenvalue with Re λ = {abscissa:e}"
                ),
            });
        }
        Some(abscissa)
    } else {
        None
    };
    if !(rel <= opts.accept_residual) {
        return Err(ControlError::Residual {
            equation: "CARE",
            residual: rel,
            bound: opts.accept_residual,
        });
    }
    Ok(RiccatiSolution {
        x,
        gain,
        residual: rel,
        iterations,
        refinements,
        closed_loop,
    })
}

/// The DARE terms: residual, relative residual and gain K.
fn dare_residual(c: &Checked, x: &Mat<f64>) -> Result<(Mat<f64>, f64, Mat<f64>)> {
    let xa = x * &c.a;
    let atxa = c.a.transpose() * &xa;
    let btxa = c.b.transpose() * &xa;
    let s = &c.r + c.b.transpose() * x * &c.b;
    let llt = s
        .llt(Side::Lower)
        .map_err(|_| ControlError::NotPositiveDefinite {
            what: "R + Bᵀ X B".into(),
            min_eigenvalue: 0.0,
        })?;
    let k = faer::linalg::solvers::Solve::solve(&llt, &btxa);
    let corr = btxa.transpose() * &k;
    let res = &atxa - x - &corr + &c.q;
    let scale = atxa.norm_l2() + x.norm_l2() + corr.norm_l2() + c.q.norm_l2();
    let rel = res.norm_l2() / scale.max(f64::MIN_POSITIVE);
    Ok((res, rel, k))
}

/// Solves the DARE Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0 for its
/// stabilising solution.
///
/// # Errors
/// As [`care`].
pub fn dare(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    opts.validate()?;
    let c = check_inputs(a, b, q, r)?;
    let n = c.a.nrows();
    let eye = Mat::<f64>::identity(n, n);
    let (mut ak, mut gk, mut hk) = (c.a.clone(), c.g.clone(), c.q.clone());
    let mut iterations = 0;
    let mut last = f64::INFINITY;
    loop {
        iterations += 1;
        if iterations > opts.max_iter {
            return Err(ControlError::NotConverged {
                what: "DARE doubling".into(),
                iterations: opts.max_iter,
                last_change: last,
            });
        }
        let w = &eye + &gk * &hk;
        let lu = w.partial_piv_lu();
        let winv_a = faer::linalg::solvers::Solve::solve(&lu, &ak);
        let winv_g = faer::linalg::solvers::Solve::solve(&lu, &gk);
        let h_next = &hk + ak.transpose() * &hk * &winv_a;
        let g_next = &gk + &ak * &winv_g * ak.transpose();
        let a_next = &ak * &winv_a;
        if !all_finite(&h_next) || !all_finite(&a_next) {
            return Err(ControlError::NotStabilisable {
                equation: "DARE",
                reason: format!("the doubling iteration diverged at step {iterations}"),
            });
        }
        let change = (&h_next - &hk).norm_l2() / h_next.norm_l2().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        sym_in_place(&mut gk);
        sym_in_place(&mut hk);
        if change <= opts.tol || ak.norm_l2() <= opts.tol * 1e-3 {
            break;
        }
        last = change;
    }
    let mut x = hk;
    let (mut res, mut rel, mut k) = dare_residual(&c, &x)?;
    let mut refinements = 0;
    while refinements < opts.max_refine && rel > opts.refine_below {
        let f = &c.a - &c.b * &k;
        let Ok(delta) = stein(f.as_ref(), res.as_ref(), opts) else {
            break;
        };
        let x_next = &x + &delta;
        let Ok((res_next, rel_next, k_next)) = dare_residual(&c, &x_next) else {
            break;
        };
        if !(rel_next < rel) {
            break;
        }
        x = x_next;
        res = res_next;
        rel = rel_next;
        k = k_next;
        refinements += 1;
    }
    let closed_loop = if opts.check_stability || opts.report_spectrum {
        let f = &c.a - &c.b * &k;
        let radius = spectral_radius(&f, "DARE")?;
        if !(radius < 1.0) {
            return Err(ControlError::NotStabilisable {
                equation: "DARE",
                reason: format!("the closed loop A − BK has spectral radius {radius:e} ≥ 1"),
            });
        }
        Some(radius)
    } else {
        None
    };
    if !(rel <= opts.accept_residual) {
        return Err(ControlError::Residual {
            equation: "DARE",
            residual: rel,
            bound: opts.accept_residual,
        });
    }
    Ok(RiccatiSolution {
        x,
        gain: k,
        residual: rel,
        iterations,
        refinements,
        closed_loop,
    })
}

/// The eigenvalues of a real square matrix as (re, im) pairs.
///
/// # Errors
/// The eigenvalue iteration of faer did not converge.
pub fn eigenvalues(m: &Mat<f64>, what: &str) -> Result<Vec<(f64, f64)>> {
    let ev = m.eigenvalues().map_err(|_| ControlError::NotConverged {
        what: format!("eigenvalues of the {what} closed loop"),
        iterations: 0,
        last_change: f64::INFINITY,
    })?;
    Ok(ev.iter().map(|z| (z.re, z.im)).collect())
}

/// max Re λ.
fn spectral_abscissa(m: &Mat<f64>, what: &str) -> Result<f64> {
    Ok(eigenvalues(m, what)?
        .iter()
        .map(|z| z.0)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// max |λ|.
fn spectral_radius(m: &Mat<f64>, what: &str) -> Result<f64> {
    Ok(eigenvalues(m, what)?
        .iter()
        .map(|z| z.0.hypot(z.1))
        .fold(0.0, f64::max))
}

/// Zero-order-hold discretisation of ẋ = A x + B u over a step `dt`:
/// A_d = e^{A dt}, B_d = ∫₀^dt e^{Aτ} dτ B, both read from the exponential of
/// the block matrix [[A, B], [0, 0]] dt.
///
/// # Errors
/// Wrong shapes, non-finite entries or a non-positive `dt`.
pub fn discretize(a: MatRef<'_, f64>, b: MatRef<'_, f64>, dt: f64) -> Result<(Mat<f64>, Mat<f64>)> {
    let (n, m) = (a.nrows(), b.ncols());
    check_matrix(a, "A", n, n)?;
    check_matrix(b, "B", n, m)?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(ControlError::InvalidParameter {
            name: "dt",
            value: dt.to_string(),
            reason: "the time step must be positive and finite",
        });
    }
    let big = Mat::from_fn(n + m, n + m, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)] * dt,
        (true, false) => b[(i, j - n)] * dt,
        _ => 0.0,
    });
    let e = expm(&big);
    let ad = Mat::from_fn(n, n, |i, j| e[(i, j)]);
    let bd = Mat::from_fn(n, m, |i, j| e[(i, n + j)]);
    Ok((ad, bd))
}

/// The matrix exponential by scaling and squaring of a degree-18 Taylor
/// polynomial, with the scaled matrix of 1-norm ≤ 1/2 (truncation error below
/// 2⁻¹⁹/19! relative, far below round-off).
pub fn expm(m: &Mat<f64>) -> Mat<f64> {
    let n = m.nrows();
    let norm1 = (0..n)
        .map(|j| (0..n).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = if norm1 > 0.5 {
        (norm1 / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scaled = faer::Scale(0.5_f64.powi(squarings)) * m;
    // Horner: I + X (I + X/2 (I + X/3 (…)))
    let eye = Mat::<f64>::identity(n, n);
    let mut acc = eye.clone();
    for k in (1..=18).rev() {
        acc = &eye + faer::Scale(1.0 / k as f64) * (&scaled * &acc);
    }
    for _ in 0..squarings {
        acc = &acc * &acc;
    }
    acc
}

//! Covariance-weighted inverse kinematics (beyond the thesis: §6.2.1
//! "covariance weighted inverse kinematics").
//!
//! The task error of a configuration q is the tangent vector ξ(q) =
//! Log_{x*} x(q) of its tip pose at the target x* on R³ × Quat, and the cost
//! is its squared Mahalanobis norm ½ ξᵀ W ξ with W = Σ⁻¹ a precision matrix in
//! the tangent space at the target — the precision of a Gaussian from GMR,
//! say. Directions the demonstrations left free (low precision) are then
//! traded for the ones they held tight.
//!
//! Each iteration is a damped (Levenberg–Marquardt) Gauss–Newton step
//! Δq = (J_ξᵀ W J_ξ + λ I)⁻¹ J_ξᵀ W (−ξ), with the exact Jacobian of ξ: the
//! tangent Jacobian J_T mapped through the inverse right Jacobian of the
//! rotation log, J_ξ = diag(I, J_r⁻¹(2 ξ_β)) J_T. λ falls after a step that
//! lowers the cost and rises after one that does not. Steps are limited in
//! size and clamped into the joint limits. A secondary objective moves the
//! configuration toward a rest posture through the damped null-space
//! projector N = I − (J_ξᵀ W J_ξ + λ I)⁻¹ J_ξᵀ W J_ξ, and is kept only when it
//! does not raise the task cost. From a start that gets stuck (a joint-limit
//! corner, a singularity) the solver restarts from deterministic
//! quasi-random configurations (a Halton sequence within the limits).

use riepbd_manifold_core::InputError;
use riepbd_manifold_core::linalg::cholesky;
use riepbd_manifold_core::rotation::cross;

use crate::tangent::{Jacobian, PoseTangent};
use crate::{Chain, KinematicsError, Limits, MultiChain, Pose};

/// Target poses (one per end effector) with the precision of each tangent
/// direction of (R³ × Quat)^k.
#[derive(Debug, Clone, PartialEq)]
pub struct IkTarget {
    poses: Vec<Pose>,
    /// 6k × 6k, row-major.
    precision: Vec<f64>,
}

impl IkTarget {
    /// The target pose with unit precision (plain least squares, metres and
    /// half-radians alike).
    #[must_use]
    pub fn new(pose: Pose) -> Self {
        Self::unit(vec![pose])
    }

    /// Several target poses (one per chain of a [`MultiChain`]) with unit
    /// precision.
    #[must_use]
    pub fn unit(poses: Vec<Pose>) -> Self {
        let m = 6 * poses.len();
        let mut precision = vec![0.0; m * m];
        for i in 0..m {
            precision[(m + 1) * i] = 1.0;
        }
        Self { poses, precision }
    }

    /// The target with precision W = Σ⁻¹ (6 × 6 row-major, symmetric positive
    /// semi-definite, in the tangent coordinates (p, β) at the target pose).
    ///
    /// # Errors
    /// [`KinematicsError::Input`] for a wrong size or a non-finite entry, or
    /// [`KinematicsError::InvalidWeight`] (asymmetric, or negative in some
    /// direction).
    pub fn with_precision(pose: Pose, precision: &[f64]) -> Result<Self, KinematicsError> {
        Self::multi_with_precision(vec![pose], precision)
    }

    /// Several target poses with a joint precision W (6k × 6k row-major, in
    /// the tangent coordinates (p₁, β₁, …, p_k, β_k) at the targets): a
    /// coupled W, such as the precision of a bimanual synergy, trades the
    /// poses of the arms against each other.
    ///
    /// # Errors
    /// As [`IkTarget::with_precision`].
    pub fn multi_with_precision(
        poses: Vec<Pose>,
        precision: &[f64],
    ) -> Result<Self, KinematicsError> {
        let m = 6 * poses.len();
        check_matrix(
            "precision matrix (6k × 6k)",
            "precision matrix",
            precision,
            m,
        )?;
        let w = precision.to_vec();
        let scale = (0..m).map(|i| w[(m + 1) * i].abs()).fold(0.0, f64::max);
        for i in 0..m {
            for j in 0..i {
                let d = (w[m * i + j] - w[m * j + i]).abs();
                if d > 1e-9 * scale.max(1e-300) {
                    return Err(KinematicsError::InvalidWeight {
                        what: "precision matrix",
                        reason: format!("entries ({i}, {j}) and ({j}, {i}) differ by {d:e}"),
                    });
                }
            }
        }
        // Semi-definite: the Cholesky factorisation of W + εI succeeds.
        let mut a = w.clone();
        for i in 0..m {
            a[(m + 1) * i] += 1e-12 * scale.max(1e-300);
        }
        let mut l = vec![0.0; m * m];
        if let Err((pivot, _)) = cholesky::factor_kernel(&a, m, &mut l, 0.0) {
            return Err(KinematicsError::InvalidWeight {
                what: "precision matrix",
                reason: format!("it is negative in a direction (Cholesky pivot {pivot})"),
            });
        }
        Ok(Self {
            poses,
            precision: w,
        })
    }

    /// The target with precision Σ⁻¹ of a covariance Σ (6 × 6, SPD).
    ///
    /// # Errors
    /// As [`IkTarget::with_precision`]; [`KinematicsError::InvalidWeight`] when
    /// Σ is not positive definite.
    pub fn with_covariance(pose: Pose, covariance: &[f64]) -> Result<Self, KinematicsError> {
        Self::multi_with_covariance(vec![pose], covariance)
    }

    /// Several target poses with the precision Σ⁻¹ of a joint covariance Σ
    /// (6k × 6k, SPD), e.g. the GMR output of a bimanual skill.
    ///
    /// # Errors
    /// As [`IkTarget::with_covariance`].
    pub fn multi_with_covariance(
        poses: Vec<Pose>,
        covariance: &[f64],
    ) -> Result<Self, KinematicsError> {
        let m = 6 * poses.len();
        check_matrix(
            "covariance matrix (6k × 6k)",
            "covariance matrix",
            covariance,
            m,
        )?;
        let mut l = vec![0.0; m * m];
        cholesky::factor_kernel(covariance, m, &mut l, 0.0).map_err(|(pivot, _)| {
            KinematicsError::InvalidWeight {
                what: "covariance matrix",
                reason: format!("it is not positive definite (Cholesky pivot {pivot})"),
            }
        })?;
        let mut inv = vec![0.0; m * m];
        let mut e = vec![0.0; m];
        for c in 0..m {
            e.iter_mut().for_each(|x| *x = 0.0);
            e[c] = 1.0;
            cholesky::solve_in_place(&l, m, &mut e);
            for r in 0..m {
                inv[m * r + c] = e[r];
            }
        }
        // Symmetrise the rounding.
        for i in 0..m {
            for j in 0..i {
                let avg = 0.5 * (inv[m * i + j] + inv[m * j + i]);
                inv[m * i + j] = avg;
                inv[m * j + i] = avg;
            }
        }
        Self::multi_with_precision(poses, &inv)
    }

    /// The target poses.
    #[must_use]
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// The precision W (6k × 6k), row-major.
    #[must_use]
    pub fn precision(&self) -> &[f64] {
        &self.precision
    }

    /// The task error ξ = (Log_{x*_b} x_b)_b of poses and its cost ½ ξᵀ W ξ.
    fn error(&self, xs: &[Pose], xi: &mut [f64]) -> f64 {
        for (b, (t, x)) in self.poses.iter().zip(xs).enumerate() {
            xi[6 * b..6 * b + 6].copy_from_slice(&t.log(x));
        }
        let m = xi.len();
        0.5 * (0..m)
            .map(|i| {
                xi[i]
                    * (0..m)
                        .map(|j| self.precision[m * i + j] * xi[j])
                        .sum::<f64>()
            })
            .sum::<f64>()
    }
}

/// An m × m matrix of finite numbers.
fn check_matrix(
    shape: &'static str,
    what: &'static str,
    a: &[f64],
    m: usize,
) -> Result<(), KinematicsError> {
    InputError::check_len(|| shape.into(), m * m, a.len())?;
    InputError::check_finite(a, || what.into())?;
    Ok(())
}

/// What the solver needs of a kinematic system: a [`Chain`] or a
/// [`MultiChain`].
trait System {
    fn dof(&self) -> usize;
    fn tips(&self) -> usize;
    /// The joint range [start, end) driving each tip.
    fn blocks(&self) -> Vec<(usize, usize)>;
    fn limits(&self) -> Vec<Limits>;
    fn check(&self, q: &[f64]) -> Result<(), KinematicsError>;
    fn poses(&self, q: &[f64], out: &mut Vec<Pose>) -> Result<(), KinematicsError>;
    fn jacobian(
        &self,
        q: &[f64],
        j: &mut Jacobian<PoseTangent>,
        poses: &mut Vec<Pose>,
    ) -> Result<(), KinematicsError>;
}

impl System for Chain {
    fn dof(&self) -> usize {
        Chain::dof(self)
    }
    fn tips(&self) -> usize {
        1
    }
    fn blocks(&self) -> Vec<(usize, usize)> {
        vec![(0, Chain::dof(self))]
    }
    fn limits(&self) -> Vec<Limits> {
        Chain::limits(self).to_vec()
    }
    fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        self.check_configuration(q)
    }
    fn poses(&self, q: &[f64], out: &mut Vec<Pose>) -> Result<(), KinematicsError> {
        out.clear();
        out.push(self.pose(q)?);
        Ok(())
    }
    fn jacobian(
        &self,
        q: &[f64],
        j: &mut Jacobian<PoseTangent>,
        poses: &mut Vec<Pose>,
    ) -> Result<(), KinematicsError> {
        poses.clear();
        poses.push(self.tangent_jacobian_into(q, j)?);
        Ok(())
    }
}

impl System for MultiChain {
    fn dof(&self) -> usize {
        MultiChain::dof(self)
    }
    fn tips(&self) -> usize {
        self.chains().len()
    }
    fn blocks(&self) -> Vec<(usize, usize)> {
        let mut start = 0;
        self.chains()
            .iter()
            .map(|c| {
                start += c.dof();
                (start - c.dof(), start)
            })
            .collect()
    }
    fn limits(&self) -> Vec<Limits> {
        self.chains()
            .iter()
            .flat_map(|c| c.limits().iter().copied())
            .collect()
    }
    fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        MultiChain::check(self, q)
    }
    fn poses(&self, q: &[f64], out: &mut Vec<Pose>) -> Result<(), KinematicsError> {
        *out = MultiChain::poses(self, q)?;
        Ok(())
    }
    fn jacobian(
        &self,
        q: &[f64],
        j: &mut Jacobian<PoseTangent>,
        poses: &mut Vec<Pose>,
    ) -> Result<(), KinematicsError> {
        self.tangent_jacobian_into(q, j, poses)
    }
}

fn clamp(limits: &[Limits], q: &[f64]) -> Vec<f64> {
    q.iter()
        .zip(limits)
        .map(|(&x, l)| x.clamp(l.lower, l.upper))
        .collect()
}

/// A secondary objective: move toward a rest configuration inside the null
/// space of the task, z = gain · (q_rest − q) per iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct RestPosture {
    /// The preferred configuration.
    pub rest: Vec<f64>,
    /// The fraction of the way toward it asked for per iteration (0, 1].
    pub gain: f64,
}

impl RestPosture {
    /// The objective of moving toward `rest` by the fraction `gain` per
    /// iteration.
    #[must_use]
    pub fn new(rest: Vec<f64>, gain: f64) -> Self {
        Self { rest, gain }
    }
}

/// Options of [`solve`]: `IkOptions::new().restarts(2).tolerance(1e-10)`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct IkOptions {
    /// Iteration cap per attempt.
    pub max_iterations: usize,
    /// Stop when the weighted error √(ξᵀ W ξ) is at most this.
    pub tolerance: f64,
    /// The starting damping λ.
    pub initial_damping: f64,
    /// Largest change of one joint in one step (rad or m).
    pub max_step: f64,
    /// Restarts from quasi-random configurations after a failed attempt.
    pub restarts: usize,
    /// An optional null-space objective.
    pub rest_posture: Option<RestPosture>,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-9,
            initial_damping: 1e-3,
            max_step: 0.5,
            restarts: 20,
            rest_posture: None,
        }
    }
}

impl IkOptions {
    /// The default options (the same as [`Default::default`]).
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Checks the ranges: a positive, finite tolerance, initial damping and
    /// step limit, and a rest posture of finite numbers with its gain in
    /// (0, 1]. Its length is checked against the chain by the solvers.
    ///
    /// # Errors
    /// [`KinematicsError::Input`] naming the option.
    pub fn validate(&self) -> Result<(), KinematicsError> {
        let positive = |name, value: f64| {
            if value > 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(InputError::invalid(
                    name,
                    value,
                    "must be positive and finite",
                ))
            }
        };
        positive("IkOptions::tolerance", self.tolerance)?;
        positive("IkOptions::initial_damping", self.initial_damping)?;
        positive("IkOptions::max_step", self.max_step)?;
        if let Some(r) = &self.rest_posture {
            InputError::check_finite(&r.rest, || "rest posture".into())?;
            if !(r.gain > 0.0 && r.gain <= 1.0) {
                return Err(InputError::invalid(
                    "IkOptions::rest_posture.gain",
                    r.gain,
                    "must be in (0, 1]",
                )
                .into());
            }
        }
        Ok(())
    }

    /// The checked form of these options: `self` if
    /// [`validate`](Self::validate) accepts it, so that
    /// `IkOptions::new().tolerance(t).check()?` fails where the options are
    /// written.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self, KinematicsError> {
        self.validate()?;
        Ok(self)
    }
}

riepbd_manifold_core::option_setters!(setters IkOptions {
    max_iterations: usize,
    tolerance: f64,
    initial_damping: f64,
    max_step: f64,
    restarts: usize,
    rest_posture: Option<RestPosture>,
});

/// The result of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// The configuration found (within the joint limits).
    pub q: Vec<f64>,
    /// Iterations of the successful attempt (for several chains, plus those
    /// of the per-chain seeds).
    pub iterations: usize,
    /// Restarts used before it (for several chains, summed over the seeds too).
    pub restarts: usize,
    /// The remaining task error Log_{x*} x(q) (6 numbers per end effector).
    pub error: Vec<f64>,
    /// Its weighted norm √(ξᵀ W ξ).
    pub weighted_error: f64,
    /// Whether the weighted error reached the tolerance.
    pub converged: bool,
}

/// Solves x(q) = x* for the chain's tip from the start `q0`, weighting the
/// task error by the target's precision (see the module documentation).
///
/// # Errors
/// [`KinematicsError::Input`] for a bad start, rest posture or a target with
/// another number of poses than tips, and for options out of range, and
/// [`KinematicsError::IkNotConverged`] with the best error reached when no
/// attempt converged.
pub fn solve(
    chain: &Chain,
    target: &IkTarget,
    q0: &[f64],
    options: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    converged(solve_system(chain, target, q0, options)?, options)
}

/// [`solve`], returning the best attempt (`converged == false`) instead of
/// an error when no attempt reaches the tolerance, e.g. for a target out of
/// reach, where the precision decides which directions are matched best.
///
/// # Errors
/// As [`solve`], except [`KinematicsError::IkNotConverged`].
pub fn solve_best(
    chain: &Chain,
    target: &IkTarget,
    q0: &[f64],
    options: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    solve_system(chain, target, q0, options)
}

/// [`solve`] for several chains at once (one target pose per chain, e.g.
/// Baxter's two hands), with a joint 6k × 6k precision that may couple them.
///
/// # Errors
/// As [`solve`].
pub fn solve_multi(
    chains: &MultiChain,
    target: &IkTarget,
    q0: &[f64],
    options: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    converged(solve_multi_best(chains, target, q0, options)?, options)
}

/// [`solve_best`] for several chains at once.
///
/// # Errors
/// As [`solve_best`].
///
/// Each chain is first solved alone for its own target pose (unit
/// precision, from its part of `q0`); the joint solve with the full precision
/// then starts there. So restarts are spent per arm, where a stuck arm does
/// not throw away the other's solution, and for reachable targets the
/// coupled precision only has to confirm a zero error.
pub fn solve_multi_best(
    chains: &MultiChain,
    target: &IkTarget,
    q0: &[f64],
    options: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    System::check(chains, q0)?;
    check_options(chains, options)?;
    if target.poses.len() != chains.chains().len() {
        return Err(InputError::Shape {
            what: "target poses (one per chain)".into(),
            expected: chains.chains().len(),
            got: target.poses.len(),
        }
        .into());
    }
    let alone = options.clone().rest_posture(None);
    let mut seed = q0.to_vec();
    let (mut iterations, mut restarts) = (0, 0);
    let blocks = chains.blocks();
    for ((chain, &(lo, hi)), pose) in chains.chains().iter().zip(&blocks).zip(&target.poses) {
        let part = solve_system(chain, &IkTarget::new(*pose), &q0[lo..hi], &alone)?;
        seed[lo..hi].copy_from_slice(&part.q);
        iterations += part.iterations;
        restarts += part.restarts;
    }
    let mut sol = solve_system(chains, target, &seed, options)?;
    // Report the work of the per-chain seeds too.
    sol.iterations += iterations;
    sol.restarts += restarts;
    Ok(sol)
}

fn converged(best: IkSolution, options: &IkOptions) -> Result<IkSolution, KinematicsError> {
    if best.converged {
        return Ok(best);
    }
    Err(KinematicsError::IkNotConverged {
        iterations: best.iterations,
        restarts: options.restarts,
        error: best.weighted_error,
        tolerance: options.tolerance,
    })
}

fn solve_system<S: System>(
    system: &S,
    target: &IkTarget,
    q0: &[f64],
    options: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    system.check(q0)?;
    check_options(system, options)?;
    if target.poses.len() != system.tips() {
        return Err(InputError::Shape {
            what: "target poses (one per chain)".into(),
            expected: system.tips(),
            got: target.poses.len(),
        }
        .into());
    }
    let limits = system.limits();
    let mut best: Option<IkSolution> = None;
    for attempt in 0..=options.restarts {
        let start = if attempt == 0 {
            clamp(&limits, q0)
        } else {
            halton_configuration(&limits, attempt)
        };
        let mut sol = attempt_from(system, &limits, target, start, options)?;
        sol.restarts = attempt;
        if sol.weighted_error <= options.tolerance {
            sol.converged = true;
            return Ok(sol);
        }
        if best
            .as_ref()
            .is_none_or(|b| sol.weighted_error < b.weighted_error)
        {
            best = Some(sol);
        }
    }
    // The loop runs at least once, so there is a best attempt.
    best.ok_or(KinematicsError::IkNotConverged {
        iterations: 0,
        restarts: 0,
        error: f64::INFINITY,
        tolerance: options.tolerance,
    })
}

/// The options' ranges, and the rest posture's length against the system.
fn check_options<S: System>(system: &S, o: &IkOptions) -> Result<(), KinematicsError> {
    o.validate()?;
    if let Some(r) = &o.rest_posture {
        InputError::check_len(|| "rest posture".into(), system.dof(), r.rest.len())?;
    }
    Ok(())
}

/// The n-th point of the Halton sequence mapped into the joint limits.
fn halton_configuration(limits: &[Limits], index: usize) -> Vec<f64> {
    const PRIMES: [usize; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];
    limits
        .iter()
        .enumerate()
        .map(|(j, l)| {
            let base = PRIMES[j % PRIMES.len()];
            let (mut f, mut r, mut i) = (1.0, 0.0, index + 1 + j / PRIMES.len());
            while i > 0 {
                f /= base as f64;
                r += f * (i % base) as f64;
                i /= base;
            }
            let (lo, hi) = l.sampling_range();
            lo + (hi - lo) * r
        })
        .collect()
}

/// The inverse right Jacobian of the SO(3) log at the rotation vector φ:
/// Log(Exp(φ) Exp(δ)) ≈ φ + J_r⁻¹(φ) δ, with
/// J_r⁻¹ = I + ½ [φ]× + (1/θ² − (1 + cos θ) / (2 θ sin θ)) [φ]×².
fn apply_inverse_right_jacobian(phi: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    let theta2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2];
    let theta = theta2.sqrt();
    let c = if theta < 1e-4 {
        1.0 / 12.0 + theta2 / 720.0
    } else if theta > std::f64::consts::PI - 1e-6 {
        // At a half turn the log is not differentiable; the first-order part
        // is still a descent direction.
        0.0
    } else {
        1.0 / theta2 - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
    };
    let pv = cross(phi, v);
    let ppv = cross(phi, &pv);
    [
        v[0] + 0.5 * pv[0] + c * ppv[0],
        v[1] + 0.5 * pv[1] + c * ppv[1],
        v[2] + 0.5 * pv[2] + c * ppv[2],
    ]
}

/// Weighted task error allowed while the rest posture is being approached;
/// the final task-only iterations then bring it below the tolerance.
const POSTURE_BAND: f64 = 1e-3;

fn attempt_from<S: System>(
    system: &S,
    limits: &[Limits],
    target: &IkTarget,
    q: Vec<f64>,
    o: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    match &o.rest_posture {
        None => iterate(system, limits, target, q, o, None),
        Some(rest) => {
            // Approach the rest posture inside the null space, then polish
            // the task alone (minimum-norm steps that keep the posture).
            let moved = iterate(system, limits, target, q, o, Some(rest))?;
            let mut polished = iterate(system, limits, target, moved.q, o, None)?;
            polished.iterations += moved.iterations;
            Ok(polished)
        }
    }
}

/// The cost ½ ξᵀ W ξ at q, with ξ written into `xi`.
fn cost_at<S: System>(
    system: &S,
    target: &IkTarget,
    q: &[f64],
    poses: &mut Vec<Pose>,
    xi: &mut [f64],
) -> Result<f64, KinematicsError> {
    system.poses(q, poses)?;
    Ok(target.error(poses, xi))
}

fn iterate<S: System>(
    system: &S,
    limits: &[Limits],
    target: &IkTarget,
    mut q: Vec<f64>,
    o: &IkOptions,
    rest: Option<&RestPosture>,
) -> Result<IkSolution, KinematicsError> {
    let n = system.dof();
    let m = 6 * system.tips();
    let w = &target.precision;
    let band = 0.5 * POSTURE_BAND * POSTURE_BAND;
    let mut lambda = o.initial_damping;
    let mut jt = Jacobian::zeros(m, n);
    let mut poses = Vec::with_capacity(system.tips());
    system.jacobian(&q, &mut jt, &mut poses)?;
    let mut xi = vec![0.0; m];
    let mut trial_xi = vec![0.0; m];
    let mut cost = target.error(&poses, &mut xi);
    let mut jx = vec![0.0; m * n];
    let mut wj = vec![0.0; m * n];
    let mut a = vec![0.0; n * n];
    let mut l = vec![0.0; n * n];
    let mut jtwj = vec![0.0; n * n];
    let mut rhs = vec![0.0; n];
    let mut iterations = 0;
    while iterations < o.max_iterations {
        if rest.is_none() && (2.0 * cost).sqrt() <= o.tolerance {
            break;
        }
        iterations += 1;
        // J_ξ = diag(I, J_r⁻¹(2 ξ_β), …) J_T, one block per end effector.
        for blk in 0..system.tips() {
            let r0 = 6 * blk;
            let phi = [2.0 * xi[r0 + 3], 2.0 * xi[r0 + 4], 2.0 * xi[r0 + 5]];
            for c in 0..n {
                for r in 0..3 {
                    jx[(r0 + r) * n + c] = jt.get(r0 + r, c);
                }
                let v = [jt.get(r0 + 3, c), jt.get(r0 + 4, c), jt.get(r0 + 5, c)];
                let col = apply_inverse_right_jacobian(&phi, &v);
                for r in 0..3 {
                    jx[(r0 + 3 + r) * n + c] = col[r];
                }
            }
        }
        // Joints at a limit that the descent direction −J_ξᵀ W ξ (or the
        // rest posture) pushes outward sit this step out: their columns are
        // dropped, so the others are not held back by a step that clamping
        // would cut, and the null space is that of the joints free to move.
        let wxi: Vec<f64> = (0..m)
            .map(|r| (0..m).map(|k| w[m * r + k] * xi[k]).sum())
            .collect();
        let mut z: Vec<f64> = match rest {
            Some(rp) => (0..n).map(|i| rp.gain * (rp.rest[i] - q[i])).collect(),
            None => vec![0.0; n],
        };
        for c in 0..n {
            let descent = -(0..m).map(|k| jx[k * n + c] * wxi[k]).sum::<f64>();
            let l = &limits[c];
            let outward = |d: f64| (q[c] <= l.lower && d < 0.0) || (q[c] >= l.upper && d > 0.0);
            if outward(descent) || outward(z[c]) {
                for k in 0..m {
                    jx[k * n + c] = 0.0;
                }
                z[c] = 0.0;
            }
        }
        // W J_ξ, J_ξᵀ W J_ξ and the right-hand side −J_ξᵀ W ξ.
        for r in 0..m {
            for c in 0..n {
                wj[r * n + c] = (0..m).map(|k| w[m * r + k] * jx[k * n + c]).sum();
            }
        }
        for i in 0..n {
            for j in 0..n {
                jtwj[i * n + j] = (0..m).map(|k| jx[k * n + i] * wj[k * n + j]).sum();
            }
            rhs[i] = -(0..m).map(|k| wj[k * n + i] * xi[k]).sum::<f64>();
        }
        let mut accepted = false;
        let mut settled = false;
        while !accepted && lambda < 1e12 {
            a.copy_from_slice(&jtwj);
            for i in 0..n {
                a[i * n + i] += lambda;
            }
            if cholesky::factor_kernel(&a, n, &mut l, 0.0).is_err() {
                lambda *= 10.0;
                continue;
            }
            let mut step = rhs.clone();
            cholesky::solve_in_place(&l, n, &mut step);
            limit_step(&mut step, o.max_step);
            if rest.is_some() {
                // N z = z − A⁻¹ J_ξᵀ W J_ξ z, backtracked until the task error
                // stays within the band.
                let mut y: Vec<f64> = (0..n)
                    .map(|i| (0..n).map(|j| jtwj[i * n + j] * z[j]).sum())
                    .collect();
                cholesky::solve_in_place(&l, n, &mut y);
                let mut nz: Vec<f64> = z.iter().zip(&y).map(|(a, b)| a - b).collect();
                limit_step(&mut nz, o.max_step);
                let mut alpha = 1.0;
                for _ in 0..8 {
                    let combined: Vec<f64> =
                        (0..n).map(|i| q[i] + step[i] + alpha * nz[i]).collect();
                    let trial = clamp(limits, &combined);
                    let tc = cost_at(system, target, &trial, &mut poses, &mut trial_xi)?;
                    if tc <= cost.max(band) {
                        let moved = trial
                            .iter()
                            .zip(&q)
                            .map(|(a, b)| (a - b).abs())
                            .fold(0.0, f64::max);
                        settled = moved < 1e-10;
                        q = trial;
                        std::mem::swap(&mut xi, &mut trial_xi);
                        cost = tc;
                        accepted = true;
                        break;
                    }
                    alpha *= 0.5;
                }
                if accepted {
                    lambda = (lambda / 3.0).max(1e-12);
                    break;
                }
            }
            let trial = clamp(limits, &add(&q, &step));
            let tc = cost_at(system, target, &trial, &mut poses, &mut trial_xi)?;
            if tc < cost {
                q = trial;
                std::mem::swap(&mut xi, &mut trial_xi);
                cost = tc;
                lambda = (lambda / 3.0).max(1e-12);
                accepted = true;
            } else {
                lambda *= 4.0;
            }
        }
        if !accepted || settled {
            break;
        }
        system.jacobian(&q, &mut jt, &mut poses)?;
    }
    Ok(IkSolution {
        q,
        iterations,
        restarts: 0,
        error: xi,
        weighted_error: (2.0 * cost).sqrt(),
        converged: false,
    })
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

fn limit_step(step: &mut [f64], max: f64) {
    let m = step.iter().map(|s| s.abs()).fold(0.0, f64::max);
    if m > max {
        let f = max / m;
        step.iter_mut().for_each(|s| *s *= f);
    }
}

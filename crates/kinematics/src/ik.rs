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

use riepbd_manifold_core::rotation::cross;

use crate::{Chain, KinematicsError, Pose};

/// A target pose with the precision of each tangent direction.
#[derive(Debug, Clone, PartialEq)]
pub struct IkTarget {
    pose: Pose,
    precision: [f64; 36],
}

impl IkTarget {
    /// The target pose with unit precision (plain least squares, metres and
    /// half-radians alike).
    #[must_use]
    pub fn new(pose: Pose) -> Self {
        let mut precision = [0.0; 36];
        for i in 0..6 {
            precision[7 * i] = 1.0;
        }
        Self { pose, precision }
    }

    /// The target with precision W = Σ⁻¹ (6 × 6 row-major, symmetric positive
    /// semi-definite, in the tangent coordinates (p, β) at the target pose).
    ///
    /// # Errors
    /// [`KinematicsError::Shape`], [`KinematicsError::NonFiniteInput`] or
    /// [`KinematicsError::InvalidWeight`] (asymmetric, or negative in some
    /// direction).
    pub fn with_precision(pose: Pose, precision: &[f64]) -> Result<Self, KinematicsError> {
        let w: [f64; 36] = precision.try_into().map_err(|_| KinematicsError::Shape {
            what: "precision matrix (6 × 6)",
            expected: 36,
            got: precision.len(),
        })?;
        crate::chain::check_finite("precision matrix", &w)?;
        let scale = (0..6).map(|i| w[7 * i].abs()).fold(0.0, f64::max);
        for i in 0..6 {
            for j in 0..i {
                let d = (w[6 * i + j] - w[6 * j + i]).abs();
                if d > 1e-9 * scale.max(1e-300) {
                    return Err(KinematicsError::InvalidWeight {
                        what: "precision matrix",
                        reason: format!("entries ({i}, {j}) and ({j}, {i}) differ by {d:e}"),
                    });
                }
            }
        }
        // Semi-definite: the Cholesky factorisation of W + εI succeeds.
        let mut a = w;
        for i in 0..6 {
            a[7 * i] += 1e-12 * scale.max(1e-300);
        }
        if let Err(pivot) = cholesky(&mut a, 6) {
            return Err(KinematicsError::InvalidWeight {
                what: "precision matrix",
                reason: format!("it is negative in a direction (Cholesky pivot {pivot})"),
            });
        }
        Ok(Self { pose, precision: w })
    }

    /// The target with precision Σ⁻¹ of a covariance Σ (6 × 6, SPD).
    ///
    /// # Errors
    /// As [`IkTarget::with_precision`]; [`KinematicsError::InvalidWeight`] when
    /// Σ is not positive definite.
    pub fn with_covariance(pose: Pose, covariance: &[f64]) -> Result<Self, KinematicsError> {
        let s: [f64; 36] = covariance.try_into().map_err(|_| KinematicsError::Shape {
            what: "covariance matrix (6 × 6)",
            expected: 36,
            got: covariance.len(),
        })?;
        crate::chain::check_finite("covariance matrix", &s)?;
        let mut l = s;
        cholesky(&mut l, 6).map_err(|pivot| KinematicsError::InvalidWeight {
            what: "covariance matrix",
            reason: format!("it is not positive definite (Cholesky pivot {pivot})"),
        })?;
        let mut inv = [0.0; 36];
        for c in 0..6 {
            let mut e = [0.0; 6];
            e[c] = 1.0;
            cholesky_solve(&l, 6, &mut e);
            for r in 0..6 {
                inv[6 * r + c] = e[r];
            }
        }
        // Symmetrise the rounding.
        for i in 0..6 {
            for j in 0..i {
                let m = 0.5 * (inv[6 * i + j] + inv[6 * j + i]);
                inv[6 * i + j] = m;
                inv[6 * j + i] = m;
            }
        }
        Self::with_precision(pose, &inv)
    }

    /// The target pose.
    #[must_use]
    pub fn pose(&self) -> &Pose {
        &self.pose
    }

    /// The precision W, row-major.
    #[must_use]
    pub fn precision(&self) -> &[f64; 36] {
        &self.precision
    }

    /// The task error ξ = Log_{x*} x of a pose and its cost ½ ξᵀ W ξ.
    fn error(&self, x: &Pose) -> ([f64; 6], f64) {
        let xi = self.pose.log(x);
        (xi, 0.5 * quadratic(&self.precision, &xi))
    }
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

/// Options of [`solve`].
#[derive(Debug, Clone, PartialEq)]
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

/// The result of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// The configuration found (within the joint limits).
    pub q: Vec<f64>,
    /// Iterations of the successful attempt.
    pub iterations: usize,
    /// Restarts used before it.
    pub restarts: usize,
    /// The remaining task error Log_{x*} x(q).
    pub error: [f64; 6],
    /// Its weighted norm √(ξᵀ W ξ).
    pub weighted_error: f64,
    /// Whether the weighted error reached the tolerance.
    pub converged: bool,
}

/// Solves x(q) = x* for the chain's tip from the start `q0`, weighting the
/// task error by the target's precision (see the module documentation).
///
/// # Errors
/// [`KinematicsError::Shape`] / [`KinematicsError::NonFiniteInput`] for a bad
/// start or rest posture, [`KinematicsError::InvalidOption`] for options out
/// of range, and [`KinematicsError::IkNotConverged`] with the best error
/// reached when no attempt converged.
pub fn solve(
    chain: &Chain,
    target: &IkTarget,
    q0: &[f64],
    options: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    let best = solve_best(chain, target, q0, options)?;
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
    chain.check_configuration(q0)?;
    check_options(chain, options)?;
    let mut best: Option<IkSolution> = None;
    for attempt in 0..=options.restarts {
        let start = if attempt == 0 {
            chain.clamp_to_limits(q0)
        } else {
            halton_configuration(chain, attempt)
        };
        let mut sol = attempt_from(chain, target, start, options)?;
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

fn check_options(chain: &Chain, o: &IkOptions) -> Result<(), KinematicsError> {
    let positive = |option, value: f64| {
        if value > 0.0 && value.is_finite() {
            Ok(())
        } else {
            Err(KinematicsError::InvalidOption {
                option,
                value,
                reason: "must be positive and finite",
            })
        }
    };
    positive("tolerance", o.tolerance)?;
    positive("initial_damping", o.initial_damping)?;
    positive("max_step", o.max_step)?;
    if let Some(r) = &o.rest_posture {
        chain.check_configuration(&r.rest)?;
        if !(r.gain > 0.0 && r.gain <= 1.0) {
            return Err(KinematicsError::InvalidOption {
                option: "rest_posture.gain",
                value: r.gain,
                reason: "must be in (0, 1]",
            });
        }
    }
    Ok(())
}

/// The n-th point of the Halton sequence mapped into the joint limits.
fn halton_configuration(chain: &Chain, index: usize) -> Vec<f64> {
    const PRIMES: [usize; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];
    chain
        .limits()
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

/// xᵀ W x for a 6 × 6 row-major W.
fn quadratic(w: &[f64; 36], x: &[f64; 6]) -> f64 {
    (0..6)
        .map(|i| x[i] * (0..6).map(|j| w[6 * i + j] * x[j]).sum::<f64>())
        .sum()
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

fn attempt_from(
    chain: &Chain,
    target: &IkTarget,
    q: Vec<f64>,
    o: &IkOptions,
) -> Result<IkSolution, KinematicsError> {
    match &o.rest_posture {
        None => iterate(chain, target, q, o, None, o.max_iterations),
        Some(rest) => {
            // Approach the rest posture inside the null space, then polish
            // the task alone (minimum-norm steps that keep the posture).
            let moved = iterate(chain, target, q, o, Some(rest), o.max_iterations)?;
            let mut polished = iterate(chain, target, moved.q, o, None, o.max_iterations)?;
            polished.iterations += moved.iterations;
            Ok(polished)
        }
    }
}

fn iterate(
    chain: &Chain,
    target: &IkTarget,
    mut q: Vec<f64>,
    o: &IkOptions,
    rest: Option<&RestPosture>,
    max_iterations: usize,
) -> Result<IkSolution, KinematicsError> {
    let n = chain.dof();
    let w = &target.precision;
    let band = 0.5 * POSTURE_BAND * POSTURE_BAND;
    let mut lambda = o.initial_damping;
    let mut jt = crate::Jacobian::zeros(6, n);
    let pose = chain.tangent_jacobian_into(&q, &mut jt)?;
    let (mut xi, mut cost) = target.error(&pose);
    let mut jx = vec![0.0; 6 * n];
    let mut wj = vec![0.0; 6 * n];
    let mut a = vec![0.0; n * n];
    let mut jtwj = vec![0.0; n * n];
    let mut rhs = vec![0.0; n];
    let mut iterations = 0;
    while iterations < max_iterations {
        if rest.is_none() && (2.0 * cost).sqrt() <= o.tolerance {
            break;
        }
        iterations += 1;
        // J_ξ = diag(I, J_r⁻¹(2 ξ_β)) J_T.
        let phi = [2.0 * xi[3], 2.0 * xi[4], 2.0 * xi[5]];
        for c in 0..n {
            for r in 0..3 {
                jx[r * n + c] = jt.get(r, c);
            }
            let col =
                apply_inverse_right_jacobian(&phi, &[jt.get(3, c), jt.get(4, c), jt.get(5, c)]);
            for r in 0..3 {
                jx[(3 + r) * n + c] = col[r];
            }
        }
        // W J_ξ, J_ξᵀ W J_ξ and the right-hand side −J_ξᵀ W ξ.
        for r in 0..6 {
            for c in 0..n {
                wj[r * n + c] = (0..6).map(|k| w[6 * r + k] * jx[k * n + c]).sum();
            }
        }
        for i in 0..n {
            for j in 0..n {
                jtwj[i * n + j] = (0..6).map(|k| jx[k * n + i] * wj[k * n + j]).sum();
            }
            rhs[i] = -(0..6).map(|k| wj[k * n + i] * xi[k]).sum::<f64>();
        }
        let mut accepted = false;
        let mut settled = false;
        while !accepted && lambda < 1e12 {
            a.copy_from_slice(&jtwj);
            for i in 0..n {
                a[i * n + i] += lambda;
            }
            if cholesky(&mut a, n).is_err() {
                lambda *= 10.0;
                continue;
            }
            let mut step = rhs.clone();
            cholesky_solve(&a, n, &mut step);
            limit_step(&mut step, o.max_step);
            if let Some(rp) = rest {
                // N z = z − A⁻¹ J_ξᵀ W J_ξ z, backtracked until the task error
                // stays within the band.
                let z: Vec<f64> = (0..n).map(|i| rp.gain * (rp.rest[i] - q[i])).collect();
                let mut y: Vec<f64> = (0..n)
                    .map(|i| (0..n).map(|j| jtwj[i * n + j] * z[j]).sum())
                    .collect();
                cholesky_solve(&a, n, &mut y);
                let mut nz: Vec<f64> = z.iter().zip(&y).map(|(a, b)| a - b).collect();
                limit_step(&mut nz, o.max_step);
                let mut alpha = 1.0;
                for _ in 0..8 {
                    let combined: Vec<f64> =
                        (0..n).map(|i| q[i] + step[i] + alpha * nz[i]).collect();
                    let trial = chain.clamp_to_limits(&combined);
                    let (tx, tc) = target.error(&chain.pose(&trial)?);
                    if tc <= cost.max(band) {
                        let moved = trial
                            .iter()
                            .zip(&q)
                            .map(|(a, b)| (a - b).abs())
                            .fold(0.0, f64::max);
                        settled = moved < 1e-10;
                        q = trial;
                        xi = tx;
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
            let trial = chain.clamp_to_limits(&add(&q, &step));
            let (tx, tc) = target.error(&chain.pose(&trial)?);
            if tc < cost {
                q = trial;
                xi = tx;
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
        chain.tangent_jacobian_into(&q, &mut jt)?;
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

/// In-place Cholesky factorisation of a row-major SPD n × n matrix (lower
/// triangle); `Err(pivot)` at the first non-positive pivot.
fn cholesky(a: &mut [f64], n: usize) -> Result<(), usize> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return Err(j);
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    Ok(())
}

/// Solves L Lᵀ x = b in place with the factor from [`cholesky`].
fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

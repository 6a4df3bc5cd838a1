//! LQR in the tangent space of a Riemannian Gaussian (thesis §3.3).
//!
//! For a Gaussian N_M(μ, Σ) on a d-dimensional manifold M (any product), the
//! state is ξ = [ε; ε̇] ∈ T_μM × R^d with ε = Log_μ(p) (3.3), and the linear
//! system (3.2) is
//!
//! ξ̇ = A ξ + B u,  A = [[0, I], [0, −M⁻¹C]],  B = [0; M⁻¹],
//!
//! with inertia M and damping C. The cost (3.4) has Q = blockdiag(Σ̃⁻¹, 0)
//! (3.9), where Σ̃ = Σ + r I carries the regularisation prior of §3.4
//! (r = 10⁻³ there; it bounds the gains of directions without variance), and
//! the gain L = R⁻¹ Bᵀ X comes from the CARE (3.6). The control is
//! u = −L ξ (3.5; the thesis folds the sign into L).
//!
//! # From a manifold state
//!
//! A state is a point p and a velocity v ∈ T_pM (orthonormal coordinates at
//! p). The controller evaluates ε = Log_μ(p) and ε̇ = Γ_{p→μ} v (the velocity
//! parallel-transported to μ, which is dε/dt to first order in ε and exactly
//! on R^n), and returns u ∈ T_μM; the force applied at p is Γ_{μ→p} u.
//!
//! # Cut locus
//!
//! Log_μ(p) is undefined on the cut locus of μ (the antipode on a sphere, a
//! rotation by π from μ for quaternions): there [`RiemannianLqr::control_into`]
//! returns [`ControlError::CutLocus`] with the distance, never NaN. The thesis
//! (§3.5) notes that this set is an unstable equilibrium of measure zero; a
//! caller that must act there can perturb the state by any small tangent
//! vector, which makes every direction of escape valid.

use faer::Mat;
use riepbd_manifold_core::format::{FormatVersion, Versioned};
use riepbd_manifold_core::{InputError, Manifold, SharedManifold};
use riepbd_stats::{Gaussian, Par};
use serde::{Deserialize, Serialize};

use crate::dense::Dense;
use crate::discretization::discretize;
use crate::error::{ControlError, Result};
use crate::riccati::checks::{check_matrix, check_pd};
use crate::riccati::{RiccatiOptions, RiccatiSolution, care};
use crate::weight::Weight;

/// The on-disk format version of LQR gain files (2: the Riccati options
/// name their closed-loop certificate by one
/// [`StabilityCheck`](crate::StabilityCheck) instead of two flags).
pub const FORMAT_VERSION: u32 = 2;

/// What defines the tangent-space LQR besides the Gaussian: the mechanical
/// system (3.2), the control cost and the regularisation prior.
///
/// The sizes and the definiteness of M, C and R are checked against the
/// manifold's dimension when a controller is built; [`validate`](Self::validate)
/// checks what does not depend on it.
///
/// ```
/// use riepbd_control::{LqrConfig, RiccatiOptions, Weight};
/// use riepbd_stats::Par;
///
/// let config = LqrConfig::new()
///     .inertia(Weight::Isotropic(0.01))
///     .damping(Weight::Isotropic(0.1))
///     .regularization(0.0)
///     .riccati(RiccatiOptions::new().par(Par::Seq))
///     .check()?;
/// assert_eq!(config.control_cost, Weight::Isotropic(1.0));
/// assert!(LqrConfig::new().regularization(-1.0).check().is_err());
/// # Ok::<(), riepbd_control::ControlError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct LqrConfig {
    /// Inertia M (d×d, positive definite).
    pub inertia: Weight,
    /// Damping C (d×d, positive semi-definite; zero for a pure double integrator).
    pub damping: Weight,
    /// Control cost R (d×d, positive definite).
    pub control_cost: Weight,
    /// r of Σ̃ = Σ + r I (§3.4: 10⁻³).
    pub regularization: f64,
    /// Riccati solver options; their [`par`](RiccatiOptions::par) is where
    /// all the dense work of the controllers built from this configuration
    /// runs.
    pub riccati: RiccatiOptions,
}

impl Default for LqrConfig {
    /// [`LqrConfig::unit`].
    fn default() -> Self {
        LqrConfig {
            inertia: Weight::Isotropic(1.0),
            damping: Weight::Isotropic(0.0),
            control_cost: Weight::Isotropic(1.0),
            regularization: 1e-3,
            riccati: RiccatiOptions::default(),
        }
    }
}

impl LqrConfig {
    /// The default configuration, [`LqrConfig::unit`].
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Unit inertia, no damping, unit control cost, prior 10⁻³.
    #[must_use]
    pub fn unit() -> Self {
        Self::default()
    }

    /// The bimanual configuration of thesis §3.4 on (R³ × Quat)², d = 12,
    /// 24 states: each hand's inertia diag(1.17, 1.17, 1.17, 0.009, 0.008,
    /// 0.005), damping diag(20, 20, 20, 1, 1, 0.1), control cost
    /// diag(1/80, 1/80, 1/80, 12.5, 12.5, 25), prior 10⁻³ I. The controller
    /// runs at [`BIMANUAL_RATE_HZ`].
    #[must_use]
    pub fn bimanual() -> Self {
        let hand = |v: [f64; 6]| -> Vec<f64> { v.iter().chain(v.iter()).copied().collect() };
        LqrConfig {
            inertia: Weight::Diagonal(hand([1.17, 1.17, 1.17, 0.009, 0.008, 0.005])),
            damping: Weight::Diagonal(hand([20.0, 20.0, 20.0, 1.0, 1.0, 0.1])),
            control_cost: Weight::Diagonal(hand([
                1.0 / 80.0,
                1.0 / 80.0,
                1.0 / 80.0,
                12.5,
                12.5,
                25.0,
            ])),
            regularization: 1e-3,
            riccati: RiccatiOptions::default(),
        }
    }

    /// Checks the regularisation and the Riccati options.
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<()> {
        check_regularization(self.regularization)?;
        self.riccati.validate()
    }

    /// The checked form of this configuration: `self` if
    /// [`validate`](Self::validate) accepts it.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }
}

riepbd_manifold_core::option_setters!(setters LqrConfig {
    inertia: Weight,
    damping: Weight,
    control_cost: Weight,
    regularization: f64,
    riccati: RiccatiOptions,
});

/// The r of Σ̃ = Σ + r I must be finite and non-negative.
fn check_regularization(r: f64) -> Result<()> {
    if !(r >= 0.0 && r.is_finite()) {
        return Err(InputError::invalid(
            "LqrConfig::regularization",
            r,
            "must be finite and non-negative",
        )
        .into());
    }
    Ok(())
}

/// The control rate of the bimanual experiment (§3.4).
pub const BIMANUAL_RATE_HZ: f64 = 500.0;

/// The matrices A and B of eq. (3.2) for inertia `m` and damping `c` (d×d),
/// computed where `par` says.
///
/// # Errors
/// M not positive definite.
pub fn mechanical_system(m: &Mat<f64>, c: &Mat<f64>, par: Par) -> Result<(Mat<f64>, Mat<f64>)> {
    let d = m.nrows();
    let dense = Dense::new(par);
    let llt = dense
        .llt(m)
        .ok_or_else(|| ControlError::NotPositiveDefinite {
            what: "inertia M".into(),
            min_eigenvalue: 0.0,
        })?;
    let minv = llt.inverse();
    let minv_c = dense.mul(&minv, c);
    let a = Mat::from_fn(2 * d, 2 * d, |i, j| {
        if i < d {
            if j == i + d { 1.0 } else { 0.0 }
        } else if j >= d {
            -minv_c[(i - d, j - d)]
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(2 * d, d, |i, j| if i >= d { minv[(i - d, j)] } else { 0.0 });
    Ok((a, b))
}

/// Q = blockdiag((Σ + r I)⁻¹, 0) of eq. (3.9), 2d×2d, from a d×d row-major Σ,
/// computed where `par` says.
///
/// # Errors
/// A negative or non-finite r, or Σ + r I not positive definite.
pub fn tracking_cost(cov: &[f64], d: usize, r: f64, par: Par) -> Result<Mat<f64>> {
    check_regularization(r)?;
    let s = Mat::from_fn(d, d, |i, j| cov[i * d + j] + if i == j { r } else { 0.0 });
    check_matrix(s.as_ref(), "covariance Σ + r I", d, d)?;
    let s = check_pd(s.as_ref(), "covariance Σ + r I")?;
    let llt = Dense::new(par)
        .llt(&s)
        .ok_or_else(|| ControlError::NotPositiveDefinite {
            what: "covariance Σ + r I".into(),
            min_eigenvalue: 0.0,
        })?;
    let prec = llt.inverse();
    Ok(Mat::from_fn(2 * d, 2 * d, |i, j| {
        if i < d && j < d {
            0.5 * (prec[(i, j)] + prec[(j, i)])
        } else {
            0.0
        }
    }))
}

/// Row-major copy of a faer matrix.
pub(crate) fn row_major(m: &Mat<f64>) -> Vec<f64> {
    let (r, c) = (m.nrows(), m.ncols());
    (0..r * c).map(|k| m[(k / c, k % c)]).collect()
}

/// A faer matrix from row-major numbers.
pub(crate) fn from_row_major(v: &[f64], rows: usize, cols: usize) -> Mat<f64> {
    Mat::from_fn(rows, cols, |i, j| v[i * cols + j])
}

/// The infinite-horizon LQR of §3.3 around the mean of a Gaussian.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "LqrFile", into = "LqrFile")]
pub struct RiemannianLqr {
    manifold: SharedManifold,
    mean: Vec<f64>,
    config: LqrConfig,
    /// L, d × 2d row-major.
    gain: Vec<f64>,
    /// X, 2d × 2d row-major.
    riccati: Vec<f64>,
    residual: f64,
}

impl RiemannianLqr {
    /// Builds the controller for the set point N(μ, Σ) of `target`.
    ///
    /// # Errors
    /// Sizes of M, C, R that do not match the manifold dimension, M or R not
    /// positive definite, C not positive semi-definite, and the Riccati errors.
    pub fn new(target: &Gaussian, config: &LqrConfig) -> Result<Self> {
        let (_, sol) = Self::solve(target.dim(), target.cov(), config)?;
        Ok(RiemannianLqr {
            manifold: target.manifold().clone(),
            mean: target.mean().to_vec(),
            config: config.clone(),
            gain: row_major(&sol.gain),
            riccati: row_major(&sol.x),
            residual: sol.residual,
        })
    }

    /// The linear system (A, B), the cost Q and the CARE solution for a d×d
    /// covariance.
    pub(crate) fn solve(
        d: usize,
        cov: &[f64],
        config: &LqrConfig,
    ) -> Result<([Mat<f64>; 3], RiccatiSolution)> {
        let (a, b, r) = plant(d, config)?;
        let q = tracking_cost(cov, d, config.regularization, config.riccati.par)?;
        let sol = care(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            &config.riccati,
        )?;
        Ok(([a, b, q], sol))
    }

    /// The manifold.
    #[must_use]
    pub fn manifold(&self) -> &SharedManifold {
        &self.manifold
    }

    /// The set point μ.
    #[must_use]
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The tangent dimension d (the system has 2d states and d inputs).
    #[must_use]
    pub fn dim(&self) -> usize {
        self.manifold.dim()
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &LqrConfig {
        &self.config
    }

    /// The gain L (d × 2d, row-major): u = −L ξ.
    #[must_use]
    pub fn gain(&self) -> &[f64] {
        &self.gain
    }

    /// The CARE solution X (2d × 2d, row-major); V(ξ) = ξᵀ X ξ is a Lyapunov
    /// function of the closed loop.
    #[must_use]
    pub fn riccati_solution(&self) -> &[f64] {
        &self.riccati
    }

    /// The relative residual of the CARE solution.
    #[must_use]
    pub fn residual(&self) -> f64 {
        self.residual
    }

    /// The tangent state ξ = [Log_μ(p); Γ_{p→μ} v] written into `xi` (2d).
    ///
    /// # Errors
    /// An invalid point or velocity, wrong sizes, or
    /// [`ControlError::CutLocus`].
    pub fn state_into(&self, point: &[f64], velocity: &[f64], xi: &mut [f64]) -> Result<()> {
        tangent_state(&*self.manifold, &self.mean, point, velocity, xi, &|| {
            String::new()
        })
    }

    /// u = −L ξ (3.5) for a tangent state ξ (2d), written into `u` (d).
    ///
    /// # Errors
    /// Wrong sizes or a non-finite ξ.
    pub fn control_tangent_into(&self, xi: &[f64], u: &mut [f64]) -> Result<()> {
        let d = self.dim();
        if xi.len() != 2 * d {
            return Err(dim_err("tangent state ξ", 2 * d, xi.len()));
        }
        if u.len() != d {
            return Err(dim_err("control output u", d, u.len()));
        }
        if let Some(k) = xi.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "tangent state ξ".into(),
                row: k,
                col: 0,
                value: xi[k],
            });
        }
        apply_gain(&self.gain, xi, u);
        Ok(())
    }

    /// The control u ∈ T_μM (d numbers, into `u`) for the state (p, v), v ∈ T_pM.
    ///
    /// # Errors
    /// As [`state_into`](Self::state_into); in particular
    /// [`ControlError::CutLocus`] for p on the cut locus of μ.
    pub fn control_into(&self, point: &[f64], velocity: &[f64], u: &mut [f64]) -> Result<()> {
        let d = self.dim();
        if u.len() != d {
            return Err(dim_err("control output u", d, u.len()));
        }
        with_buffer(2 * d, |xi| {
            self.state_into(point, velocity, xi)?;
            apply_gain(&self.gain, xi, u);
            Ok(())
        })
    }

    /// The Lyapunov function V = ξᵀ X ξ of a tangent state.
    #[must_use]
    pub fn lyapunov(&self, xi: &[f64]) -> f64 {
        let n = xi.len();
        (0..n)
            .map(|i| xi[i] * (0..n).map(|j| self.riccati[i * n + j] * xi[j]).sum::<f64>())
            .sum()
    }

    /// Simulates the closed loop on the manifold (see [`simulate`]).
    ///
    /// # Errors
    /// As [`simulate`].
    pub fn simulate(
        &self,
        start: &[f64],
        velocity: &[f64],
        rate_hz: f64,
        steps: usize,
    ) -> Result<Trajectory> {
        simulate(self, start, velocity, rate_hz, steps)
    }
}

/// The matrices A, B of (3.2) and the control cost R of a configuration for
/// dimension d, each checked (M, R positive definite, C positive semi-definite);
/// computed where the configuration's [`RiccatiOptions::par`] says.
///
/// # Errors
/// Wrong sizes, non-finite entries, or matrices without the required definiteness.
pub fn plant(d: usize, config: &LqrConfig) -> Result<(Mat<f64>, Mat<f64>, Mat<f64>)> {
    let m = config.inertia.to_pd(d, "inertia M")?;
    let c = config.damping.to_psd(d, "damping C")?;
    let r = config.control_cost.to_pd(d, "control cost R")?;
    let (a, b) = mechanical_system(&m, &c, config.riccati.par)?;
    Ok((a, b, r))
}

/// ξ = [Log_μ(p); Γ_{p→μ} v] into `xi` (2d); `at` names the step in errors.
pub(crate) fn tangent_state(
    m: &dyn Manifold,
    mu: &[f64],
    point: &[f64],
    velocity: &[f64],
    xi: &mut [f64],
    at: &dyn Fn() -> String,
) -> Result<()> {
    let d = m.dim();
    if xi.len() != 2 * d {
        return Err(dim_err("tangent state ξ", 2 * d, xi.len()));
    }
    let (e, de) = xi.split_at_mut(d);
    m.log_into(mu, point, e)
        .map_err(|err| ControlError::at(format!("state point (error Log_μ(p)){}", at()), err))?;
    m.transport_into(point, mu, velocity, de)
        .map_err(|err| ControlError::at(format!("state velocity (transport to μ){}", at()), err))
}

pub(crate) fn dim_err(what: &str, expected: usize, got: usize) -> ControlError {
    ControlError::Dimension {
        what: what.into(),
        expected_rows: expected,
        expected_cols: 1,
        got_rows: got,
        got_cols: 1,
    }
}

/// Runs `f` on a zeroed scratch slice of `n` numbers, on the stack when small.
#[inline]
pub(crate) fn with_buffer<T>(n: usize, f: impl FnOnce(&mut [f64]) -> T) -> T {
    if n <= 64 {
        let mut buf = [0.0; 64];
        f(&mut buf[..n])
    } else {
        let mut buf = vec![0.0; n];
        f(&mut buf)
    }
}

/// u = −L ξ with L row-major (u.len() × ξ.len()).
#[inline]
pub(crate) fn apply_gain(gain: &[f64], xi: &[f64], u: &mut [f64]) {
    let n = xi.len();
    for (ui, row) in u.iter_mut().zip(gain.chunks_exact(n)) {
        *ui = -row.iter().zip(xi).map(|(a, b)| a * b).sum::<f64>();
    }
}

/// A closed-loop run: one entry per sample, the start included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Time of each sample (s).
    pub times: Vec<f64>,
    /// Points, row by row (ambient_dim each).
    pub points: Vec<f64>,
    /// Velocities in T_pM, row by row (d each).
    pub velocities: Vec<f64>,
    /// Tangent states ξ at μ, row by row (2d each).
    pub states: Vec<f64>,
    /// Controls u ∈ T_μM applied from each sample to the next, row by row (d each;
    /// the last row is the control at the final state).
    pub controls: Vec<f64>,
    /// V = ξᵀ X ξ at each sample.
    pub lyapunov: Vec<f64>,
}

impl Trajectory {
    pub(crate) fn with_capacity(samples: usize, amb: usize, d: usize) -> Self {
        Trajectory {
            times: Vec::with_capacity(samples),
            points: Vec::with_capacity(samples * amb),
            velocities: Vec::with_capacity(samples * d),
            states: Vec::with_capacity(samples * 2 * d),
            controls: Vec::with_capacity(samples * d),
            lyapunov: Vec::with_capacity(samples),
        }
    }

    pub(crate) fn push(
        &mut self,
        t: f64,
        p: &[f64],
        v: &[f64],
        xi: &[f64],
        u: &[f64],
        lyapunov: f64,
    ) {
        self.times.push(t);
        self.points.extend_from_slice(p);
        self.velocities.extend_from_slice(v);
        self.states.extend_from_slice(xi);
        self.controls.extend_from_slice(u);
        self.lyapunov.push(lyapunov);
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}

/// Simulates the closed loop of `lqr` on its manifold at `rate_hz`.
///
/// Each sample period the control u = −L ξ is held (zero-order hold), the
/// force Γ_{μ→p} u acts at the current point, and the mechanical system
/// M v̇ + C v = f is integrated exactly over the period *in T_pM*, from
/// position 0 and velocity v: [δ; v'] = A_d [0; v] + B_d f with
/// (A_d, B_d) = [`discretize`] of (3.2). The point moves along the
/// geodesic, p' = Exp_p(δ), and the velocity is parallel-transported,
/// v'' = Γ_{p→p'} v'. On R^n this is exactly the sampled-data closed loop
/// ξ_{k+1} = (A_d − B_d L) ξ_k of the linear system.
///
/// # Errors
/// A non-positive rate, an invalid start, or a state reaching the cut locus.
pub fn simulate(
    lqr: &RiemannianLqr,
    start: &[f64],
    velocity: &[f64],
    rate_hz: f64,
    steps: usize,
) -> Result<Trajectory> {
    check_rate(rate_hz)?;
    let m: &dyn Manifold = &**lqr.manifold();
    let d = m.dim();
    m.check(start)
        .map_err(|e| ControlError::at("start point", e))?;
    if velocity.len() != d {
        return Err(dim_err("start velocity", d, velocity.len()));
    }
    let plant = SampledPlant::new(d, lqr.config(), rate_hz)?;
    let amb = m.ambient_dim();
    let mut traj = Trajectory::with_capacity(steps + 1, amb, d);
    let mut p = start.to_vec();
    let mut v = velocity.to_vec();
    let mut xi = vec![0.0; 2 * d];
    let mut u = vec![0.0; d];
    let mut f = vec![0.0; d];
    let mut p_next = vec![0.0; amb];
    for k in 0..=steps {
        lqr.state_into(&p, &v, &mut xi).map_err(|e| at_step(e, k))?;
        apply_gain(lqr.gain(), &xi, &mut u);
        traj.push(k as f64 * plant.dt, &p, &v, &xi, &u, lqr.lyapunov(&xi));
        if k == steps {
            break;
        }
        m.transport_into(lqr.mean(), &p, &u, &mut f)
            .map_err(|e| at_step(ControlError::at("force transport μ → p", e), k))?;
        plant
            .step(m, &mut p, &mut v, &f, &mut p_next)
            .map_err(|e| at_step(e, k))?;
    }
    Ok(traj)
}

/// A control rate must be positive and finite.
pub(crate) fn check_rate(rate_hz: f64) -> Result<()> {
    if !(rate_hz > 0.0 && rate_hz.is_finite()) {
        return Err(InputError::invalid(
            "rate_hz",
            rate_hz,
            "the control rate must be positive and finite",
        )
        .into());
    }
    Ok(())
}

/// The mechanical system (3.2) sampled with a zero-order hold, stepped on a
/// manifold: the exact ZOH solution in T_pM from position 0 and velocity v,
/// a geodesic step and a parallel transport of the velocity.
#[derive(Debug, Clone)]
pub(crate) struct SampledPlant {
    d: usize,
    /// The sample period.
    pub(crate) dt: f64,
    ad: Vec<f64>,
    bd: Vec<f64>,
}

impl SampledPlant {
    pub(crate) fn new(d: usize, config: &LqrConfig, rate_hz: f64) -> Result<Self> {
        let (a, b, _) = plant(d, config)?;
        let dt = 1.0 / rate_hz;
        let (ad, bd) = discretize(a.as_ref(), b.as_ref(), dt, config.riccati.par)?;
        Ok(SampledPlant {
            d,
            dt,
            ad: row_major(&ad),
            bd: row_major(&bd),
        })
    }

    /// One period under the force `f` ∈ T_pM: [δ; v'] = A_d [0; v] + B_d f,
    /// p ← Exp_p(δ), v ← Γ_{p→p'} v'. `p_next` is scratch of ambient size.
    pub(crate) fn step(
        &self,
        m: &dyn Manifold,
        p: &mut Vec<f64>,
        v: &mut [f64],
        f: &[f64],
        p_next: &mut Vec<f64>,
    ) -> Result<()> {
        let d = self.d;
        with_buffer(2 * d, |inc| {
            for i in 0..2 * d {
                let row_a = &self.ad[i * 2 * d + d..(i + 1) * 2 * d];
                let row_b = &self.bd[i * d..(i + 1) * d];
                inc[i] = row_a.iter().zip(v.iter()).map(|(x, y)| x * y).sum::<f64>()
                    + row_b.iter().zip(f).map(|(x, y)| x * y).sum::<f64>();
            }
            let (delta, v_new) = inc.split_at(d);
            m.exp_into(p, delta, p_next)
                .map_err(|e| ControlError::at("geodesic step Exp_p(δ)", e))?;
            m.transport_into(p, p_next, v_new, v)
                .map_err(|e| ControlError::at("velocity transport p → p'", e))?;
            std::mem::swap(p, p_next);
            Ok(())
        })
    }
}

fn at_step(e: ControlError, k: usize) -> ControlError {
    match e {
        ControlError::CutLocus { what, distance } => ControlError::CutLocus {
            what: format!("{what} at simulation step {k}"),
            distance,
        },
        other => other,
    }
}

impl Versioned for RiemannianLqr {
    const FORMAT_VERSION: u32 = FORMAT_VERSION;
    const FORMAT_NAME: &'static str = "gain file";
}

/// The serialised form of a [`RiemannianLqr`].
#[derive(Serialize, Deserialize)]
struct LqrFile {
    format_version: FormatVersion<RiemannianLqr>,
    manifold: SharedManifold,
    mean: Vec<f64>,
    config: LqrConfig,
    /// Rows of L (d × 2d).
    gain: Vec<Vec<f64>>,
    /// Rows of X (2d × 2d).
    riccati_solution: Vec<Vec<f64>>,
    residual: f64,
}

impl From<RiemannianLqr> for LqrFile {
    fn from(l: RiemannianLqr) -> Self {
        let d = l.dim();
        LqrFile {
            format_version: FormatVersion::new(),
            gain: l.gain.chunks(2 * d).map(<[f64]>::to_vec).collect(),
            riccati_solution: l.riccati.chunks(2 * d).map(<[f64]>::to_vec).collect(),
            manifold: l.manifold,
            mean: l.mean,
            config: l.config,
            residual: l.residual,
        }
    }
}

impl TryFrom<LqrFile> for RiemannianLqr {
    type Error = ControlError;
    fn try_from(f: LqrFile) -> Result<Self> {
        f.manifold
            .check(&f.mean)
            .map_err(|e| ControlError::at("set point μ of the gain file", e))?;
        let d = f.manifold.dim();
        let rows = |v: Vec<Vec<f64>>, r: usize, c: usize, what: &str| -> Result<Vec<f64>> {
            if v.len() != r || v.iter().any(|row| row.len() != c) {
                return Err(ControlError::Dimension {
                    what: what.into(),
                    expected_rows: r,
                    expected_cols: c,
                    got_rows: v.len(),
                    got_cols: v.first().map_or(0, Vec::len),
                });
            }
            let flat: Vec<f64> = v.into_iter().flatten().collect();
            check_matrix(from_row_major(&flat, r, c).as_ref(), what, r, c)?;
            Ok(flat)
        };
        Ok(RiemannianLqr {
            gain: rows(f.gain, d, 2 * d, "gain L of the gain file")?,
            riccati: rows(
                f.riccati_solution,
                2 * d,
                2 * d,
                "Riccati solution X of the gain file",
            )?,
            manifold: f.manifold,
            mean: f.mean,
            config: f.config,
            residual: f.residual,
        })
    }
}

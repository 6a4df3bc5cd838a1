//! Shared control (thesis chapter 5, §5.3): the operator's intention
//! N_H(μ_H, Σ_H) (5.1) and the assistance N_A(μ_A, Σ_A) (5.2, from GMR on a
//! task model) are combined according to their confidence Λ = Σ⁻¹.
//!
//! - **State shared control** (SSC): the commanded state is the mean of the
//!   manifold Gaussian product N_d = N_A N_H (eqs. 2.46–2.49). Around the
//!   fused mean μ_d, with the precisions transported there (Λ_∥), the product
//!   mean is the information-weighted average μ_d ≈ W_A μ_A + (I − W_A) μ_H
//!   with W_A = Σ_d Λ_A∥ (exact on R^n): the **level of automation** reported
//!   is tr(W_A)/d ∈ [0, 1] — 0 is manual control, 1 full automation.
//! - **Haptic shared control** (HSC): an LQR on the cost (5.3) with
//!   Q = blockdiag(Σ_A⁻¹, 0) and R the operator confidence drives the haptic
//!   interface, u_A = −L [Log_{μ_A}(x_s); ε̇] (5.4 written through Log, with
//!   the sign that pulls the interface toward μ_A).
//! - The **variant prior** of §5.4.3 ([`with_variant`]): a wide Gaussian mixed
//!   into the task model so that, away from the demonstrations, GMR returns a
//!   wide N_A: HSC becomes compliant and SSC follows the operator.
//! - **Confidence structures** (§5.3.3): Σ_H = β I, diag(β), or full, as a
//!   [`Weight`] ([`operator_intention`]).
//!
//! [`teleoperation`] runs a scripted, noisy operator through both schemes and
//! measures the authority of the assistance at each sample as the position of
//! the outcome x between the two intentions along the geodesic from μ_H to
//! μ_A: α = ⟨Log_{μ_H}(x), Log_{μ_H}(μ_A)⟩ / ‖Log_{μ_H}(μ_A)‖² (0: the
//! operator's state, 1: the assistance's). For SSC x is the fused mean; for
//! HSC it is the state of the haptic interface, pushed by the operator's
//! spring–damper toward μ_H and by u_A toward μ_A.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use riepbd_manifold_core::{InputError, Manifold, ManifoldExt, SharedManifold};
use riepbd_stats::{GaussNewton, Gaussian, Gmm, Gmr, Par, product};

use crate::dense::Dense;
use crate::error::{ControlError, Result};
use crate::lqr::{LqrConfig, RiemannianLqr, SampledPlant, dim_err, from_row_major};
use crate::weight::Weight;

/// The operator's intention N_H(μ_H, Σ_H) with the confidence structure
/// `confidence` (§5.3.3: Σ_H = β I, diag(β₁…β_d) or full).
///
/// # Errors
/// An invalid point, a covariance of the wrong size, or not positive definite.
pub fn operator_intention(
    manifold: SharedManifold,
    mean: Vec<f64>,
    confidence: &Weight,
) -> Result<Gaussian> {
    let d = manifold.dim();
    let cov = confidence.to_pd(d, "operator covariance Σ_H")?;
    let cov: Vec<f64> = (0..d * d).map(|k| cov[(k / d, k % d)]).collect();
    Gaussian::new(manifold, mean, cov).map_err(|e| ControlError::stats("operator intention N_H", e))
}

/// The outcome of state shared control.
#[derive(Debug, Clone)]
pub struct Ssc {
    /// N_d = N_A N_H; its mean is the commanded state.
    pub fused: Gaussian,
    /// W_A = Σ_d Λ_A∥ (d×d, row-major): the weight of the assistance.
    pub assist_weight: Vec<f64>,
    /// tr(W_A)/d: the level of automation.
    pub level_of_automation: f64,
}

/// State shared control: the product of the assistance and operator
/// Gaussians and the level of automation it implies; the matrix products of
/// W_A run where `par` says.
///
/// # Errors
/// Gaussians on different manifolds, a failing product, or a cut locus.
pub fn ssc(assist: &Gaussian, operator: &Gaussian, gn: &GaussNewton, par: Par) -> Result<Ssc> {
    let (fused, _) = product::product(&[assist, operator], gn)
        .map_err(|e| ControlError::stats("SSC product N_A N_H", e))?;
    let m = fused.manifold();
    let d = m.dim();
    let mut gamma = vec![0.0; d * d];
    m.transport_matrix_into(assist.mean(), fused.mean(), &mut gamma)
        .map_err(|e| ControlError::at("SSC: transport of Λ_A to the fused mean", e))?;
    let g = from_row_major(&gamma, d, d);
    let lam = from_row_major(&assist.precision(), d, d);
    let cov = from_row_major(fused.cov(), d, d);
    let dense = Dense::new(par);
    let w = dense.mul(&cov, dense.mul3(&g, &lam, g.transpose()));
    let level = (0..d).map(|i| w[(i, i)]).sum::<f64>() / d as f64;
    Ok(Ssc {
        assist_weight: (0..d * d).map(|k| w[(k / d, k % d)]).collect(),
        level_of_automation: level,
        fused,
    })
}

/// The HSC controller for one assistance Gaussian: the LQR of (5.3) with
/// the haptic interface's inertia and damping and R = the operator confidence
/// (`config.control_cost`).
///
/// # Errors
/// As [`RiemannianLqr::new`].
pub fn hsc(assist: &Gaussian, config: &LqrConfig) -> Result<RiemannianLqr> {
    RiemannianLqr::new(assist, config)
}

/// The task model with the variant prior of §5.4.3: the components of `task`
/// with their priors scaled by 1 − `weight`, plus N(`mean`, `cov`) with
/// prior `weight` (the thesis uses Σ_var = 10 I and equal priors 0.5).
///
/// # Errors
/// A weight outside (0, 1), or an invalid variant Gaussian.
pub fn with_variant(task: &Gmm, mean: Vec<f64>, cov: &Weight, weight: f64) -> Result<Gmm> {
    if !(weight > 0.0 && weight < 1.0) {
        return Err(
            InputError::invalid("variant prior weight", weight, "must lie in (0, 1)").into(),
        );
    }
    let m = task.manifold().clone();
    let d = m.dim();
    let c = cov.to_pd(d, "variant covariance Σ_var")?;
    let c: Vec<f64> = (0..d * d).map(|k| c[(k / d, k % d)]).collect();
    let variant =
        Gaussian::new(m, mean, c).map_err(|e| ControlError::stats("variant Gaussian", e))?;
    let mut priors: Vec<f64> = task.priors().iter().map(|p| p * (1.0 - weight)).collect();
    priors.push(weight);
    let mut comps = task.components().to_vec();
    comps.push(variant);
    Gmm::new(priors, comps).map_err(|e| ControlError::stats("task model with the variant prior", e))
}

/// A scripted operator for [`teleoperation`].
///
/// ```
/// use riepbd_control::Weight;
/// use riepbd_control::shared::OperatorScript;
///
/// let script = OperatorScript::new()
///     .inputs(vec![0.0, 0.1])
///     .intentions(vec![0.5, 0.5])
///     .confidence(Weight::Isotropic(0.1))
///     .stiffness(5.0)
///     .damping(0.2)
///     .check()?;
/// assert_eq!(script.noise, 0.0);
/// assert!(OperatorScript::new().noise(-1.0).check().is_err());
/// # Ok::<(), riepbd_control::ControlError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct OperatorScript {
    /// GMR input at each sample (e.g. the end-effector position), row by row.
    pub inputs: Vec<f64>,
    /// The operator's intended output state at each sample, row by row.
    pub intentions: Vec<f64>,
    /// Σ_H for SSC.
    pub confidence: Weight,
    /// Standard deviation of the isotropic tangent noise on each intention.
    pub noise: f64,
    /// Stiffness of the operator's hand on the haptic interface (HSC).
    pub stiffness: f64,
    /// Damping of the operator's hand on the haptic interface (HSC).
    pub damping: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for OperatorScript {
    /// No samples yet, Σ_H = I, no noise, a hand without stiffness or
    /// damping, seed 0.
    fn default() -> Self {
        OperatorScript {
            inputs: Vec::new(),
            intentions: Vec::new(),
            confidence: Weight::Isotropic(1.0),
            noise: 0.0,
            stiffness: 0.0,
            damping: 0.0,
            seed: 0,
        }
    }
}

impl OperatorScript {
    /// The default script (the same as [`Default::default`]).
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Checks that noise, stiffness and damping are non-negative (the sizes
    /// of the samples are checked against the GMR by [`teleoperation`]).
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`].
    pub fn validate(&self) -> Result<()> {
        if !(self.noise >= 0.0 && self.stiffness >= 0.0 && self.damping >= 0.0) {
            return Err(InputError::invalid(
                "OperatorScript",
                format_args!(
                    "noise {}, stiffness {}, damping {}",
                    self.noise, self.stiffness, self.damping
                ),
                "noise, stiffness and damping must be non-negative",
            )
            .into());
        }
        Ok(())
    }

    /// The checked form of this script: `self` if
    /// [`validate`](Self::validate) accepts it.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }
}

riepbd_manifold_core::option_setters!(setters OperatorScript {
    inputs: Vec<f64>,
    intentions: Vec<f64>,
    confidence: Weight,
    noise: f64,
    stiffness: f64,
    damping: f64,
    seed: u64,
});

/// What the simulated teleoperation measured at each sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TeleopReport {
    /// SSC level of automation tr(W_A)/d.
    pub ssc_level: Vec<f64>,
    /// SSC authority α of the fused mean (`None` where μ_H and μ_A coincide).
    pub ssc_authority: Vec<Option<f64>>,
    /// HSC authority α of the interface state.
    pub hsc_authority: Vec<Option<f64>>,
    /// The HSC stiffness tr(L_ε)/d of the assistance gain on the error.
    pub hsc_stiffness: Vec<f64>,
    /// The SSC command at each sample, the mean of the fused Gaussian: rows
    /// of the output's ambient size (samples × ambient, row-major).
    pub ssc_states: Vec<f64>,
    /// The HSC interface state x_s after each sample's period, laid out
    /// like `ssc_states`.
    pub hsc_states: Vec<f64>,
}

impl TeleopReport {
    /// Mean of the defined entries of `values` among samples `range`.
    #[must_use]
    pub fn mean(values: &[Option<f64>], range: std::ops::Range<usize>) -> Option<f64> {
        let v: Vec<f64> = values[range].iter().flatten().copied().collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }
}

/// α = ⟨Log_{μ_H}(x), Log_{μ_H}(μ_A)⟩ / ‖Log_{μ_H}(μ_A)‖², `None` when the
/// intentions are closer than 10⁻⁹.
fn authority(m: &dyn Manifold, mu_h: &[f64], mu_a: &[f64], x: &[f64]) -> Result<Option<f64>> {
    let to_a = m
        .log(mu_h, mu_a)
        .map_err(|e| ControlError::at("authority: Log_{μ_H}(μ_A)", e))?;
    let to_x = m
        .log(mu_h, x)
        .map_err(|e| ControlError::at("authority: Log_{μ_H}(x)", e))?;
    let nn: f64 = to_a.iter().map(|a| a * a).sum();
    if nn < 1e-18 {
        return Ok(None);
    }
    Ok(Some(
        to_a.iter().zip(&to_x).map(|(a, b)| a * b).sum::<f64>() / nn,
    ))
}

/// Runs the scripted operator through SSC and HSC at `rate_hz`.
///
/// At each sample: N_A = GMR(input); the noisy intention μ_H = Exp(μ_script,
/// σ z); SSC fuses N_A with N_H(μ_H, Σ_H); HSC computes the gain of (5.3)
/// for N_A and steps the haptic interface (inertia and damping of
/// `hsc_config`) under the operator force K_H Log_{x_s}(μ_H) − D_H v_s and
/// the assistance force Γ_{μ_A→x_s} u_A. The dense work of SSC and HSC runs
/// where `hsc_config.riccati.par` says.
///
/// # Errors
/// Script sizes that do not match the GMR manifolds, an empty script, script
/// parameters that [`OperatorScript::validate`] rejects, and the errors of
/// GMR, SSC and HSC.
pub fn teleoperation(
    gmr: &Gmr,
    script: &OperatorScript,
    hsc_config: &LqrConfig,
    rate_hz: f64,
) -> Result<TeleopReport> {
    let m_in = gmr.input_manifold();
    let m_out = gmr.output_manifold().clone();
    let m: &dyn Manifold = &*m_out;
    let (ai, ao, d) = (m_in.ambient_dim(), m.ambient_dim(), m.dim());
    let n = script.inputs.len() / ai.max(1);
    if script.inputs.len() != n * ai || script.intentions.len() != n * ao {
        return Err(dim_err(
            "operator script intentions (rows × output ambient size)",
            n * ao,
            script.intentions.len(),
        ));
    }
    if n == 0 {
        return Err(InputError::invalid(
            "operator script samples",
            0,
            "the script needs at least one sample",
        )
        .into());
    }
    script.validate()?;
    let plant = SampledPlant::new(d, hsc_config, rate_hz)?;
    let gn = GaussNewton::default();
    let mut rng = StdRng::seed_from_u64(script.seed);
    let mut report = TeleopReport {
        ssc_level: Vec::with_capacity(n),
        ssc_authority: Vec::with_capacity(n),
        hsc_authority: Vec::with_capacity(n),
        hsc_stiffness: Vec::with_capacity(n),
        ssc_states: Vec::with_capacity(n * ao),
        hsc_states: Vec::with_capacity(n * ao),
    };
    let mut xs = script.intentions[..ao].to_vec();
    let mut vs = vec![0.0; d];
    let mut x_next = vec![0.0; ao];
    let (mut z, mut u, mut f, mut fa) = (vec![0.0; d], vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    for k in 0..n {
        let input = &script.inputs[k * ai..(k + 1) * ai];
        let assist = gmr
            .predict(input)
            .map_err(|e| ControlError::stats(format!("GMR assistance at sample {k}"), e))?;
        for zi in z.iter_mut() {
            *zi = script.noise * rng.sample::<f64, _>(StandardNormal);
        }
        let mu_h = m
            .exp(&script.intentions[k * ao..(k + 1) * ao], &z)
            .map_err(|e| ControlError::at(format!("noisy operator intention at sample {k}"), e))?;
        let operator = operator_intention(m_out.clone(), mu_h.clone(), &script.confidence)?;
        let shared = ssc(&assist, &operator, &gn, hsc_config.riccati.par)?;
        report.ssc_level.push(shared.level_of_automation);
        report
            .ssc_authority
            .push(authority(m, &mu_h, assist.mean(), shared.fused.mean())?);
        report.ssc_states.extend_from_slice(shared.fused.mean());
        // HSC: the assistance gain for N_A and one period of the interface
        let lqr = hsc(&assist, hsc_config)?;
        let l = lqr.gain();
        report
            .hsc_stiffness
            .push((0..d).map(|i| l[i * 2 * d + i]).sum::<f64>() / d as f64);
        lqr.control_into(&xs, &vs, &mut u)?;
        m.transport_into(assist.mean(), &xs, &u, &mut fa)
            .map_err(|e| ControlError::at(format!("HSC force transport at sample {k}"), e))?;
        let pull = m
            .log(&xs, &mu_h)
            .map_err(|e| ControlError::at(format!("operator force at sample {k}"), e))?;
        for i in 0..d {
            f[i] = script.stiffness * pull[i] - script.damping * vs[i] + fa[i];
        }
        plant.step(m, &mut xs, &mut vs, &f, &mut x_next)?;
        report
            .hsc_authority
            .push(authority(m, &mu_h, assist.mean(), &xs)?);
        report.hsc_states.extend_from_slice(&xs);
    }
    Ok(report)
}

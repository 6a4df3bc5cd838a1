//! Shared control of the collimator-cap task (thesis chapter 5, §5.3–5.4,
//! Figs. 5.1, 5.2 and 5.5): a task model programmed by demonstration with the
//! variant prior, and the two ways of mixing it with a teleoperator, state
//! shared control (SSC) and haptic shared control (HSC), in a simulated
//! teleoperation.
//!
//! **Task model** (§5.3.1, §5.4.3). Kinesthetic demonstrations of the skill
//! around the cap are generated in the collimator frame: the end effector
//! descends 8 cm onto the cap along the collimator z axis, holding the
//! orientation the cap requires (a yaw ψ* about z), then unlocks it with a
//! 10° clockwise rotation about z. Each demonstration has its own lateral
//! offset (1 cm: where on the cap it is grasped), tilt (0.6°) and grasp yaw (8°: the demonstrations of
//! removal and replacement hold the tilt tight but not the angle about the
//! unlocking axis), each sample 1 mm and 0.3° of tremor. The
//! poses on R³ × S³ are encoded in one Riemannian Gaussian
//! N(μ^skill, Σ^skill) (MLE, eqs. 2.38–2.45), mixed with the variant Gaussian
//! N(μ^var, 10 I₆) at the collimator base with equal priors 0.5. The
//! assistance is GMR from position to orientation, N_A = P(q | x) (eqs.
//! 2.55–2.61, 5.2).
//!
//! **Operator** (§5.4.2–5.4.3). A simulated teleoperator moves from a random
//! start 0.4–0.6 m away to the pre-grasp point above the cap (minimum-jerk),
//! descends, grasps, unlocks (−10° about z) and retreats, at 500 Hz. Their
//! intended orientation starts tilted (0.3–0.5 rad) with a yaw error
//! (≤ 0.4 rad), turns to the right yaw but keeps a residual tilt of 7–11°
//! (the operator cannot see the cap well), and carries low-pass (τ = 0.2 s)
//! tremor of 2 mm and 1.7°. Position is the operator's (as in the thesis,
//! only the orientation is assisted).
//!
//! **Shared control.** SSC commands the mean of N_A N_H (§5.3.2, eqs.
//! 2.46–2.49) with Σ_H = diag(0.5, 0.5, 0.001): the operator keeps the
//! unlocking axis. HSC drives a haptic interface (inertia 0.01, damping 0.1)
//! with the LQR of cost (5.3), R = diag(75, 75, 150), force (5.4), against the
//! operator's hand (stiffness 5, damping 0.2). Both come from
//! [`riepbd_control::shared`]; its [`teleoperation`] loop gives the authority
//! α of the assistance per sample (0: operator, 1: assistance). That loop
//! returns only α, so this module steps the same loop once more to record the
//! executed orientations (the SSC fused mean, the HSC interface state) and
//! checks that its α equals the library's.
//!
//! **Measured.** Mean authority inside the manipulation zone (0.08 m around
//! the cap, §5.4.4) and outside it, for SSC and HSC; the SSC level of
//! automation far from the cap (> 0.25 m) against its closed form
//! mean_i σ_H,i / (σ_H,i + σ_var) (the variant prior is wide, not infinitely
//! so); the tilt of the tool axis from the cap's axis while grasping, for
//! manual control (the operator's own command), SSC and HSC; and how much of
//! the operator's 10° unlocking rotation each scheme executes.

use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_control::shared::{
    OperatorScript, TeleopReport, hsc, operator_intention, ssc, teleoperation, with_variant,
};
use riepbd_control::{LqrConfig, Weight, discretize, lqr};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::rotation::{self, Quat};
use riepbd_manifold_core::{Manifold, ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_stats::mle::{self, MleOptions};
use riepbd_stats::{GaussNewton, Gaussian, Gmm, Gmr, GmrOptions, Par};
use serde::Serialize;

use crate::motion_profiles::{lerp, min_jerk, normal, uniform, yaw_then};
use crate::plot::{BLACK, Chart, Figure, GREY, palette};
use crate::{ExperimentError, Result, Run};

/// The cap in the collimator frame (m).
const CAP: [f64; 3] = [0.40, 0.20, 0.30];
/// Height of the pre-grasp point above the cap (m): the top of the demonstrations.
const PRE_GRASP: f64 = 0.08;
/// Radius of the manipulation zone around the cap (m, §5.4.4).
const ZONE: f64 = 0.08;
/// Distance (m) beyond which only the variant prior answers.
const FAR: f64 = 0.25;
/// Yaw of the orientation the cap requires (rad about the collimator z axis).
const CAP_YAW: f64 = 0.6;
/// Spread of the yaw at which the cap is grasped between demonstrations (rad).
const YAW_SPREAD: f64 = 8.0 * std::f64::consts::PI / 180.0;
/// The unlocking rotation: 10° clockwise about z.
const UNLOCK: f64 = -10.0 * std::f64::consts::PI / 180.0;
/// Σ_H of SSC (§5.4.3), in the tangent coordinates of S³ at μ_H.
const SIGMA_H: [f64; 3] = [0.5, 0.5, 0.001];
/// R of HSC (§5.4.3).
const R_HSC: [f64; 3] = [75.0, 75.0, 150.0];
/// Σ_var = 10 I (§5.4.3).
const SIGMA_VAR: f64 = 10.0;
/// Rate of the teleoperation loop (Hz).
const RATE_HZ: f64 = 500.0;
/// Stiffness and damping of the operator's hand on the haptic interface.
const HAND: (f64, f64) = (5.0, 0.2);

/// R³ × S³: the end-effector pose.
fn pose_manifold() -> Result<SharedManifold> {
    let parts = vec![Euclidean::new(3)?.shared(), Quaternion.shared()];
    Ok(Product::new(parts)?.shared())
}

/// A random rotation vector of norm in `range` orthogonal to z.
fn horizontal(rng: &mut StdRng, range: std::ops::Range<f64>) -> [f64; 3] {
    let (phi, norm) = (
        uniform(rng, 0.0..std::f64::consts::TAU),
        uniform(rng, range),
    );
    [norm * phi.cos(), norm * phi.sin(), 0.0]
}

fn cap_plus(dz: f64) -> [f64; 3] {
    [CAP[0], CAP[1], CAP[2] + dz]
}

/// `n` kinesthetic demonstrations of `samples` poses each, rows of R³ × S³
/// (see the module documentation).
fn demonstrations(rng: &mut StdRng, n: usize, samples: usize) -> Vec<f64> {
    let mut data = Vec::with_capacity(n * samples * 7);
    for _ in 0..n {
        let offset = [0.01 * normal(rng), 0.01 * normal(rng)];
        let tilt = [0.01 * normal(rng), 0.01 * normal(rng), 0.0];
        let yaw = YAW_SPREAD * normal(rng);
        for k in 0..samples {
            let s = k as f64 / (samples - 1) as f64;
            let height = PRE_GRASP * (1.0 - s / 0.6).max(0.0);
            let unlock = UNLOCK * ((s - 0.7) / 0.3).clamp(0.0, 1.0);
            let p = [
                CAP[0] + offset[0] + 0.001 * normal(rng),
                CAP[1] + offset[1] + 0.001 * normal(rng),
                CAP[2] + height + 0.001 * normal(rng),
            ];
            let noise = [0, 1, 2].map(|i| tilt[i] + 0.005 * normal(rng));
            data.extend(p);
            data.extend(yaw_then(CAP_YAW + yaw + unlock, noise));
        }
    }
    data
}

/// The task model with the variant prior and its GMR P(q | x).
struct TaskModel {
    skill: Gaussian,
    gmr: Gmr,
}

fn task_model(manifold: &SharedManifold, data: &[f64]) -> Result<TaskModel> {
    let (skill, _) = mle::fit(manifold.clone(), data, None, &MleOptions::default())?;
    let task = Gmm::new(vec![1.0], vec![skill.clone()])?;
    let variant_mean = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let model = with_variant(&task, variant_mean, &Weight::Isotropic(SIGMA_VAR), 0.5)?;
    let gmr = Gmr::new(&model, &[0], GmrOptions::default())?;
    Ok(TaskModel { skill, gmr })
}

/// The phases of a trial (s).
#[derive(Debug, Clone, Copy)]
struct Phases {
    approach: f64,
    descend: f64,
    grasp: f64,
    unlock: f64,
    retreat: f64,
}

impl Phases {
    fn scaled(s: f64) -> Self {
        Phases {
            approach: 4.0 * s,
            descend: 2.0 * s,
            grasp: 1.0 * s,
            unlock: 1.5 * s,
            retreat: 2.5 * s,
        }
    }

    /// Start times of descend, grasp, unlock and retreat, and the end.
    fn marks(&self) -> [f64; 5] {
        let a = self.approach;
        let b = a + self.descend;
        let c = b + self.grasp;
        let d = c + self.unlock;
        [a, b, c, d, d + self.retreat]
    }
}

/// One simulated operator: GMR inputs (positions) and noisy intentions.
#[derive(Debug, Clone)]
struct Trial {
    positions: Vec<[f64; 3]>,
    intentions: Vec<Quat>,
    /// Sample indices of the grasp phase (before unlocking) and of the unlock.
    grasp: std::ops::Range<usize>,
    unlock: std::ops::Range<usize>,
}

/// Low-pass (AR(1), time constant `tau`) Gaussian noise of standard
/// deviation `sigma` in three channels.
struct Tremor {
    a: f64,
    sigma: f64,
    state: [f64; 3],
}

impl Tremor {
    fn new(tau: f64, sigma: f64, rng: &mut StdRng) -> Self {
        Tremor {
            a: (-1.0 / (tau * RATE_HZ)).exp(),
            sigma,
            state: [0; 3].map(|_| sigma * normal(rng)),
        }
    }

    fn next(&mut self, rng: &mut StdRng) -> [f64; 3] {
        let b = (1.0 - self.a * self.a).sqrt() * self.sigma;
        for x in &mut self.state {
            *x = self.a * *x + b * normal(rng);
        }
        self.state
    }
}

/// The operator's noise-free pose at time `t`.
fn scripted_pose(t: f64, ph: &Phases, start: &[f64; 3], q0: &Quat, qg: &Quat) -> ([f64; 3], Quat) {
    let [d, g, u, r, _] = ph.marks();
    let pre = cap_plus(PRE_GRASP);
    if t < d {
        let s = min_jerk(t / ph.approach);
        (lerp(start, &pre, s), slerp(q0, qg, s))
    } else if t < g {
        (lerp(&pre, &CAP, min_jerk((t - d) / ph.descend)), *qg)
    } else if t < u {
        (CAP, *qg)
    } else if t < r {
        let s = min_jerk((t - u) / ph.unlock);
        let turn = rotation::quat_from_rotation_vector(&[0.0, 0.0, UNLOCK * s]);
        (CAP, rotation::quat_mul(qg, &turn))
    } else {
        let turn = rotation::quat_from_rotation_vector(&[0.0, 0.0, UNLOCK]);
        let s = min_jerk((t - r) / ph.retreat);
        (lerp(&CAP, start, s), rotation::quat_mul(qg, &turn))
    }
}

/// The geodesic from `a` to `b` at fraction `s`: a ∗ Exp(s Log(a⁻¹ b)).
fn slerp(a: &Quat, b: &Quat, s: f64) -> Quat {
    let w = rotation::quat_log(&rotation::quat_conj_mul(a, b));
    rotation::quat_mul(a, &rotation::quat_exp(&w.map(|x| s * x)))
}

fn trial(rng: &mut StdRng, ph: &Phases) -> Trial {
    let dir = horizontal(rng, 0.3..0.45);
    let start = [CAP[0] + dir[0], CAP[1] + dir[1], CAP[2] + 0.3];
    let q0 = yaw_then(CAP_YAW + uniform(rng, -0.4..0.4), horizontal(rng, 0.3..0.5));
    let bias = horizontal(rng, 7f64.to_radians()..11f64.to_radians());
    let qg = yaw_then(CAP_YAW, bias);
    let mut pos_noise = Tremor::new(0.2, 0.002, rng);
    let mut rot_noise = Tremor::new(0.2, 1.7f64.to_radians(), rng);
    let marks = ph.marks();
    let n = (marks[4] * RATE_HZ).round() as usize;
    let index = |t: f64| ((t * RATE_HZ).round() as usize).min(n);
    let mut out = Trial {
        positions: Vec::with_capacity(n),
        intentions: Vec::with_capacity(n),
        grasp: index(marks[1])..index(marks[2]),
        unlock: index(marks[2])..index(marks[3]),
    };
    for k in 0..n {
        let (p, q) = scripted_pose(k as f64 / RATE_HZ, ph, &start, &q0, &qg);
        let dp = pos_noise.next(rng);
        let dq = rotation::quat_from_rotation_vector(&rot_noise.next(rng));
        out.positions.push([0, 1, 2].map(|i| p[i] + dp[i]));
        out.intentions.push(rotation::quat_mul(&q, &dq));
    }
    out
}

/// The HSC interface: config of the LQR and the sampled mechanical system.
struct Interface {
    config: LqrConfig,
    /// Rows of [A_d B_d] acting on [0; v] and f: the velocity columns of A_d
    /// (2d × d) and B_d (2d × d), row-major.
    ad_v: Vec<f64>,
    bd: Vec<f64>,
}

impl Interface {
    fn new() -> Result<Self> {
        let config = LqrConfig::unit()
            .inertia(Weight::Isotropic(0.01))
            .damping(Weight::Isotropic(0.1))
            .control_cost(Weight::Diagonal(R_HSC.to_vec()))
            .regularization(0.0);
        let d = 3;
        let (a, b, _) = lqr::plant(d, &config)?;
        let (ad, bd) = discretize(a.as_ref(), b.as_ref(), 1.0 / RATE_HZ, Par::Seq)?;
        Ok(Interface {
            config,
            ad_v: (0..2 * d)
                .flat_map(|i| (0..d).map(move |j| (i, d + j)))
                .map(|ij| ad[ij])
                .collect(),
            bd: (0..2 * d)
                .flat_map(|i| (0..d).map(move |j| (i, j)))
                .map(|ij| bd[ij])
                .collect(),
        })
    }

    /// One zero-order-hold period under force `f`: [δ; v'] = A_d [0; v] +
    /// B_d f, x ← Exp_x(δ), v ← Γ_{x→x'} v'.
    fn step(&self, m: &dyn Manifold, x: &mut Vec<f64>, v: &mut Vec<f64>, f: &[f64]) -> Result<()> {
        let d = v.len();
        let inc: Vec<f64> = (0..2 * d)
            .map(|i| {
                (0..d)
                    .map(|j| self.ad_v[i * d + j] * v[j] + self.bd[i * d + j] * f[j])
                    .sum()
            })
            .collect();
        let next = m.exp(x, &inc[..d])?;
        *v = m.transport(x, &next, &inc[d..])?;
        *x = next;
        Ok(())
    }
}

/// What the executed orientations of one trial were.
struct Executed {
    ssc: Vec<Quat>,
    hsc: Vec<Quat>,
    /// α of the HSC interface state and of the SSC command, recomputed here.
    ssc_authority: Vec<Option<f64>>,
    hsc_authority: Vec<Option<f64>>,
}

/// α = ⟨Log_{μ_H}(x), Log_{μ_H}(μ_A)⟩ / ‖Log_{μ_H}(μ_A)‖² (the authority
/// of [`teleoperation`]).
fn authority(m: &dyn Manifold, mu_h: &[f64], mu_a: &[f64], x: &[f64]) -> Result<Option<f64>> {
    let (to_a, to_x) = (m.log(mu_h, mu_a)?, m.log(mu_h, x)?);
    let nn: f64 = to_a.iter().map(|a| a * a).sum();
    Ok((nn >= 1e-18).then(|| to_a.iter().zip(&to_x).map(|(a, b)| a * b).sum::<f64>() / nn))
}

fn quat_of(x: &[f64]) -> Quat {
    [x[0], x[1], x[2], x[3]]
}

/// Steps SSC and HSC through the trial, recording the executed orientations.
fn execute(gmr: &Gmr, tr: &Trial, iface: &Interface) -> Result<Executed> {
    let m_out = gmr.output_manifold().clone();
    let m: &dyn Manifold = &*m_out;
    let gn = GaussNewton::default();
    let confidence = Weight::Diagonal(SIGMA_H.to_vec());
    let n = tr.positions.len();
    let mut ex = Executed {
        ssc: Vec::with_capacity(n),
        hsc: Vec::with_capacity(n),
        ssc_authority: Vec::with_capacity(n),
        hsc_authority: Vec::with_capacity(n),
    };
    let mut xs = tr.intentions[0].to_vec();
    let mut vs = vec![0.0; 3];
    let mut u = vec![0.0; 3];
    for (p, q) in tr.positions.iter().zip(&tr.intentions) {
        let assist = gmr.predict(p)?;
        let operator = operator_intention(m_out.clone(), q.to_vec(), &confidence)?;
        let fused = ssc(&assist, &operator, &gn, Par::Seq)?.fused;
        ex.ssc_authority
            .push(authority(m, q, assist.mean(), fused.mean())?);
        ex.ssc.push(quat_of(fused.mean()));
        let law = hsc(&assist, &iface.config)?;
        law.control_into(&xs, &vs, &mut u)?;
        let fa = m.transport(assist.mean(), &xs, &u)?;
        let pull = m.log(&xs, q)?;
        let f: Vec<f64> = (0..3)
            .map(|i| HAND.0 * pull[i] - HAND.1 * vs[i] + fa[i])
            .collect();
        iface.step(m, &mut xs, &mut vs, &f)?;
        ex.hsc_authority.push(authority(m, q, assist.mean(), &xs)?);
        ex.hsc.push(quat_of(&xs));
    }
    Ok(ex)
}

/// The library's teleoperation loop on the same (already noisy) operator.
fn library_report(gmr: &Gmr, tr: &Trial, iface: &Interface, seed: u64) -> Result<TeleopReport> {
    let script = OperatorScript::new()
        .inputs(tr.positions.iter().flatten().copied().collect())
        .intentions(tr.intentions.iter().flatten().copied().collect())
        .confidence(Weight::Diagonal(SIGMA_H.to_vec()))
        .noise(0.0)
        .stiffness(HAND.0)
        .damping(HAND.1)
        .seed(seed);
    Ok(teleoperation(gmr, &script, &iface.config, RATE_HZ)?)
}

/// Angle (rad) between the tool z axes of `q` and of the cap's orientation.
fn tilt(q: &Quat, cap: &Quat) -> f64 {
    let (a, b) = (
        rotation::quat_rotate(q, &[0.0, 0.0, 1.0]),
        rotation::quat_rotate(cap, &[0.0, 0.0, 1.0]),
    );
    let dot = a.iter().zip(&b).map(|(x, y)| x * y).sum::<f64>();
    dot.clamp(-1.0, 1.0).acos()
}

/// Rotation (rad) about z of `q` relative to `cap`.
fn yaw_from(q: &Quat, cap: &Quat) -> f64 {
    rotation::quat_to_rotation_vector(&rotation::quat_conj_mul(cap, q))[2]
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn mean_where(values: &[Option<f64>], mask: &[bool], want: bool) -> Vec<f64> {
    values
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m == want)
        .filter_map(|(v, _)| *v)
        .collect()
}

/// Per-trial numbers stored in the report.
#[derive(Debug, Clone, Serialize)]
struct TrialResult {
    samples: usize,
    ssc_authority_inside: f64,
    ssc_authority_outside: f64,
    hsc_authority_inside: f64,
    hsc_authority_outside: f64,
    ssc_level_far: f64,
    tilt_manual_deg: f64,
    tilt_ssc_deg: f64,
    tilt_hsc_deg: f64,
    unlock_manual_deg: f64,
    unlock_ssc_deg: f64,
    unlock_hsc_deg: f64,
    max_authority_mismatch: f64,
}

/// The largest |α_here − α_library| over the defined samples.
fn mismatch(a: &[Option<f64>], b: &[Option<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| match (x, y) {
            (Some(x), Some(y)) => (x - y).abs(),
            (None, None) => 0.0,
            _ => f64::INFINITY,
        })
        .fold(0.0, f64::max)
}

/// Unlock rotation executed by the end of the unlock phase (deg).
fn unlock_deg(qs: &[Quat], tr: &Trial, cap: &Quat) -> f64 {
    let (a, b) = (tr.unlock.start, tr.unlock.end.saturating_sub(1));
    (yaw_from(&qs[b], cap) - yaw_from(&qs[a], cap)).to_degrees()
}

fn evaluate(
    tr: &Trial,
    ex: &Executed,
    lib: &TeleopReport,
    inside: &[bool],
    cap: &Quat,
) -> TrialResult {
    let tilt_over = |qs: &[Quat]| {
        let v: Vec<f64> = qs[tr.grasp.clone()].iter().map(|q| tilt(q, cap)).collect();
        mean(&v).to_degrees()
    };
    let level: Vec<Option<f64>> = lib.ssc_level.iter().map(|l| Some(*l)).collect();
    let far: Vec<bool> = tr
        .positions
        .iter()
        .map(|p| distance_to_cap(p) > FAR)
        .collect();
    TrialResult {
        samples: tr.positions.len(),
        ssc_authority_inside: mean(&mean_where(&lib.ssc_authority, inside, true)),
        ssc_authority_outside: mean(&mean_where(&lib.ssc_authority, inside, false)),
        hsc_authority_inside: mean(&mean_where(&lib.hsc_authority, inside, true)),
        hsc_authority_outside: mean(&mean_where(&lib.hsc_authority, inside, false)),
        ssc_level_far: mean(&mean_where(&level, &far, true)),
        tilt_manual_deg: tilt_over(&tr.intentions),
        tilt_ssc_deg: tilt_over(&ex.ssc),
        tilt_hsc_deg: tilt_over(&ex.hsc),
        unlock_manual_deg: unlock_deg(&tr.intentions, tr, cap),
        unlock_ssc_deg: unlock_deg(&ex.ssc, tr, cap),
        unlock_hsc_deg: unlock_deg(&ex.hsc, tr, cap),
        max_authority_mismatch: mismatch(&ex.ssc_authority, &lib.ssc_authority)
            .max(mismatch(&ex.hsc_authority, &lib.hsc_authority)),
    }
}

fn distance_to_cap(p: &[f64; 3]) -> f64 {
    p.iter()
        .zip(&CAP)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

/// Every `step`-th sample of `values` against time.
fn series(values: impl Iterator<Item = Option<f64>>, step: usize) -> Vec<(f64, f64)> {
    values
        .enumerate()
        .step_by(step)
        .filter_map(|(k, v)| v.map(|v| (k as f64 / RATE_HZ, v)))
        .collect()
}

/// Everything the figures need from the first trial and all trials.
struct Shown<'a> {
    trial: &'a Trial,
    executed: &'a Executed,
    report: &'a TeleopReport,
    all: Vec<(&'a Trial, &'a TeleopReport)>,
    skill: &'a Gaussian,
    cap: Quat,
}

fn authority_figure(s: &Shown<'_>) -> Figure {
    let step = 10;
    let mut time = Chart::new("Authority of the assistance along trial 1")
        .labels("time (s)", "authority α / level of automation")
        .ranges((0.0, s.trial.positions.len() as f64 / RATE_HZ), (-0.1, 1.1));
    let zone = series(
        s.trial
            .positions
            .iter()
            .map(|p| Some(f64::from(u8::from(distance_to_cap(p) <= ZONE)))),
        step,
    );
    time.line(zone, GREY, Some("inside the zone (0/1)"))
        .line(
            series(s.report.ssc_authority.iter().copied(), step),
            palette(0),
            Some("SSC α"),
        )
        .line(
            series(s.report.ssc_level.iter().map(|l| Some(*l)), step),
            palette(2),
            Some("SSC tr(W_A)/d"),
        )
        .line(
            series(s.report.hsc_authority.iter().copied(), step),
            palette(1),
            Some("HSC α"),
        );
    let mut dist = Chart::new("Authority against distance to the cap (all trials)")
        .labels("distance to the cap (m)", "authority α")
        .ranges((0.0, 0.75), (-0.1, 1.1));
    let (mut ssc_pts, mut hsc_pts) = (Vec::new(), Vec::new());
    for (tr, rep) in &s.all {
        for k in (0..tr.positions.len()).step_by(4 * step) {
            let d = distance_to_cap(&tr.positions[k]);
            ssc_pts.extend(rep.ssc_authority[k].map(|a| (d, a)));
            hsc_pts.extend(rep.hsc_authority[k].map(|a| (d, a)));
        }
    }
    dist.points(ssc_pts, palette(0), Some("SSC"))
        .points(hsc_pts, palette(1), Some("HSC"))
        .segment((ZONE, -0.1), (ZONE, 1.1), BLACK);
    Figure::grid(vec![time.into(), dist.into()], 2).panel_size(560, 420)
}

fn trajectory_figure(s: &Shown<'_>) -> Result<Figure> {
    let step = 10;
    let mut path = Chart::new("Operator paths, skill and zone (collimator x–z)")
        .labels("x (m)", "z (m)")
        .equal_aspect();
    for (tr, _) in s.all.iter().skip(1) {
        path.thin_line(
            tr.positions
                .iter()
                .step_by(step)
                .map(|p| (p[0], p[2]))
                .collect(),
            GREY,
        );
    }
    path.line(
        s.trial
            .positions
            .iter()
            .step_by(step)
            .map(|p| (p[0], p[2]))
            .collect(),
        palette(0),
        Some("operator, trial 1"),
    );
    let (mu, c) = (s.skill.mean(), s.skill.cov());
    path.ellipse((mu[0], mu[2]), [c[0], c[2], c[12], c[14]], 2.0, palette(2))
        .ellipse(
            (CAP[0], CAP[2]),
            [ZONE * ZONE, 0.0, 0.0, ZONE * ZONE],
            1.0,
            GREY,
        )
        .points(vec![(CAP[0], CAP[2])], BLACK, Some("cap"));
    let over = |qs: &[Quat], f: &dyn Fn(&Quat) -> f64| -> Vec<(f64, f64)> {
        series(qs.iter().map(|q| Some(f(q).to_degrees())), step)
    };
    let cap = s.cap;
    let tilt_of = |q: &Quat| tilt(q, &cap);
    let yaw_of = |q: &Quat| yaw_from(q, &cap);
    let mut tilt_chart = Chart::new("Tilt of the tool axis from the cap axis, trial 1")
        .labels("time (s)", "tilt (deg)");
    let mut yaw_chart = Chart::new("Rotation about the cap axis (unlocking), trial 1")
        .labels("time (s)", "yaw − cap yaw (deg)");
    for (chart, f) in [
        (&mut tilt_chart, &tilt_of as &dyn Fn(&Quat) -> f64),
        (&mut yaw_chart, &yaw_of),
    ] {
        chart
            .line(
                over(&s.trial.intentions, f),
                GREY,
                Some("operator (manual)"),
            )
            .line(over(&s.executed.ssc, f), palette(0), Some("SSC executed"))
            .line(over(&s.executed.hsc, f), palette(1), Some("HSC executed"));
    }
    if s.trial.positions.is_empty() {
        return Err(ExperimentError::Data("empty teleoperation trial".into()));
    }
    Ok(Figure::grid(
        vec![path.into(), tilt_chart.into(), yaw_chart.into()],
        3,
    ))
}

/// Runs the demo.
///
/// # Errors
/// The errors of the statistics, control and plotting layers.
pub(crate) fn run(run: &mut Run) -> Result<()> {
    let mut rng = StdRng::seed_from_u64(run.seed());
    let manifold = pose_manifold()?;
    let demos = demonstrations(&mut rng, run.size(8, 4), run.size(200, 100));
    let model = task_model(&manifold, &demos)?;
    let cap = yaw_then(CAP_YAW, [0.0; 3]);
    let iface = Interface::new()?;
    let phases = Phases::scaled(if run.quick() { 0.5 } else { 1.0 });
    let n_trials = run.size(11, 2);
    let bar = run.progress(n_trials as u64, "teleoperation trials");
    let mut trials = Vec::with_capacity(n_trials);
    for i in 0..n_trials {
        let tr = trial(&mut rng, &phases);
        let ex = execute(&model.gmr, &tr, &iface)?;
        let lib = library_report(&model.gmr, &tr, &iface, run.seed() + i as u64)?;
        trials.push((tr, ex, lib));
        bar.inc(1);
    }
    bar.finish_and_clear();
    let results: Vec<TrialResult> = trials
        .iter()
        .map(|(tr, ex, lib)| {
            let inside: Vec<bool> = tr
                .positions
                .iter()
                .map(|p| distance_to_cap(p) <= ZONE)
                .collect();
            evaluate(tr, ex, lib, &inside, &cap)
        })
        .collect();
    let at_cap = model.gmr.predict(&CAP)?;
    record(run, &results, &model.skill, operator_share(&at_cap))?;
    let shown = Shown {
        trial: &trials[0].0,
        executed: &trials[0].1,
        report: &trials[0].2,
        all: trials.iter().map(|(t, _, r)| (t, r)).collect(),
        skill: &model.skill,
        cap,
    };
    run.figure("authority", &authority_figure(&shown))?;
    run.figure("trajectories", &trajectory_figure(&shown)?)?;
    Ok(())
}

/// The closed-form SSC level of automation where only the variant answers:
/// W_A = Σ_d Λ_A = (Λ_A + Λ_H)⁻¹ Λ_A with Σ_A = σ_var I and Σ_H diagonal.
fn variant_level() -> f64 {
    SIGMA_H.iter().map(|s| s / (s + SIGMA_VAR)).sum::<f64>() / 3.0
}

/// The operator's share of the rotation about the unlocking axis under SSC
/// at the cap, Σ_A,zz / (Σ_A,zz + Σ_H,zz) (the z row of I − W_A when the
/// couplings are negligible).
fn operator_share(assist_at_cap: &Gaussian) -> f64 {
    let s_zz = assist_at_cap.cov()[8];
    s_zz / (s_zz + SIGMA_H[2])
}

fn record(run: &mut Run, results: &[TrialResult], skill: &Gaussian, share: f64) -> Result<()> {
    let avg = |f: &dyn Fn(&TrialResult) -> f64| mean(&results.iter().map(f).collect::<Vec<_>>());
    run.metric(
        "ssc_authority_inside",
        avg(&|r| r.ssc_authority_inside),
        "",
        "mean SSC authority α within 0.08 m of the cap",
    );
    run.metric(
        "ssc_authority_outside",
        avg(&|r| r.ssc_authority_outside),
        "",
        "mean SSC authority α farther than 0.08 m from the cap",
    );
    run.metric(
        "hsc_authority_inside",
        avg(&|r| r.hsc_authority_inside),
        "",
        "mean HSC authority α within 0.08 m of the cap",
    );
    run.metric(
        "hsc_authority_outside",
        avg(&|r| r.hsc_authority_outside),
        "",
        "mean HSC authority α farther than 0.08 m from the cap",
    );
    run.metric(
        "ssc_level_far",
        avg(&|r| r.ssc_level_far),
        "",
        "SSC level of automation tr(W_A)/d beyond 0.25 m from the cap (closed form in the details)",
    );
    run.metric(
        "tilt_manual",
        avg(&|r| r.tilt_manual_deg),
        "deg",
        "tilt of the tool axis from the cap axis while grasping, manual control",
    );
    run.metric(
        "tilt_ssc",
        avg(&|r| r.tilt_ssc_deg),
        "deg",
        "the same with SSC",
    );
    run.metric(
        "tilt_hsc",
        avg(&|r| r.tilt_hsc_deg),
        "deg",
        "the same with HSC",
    );
    run.metric(
        "unlock_ssc",
        avg(&|r| r.unlock_ssc_deg),
        "deg",
        "unlocking rotation executed with SSC (the operator commands -10°)",
    );
    run.metric(
        "unlock_hsc",
        avg(&|r| r.unlock_hsc_deg),
        "deg",
        "unlocking rotation executed with HSC",
    );
    let mism = results
        .iter()
        .map(|r| r.max_authority_mismatch)
        .fold(0.0, f64::max);
    run.detail("trials", results);
    run.detail("ssc_operator_share_unlock_axis", share);
    run.detail(
        "ssc_unlock_predicted_deg",
        share * avg(&|r| r.unlock_manual_deg),
    );
    run.detail("ssc_level_far_closed_form", variant_level());
    run.detail("max_authority_mismatch_with_library", mism);
    run.detail(
        "skill",
        serde_json::json!({ "mean": skill.mean(), "cov": skill.cov() }),
    );
    run.detail(
        "setup",
        serde_json::json!({
            "cap": CAP, "zone_radius": ZONE, "sigma_h": SIGMA_H, "r_hsc": R_HSC,
            "sigma_var": SIGMA_VAR, "rate_hz": RATE_HZ, "hand_stiffness": HAND.0,
            "hand_damping": HAND.1,
        }),
    );
    Ok(())
}

//! Synergies of bimanual manipulation and their Riemannian LQR (thesis §3.3–3.4.1,
//! Figs. 3.3–3.5).
//!
//! Setup: two Barrett WAMs, bases 0.9 m apart along x₂, hold a ball between
//! their hands. The hand poses (R³ × Quat)² of a grasp are found by IK (the
//! hands 0.3 m apart, at 0.5 m in front and 0.35 m up); the demonstrations of
//! each behaviour move both hands around that grasp, as the kinesthetic ones
//! of the thesis:
//!
//! - **i) horizontal planar translation**: both hands shifted by the same
//!   (a, b, 0), no rotation;
//! - **ii) vertical planar rotation**: the grasp rotated rigidly about the
//!   global x₁ axis through the ball centre by φ (positions on circles in the
//!   x₂–x₃ plane, orientations q ↦ R_x(φ) q);
//! - **iii) translation coupled with rotation**: both hands shifted by d
//!   along x₂ (the axis through the hands) while rotating about that axis by
//!   κ d, up to ±1.2 rad.
//!
//! Every sample carries 2 mm of position noise and 0.01 rad of orientation
//! noise. Per behaviour: the Riemannian MLE (2.38–2.45) with its correlation
//! matrix (Fig. 3.3b); the eigen-spectra of the Riemannian covariance (12
//! values) and of the covariance of the ambient coordinates (14 values,
//! quaternions as R⁴) (§3.4.1, Fig. 3.5), counted as significant above ten
//! times the variance of the sample noise.
//!
//! Control: the LQR in the tangent space of the mean (3.2–3.6) with Q from
//! Σ⁻¹ plus the 10⁻³ I prior (3.9), the inertia, damping and control cost of
//! §3.4, at 500 Hz. For behaviour iii the step response from a 5 cm / 0.1 rad
//! offset of both hands is simulated on the manifold (Fig. 3.4) and compared
//! with the sampled linear system ξ_{k+1} = (A_d − B_d L) ξ_k; along it the
//! joint torques of both WAMs follow from eq. (3.10), τ = τ_g(q) + J(q)ᵀ u,
//! with q from IK on the simulated hand poses (every 10th control step).

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use riepbd_control::faer::Mat;
use riepbd_control::synergy;
use riepbd_control::{BIMANUAL_RATE_HZ, LqrConfig, RiemannianLqr, discretize, lqr};
use riepbd_kinematics::ik::{self, IkOptions, IkTarget};
use riepbd_kinematics::{Chain, Pose, robots};
use riepbd_manifold_core::{Manifold, ManifoldExt, SharedManifold, rotation};
use riepbd_stats::mle::{self, MleOptions};
use riepbd_stats::{Gaussian, Par, Regularization, correlation};
use serde::Serialize;

use crate::bimanual_pouring::data::{WIDTH, two_hands};
use crate::plot::{Bars, Chart, Figure, Heatmap, Panel, palette};
use crate::task_torques::{effort_ratio, hand_force};
use crate::{ExperimentError, Result, Run};

/// World positions of the two WAM bases (left, right); the bases are not
/// rotated.
const BASES: [[f64; 3]; 2] = [[0.0, 0.45, 0.0], [0.0, -0.45, 0.0]];

/// The three behaviours.
const BEHAVIOURS: [&str; 3] = ["i) translation", "ii) rotation", "iii) coupled"];

/// Runs the demo.
pub(crate) fn run(run: &mut Run) -> Result<()> {
    let mut rng = StdRng::seed_from_u64(run.seed());
    let wam = robots::chain("wam")?;
    let (grasp, q_grasp) = grasp(&wam)?;
    let manifold = two_hands()?;
    let samples = run.size(200, 60);
    let mut heatmaps: Vec<Panel> = Vec::new();
    let mut bars: Vec<Panel> = Vec::new();
    let mut models = Vec::new();
    for (b, name) in BEHAVIOURS.iter().enumerate() {
        let data = behaviour_samples(&mut rng, &grasp, b, samples)?;
        let model = fit(&manifold, &data)?;
        let corr = correlation(model.cov(), model.dim())?;
        heatmaps.push(Heatmap::new(&format!("{name}: correlation"), labels(), corr).into());
        let spectra = synergy::spectra(manifold.clone(), &data)?;
        let (riem, eucl) = (
            significant(&spectra.riemannian),
            significant(&spectra.euclidean),
        );
        let key = ["translation", "rotation", "coupled"][b];
        run.metric(
            &format!("{key}_riemannian_synergies"),
            riem as f64,
            "",
            &format!("{name}: Riemannian eigenvalues above 10x the noise variance (Fig. 3.5)"),
        );
        run.metric(
            &format!("{key}_euclidean_synergies"),
            eucl as f64,
            "",
            &format!("{name}: the same for the Euclidean (quaternions as R^4) covariance"),
        );
        #[derive(Serialize)]
        struct Spectra<'a> {
            riemannian: &'a [f64],
            euclidean: &'a [f64],
        }
        run.detail(
            &format!("{key}_spectra"),
            Spectra {
                riemannian: &spectra.riemannian,
                euclidean: &spectra.euclidean,
            },
        );
        bars.push(spectrum_bars(name, &spectra.riemannian, &spectra.euclidean).into());
        models.push(model);
    }
    run.figure("correlations", &Figure::grid(heatmaps, 3))?;
    run.figure("spectra", &Figure::grid(bars, 3))?;

    let coupled = &models[2];
    let lqr = RiemannianLqr::new(coupled, &LqrConfig::bimanual())?;
    let duration = if run.quick() { 0.5 } else { 1.5 };
    let steps = (duration * BIMANUAL_RATE_HZ).round() as usize;
    let start = offset_start(&*manifold, coupled.mean())?;
    let traj = lqr.simulate(&start, &[0.0; 12], BIMANUAL_RATE_HZ, steps)?;
    let linear = linear_response(&lqr, &traj.states[..24], steps)?;
    let gap = traj
        .states
        .chunks_exact(24)
        .zip(linear.chunks_exact(24))
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let initial = norm(&traj.states[..12]);
    let settle = traj
        .states
        .chunks_exact(24)
        .zip(&traj.times)
        .filter(|(s, _)| norm(&s[..12]) > 0.05 * initial)
        .map(|(_, t)| *t)
        .fold(0.0, f64::max);
    run.metric(
        "step_manifold_vs_linear",
        gap,
        "",
        "largest |ξ_manifold − ξ_linear| over the step response of behaviour iii (500 Hz)",
    );
    run.metric(
        "step_settling_time",
        settle,
        "s",
        "last time the pose error ‖ε‖ exceeds 5 % of its initial value",
    );
    run.metric(
        "step_final_error",
        norm(&traj.states[traj.states.len() - 24..traj.states.len() - 12]) / initial,
        "",
        "pose error at the end of the step response relative to the start",
    );
    let step = step_chart(&traj.times, &traj.states, &linear);

    let torques = torques_along(run, &wam, &q_grasp, &*manifold, &lqr, &traj)?;
    let torque_chart = torque_chart(&torques);
    run.figure(
        "step-response",
        &Figure::grid(vec![step.into(), torque_chart.into()], 2),
    )?;
    Ok(())
}

/// Variance of the per-sample noise in tangent units: 0.01 rad of body
/// rotation is 0.005 in the quaternion tangent (β = ω/2), squared.
const NOISE_VARIANCE: f64 = 2.5e-5;

/// The number of eigenvalues above ten times [`NOISE_VARIANCE`]: the
/// synergies that are more than noise.
fn significant(spectrum: &[f64]) -> usize {
    spectrum
        .iter()
        .filter(|&&v| v > 10.0 * NOISE_VARIANCE)
        .count()
}

/// The MLE with the 10⁻³ I prior of §3.4.
fn fit(manifold: &SharedManifold, rows: &[f64]) -> Result<Gaussian> {
    let opts = MleOptions::new().regularization(Regularization::floor(1e-3));
    Ok(mle::fit(manifold.clone(), rows, None, &opts)?.0)
}

/// Labels of the 12 tangent coordinates.
fn labels() -> Vec<String> {
    let mut out = Vec::new();
    for hand in ["L", "R"] {
        out.extend((1..=3).map(|k| format!("x{hand}{k}")));
        out.extend((1..=3).map(|k| format!("w{hand}{k}")));
    }
    out
}

/// The grasp: both hands by IK at 0.5 m in front, 0.35 m up and ±0.15 m in
/// x₂, the orientation left loose (σ = 3 rad) so the arm picks a natural one.
/// Returns the world hand poses as a point of (R³ × Quat)² and the joint
/// angles of each WAM.
fn grasp(wam: &Chain) -> Result<(Vec<f64>, [Vec<f64>; 2])> {
    let mut point = Vec::with_capacity(WIDTH);
    let mut qs: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for (arm, side) in [1.0, -1.0].into_iter().enumerate() {
        let target = [0.5, 0.15 * side, 0.35];
        let local = sub(&target, &BASES[arm]);
        let pose = Pose {
            position: local,
            orientation: [1.0, 0.0, 0.0, 0.0],
        };
        let mut cov = vec![0.0; 36];
        for k in 0..6 {
            cov[k * 7] = if k < 3 { 1e-6 } else { 9.0 };
        }
        let target = IkTarget::with_covariance(pose, &cov)?;
        let q0 = [0.0, 0.6 * side, 0.0, 1.5, 0.0, 0.3, 0.0];
        let sol = ik::solve_best(wam, &target, &q0, &IkOptions::default())?;
        let reached = wam.pose(&sol.q)?;
        point.extend(add(&reached.position, &BASES[arm]));
        point.extend(reached.orientation);
        qs[arm] = sol.q;
    }
    Ok((point, qs))
}

fn add(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The hand positions and orientations of `point` ((R³ × Quat)²).
fn hands(point: &[f64]) -> [([f64; 3], rotation::Quat); 2] {
    let hand = |o: usize| {
        (
            [point[o], point[o + 1], point[o + 2]],
            [point[o + 3], point[o + 4], point[o + 5], point[o + 6]],
        )
    };
    [hand(0), hand(7)]
}

/// Both hands moved rigidly: rotated by `r` about `centre`, then shifted by
/// `shift`.
fn moved(grasp: &[f64], centre: &[f64; 3], r: &rotation::Quat, shift: &[f64; 3]) -> Vec<f64> {
    let mut out = Vec::with_capacity(WIDTH);
    for (x, q) in hands(grasp) {
        let rel = rotation::quat_rotate(r, &sub(&x, centre));
        out.extend(add(&add(&rel, centre), shift));
        out.extend(rotation::quat_mul(r, &q));
    }
    out
}

/// `n` samples of behaviour `b` around the grasp (see the module doc).
fn behaviour_samples(rng: &mut StdRng, grasp: &[f64], b: usize, n: usize) -> Result<Vec<f64>> {
    let [(xl, _), (xr, _)] = hands(grasp);
    let centre = [
        0.5 * (xl[0] + xr[0]),
        0.5 * (xl[1] + xr[1]),
        0.5 * (xl[2] + xr[2]),
    ];
    let axis = {
        let d = sub(&xl, &xr);
        let l = norm(&d);
        [d[0] / l, d[1] / l, d[2] / l]
    };
    let uniform = |rng: &mut StdRng, half: f64| rand::RngExt::random_range(rng, -half..half);
    let pos_noise = Normal::new(0.0, 0.002).map_err(|e| ExperimentError::Data(e.to_string()))?;
    let rot_noise = Normal::new(0.0, 0.01).map_err(|e| ExperimentError::Data(e.to_string()))?;
    let mut rows = Vec::with_capacity(n * WIDTH);
    for _ in 0..n {
        let identity = [1.0, 0.0, 0.0, 0.0];
        let clean = match b {
            0 => moved(
                grasp,
                &centre,
                &identity,
                &[uniform(rng, 0.12), uniform(rng, 0.12), 0.0],
            ),
            1 => {
                let phi = uniform(rng, 0.8);
                moved(
                    grasp,
                    &centre,
                    &rotation::quat_from_rotation_vector(&[phi, 0.0, 0.0]),
                    &[0.0; 3],
                )
            }
            _ => {
                let d = uniform(rng, 0.12);
                let angle = d * 1.2 / 0.12;
                let r = rotation::quat_from_rotation_vector(&axis.map(|a| a * angle));
                moved(grasp, &centre, &r, &axis.map(|a| a * d))
            }
        };
        for (x, q) in hands(&clean) {
            rows.extend(x.map(|v| v + pos_noise.sample(rng)));
            let w = [
                rot_noise.sample(rng),
                rot_noise.sample(rng),
                rot_noise.sample(rng),
            ];
            let q = rotation::quat_mul(&q, &rotation::quat_from_rotation_vector(&w));
            rows.extend(q);
        }
    }
    Ok(rows)
}

/// Fig. 3.5: sorted eigenvalues on a log scale, Riemannian (12) and
/// Euclidean (14); values are shown from [`SPECTRUM_FLOOR`] up, which also
/// stands in for the two Riemannian eigenvalues that do not exist.
fn spectrum_bars(name: &str, riemannian: &[f64], euclidean: &[f64]) -> Bars {
    let n = euclidean.len().max(riemannian.len());
    let pad = |v: &[f64]| {
        (0..n)
            .map(|i| v.get(i).copied().unwrap_or(0.0).max(SPECTRUM_FLOOR))
            .collect()
    };
    Bars::new(
        &format!("{name}: eigenvalues (log)"),
        (1..=n).map(|i| i.to_string()).collect(),
    )
    .series("Riemannian", pad(riemannian), palette(0))
    .series("Euclidean", pad(euclidean), palette(1))
    .log_scale()
}

/// The smallest eigenvalue drawn.
const SPECTRUM_FLOOR: f64 = 1e-7;

/// The start of the step response: both hands offset from `mean` by 5 cm
/// along x₁ and 0.1 (tangent units) about their body x₃.
fn offset_start(m: &dyn Manifold, mean: &[f64]) -> Result<Vec<f64>> {
    let mut v = vec![0.0; 12];
    for o in [0, 6] {
        v[o] = 0.05;
        v[o + 5] = 0.1;
    }
    Ok(m.exp(mean, &v)?)
}

/// The sampled linear system's response ξ_{k+1} = (A_d − B_d L) ξ_k from
/// `xi0` (2d numbers), `steps` steps at the bimanual rate: the reference
/// the manifold simulation is compared with.
fn linear_response(lqr: &RiemannianLqr, xi0: &[f64], steps: usize) -> Result<Vec<f64>> {
    let d = lqr.dim();
    let (a, b, _) = lqr::plant(d, lqr.config())?;
    let (ad, bd) = discretize(a.as_ref(), b.as_ref(), 1.0 / BIMANUAL_RATE_HZ, Par::Seq)?;
    let gain = Mat::from_fn(d, 2 * d, |i, j| lqr.gain()[i * 2 * d + j]);
    let closed = &ad - &bd * &gain;
    let mut xi = Mat::from_fn(2 * d, 1, |i, _| xi0[i]);
    let mut out = Vec::with_capacity((steps + 1) * 2 * d);
    for k in 0..=steps {
        out.extend((0..2 * d).map(|i| xi[(i, 0)]));
        if k < steps {
            xi = &closed * &xi;
        }
    }
    Ok(out)
}

/// Fig. 3.4: the left hand's ε₁–ε₆ over time, manifold (solid) and linear
/// system (thin).
fn step_chart(times: &[f64], states: &[f64], linear: &[f64]) -> Chart {
    let mut chart =
        Chart::new("iii) step response, left hand (500 Hz)").labels("time (s)", "tangent error ε");
    for k in 0..6 {
        let series = |s: &[f64]| -> Vec<(f64, f64)> {
            times
                .iter()
                .zip(s.chunks_exact(24))
                .map(|(t, x)| (*t, x[k]))
                .collect()
        };
        let label = format!("ε{}", k + 1);
        chart.line(series(states), palette(k), Some(&label));
        chart.thin_line(series(linear), palette(k));
    }
    chart
}

/// The joint torques of both WAMs along the step response.
#[derive(Debug, Clone, Serialize)]
struct TorqueTrace {
    times: Vec<f64>,
    /// Per sample, 14 torques (left 7, right 7).
    torques: Vec<Vec<f64>>,
    /// Largest |τ_j| / effort limit over the run.
    worst_effort_ratio: f64,
    /// Largest IK position error of the tracked poses (m).
    worst_ik_error: f64,
}

/// τ = τ_g(q) + J(q)ᵀ Γ_{μ→p} u (3.10) for each WAM every 10th step, with q
/// by IK on the simulated hand pose (warm-started from the previous one).
fn torques_along(
    run: &mut Run,
    wam: &Chain,
    q_grasp: &[Vec<f64>; 2],
    m: &dyn Manifold,
    lqr: &RiemannianLqr,
    traj: &riepbd_control::Trajectory,
) -> Result<TorqueTrace> {
    let mut q = q_grasp.clone();
    let mut trace = TorqueTrace {
        times: Vec::new(),
        torques: Vec::new(),
        worst_effort_ratio: 0.0,
        worst_ik_error: 0.0,
    };
    let opts = IkOptions::new().restarts(0);
    let efforts: Vec<f64> = wam.limits().iter().map(|l| l.effort).collect();
    let samples = traj.times.len();
    let bar = run.progress(samples.div_ceil(10) as u64, "joint torques");
    for k in (0..samples).step_by(10) {
        let point = &traj.points[k * WIDTH..(k + 1) * WIDTH];
        let force = m.transport(lqr.mean(), point, &traj.controls[k * 12..(k + 1) * 12])?;
        let mut row = Vec::with_capacity(14);
        for (arm, (x, orientation)) in hands(point).into_iter().enumerate() {
            let pose = Pose {
                position: sub(&x, &BASES[arm]),
                orientation,
            };
            let sol = ik::solve_best(wam, &IkTarget::new(pose), &q[arm], &opts)?;
            let reached = wam.pose(&sol.q)?;
            trace.worst_ik_error = trace
                .worst_ik_error
                .max(norm(&sub(&reached.position, &pose.position)));
            let tau = wam.task_space_torques(&sol.q, &hand_force(&force, arm))?;
            trace.worst_effort_ratio = trace
                .worst_effort_ratio
                .max(effort_ratio(tau.as_slice(), &efforts));
            row.extend_from_slice(tau.as_slice());
            q[arm] = sol.q;
        }
        trace.times.push(traj.times[k]);
        trace.torques.push(row);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let peak = trace
        .torques
        .iter()
        .flat_map(|r| r.iter().map(|t| t.abs()))
        .fold(0.0, f64::max);
    run.metric(
        "wam_peak_torque",
        peak,
        "N·m",
        "largest |τ| of eq. (3.10) on either WAM along the step response",
    );
    run.metric(
        "wam_effort_ratio",
        trace.worst_effort_ratio,
        "",
        "largest |τ_j| / URDF effort limit (below 1: within the limits)",
    );
    run.metric(
        "wam_ik_error",
        trace.worst_ik_error,
        "m",
        "largest position error of the IK that follows the simulated hand poses",
    );
    run.detail("wam_torques", &trace);
    Ok(trace)
}

/// The left WAM's joint torques over time.
fn torque_chart(trace: &TorqueTrace) -> Chart {
    let mut chart = Chart::new("left WAM joint torques, eq. (3.10)").labels("time (s)", "τ (N·m)");
    for j in 0..7 {
        let series = trace
            .times
            .iter()
            .zip(&trace.torques)
            .map(|(t, r)| (*t, r[j]))
            .collect();
        let label = format!("joint {}", j + 1);
        chart.line(series, palette(j), Some(&label));
    }
    chart
}

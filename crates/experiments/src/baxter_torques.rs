//! A bimanual skill on Baxter's two arms turned into joint torques (thesis
//! §2.6 skill, §3.3–3.5 control, eq. 3.10).
//!
//! Data: the three pouring demonstrations at the middle bottle location of
//! [`crate::bimanual_pouring::data`], moved into Baxter's workspace (shifted
//! so that their mean hand midpoint is the midpoint of Baxter's hands in a
//! reference posture, orientations turned so that the generator's gripper
//! "mount" is the reference left-hand orientation) and given a time stamp:
//! points (t, x_L, q_L, x_R, q_R) of R × (R³ × S³)².
//!
//! Model: a GMM of K = 6 components fitted by EM (Alg. 2.1, K-bins
//! initialisation over time), and GMR (2.55–2.61) P(x_L, q_L, x_R, q_R | t)
//! sampled at the 500 Hz of §3.4 over the skill duration.
//!
//! Control: the finite-horizon tracking LQR on (R³ × Quat)² (the time-varying
//! synergies of §3.5: Q_t from the GMR covariance Σ_t plus 10⁻³ I, inertia,
//! damping and control cost of §3.4) simulated on the manifold from a start
//! 3 cm off the first GMR mean. Along the run the joint angles follow the
//! simulated hand poses by covariance-weighted IK (warm-started), and the
//! torques are eq. (3.10), τ = τ_g(q) + J(q)ᵀ Γ_{μ_t→p} u_t, for both 7-joint
//! arms, compared with the effort limits of Baxter's URDF.
//!
//! Measured: the task-space tracking error against the GMR means (position
//! RMS and largest orientation error), the IK residual, the peak torque and
//! the largest |τ_j| / effort limit.

use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_control::{BIMANUAL_RATE_HZ, LqrConfig, TrackingLqr, Trajectory};
use riepbd_euclidean::Euclidean;
use riepbd_kinematics::ik::{self, IkOptions, IkTarget};
use riepbd_kinematics::{MultiChain, Pose, robots};
use riepbd_manifold_core::{Manifold, ManifoldExt, Product, SharedManifold, rotation};
use riepbd_quaternion::Quaternion;
use riepbd_stats::{EmOptions, Gmr, GmrOptions, Init, Regularization};
use serde::Serialize;

use crate::bimanual_pouring::data::{self, WIDTH};
use crate::plot::{Chart, Figure, GREY, palette};
use crate::task_torques::{effort_ratio, hand_force};
use crate::{Result, Run};

/// A reference posture of both arms (left 7, right 7) whose hand poses
/// anchor the skill in Baxter's workspace.
const REFERENCE: [f64; 14] = [
    -0.3, -0.5, 0.2, 1.2, -0.1, 0.9, 0.0, 0.3, -0.5, -0.2, 1.2, 0.1, 0.9, 0.0,
];

/// The middle bottle location of the generator.
const LOCATION: usize = 1;

/// GMM components.
const COMPONENTS: usize = 6;

/// Runs the demo.
pub(crate) fn run(run: &mut Run) -> Result<()> {
    let mut rng = StdRng::seed_from_u64(run.seed());
    let arms = robots::multi_chain("baxter/bimanual")?;
    let demos = skill_demos(&mut rng, &arms, run.size(100, 50))?;
    let timed = timed_manifold()?;
    let times: Vec<f64> = demos.chunks_exact(WIDTH + 1).map(|r| r[0]).collect();
    let opts = EmOptions::new().regularization(Regularization::floor(1e-5));
    let (gmm, em) = riepbd_stats::fit(timed, &demos, COMPONENTS, Init::KBins(&times), &opts)?;
    run.detail("em_iterations", em.iterations);
    let gmr = Gmr::new(&gmm, &[0], GmrOptions::default())?;

    let duration = if run.quick() { 1.0 } else { 3.0 };
    let samples = (duration * BIMANUAL_RATE_HZ).round() as usize;
    let phases: Vec<f64> = (0..samples)
        .map(|k| k as f64 / (samples - 1) as f64)
        .collect();
    let tracking = TrackingLqr::from_gmr(&gmr, &phases, &LqrConfig::bimanual(), BIMANUAL_RATE_HZ)?;
    let hands = data::two_hands()?;
    let mut offset = vec![0.0; 12];
    for o in [0, 6] {
        offset[o] = 0.03;
    }
    let start = hands.exp(tracking.mean(0), &offset)?;
    let traj = tracking.simulate(&start, &[0.0; 12])?;
    let errors = tracking_errors(&tracking, &traj)?;
    let rms =
        (errors.position.iter().map(|e| e * e).sum::<f64>() / errors.position.len() as f64).sqrt();
    let settled = errors.position.len() / 5;
    let rms_after = (errors.position[settled..]
        .iter()
        .map(|e| e * e)
        .sum::<f64>()
        / (errors.position.len() - settled) as f64)
        .sqrt();
    run.metric(
        "tracking_position_rms",
        rms,
        "m",
        "RMS over time of the hands' distance to the GMR means (start 3 cm off)",
    );
    run.metric(
        "tracking_position_rms_settled",
        rms_after,
        "m",
        "the same after the first fifth of the skill",
    );
    run.metric(
        "tracking_orientation_max",
        errors.orientation.iter().copied().fold(0.0, f64::max),
        "rad",
        "largest quaternion distance ‖Log‖ of either hand to the GMR mean",
    );

    let stride = run.size(5, 10);
    let torques = joint_torques(run, &arms, &hands, &tracking, &traj, stride)?;
    let [left, right] = torque_charts(&arms, &torques);
    let path = path_chart(&demos, &tracking, &traj);
    let error_chart = error_chart(&traj.times, &errors);
    run.figure(
        "baxter-torques",
        &Figure::grid(
            vec![path.into(), error_chart.into(), left.into(), right.into()],
            2,
        ),
    )?;
    Ok(())
}

/// R × (R³ × Quat)²: time and both hands.
fn timed_manifold() -> Result<SharedManifold> {
    let r3 = Euclidean::new(3)?.shared();
    let quat = Quaternion.shared();
    Ok(Product::new(vec![
        Euclidean::new(1)?.shared(),
        r3.clone(),
        quat.clone(),
        r3,
        quat,
    ])?
    .shared())
}

/// The demonstrations at [`LOCATION`] in Baxter's frame, with the phase in
/// front of each sample (rows of 15 numbers).
fn skill_demos(rng: &mut StdRng, arms: &MultiChain, steps: usize) -> Result<Vec<f64>> {
    let all = data::pouring_demos(rng, 3, steps)?;
    let chosen: Vec<&data::PouringDemo> = all.iter().filter(|d| d.location == LOCATION).collect();
    let reference = arms.poses(&REFERENCE)?;
    let mid_ref = midpoint(&reference[0].position, &reference[1].position);
    let count = chosen.iter().map(|d| d.phases.len()).sum::<usize>() as f64;
    let mut mid_data = [0.0; 3];
    for d in &chosen {
        for r in d.rows.chunks_exact(WIDTH) {
            let m = midpoint(&[r[0], r[1], r[2]], &[r[7], r[8], r[9]]);
            (0..3).for_each(|k| mid_data[k] += m[k] / count);
        }
    }
    let shift = [0, 1, 2].map(|k| mid_ref[k] - mid_data[k]);
    // Turns the generator's mount orientation into the reference left hand.
    let turn = rotation::quat_mul(
        &reference[0].orientation,
        &rotation::quat_conj(&data::mount()),
    );
    let mut rows = Vec::new();
    for d in &chosen {
        for (r, s) in d.rows.chunks_exact(WIDTH).zip(&d.phases) {
            rows.push(*s);
            for o in [0, 7] {
                rows.extend((0..3).map(|k| r[o + k] + shift[k]));
                let q = [r[o + 3], r[o + 4], r[o + 5], r[o + 6]];
                rows.extend(rotation::quat_mul(&turn, &q));
            }
        }
    }
    Ok(rows)
}

fn midpoint(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]))
}

/// Per-sample tracking errors of both hands (the larger of the two).
#[derive(Debug, Clone, Serialize)]
struct TrackingErrors {
    position: Vec<f64>,
    orientation: Vec<f64>,
}

fn tracking_errors(tracking: &TrackingLqr, traj: &Trajectory) -> Result<TrackingErrors> {
    let quat = Quaternion;
    let mut out = TrackingErrors {
        position: Vec::new(),
        orientation: Vec::new(),
    };
    for (t, p) in traj.points.chunks_exact(WIDTH).enumerate() {
        let mu = tracking.mean(t.min(tracking.len() - 1));
        let (mut dp, mut dq) = (0.0f64, 0.0f64);
        for o in [0, 7] {
            let d: f64 = (0..3).map(|k| (p[o + k] - mu[o + k]).powi(2)).sum();
            dp = dp.max(d.sqrt());
            dq = dq.max(quat.dist(&p[o + 3..o + 7], &mu[o + 3..o + 7])?);
        }
        out.position.push(dp);
        out.orientation.push(dq);
    }
    Ok(out)
}

/// The joint torques of eq. (3.10) along the run.
#[derive(Debug, Clone, Serialize)]
struct Torques {
    times: Vec<f64>,
    /// Per sample, 14 torques (left 7, right 7).
    tau: Vec<Vec<f64>>,
    /// Largest IK position error (m).
    ik_error: f64,
}

/// IK on every `stride`-th simulated pose pair and τ = τ_g + Jᵀ Γ u there.
fn joint_torques(
    run: &mut Run,
    arms: &MultiChain,
    hands: &SharedManifold,
    tracking: &TrackingLqr,
    traj: &Trajectory,
    stride: usize,
) -> Result<Torques> {
    let mut q = REFERENCE.to_vec();
    let mut out = Torques {
        times: Vec::new(),
        tau: Vec::new(),
        ik_error: 0.0,
    };
    let opts = IkOptions::new().restarts(2);
    let samples = traj.times.len();
    let bar = run.progress(samples.div_ceil(stride) as u64, "IK and joint torques");
    for k in (0..samples).step_by(stride) {
        let point = &traj.points[k * WIDTH..(k + 1) * WIDTH];
        let mu = tracking.mean(k.min(tracking.len() - 1));
        let force = hands.transport(mu, point, &traj.controls[k * 12..(k + 1) * 12])?;
        let poses = [0, 7].map(|o| Pose {
            position: [point[o], point[o + 1], point[o + 2]],
            orientation: [point[o + 3], point[o + 4], point[o + 5], point[o + 6]],
        });
        let sol = ik::solve_multi_best(arms, &IkTarget::unit(poses.to_vec()), &q, &opts)?;
        let reached = arms.poses(&sol.q)?;
        for (r, p) in reached.iter().zip(&poses) {
            let d: f64 = (0..3)
                .map(|i| (r.position[i] - p.position[i]).powi(2))
                .sum();
            out.ik_error = out.ik_error.max(d.sqrt());
        }
        let u = [0, 1].map(|h| hand_force(&force, h));
        let tau = arms.task_space_torques(&sol.q, &u)?;
        out.times.push(traj.times[k]);
        out.tau.push(tau.as_slice().to_vec());
        q = sol.q;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let limits: Vec<f64> = arms
        .chains()
        .iter()
        .flat_map(|c| c.limits().iter().map(|l| l.effort))
        .collect();
    let peak = out
        .tau
        .iter()
        .flatten()
        .map(|t| t.abs())
        .fold(0.0, f64::max);
    let ratio = out
        .tau
        .iter()
        .map(|row| effort_ratio(row, &limits))
        .fold(0.0, f64::max);
    run.metric(
        "ik_position_error_max",
        out.ik_error,
        "m",
        "largest position residual of the IK that follows the simulated hands",
    );
    run.metric(
        "peak_torque",
        peak,
        "N·m",
        "largest |τ| of eq. (3.10) over both arms and the run",
    );
    run.metric(
        "effort_ratio_max",
        ratio,
        "",
        "largest |τ_j| / URDF effort limit (below 1: within Baxter's limits)",
    );
    run.detail("effort_limits", &limits);
    run.detail("torques", &out);
    Ok(out)
}

/// Top view of the demonstrations, the GMR means and the simulated hands.
fn path_chart(demos: &[f64], tracking: &TrackingLqr, traj: &Trajectory) -> Chart {
    let mut chart = Chart::new("hand paths, top view")
        .labels("x1 (m)", "x2 (m)")
        .equal_aspect();
    for o in [1, 8] {
        chart.points(
            demos
                .chunks_exact(WIDTH + 1)
                .map(|r| (r[o], r[o + 1]))
                .collect(),
            GREY,
            None,
        );
    }
    for (hand, o) in [0, 7].into_iter().enumerate() {
        let reference = (0..tracking.len())
            .map(|t| (tracking.mean(t)[o], tracking.mean(t)[o + 1]))
            .collect();
        let simulated = traj
            .points
            .chunks_exact(WIDTH)
            .map(|p| (p[o], p[o + 1]))
            .collect();
        let name = ["left", "right"][hand];
        chart.line(reference, palette(hand), Some(&format!("{name}: GMR mean")));
        chart.thin_line(simulated, palette(hand + 2));
    }
    chart
}

/// Tracking errors over time.
fn error_chart(times: &[f64], errors: &TrackingErrors) -> Chart {
    let mut chart = Chart::new("tracking error (worse hand)").labels("time (s)", "error (m / rad)");
    let series = |v: &[f64]| times.iter().copied().zip(v.iter().copied()).collect();
    chart.line(series(&errors.position), palette(0), Some("position (m)"));
    chart.line(
        series(&errors.orientation),
        palette(1),
        Some("orientation (rad)"),
    );
    chart
}

/// The torques of each arm over time.
fn torque_charts(arms: &MultiChain, torques: &Torques) -> [Chart; 2] {
    [0, 1].map(|arm| {
        let name = ["left", "right"][arm];
        let mut chart = Chart::new(&format!("{name} arm joint torques, eq. (3.10)"))
            .labels("time (s)", "τ (N·m)");
        for (j, joint) in arms.chains()[arm].joint_names().iter().enumerate() {
            let series = torques
                .times
                .iter()
                .zip(&torques.tau)
                .map(|(t, r)| (*t, r[7 * arm + j]))
                .collect();
            chart.line(series, palette(j), Some(joint));
        }
        chart
    })
}

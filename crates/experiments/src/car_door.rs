//! The car-door task of thesis Appendix B.1.3 (Figs. B.5–B.6, Tables 4.5–4.6):
//! one task frame (the door), the number of Gaussians chosen by BIC, GMR from
//! time to pose in a new door pose, covariance-weighted inverse kinematics on
//! the Schunk LWA4P and a re-timing that keeps the joint velocities within
//! the hardware limits.
//!
//! **Data.** The thesis's door task follows a curved profile on the door
//! with the tool held perpendicular to it, demonstrated three times and
//! recorded in the door frame with time rescaled to [0, 1]. The synthetic
//! profile here is the arc of the door handle about the hinge axis while the
//! door opens: in the door frame (z the hinge axis, x toward the handle of
//! the closed door) the hand is at r (cos θ, sin θ, h) with the gripper axis
//! normal to the door, q = R_z(θ) ∗ q_grip, and θ(t) = θ_max s(t^γ) with s
//! the minimum-jerk profile. Each of the 3 demonstrations has its own opening
//! θ_max = 35° ± 2°, radius 0.45 m ± 5 mm, height ± 5 mm, time warp
//! γ ∈ [0.85, 1.15] and grip tilt (1.5°), each sample 1 mm and 0.3° of
//! tremor. The demonstrated motion lasts 1 s.
//!
//! **Model.** Rows (t, p, q) on R¹ × R³ × S³ are fitted by K-means + EM
//! (Algorithm 2.1) for every K of a range; BIC = −2 L + p ln N picks K (the
//! thesis got 15 on its data). The model lives in the door frame; the new
//! door pose A = (R_door, p_door) moves each Gaussian by eqs. (2.53)–(2.54) /
//! (4.5)–(4.6) (a TP-GMM frame with a single frame, Table 4.3). The new door
//! stands upright in front of the arm, turned so that in the middle of the
//! motion the hand (the wrist centre, the tip of the chain) is 0.35 m ahead
//! of the shoulder and 0.25 m above it with the gripper pointing
//! forward.
//!
//! **Synthesis.** GMR with time as input (eqs. 2.55–2.61) gives N(μ̂_t, Σ̂_t)
//! on R³ × S³. Each μ̂_t is solved by the kinematics crate's damped
//! least-squares IK weighted by the GMR precision Σ̂_t⁻¹ (its
//! [`IkTarget::with_covariance`]; §6.2.1), warm-started from the previous
//! sample (the first from quasi-random restarts). With 6 joints and a reachable pose the weighted and the plain
//! solution coincide; the precision decides only what gives way when a pose
//! is not reachable.
//!
//! **Re-timing.** On the demonstrated timing the joint velocities of each
//! segment, |q_{k+1} − q_k| / Δt, are compared with the URDF limits; each
//! segment is stretched by the factor r_k = max_i |q̇_ik| / q̇_max,i where
//! r_k > 1, after a running maximum over ±2 % of the motion so that the time
//! scaling changes smoothly ("dynamically rescaled in time", §B.1.3). The
//! metrics are max_i,k |q̇_ik| / q̇_max,i before and after (≤ 1 by
//! construction; the test checks it with central differences), the new
//! duration, and the IK tracking errors.

use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_euclidean::Euclidean;
use riepbd_kinematics::ik::{self, IkOptions, IkTarget};
use riepbd_kinematics::{Chain, Pose, robots};
use riepbd_manifold_core::rotation::{self, Quat};
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_stats::{EmOptions, Gaussian, Gmm, Gmr, GmrOptions, KMeansOptions, best_bic, select_k};
use riepbd_tpgmm::{Role, TaskSpace, Transform};
use serde::Serialize;

use crate::motion_profiles::{min_jerk, normal, normal3, uniform, yaw_then};
use crate::plot::{BLACK, Chart, Figure, GREY, orientation_axes, palette};
use crate::{ExperimentError, Result, Run};

/// Demonstrations (thesis Table 4.6).
const DEMOS: usize = 3;
/// Duration of the demonstrated motion (s).
const DURATION: f64 = 1.0;
/// Hinge to handle (m).
const RADIUS: f64 = 0.45;
/// Nominal opening angle (rad).
const OPENING: f64 = 35.0 * std::f64::consts::PI / 180.0;
/// Where the new door pose puts the hand in the middle of the motion (m,
/// robot base frame): in front of the arm, within its reach.
const HAND_MID: [f64; 3] = [0.35, 0.0, 0.25];
/// Half-width of the running maximum of the stretch factors (fraction of
/// the samples).
const SMOOTHING: f64 = 0.02;

/// R¹ × R³ × S³: time and the hand pose.
fn task_space() -> Result<TaskSpace> {
    let parts = vec![
        Euclidean::new(1)?.shared(),
        Euclidean::new(3)?.shared(),
        Quaternion.shared(),
    ];
    let m = Product::new(parts)?.shared();
    Ok(TaskSpace::new(
        m,
        vec![Role::Time, Role::Position, Role::Orientation],
    )?)
}

/// The gripper orientation on the closed door: its axis (z) normal to the
/// door, pointing into it (+y), i.e. R_x(−90°).
fn grip() -> Quat {
    rotation::quat_from_rotation_vector(&[-std::f64::consts::FRAC_PI_2, 0.0, 0.0])
}

/// `DEMOS` demonstrations of `samples` rows (t, p, q) each, in the door frame.
fn demonstrations(rng: &mut StdRng, samples: usize) -> Vec<f64> {
    let mut data = Vec::with_capacity(DEMOS * samples * 8);
    for _ in 0..DEMOS {
        let opening = OPENING + 2f64.to_radians() * normal(rng);
        let radius = RADIUS + 0.005 * normal(rng);
        let height = 0.005 * normal(rng);
        let warp = uniform(rng, 0.85..1.15);
        let tilt = normal3(rng, 1.5f64.to_radians());
        for k in 0..samples {
            let t = k as f64 / (samples - 1) as f64;
            let theta = opening * min_jerk(t.powf(warp));
            let dp = normal3(rng, 0.001);
            let body = [0, 1, 2].map(|i| tilt[i] + 0.3f64.to_radians() * normal(rng));
            data.push(t);
            data.extend([
                radius * theta.cos() + dp[0],
                radius * theta.sin() + dp[1],
                height + dp[2],
            ]);
            data.extend(rotation::quat_mul(
                &yaw_then(theta, [0.0; 3]),
                &rotation::quat_mul(&grip(), &rotation::quat_from_rotation_vector(&body)),
            ));
        }
    }
    data
}

/// The BIC sweep: every K's score and the chosen model.
struct Selection {
    ks: Vec<usize>,
    bic: Vec<f64>,
    aic: Vec<f64>,
    chosen: usize,
    model: Gmm,
}

fn select(manifold: &SharedManifold, data: &[f64], ks: Vec<usize>, seed: u64) -> Result<Selection> {
    let kmeans = KMeansOptions::new().seed(seed);
    let em = EmOptions::new().max_iter(100);
    let scores = select_k(manifold.clone(), data, &ks, &kmeans, &em)?;
    let best = best_bic(&scores)
        .ok_or_else(|| ExperimentError::Data("no candidate number of Gaussians".into()))?;
    Ok(Selection {
        ks: scores.iter().map(|s| s.k).collect(),
        bic: scores.iter().map(|s| s.bic).collect(),
        aic: scores.iter().map(|s| s.aic).collect(),
        chosen: best.k,
        model: best.model.clone(),
    })
}

fn pose_of(g: &Gaussian) -> Pose {
    let m = g.mean();
    Pose {
        position: [m[0], m[1], m[2]],
        orientation: [m[3], m[4], m[5], m[6]],
    }
}

/// The new door pose: upright (hinge axis along the base z axis), turned
/// and placed so that the middle of the motion, `mid` in the door frame,
/// puts the hand at [`HAND_MID`] with the gripper axis pointing forward
/// (+x of the base): T_door = (R_z(φ), HAND_MID − R_z(φ) p_mid), with φ the
/// yaw that turns the gripper axis of `mid` onto +x.
fn door_pose(mid: &Pose) -> Result<Transform> {
    let axis = rotation::quat_rotate(&mid.orientation, &[0.0, 0.0, 1.0]);
    let phi = -axis[1].atan2(axis[0]);
    let q = rotation::quat_from_rotation_vector(&[0.0, 0.0, phi]);
    let r_mid = rotation::quat_rotate(&q, &mid.position);
    let v = [0, 1, 2].map(|i| HAND_MID[i] - r_mid[i]);
    Ok(Transform::se3(&q, v)?)
}

/// The joint trajectory and how well it tracks the GMR poses.
#[derive(Debug, Clone, Serialize)]
struct Tracking {
    q: Vec<Vec<f64>>,
    max_position_error_mm: f64,
    max_orientation_error_deg: f64,
    max_weighted_error: f64,
    all_converged: bool,
    restarts: usize,
}

/// Covariance-weighted IK along the GMR trajectory, warm-started.
fn track(chain: &Chain, outputs: &[Gaussian]) -> Result<Tracking> {
    let first = IkOptions::new()
        .tolerance(1e-6)
        .max_iterations(200)
        .restarts(20);
    // later samples start from the previous solution and do not restart
    // (a restart could land on another branch of the inverse kinematics)
    let warm = first.clone().restarts(0);
    let mut q = vec![0.0; chain.dof()];
    let mut out = Tracking {
        q: Vec::with_capacity(outputs.len()),
        max_position_error_mm: 0.0,
        max_orientation_error_deg: 0.0,
        max_weighted_error: 0.0,
        all_converged: true,
        restarts: 0,
    };
    for (k, g) in outputs.iter().enumerate() {
        let target = IkTarget::with_covariance(pose_of(g), g.cov())?;
        let options = if k == 0 { &first } else { &warm };
        let sol = ik::solve_best(chain, &target, &q, options)?;
        let e = &sol.error;
        let pos = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        // β = ω/2: the rotation angle is twice the norm of β
        let rot = 2.0 * (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt();
        out.max_position_error_mm = out.max_position_error_mm.max(1e3 * pos);
        out.max_orientation_error_deg = out.max_orientation_error_deg.max(rot.to_degrees());
        out.max_weighted_error = out.max_weighted_error.max(sol.weighted_error);
        out.all_converged &= sol.converged;
        out.restarts += sol.restarts;
        q.clone_from(&sol.q);
        out.q.push(sol.q);
    }
    Ok(out)
}

/// max_i |q_{i,k+1} − q_{i,k}| / (Δt_k q̇_max,i) of each segment k.
fn segment_ratios(q: &[Vec<f64>], times: &[f64], limits: &[f64]) -> Vec<f64> {
    q.windows(2)
        .zip(times.windows(2))
        .map(|(qs, ts)| {
            let dt = ts[1] - ts[0];
            qs[0]
                .iter()
                .zip(&qs[1])
                .zip(limits)
                .map(|((a, b), l)| (b - a).abs() / (dt * l))
                .fold(0.0, f64::max)
        })
        .collect()
}

/// Times stretched segment by segment so that no joint exceeds its limit:
/// Δt'_k = Δt_k max(1, max_{|j−k|≤w} r_j).
fn retime(times: &[f64], ratios: &[f64], half_width: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(times.len());
    out.push(times[0]);
    for k in 0..ratios.len() {
        let lo = k.saturating_sub(half_width);
        let hi = (k + half_width + 1).min(ratios.len());
        let stretch = ratios[lo..hi].iter().copied().fold(1.0, f64::max);
        let last = out[k];
        out.push(last + stretch * (times[k + 1] - times[k]));
    }
    out
}

/// Joint velocities over the limits, per joint, at each segment's midpoint.
fn normalised_velocities(q: &[Vec<f64>], times: &[f64], limits: &[f64]) -> Vec<Vec<(f64, f64)>> {
    (0..limits.len())
        .map(|i| {
            q.windows(2)
                .zip(times.windows(2))
                .map(|(qs, ts)| {
                    let v = (qs[1][i] - qs[0][i]) / (ts[1] - ts[0]);
                    (0.5 * (ts[0] + ts[1]), v.abs() / limits[i])
                })
                .collect()
        })
        .collect()
}

fn max_of(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// Runs the demo.
///
/// # Errors
/// The errors of the statistics, TP-GMM, kinematics and plotting layers.
pub(crate) fn run(run: &mut Run) -> Result<()> {
    let mut rng = StdRng::seed_from_u64(run.seed());
    let task = task_space()?;
    let manifold = task.manifold().clone();
    let samples = run.size(150, 80);
    let data = demonstrations(&mut rng, samples);
    let ks: Vec<usize> = (1..=run.size(20, 12)).collect();
    let sel = select(&manifold, &data, ks, run.seed())?;
    let local = Gmr::new(&sel.model, &[0], GmrOptions::default())?;
    let chain = robots::chain("lwa4p")?;
    let door = door_pose(&pose_of(&local.predict(&[0.5])?))?;
    let frame = task.frame(&door)?;
    let placed = frame.gmm(&sel.model)?;
    let gmr = Gmr::new(&placed, &[0], GmrOptions::default())?;
    let n = run.size(200, 100);
    let phases: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    let outputs = gmr.predict_batch(&phases)?;
    let local_outputs = local.predict_batch(&phases)?;
    let tracking = track(&chain, &outputs)?;
    let limits: Vec<f64> = chain.limits().iter().map(|l| l.velocity).collect();
    let times: Vec<f64> = phases.iter().map(|s| s * DURATION).collect();
    let before = segment_ratios(&tracking.q, &times, &limits);
    let half_width = ((SMOOTHING * n as f64).round() as usize).max(1);
    let retimed = retime(&times, &before, half_width);
    let after = segment_ratios(&tracking.q, &retimed, &limits);
    let results = Results {
        sel: &sel,
        tracking: &tracking,
        before: max_of(&before),
        after: max_of(&after),
        duration: retimed[retimed.len() - 1],
    };
    record(run, &results, &door, &retimed, &limits);
    let views = Views {
        data: &data,
        local: &sel.model,
        local_outputs: &local_outputs,
        outputs: &outputs,
        executed: chain.poses_along(&tracking.q)?,
        before: normalised_velocities(&tracking.q, &times, &limits),
        after: normalised_velocities(&tracking.q, &retimed, &limits),
    };
    run.figure("bic", &bic_figure(&sel))?;
    run.figure("model", &model_figure(&views))?;
    run.figure("reproduction", &reproduction_figure(&views))?;
    run.figure("joint-velocities", &velocity_figure(&views))?;
    Ok(())
}

struct Results<'a> {
    sel: &'a Selection,
    tracking: &'a Tracking,
    before: f64,
    after: f64,
    duration: f64,
}

fn record(run: &mut Run, r: &Results<'_>, door: &Transform, retimed: &[f64], limits: &[f64]) {
    run.metric(
        "chosen_k",
        r.sel.chosen as f64,
        "",
        "number of Gaussians with the smallest BIC (thesis: 15)",
    );
    run.metric(
        "max_velocity_ratio_before",
        r.before,
        "",
        "max over joints and time of |dq/dt| / URDF limit on the demonstrated timing",
    );
    run.metric(
        "max_velocity_ratio_after",
        r.after,
        "",
        "the same after re-timing (must be <= 1)",
    );
    run.metric(
        "retimed_duration",
        r.duration,
        "s",
        "duration of the re-timed motion (demonstrated: 1 s)",
    );
    run.metric(
        "ik_position_error",
        r.tracking.max_position_error_mm,
        "mm",
        "largest position error of the weighted IK along the GMR trajectory",
    );
    run.metric(
        "ik_orientation_error",
        r.tracking.max_orientation_error_deg,
        "deg",
        "largest orientation error of the weighted IK along the GMR trajectory",
    );
    run.detail(
        "bic_curve",
        serde_json::json!({ "k": r.sel.ks, "bic": r.sel.bic, "aic": r.sel.aic }),
    );
    run.detail(
        "door_pose",
        serde_json::json!({ "rotation": door.linear(), "translation": door.translation_part() }),
    );
    run.detail(
        "ik",
        serde_json::json!({
            "all_converged": r.tracking.all_converged,
            "restarts": r.tracking.restarts,
            "max_weighted_error": r.tracking.max_weighted_error,
        }),
    );
    run.detail("joint_trajectory", &r.tracking.q);
    run.detail("retimed_times", retimed);
    run.detail("velocity_limits", limits);
}

/// What the figures show.
struct Views<'a> {
    data: &'a [f64],
    local: &'a Gmm,
    local_outputs: &'a [Gaussian],
    outputs: &'a [Gaussian],
    executed: Vec<Pose>,
    before: Vec<Vec<(f64, f64)>>,
    after: Vec<Vec<(f64, f64)>>,
}

fn bic_figure(sel: &Selection) -> Figure {
    let mut chart = Chart::new("Model selection: BIC against the number of Gaussians")
        .labels("number of Gaussians K", "BIC");
    let bic: Vec<(f64, f64)> = sel
        .ks
        .iter()
        .zip(&sel.bic)
        .map(|(k, b)| (*k as f64, *b))
        .collect();
    let chosen = bic
        .iter()
        .copied()
        .filter(|(k, _)| *k as usize == sel.chosen)
        .collect();
    chart
        .line(bic, palette(0), Some("BIC"))
        .points(chosen, palette(1), Some("chosen K"));
    Figure::single(chart)
}

/// A polyline of a chart.
type Curve = Vec<(f64, f64)>;

/// Rows of the demonstrations split per demonstration, as (x, y) of the
/// position and (t, yaw of the gripper axis) in the door frame.
fn demo_curves(data: &[f64]) -> Vec<(Curve, Curve)> {
    let rows: Vec<&[f64]> = data.chunks_exact(8).collect();
    let per = rows.len() / DEMOS;
    rows.chunks(per)
        .map(|demo| {
            let xy = demo.iter().map(|r| (r[1], r[2])).collect();
            let yaw = demo
                .iter()
                .map(|r| (r[0], axis_yaw(&[r[4], r[5], r[6], r[7]]).to_degrees()))
                .collect();
            (xy, yaw)
        })
        .collect()
}

/// Heading (rad) of the gripper axis in the x–y plane.
fn axis_yaw(q: &Quat) -> f64 {
    let a = rotation::quat_rotate(q, &[0.0, 0.0, 1.0]);
    a[1].atan2(a[0])
}

fn model_figure(v: &Views<'_>) -> Figure {
    let mut xy = Chart::new("Demonstrations and GMM in the door frame (top view)")
        .labels("x (m)", "y (m)")
        .equal_aspect();
    let mut yaw = Chart::new("Gripper heading following the door")
        .labels("time (normalised)", "heading of the gripper axis (deg)");
    for (i, (path, heading)) in demo_curves(v.data).into_iter().enumerate() {
        let label = (i == 0).then_some("demonstrations");
        xy.line(path, GREY, label);
        yaw.line(heading, GREY, label);
    }
    for (k, g) in v.local.components().iter().enumerate() {
        let (m, c, d) = (g.mean(), g.cov(), g.dim());
        // tangent order (t, x, y, z, β): the x–y block is rows/columns 1–2
        xy.ellipse(
            (m[1], m[2]),
            [c[d + 1], c[d + 2], c[2 * d + 1], c[2 * d + 2]],
            2.0,
            palette(k % 6),
        );
    }
    let n = v.local_outputs.len().max(2);
    let gmr_xy = v
        .local_outputs
        .iter()
        .map(|g| (g.mean()[0], g.mean()[1]))
        .collect();
    let gmr_yaw = v
        .local_outputs
        .iter()
        .enumerate()
        .map(|(k, g)| {
            let m = g.mean();
            let q = [m[3], m[4], m[5], m[6]];
            (k as f64 / (n - 1) as f64, axis_yaw(&q).to_degrees())
        })
        .collect();
    xy.line(gmr_xy, BLACK, Some("GMR"))
        .points(vec![(0.0, 0.0)], BLACK, Some("hinge axis"));
    yaw.line(gmr_yaw, BLACK, Some("GMR"));
    Figure::grid(vec![xy.into(), yaw.into()], 2)
}

/// The reproduction projected on the base plane of coordinates (0, `j`):
/// GMR means with 2σ ellipses (marginal 2 × 2 covariances), the gripper's
/// axes with the ±2σ spread of its orientation, and the tip of the arm.
fn reproduction_chart(v: &Views<'_>, j: usize, axis: &str) -> Chart {
    let mut chart = Chart::new(&format!(
        "Reproduction in the new door pose (robot base, x–{axis})"
    ))
    .labels("x (m)", &format!("{axis} (m)"))
    .equal_aspect();
    let stride = (v.outputs.len() / 12).max(1);
    for g in v.outputs.iter().step_by(stride) {
        let (m, c) = (g.mean(), g.cov());
        // the output tangent is (p, β): 6 columns
        chart.ellipse(
            (m[0], m[j]),
            [c[0], c[j], c[6 * j], c[7 * j]],
            2.0,
            palette(2),
        );
        let beta: [f64; 9] = std::array::from_fn(|k| c[(3 + k / 3) * 6 + 3 + k % 3]);
        let q: Quat = [m[3], m[4], m[5], m[6]];
        orientation_axes(&mut chart, [m[0], m[1], m[2]], &q, &beta, (0, j), 0.03);
    }
    let gmr = v
        .outputs
        .iter()
        .map(|g| (g.mean()[0], g.mean()[j]))
        .collect();
    let tip = v
        .executed
        .iter()
        .map(|p| (p.position[0], p.position[j]))
        .collect();
    chart
        .line(gmr, palette(0), Some("GMR mean (2σ ellipses)"))
        .line(tip, palette(1), Some("LWA4P tip (weighted IK)"));
    chart
}

fn reproduction_figure(v: &Views<'_>) -> Figure {
    Figure::grid(
        vec![
            reproduction_chart(v, 1, "y").into(),
            reproduction_chart(v, 2, "z").into(),
        ],
        2,
    )
}

fn velocity_figure(v: &Views<'_>) -> Figure {
    let chart = |title: &str, series: &[Vec<(f64, f64)>]| {
        let mut c = Chart::new(title).labels("time (s)", "|dq_i/dt| / velocity limit");
        let end = series.first().and_then(|s| s.last()).map_or(1.0, |p| p.0);
        for (i, s) in series.iter().enumerate() {
            c.line(s.clone(), palette(i), Some(&format!("joint {}", i + 1)));
        }
        c.line(vec![(0.0, 1.0), (end, 1.0)], BLACK, Some("limit"));
        c
    };
    Figure::grid(
        vec![
            chart("Joint velocities on the demonstrated timing", &v.before).into(),
            chart("Joint velocities after re-timing", &v.after).into(),
        ],
        2,
    )
}

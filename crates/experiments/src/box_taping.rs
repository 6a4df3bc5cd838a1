//! Box taping with an affine box frame (thesis §B.2, eq. B.2, Figs.
//! B.12–B.14).
//!
//! **Data.** The tool pose on R × R³ × S³ while taping the closing seam of
//! a carton box, in the context of two frames (eq. B.2): the box, an affine
//! frame Q_box = R_box diag(W/2, D/2, H/2), v_box = its centre (the box
//! axes scaled by half its width, depth and height, so that every box is
//! the cube [−1, 1]³ in its frame; orientations are rotated by the closest
//! rotation R_box), and the pick-up location, a rigid frame at the first
//! tool pose. The boxes are those of Fig. B.12 (H × W × D = 0.175 × 0.275 ×
//! 0.215, 0.260 × 0.22 × 0.16, 0.22 × 0.40 × 0.31 m), each placed with a
//! random yaw and position on a table (seeded from `run.seed()`). A
//! demonstration moves from the pick-up pose to half-way down one side
//! face, up over the edge, along the seam across the top, over the far edge
//! to half-way down the other side, and back to the pick-up pose; the tool
//! points into the surface with its x axis along the tape and turns about
//! the box's y axis at the edges. Each demonstration varies the seam offset,
//! the start and stop heights, and adds noise. As in the thesis, boxes 2 and
//! 3 are demonstrated (three times each) and the model is validated on box
//! 2 in a new pose (a seen box) and on box 1 (an unseen box).
//!
//! **Model.** The joint TP-GMM with K = 9 (Alg. 4.1), initialised by K-bins
//! over time (Alg. A.2). The thesis initialises this model by K-means
//! (Alg. A.1); on these demonstrations K-means (5 restarts, the best total
//! squared distance kept) lands EM in poor optima for many seeds. Over seeds
//! 1–8 of the full run the mean tape-path error on the seen / unseen box was
//! 1.8–37 / 2.2–42 mm from K-means and 1.6–5.7 / 1.7–6.4 mm from K-bins.
//! K-means weighs the normalised box coordinates ([−1, 1]) and the pick-up
//! frame's metres alike, so its clusters need not follow the phases of the
//! motion; the time bins do.
//!
//! **Reproduction** (Alg. 4.2) with time as input. Measured on each box:
//! the mean distance of the synthesised taping positions (t between the
//! arrival at and the departure from the box) to the ideal tape path, the
//! seam across the top and half-way down the adjacent sides, in metres; and
//! the distances of the start and stop points to where the tape should
//! start and stop.

use riepbd_manifold_core::rotation::{self, Quat};
use riepbd_tpgmm::{
    Demonstration, FitOptions, Frame, SynthesisOptions, TaskSpace, TpGmm, Trajectory, Transform,
};
use serde::Serialize;

use crate::plot::{BLACK, Chart, Figure, GREY, Panel, palette};
use crate::tp_common::{dist, draw_gmm, grid, normal, pose_task, rng, symmetric};
use crate::{Result, Run};

/// Gaussians of the model (§B.2.1).
const K: usize = 9;
/// The boxes of Fig. B.12: width, depth, height (m).
const BOXES: [[f64; 3]; 3] = [
    [0.275, 0.215, 0.175],
    [0.22, 0.16, 0.26],
    [0.40, 0.31, 0.22],
];
/// Phase boundaries: arrival at the box, the first edge, the second edge,
/// departure from the box.
const PHASES: [f64; 4] = [0.2, 0.35, 0.65, 0.8];

/// One box in a pose: its size and placement.
#[derive(Debug, Clone)]
struct BoxPose {
    size: [f64; 3],
    yaw: f64,
    centre: [f64; 3],
}

impl BoxPose {
    /// A box of `size` standing on the table with a random yaw and position.
    fn random(size: [f64; 3], g: &mut rand::rngs::StdRng) -> Self {
        BoxPose {
            size,
            yaw: 0.4 * symmetric(g),
            centre: [0.6 + 0.1 * symmetric(g), 0.1 * symmetric(g), 0.5 * size[2]],
        }
    }

    /// The rotation about the vertical.
    fn rotation(&self) -> Quat {
        rotation::quat_exp(&[0.0, 0.0, 0.5 * self.yaw])
    }

    /// The affine box frame of eq. B.2: Q = R diag(W/2, D/2, H/2), v = centre.
    fn frame(&self) -> Result<Transform> {
        let r = rotation::quat_to_matrix(&self.rotation());
        let mut q = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                q[3 * i + j] = r[3 * i + j] * 0.5 * self.size[j];
            }
        }
        Ok(Transform::affine(&q, &self.centre)?)
    }

    /// A point of the box's normalised coordinates [−1, 1]³ in the world.
    fn world(&self, local: &[f64; 3]) -> Result<[f64; 3]> {
        let p = self.frame()?.apply(local);
        Ok([p[0], p[1], p[2]])
    }

    /// A world point in the box's unscaled, rotated coordinates.
    fn aligned(&self, p: &[f64]) -> [f64; 3] {
        let d = [
            p[0] - self.centre[0],
            p[1] - self.centre[1],
            p[2] - self.centre[2],
        ];
        let r = rotation::quat_to_matrix(&self.rotation());
        rotation::mat3_vec(&rotation::mat3_transpose(&r), &d)
    }

    /// The ideal tape path: half-way down one side, over the top along the
    /// seam, half-way down the other side (world points of a polyline).
    fn tape_path(&self) -> Result<Vec<[f64; 3]>> {
        [
            [-1.0, 0.0, 0.0],
            [-1.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
        ]
        .iter()
        .map(|l| self.world(l))
        .collect()
    }
}

/// Reproduction errors on one box.
#[derive(Debug, Clone, Serialize)]
struct Reproduction {
    r#box: usize,
    seen: bool,
    /// Mean distance of the taping positions to the ideal path (m).
    path_error: f64,
    /// Largest distance (m).
    path_error_max: f64,
    /// Distance of the start of the taping to the ideal start (m).
    start_error: f64,
    /// Distance of its end to the ideal end (m).
    end_error: f64,
}

pub(crate) fn run(run: &mut Run) -> Result<()> {
    let task = pose_task(0)?;
    let mut g = rng(run.seed(), 400);
    let n = run.size(200, 100);
    let per_box = run.size(3, 3);
    let mut demos = Vec::new();
    let mut shown = Vec::new();
    for b in [1, 2] {
        for _ in 0..per_box {
            let pose = BoxPose::random(BOXES[b], &mut g);
            let pickup = pickup_pose(&pose, &mut g)?;
            let points = demonstration(&pose, &pickup, n, &mut g)?;
            let frames = context(&task, &pose, &pickup)?;
            shown.push((points.clone(), frames.clone()));
            demos.push(Demonstration::new(points, frames));
        }
    }
    // K-bins over time (see the module docs for why not K-means).
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(K))?;
    run.figure("box-taping-model", &model_figure(&model, &shown)?)?;

    let times = grid(run.size(200, 100));
    let mut results = Vec::new();
    let mut panels: Vec<Panel> = Vec::new();
    for (b, seen) in [(1, true), (0, false)] {
        let pose = BoxPose::random(BOXES[b], &mut g);
        let pickup = pickup_pose(&pose, &mut g)?;
        let frames = context(&task, &pose, &pickup)?;
        let traj = model.synthesize(&frames, &times, &SynthesisOptions::default())?;
        let r = reproduction_error(&pose, &times, &traj, b, seen)?;
        let kind = if seen { "seen" } else { "unseen" };
        run.metric(
            &format!("tape_path_error_{kind}"),
            r.path_error,
            "m",
            &format!(
                "mean distance of the taping positions to the ideal tape path on box {} ({kind})",
                b + 1
            ),
        );
        run.metric(
            &format!("tape_endpoint_error_{kind}"),
            r.start_error.max(r.end_error),
            "m",
            &format!(
                "the worse of the start and stop points' distances to half-way down the sides, box {}",
                b + 1
            ),
        );
        panels.extend(reproduction_panels(
            &model, &frames, &pose, &times, &traj, b, kind,
        )?);
        results.push(r);
    }
    run.detail("reproductions", &results);
    run.figure("box-taping-reproduction", &Figure::grid(panels, 2))?;
    Ok(())
}

/// The pick-up location: a tool pose beside and above the box, pointing
/// down (Rz(yaw) Rx(π)).
fn pickup_pose(b: &BoxPose, g: &mut rand::rngs::StdRng) -> Result<Transform> {
    let p = b.world(&[-1.0, -1.0, 1.0])?;
    let yaw = b.yaw + 0.3 * symmetric(g);
    let down = rotation::quat_mul(
        &rotation::quat_exp(&[0.0, 0.0, 0.5 * yaw]),
        &rotation::quat_exp(&[0.5 * std::f64::consts::PI, 0.0, 0.0]),
    );
    Ok(Transform::se3(
        &down,
        [
            p[0] - 0.15 + 0.03 * normal(g),
            p[1] - 0.1 + 0.03 * normal(g),
            p[2] + 0.1 + 0.02 * normal(g),
        ],
    )?)
}

/// The two frames of eq. B.2: the rigid pick-up frame, then the affine box frame.
fn context(task: &TaskSpace, b: &BoxPose, pickup: &Transform) -> Result<Vec<Frame>> {
    Ok(vec![task.frame(pickup)?, task.frame(&b.frame()?)?])
}

/// The tool orientation at the box: R_box Ry(φ) Rx(π), pointing down into
/// the top for φ = 0 and into the side faces for φ = ∓π/2.
fn tool_on_box(b: &BoxPose, phi: f64) -> Quat {
    let local = rotation::quat_mul(
        &rotation::quat_exp(&[0.0, 0.5 * phi, 0.0]),
        &rotation::quat_exp(&[0.5 * std::f64::consts::PI, 0.0, 0.0]),
    );
    rotation::quat_mul(&b.rotation(), &local)
}

/// The geodesic from `a` to `b` at fraction `w`.
fn slerp(a: &Quat, b: &Quat, w: f64) -> Quat {
    let u = rotation::quat_log(&rotation::quat_conj_mul(a, b));
    rotation::quat_mul(a, &rotation::quat_exp(&[w * u[0], w * u[1], w * u[2]]))
}

fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// One demonstration of `n` samples, rows (t, x, y, z, qw, qx, qy, qz).
fn demonstration(
    b: &BoxPose,
    pickup: &Transform,
    n: usize,
    g: &mut rand::rngs::StdRng,
) -> Result<Vec<f64>> {
    let seam = 0.05 * normal(g);
    let (start, stop) = (0.1 * normal(g), 0.1 * normal(g));
    let home_p = pickup.translation_part().to_vec();
    let home_q = pickup.orientation()?;
    // Normalised box coordinates of the taping path at phase u ∈ [0, 1]
    // (first side up, top across, second side down) and the tool's φ.
    let on_box = |u: f64| -> ([f64; 3], f64) {
        let u = u.clamp(0.0, 1.0);
        let s = [1.0 / 3.0, 2.0 / 3.0];
        let phi = -0.5 * std::f64::consts::PI * (1.0 - smoothstep((u - s[0]) / 0.1 + 0.5))
            + 0.5 * std::f64::consts::PI * smoothstep((u - s[1]) / 0.1 + 0.5);
        let p = if u < s[0] {
            [-1.0, seam, start + (1.0 - start) * u / s[0]]
        } else if u < s[1] {
            [-1.0 + 2.0 * (u - s[0]) / (s[1] - s[0]), seam, 1.0]
        } else {
            [1.0, seam, 1.0 - (1.0 - stop) * (u - s[1]) / (1.0 - s[1])]
        };
        (p, phi)
    };
    let (first, phi0) = on_box(0.0);
    let (last, phi1) = on_box(1.0);
    let (first_p, last_p) = (b.world(&first)?, b.world(&last)?);
    let (first_q, last_q) = (tool_on_box(b, phi0), tool_on_box(b, phi1));
    let mut out = Vec::with_capacity(8 * n);
    for t in grid(n) {
        let (p, q) = if t < PHASES[0] {
            let w = smoothstep(t / PHASES[0]);
            let lift = 0.05 * (std::f64::consts::PI * w).sin();
            let mut p = lerp(&home_p, &first_p, w);
            p[2] += lift;
            (p, slerp(&home_q, &first_q, w))
        } else if t <= PHASES[3] {
            let u = (t - PHASES[0]) / (PHASES[3] - PHASES[0]);
            let (l, phi) = on_box(u);
            (b.world(&l)?.to_vec(), tool_on_box(b, phi))
        } else {
            let w = smoothstep((t - PHASES[3]) / (1.0 - PHASES[3]));
            let lift = 0.05 * (std::f64::consts::PI * w).sin();
            let mut p = lerp(&last_p, &home_p, w);
            p[2] += lift;
            (p, slerp(&last_q, &home_q, w))
        };
        out.push(t);
        out.extend(p.iter().map(|x| x + 0.002 * normal(g)));
        let jitter = rotation::quat_exp(&[0.01 * normal(g), 0.01 * normal(g), 0.01 * normal(g)]);
        out.extend(rotation::quat_mul(&q, &jitter));
    }
    Ok(out)
}

/// (1 − w) a + w b.
fn lerp(a: &[f64], b: &[f64], w: f64) -> Vec<f64> {
    a.iter()
        .zip(b)
        .map(|(x, y)| (1.0 - w) * x + w * y)
        .collect()
}

/// The distance of `p` to the polyline through `path`.
fn polyline_distance(p: &[f64], path: &[[f64; 3]]) -> f64 {
    path.windows(2)
        .map(|w| {
            let d: Vec<f64> = (0..3).map(|i| w[1][i] - w[0][i]).collect();
            let len2: f64 = d.iter().map(|x| x * x).sum();
            let s = ((0..3).map(|i| (p[i] - w[0][i]) * d[i]).sum::<f64>() / len2).clamp(0.0, 1.0);
            let q: Vec<f64> = (0..3).map(|i| w[0][i] + s * d[i]).collect();
            dist(p, &q)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The errors of a reproduction on box `b`.
fn reproduction_error(
    pose: &BoxPose,
    times: &[f64],
    traj: &Trajectory,
    b: usize,
    seen: bool,
) -> Result<Reproduction> {
    let path = pose.tape_path()?;
    let taping: Vec<&[f64]> = times
        .iter()
        .zip(&traj.steps)
        .filter(|(t, _)| **t >= PHASES[0] && **t <= PHASES[3])
        .map(|(_, g)| &g.mean()[..3])
        .collect();
    let errors: Vec<f64> = taping.iter().map(|p| polyline_distance(p, &path)).collect();
    let m = errors.len().max(1) as f64;
    let (first, last) = (taping.first(), taping.last());
    Ok(Reproduction {
        r#box: b + 1,
        seen,
        path_error: errors.iter().sum::<f64>() / m,
        path_error_max: errors.iter().copied().fold(0.0, f64::max),
        start_error: first.map_or(f64::NAN, |p| dist(p, &path[0])),
        end_error: last.map_or(f64::NAN, |p| dist(p, &path[3])),
    })
}

/// Fig. B.13: the demonstrations and the model in the pick-up frame and in
/// the box frame (x–z views).
fn model_figure(model: &TpGmm, demos: &[(Vec<f64>, Vec<Frame>)]) -> Result<Figure> {
    let names = ["(a) pick-up frame", "(b) box frame (box = [−1, 1]³)"];
    let mut panels: Vec<Panel> = Vec::new();
    for (f, name) in names.iter().enumerate() {
        let mut c = Chart::new(&format!("{name}: demos and model, x–z"))
            .labels("x", "z")
            .equal_aspect();
        for (i, (points, frames)) in demos.iter().enumerate() {
            let local = points
                .chunks_exact(8)
                .map(|row| {
                    let y = frames[f].inverse_apply(row)?;
                    Ok((y[1], y[3]))
                })
                .collect::<Result<Vec<_>>>()?;
            c.thin_line(local, palette(i));
        }
        draw_gmm(&mut c, model.frame_model(f), (1, 3), BLACK);
        panels.push(c.into());
    }
    Ok(Figure::grid(panels, 2))
}

/// Fig. B.14c: a reproduction in the box's own (rotated, unscaled)
/// coordinates, front (x–z) and top (x–y) views: the box, the ideal tape
/// path, both frames' GMR outputs and their product with the tool's
/// pointing direction.
fn reproduction_panels(
    model: &TpGmm,
    frames: &[Frame],
    pose: &BoxPose,
    times: &[f64],
    traj: &Trajectory,
    b: usize,
    kind: &str,
) -> Result<Vec<Panel>> {
    let syn = model.synthesizer(frames, &SynthesisOptions::default())?;
    let mut views = vec![Vec::new(); 2];
    for &t in times {
        for (p, v) in syn.views(&[t])?.iter().enumerate() {
            views[p].push(pose.aligned(&v.mean()[..3]));
        }
    }
    let product: Vec<[f64; 3]> = traj
        .steps
        .iter()
        .map(|g| pose.aligned(&g.mean()[..3]))
        .collect();
    let ideal: Vec<[f64; 3]> = pose.tape_path()?.iter().map(|p| pose.aligned(p)).collect();
    let [w, d, h] = pose.size.map(|s| 0.5 * s);
    let mut panels = Vec::new();
    for (axes, (hx, hy), label) in [((0, 2), (w, h), "z"), ((0, 1), (w, d), "y")] {
        let mut c = Chart::new(&format!(
            "box {} ({kind}): {} view",
            b + 1,
            if axes.1 == 2 { "front" } else { "top" }
        ))
        .labels("x along the box [m]", &format!("{label} [m]"))
        .equal_aspect();
        let corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)];
        for k in corners.windows(2) {
            c.segment(k[0], k[1], BLACK);
        }
        let pts = |v: &[[f64; 3]]| -> Vec<(f64, f64)> {
            v.iter().map(|p| (p[axes.0], p[axes.1])).collect()
        };
        c.line(pts(&ideal), GREY, Some("ideal tape path"));
        c.line(pts(&views[0]), palette(3), Some("GMR, pick-up frame"));
        c.line(pts(&views[1]), palette(2), Some("GMR, box frame"));
        c.line(pts(&product), palette(4), Some("product"));
        for (i, g) in traj.steps.iter().enumerate().step_by(times.len() / 12 + 1) {
            let q: Quat = [g.mean()[3], g.mean()[4], g.mean()[5], g.mean()[6]];
            let r = rotation::quat_to_matrix(&pose.rotation());
            let z = rotation::mat3_vec(
                &rotation::mat3_transpose(&r),
                &rotation::quat_rotate(&q, &[0.0, 0.0, 0.04]),
            );
            let p = product[i];
            c.segment(
                (p[axes.0], p[axes.1]),
                (p[axes.0] + z[axes.0], p[axes.1] + z[axes.1]),
                BLACK,
            );
        }
        panels.push(c.into());
    }
    Ok(panels)
}

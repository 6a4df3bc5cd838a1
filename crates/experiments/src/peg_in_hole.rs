//! Peg in hole, a two-frame TP-GMM (thesis §4.4.2, Figs. 4.10–4.13).
//!
//! **Data.** A planar motion from a start hole to a goal hole, each a rigid
//! frame (θ, v) ∈ SE(2), with sample noise: the peg is drawn straight out of
//! the start hole along its x axis, travels, and is pushed straight into the
//! goal hole along the goal's x axis, since the thesis constrains the
//! direction of both the departure and the arrival; see [`reach`].
//! Between demonstrations both holes move and turn (the goal more, as in the
//! thesis where the goal was changed each time), seeded from `run.seed()`.
//!
//! **Modeling** (Alg. 4.1): the joint model on R × R² × R² of the thesis
//! (K = 6), and the classic TP-GMM (one GMM per frame on R × R²) for
//! inference: the joint model also learns how the demonstrated contexts
//! correlate the two holes, which biases the inference of contexts away
//! from them (both are reported). **Context distribution** (§4.4.2): a Riemannian Gaussian on
//! S¹ × R² × S¹ × R² fitted to the demonstrated contexts; contexts on its 1σ,
//! 2σ and 3σ contours (six each, along its two main directions) are the test
//! cases.
//!
//! **Synthesis** (Alg. 4.2) with the joint model in each test context, measured by the largest
//! distance of the motion from the hole axes (the start hole's over the
//! first 15 % of the motion, the goal's over the last 15 %, where every
//! demonstration is on the axis up to the noise: the border crossings of
//! Fig. 4.11c), without and with the discrete context constraints of
//! §6.2.1 (hard below a variance of 10⁻², views dropped above 0.5). The
//! deviation grows with σ as in the thesis, but in full runs it stays well
//! inside the holes (half-width 0.35; at most 0.14 at 3σ over seeds 1–7):
//! with noise 0.01 the hole frames' views are tight at the ends of the
//! motion. Quick runs, with fewer demonstrations, cross the walls for some
//! seeds. The constraints cut the 3σ deviation by 8–55 % for six of those
//! seven seeds and made it 7 % larger for the seventh. They pin the mean
//! only along a view's smallest eigenvectors, and the start view's are
//! tilted against the axis where its first Gaussian also covers the start
//! of the transit.
//!
//! **Inference** (§4.3.4, (4.11)–(4.15)) of the test contexts from the
//! positions only (no time) of each model's own synthesised motion, started at the mean
//! context with λ = 0.1 for the first three E-steps, as in the thesis.
//! Measured: per σ the mean angle and translation errors over both holes
//! (the worse hole per context), Fig. 4.13.

use rand::rngs::StdRng;
use riepbd_manifold_core::{ManifoldExt, SharedManifold};
use riepbd_sphere::Sphere;
use riepbd_tpgmm::{
    Constraints, ContextDistribution, Demonstration, FitOptions, Frame, Group, InferenceOptions,
    ModelKind, Starts, SynthesisOptions, TaskSpace, TpGmm, Trajectory, Transform, infer,
};
use serde::Serialize;

use crate::plot::{BLACK, Chart, Figure, GREY, Panel, palette};
use crate::tp_common::{
    draw_gmm, grid, mean_path, normal, planar_error, planar_task, prod, r, rng,
};
use crate::{Result, Run};

/// Gaussians of the model.
const K: usize = 6;
/// The σ levels of the test contexts.
const SIGMAS: [f64; 3] = [1.0, 2.0, 3.0];
/// Fraction of the motion at either end checked against the hole axes.
const END_WINDOW: f64 = 0.15;

/// The results at one σ level.
#[derive(Debug, Clone, Serialize)]
struct Level {
    sigma: f64,
    /// Mean over the contexts of the worse hole's angle error (rad).
    angle_error: f64,
    /// Mean over the contexts of the worse hole's translation error.
    translation_error: f64,
    /// The same with the joint model.
    joint_translation_error: f64,
    /// Largest distance of the synthesis from the hole axes, plain.
    axis_deviation: f64,
    /// The same with discrete context constraints.
    constrained_axis_deviation: f64,
}

/// One test context with what was synthesised and inferred in it.
struct Case {
    truth: Vec<Transform>,
    synthesis: Trajectory,
    inferred: Vec<Transform>,
}

pub(crate) fn run(run: &mut Run) -> Result<()> {
    let task = planar_task()?;
    let n = run.size(100, 60);
    let (demos, contexts, paths) = demonstrations(&task, run.size(8, 6), n, run.seed())?;
    let classic = FitOptions::new(K).kind(ModelKind::Classic);
    let (model, _) = TpGmm::fit(&task, &demos, &classic)?;
    let (joint, _) = TpGmm::fit(&task, &demos, &FitOptions::new(K))?;
    let dist = ContextDistribution::fit(context_manifold()?, &contexts, 1e-4)?;
    let demo_sigmas = contexts
        .iter()
        .map(|c| dist.sigma_distance(c))
        .collect::<riepbd_tpgmm::Result<Vec<_>>>()?;
    run.detail("demonstration_sigma_distances", &demo_sigmas);
    run.figure(
        "peg-in-hole-model",
        &model_figure(&model, &contexts, &paths)?,
    )?;

    let mean = dist.mean()?;
    let times = grid(run.size(100, 60));
    let per_ring = run.size(6, 4);
    let mut levels = Vec::new();
    let mut rings = Vec::new();
    let bar = run.progress(SIGMAS.len() as u64, "synthesis and inference per σ");
    for sigma in SIGMAS {
        let (level, cases) = evaluate(
            &dist.contour(sigma, per_ring)?,
            sigma,
            (&model, &joint),
            &mean,
            &times,
        )?;
        levels.push(level);
        rings.push(cases);
        bar.inc(1);
    }
    bar.finish_and_clear();
    for l in &levels {
        let s = l.sigma;
        run.metric(
            &format!("inference_translation_error_{s}sigma"),
            l.translation_error,
            "units",
            &format!(
                "mean translation error of the worse hole, contexts at {s}σ (holes ~8 units apart)"
            ),
        );
        run.metric(
            &format!("inference_angle_error_{s}sigma"),
            l.angle_error,
            "rad",
            &format!("mean angle error of the worse hole, contexts at {s}σ"),
        );
    }
    let last = &levels[levels.len() - 1];
    run.metric(
        "axis_deviation_3sigma",
        last.axis_deviation,
        "units",
        "largest distance of the synthesis from the hole axes at 3σ (Fig. 4.11c)",
    );
    run.metric(
        "axis_deviation_3sigma_constrained",
        last.constrained_axis_deviation,
        "units",
        "the same with the discrete context constraints of §6.2.1",
    );
    run.detail("levels", &levels);
    run.figure(
        "peg-in-hole-synthesis",
        &rings_figure(&rings, &contexts, &paths, false),
    )?;
    run.figure(
        "peg-in-hole-inference",
        &rings_figure(&rings, &contexts, &paths, true),
    )?;
    run.figure("peg-in-hole-error", &error_figure(&levels))?;
    Ok(())
}

/// S¹ × R² × S¹ × R²: the rotation and translation of both holes.
fn context_manifold() -> Result<SharedManifold> {
    let s1 = Sphere::new(1)?.shared();
    prod(vec![s1.clone(), r(2)?, s1, r(2)?])
}

/// Depth of a hole along its x axis: the peg rests at the frame's origin, at
/// the bottom, and the mouth is at x = `HOLE_DEPTH` (start hole) or
/// x = −`HOLE_DEPTH` (goal hole).
const HOLE_DEPTH: f64 = 1.0;
/// Length of the straight extraction and insertion along a hole's axis: the
/// depth and a clearance beyond the mouth.
const STRAIGHT: f64 = HOLE_DEPTH + 0.2;
/// Fraction of the phase spent on each straight segment.
const STRAIGHT_PHASE: f64 = 0.2;

/// The motion from hole `a` to hole `b` at phases `s`, with sample noise
/// `noise`, as rows (s, x, y).
///
/// The peg leaves the start hole straight along its x axis over the first
/// [`STRAIGHT_PHASE`] of the phase, from the bottom (the origin) to
/// x = [`STRAIGHT`], past the mouth, and enters the goal hole the same way
/// over the last [`STRAIGHT_PHASE`]. In between, at the transit's own phase
/// u ∈ [0, 1], it blends the two axes' continuations with the smoothstep
/// w(u) = 3u² − 2u³, so the path is tangent to each axis where it leaves it. The end windows of [`axis_deviation`] lie inside the
/// straight parts: there the demonstrations are on the axes up to the noise.
fn reach(a: &Transform, b: &Transform, s: &[f64], noise: f64, g: &mut StdRng) -> Vec<[f64; 3]> {
    let transit = 1.0 - 2.0 * STRAIGHT_PHASE;
    s.iter()
        .map(|&s| {
            let p = if s <= STRAIGHT_PHASE {
                a.apply(&[STRAIGHT * s / STRAIGHT_PHASE, 0.0])
            } else if s >= 1.0 - STRAIGHT_PHASE {
                b.apply(&[-STRAIGHT * (1.0 - s) / STRAIGHT_PHASE, 0.0])
            } else {
                let u = (s - STRAIGHT_PHASE) / transit;
                let pa = a.apply(&[STRAIGHT + 3.0 * u, 0.0]);
                let pb = b.apply(&[-STRAIGHT - 3.0 * (1.0 - u), 0.0]);
                let w = u * u * (3.0 - 2.0 * u);
                vec![(1.0 - w) * pa[0] + w * pb[0], (1.0 - w) * pa[1] + w * pb[1]]
            };
            [s, p[0] + noise * normal(g), p[1] + noise * normal(g)]
        })
        .collect()
}

/// Demonstrations, their contexts (start and goal hole) and their paths
/// as rows (s, x, y).
type Demonstrations = (Vec<Demonstration>, Vec<Vec<Transform>>, Vec<Vec<[f64; 3]>>);

/// `count` demonstrations of `n` samples, their contexts and their paths.
fn demonstrations(task: &TaskSpace, count: usize, n: usize, seed: u64) -> Result<Demonstrations> {
    let mut g = rng(seed, 200);
    let s = grid(n);
    let (mut demos, mut contexts, mut paths) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..count {
        let u = i as f64 / (count.max(2) - 1) as f64 - 0.5;
        let a = Transform::se2(0.6 * u + 0.1 * normal(&mut g), [u, 0.3 * normal(&mut g)])?;
        let b = Transform::se2(
            -0.8 * u + 0.1 * normal(&mut g),
            [8.0 + normal(&mut g), 3.0 - 4.0 * u],
        )?;
        let path = reach(&a, &b, &s, 0.01, &mut g);
        demos.push(Demonstration::new(
            path.iter().flatten().copied().collect(),
            vec![task.frame(&a)?, task.frame(&b)?],
        ));
        contexts.push(vec![a, b]);
        paths.push(path);
    }
    Ok((demos, contexts, paths))
}

/// Synthesis (plain and constrained) and inference in every context of a ring.
fn evaluate(
    ring: &[Vec<Transform>],
    sigma: f64,
    (model, joint): (&TpGmm, &TpGmm),
    mean: &[Transform],
    times: &[f64],
) -> Result<(Level, Vec<Case>)> {
    let task = model.task();
    let constrained = SynthesisOptions::default().constraints(Some(Constraints::new(1e-2, 0.5)));
    let opts = InferenceOptions::new(Group::Rigid)
        .observed(Some(vec![1]))
        .lambda(0.1)
        .regularized_steps(3)
        .starts(Starts::Given(vec![mean.to_vec()]));
    let mut cases = Vec::new();
    let (mut angle, mut translation, mut joint_translation) = (0.0, 0.0, 0.0);
    let (mut plain_dev, mut hard_dev) = (0.0f64, 0.0f64);
    for truth in ring {
        let frames: Vec<Frame> = truth
            .iter()
            .map(|t| task.frame(t))
            .collect::<riepbd_tpgmm::Result<_>>()?;
        let synthesis = joint.synthesize(&frames, times, &SynthesisOptions::default())?;
        let hard = joint.synthesize(&frames, times, &constrained)?;
        plain_dev = plain_dev.max(axis_deviation(truth, &synthesis));
        hard_dev = hard_dev.max(axis_deviation(truth, &hard));
        // Each model infers from its own most likely motion.
        let own = model.synthesize(&frames, times, &SynthesisOptions::default())?;
        let got = infer(model, &positions(&own), &opts)?;
        let (da, dv) = context_error(truth, &got.transforms);
        angle += da;
        translation += dv;
        let j = infer(joint, &positions(&synthesis), &opts)?;
        joint_translation += context_error(truth, &j.transforms).1;
        cases.push(Case {
            truth: truth.clone(),
            synthesis,
            inferred: got.transforms,
        });
    }
    let m = ring.len().max(1) as f64;
    Ok((
        Level {
            sigma,
            angle_error: angle / m,
            translation_error: translation / m,
            joint_translation_error: joint_translation / m,
            axis_deviation: plain_dev,
            constrained_axis_deviation: hard_dev,
        },
        cases,
    ))
}

/// The positions of a trajectory's means (the spatial data of inference).
fn positions(traj: &Trajectory) -> Vec<f64> {
    traj.steps
        .iter()
        .flat_map(|g| [g.mean()[0], g.mean()[1]])
        .collect()
}

/// The worse hole's angle and translation errors.
fn context_error(truth: &[Transform], got: &[Transform]) -> (f64, f64) {
    truth
        .iter()
        .zip(got)
        .map(|(t, g)| planar_error(t, g))
        .fold((0.0, 0.0), |(a, v), (da, dv)| (a.max(da), v.max(dv)))
}

/// The planar point `x` in the coordinates of the rigid frame `t`:
/// Qᵀ (x − v), i.e. (along the frame's x axis, across it).
fn in_frame(t: &Transform, x: &[f64]) -> [f64; 2] {
    let (q, v) = (t.linear(), t.translation_part());
    let (dx, dy) = (x[0] - v[0], x[1] - v[1]);
    [q[0] * dx + q[2] * dy, q[1] * dx + q[3] * dy]
}

/// The largest distance of the synthesis from the start hole's x axis over
/// the first [`END_WINDOW`] of the motion and from the goal's over the last.
fn axis_deviation(ctx: &[Transform], traj: &Trajectory) -> f64 {
    let n = traj.steps.len();
    let window = ((n as f64 * END_WINDOW) as usize).max(1);
    let lateral = |t: &Transform, x: &[f64]| in_frame(t, x)[1].abs();
    let start = traj.steps[..window]
        .iter()
        .map(|g| lateral(&ctx[0], g.mean()))
        .fold(0.0, f64::max);
    let end = traj.steps[n - window..]
        .iter()
        .map(|g| lateral(&ctx[1], g.mean()))
        .fold(0.0, f64::max);
    start.max(end)
}

/// Draws a hole of the frame `t`: two walls along its x axis from the mouth
/// to the bottom just behind the origin, the mouth ahead (+x) for the start
/// hole (`goal` false) and behind (−x) for the goal.
fn draw_hole(c: &mut Chart, t: &Transform, goal: bool, colour: crate::plot::Rgb) {
    let sign = if goal { -1.0 } else { 1.0 };
    let (near, far) = (sign * HOLE_DEPTH, -sign * 0.1);
    let p = |x: f64, y: f64| {
        let q = t.apply(&[x, y]);
        (q[0], q[1])
    };
    c.segment(p(near, 0.35), p(far, 0.35), colour);
    c.segment(p(near, -0.35), p(far, -0.35), colour);
    c.segment(p(far, 0.35), p(far, -0.35), colour);
}

/// The demonstrations and holes in grey.
fn draw_demonstrations(c: &mut Chart, contexts: &[Vec<Transform>], paths: &[Vec<[f64; 3]>]) {
    for (ctx, p) in contexts.iter().zip(paths) {
        c.thin_line(p.iter().map(|r| (r[1], r[2])).collect(), GREY);
        draw_hole(c, &ctx[0], false, GREY);
        draw_hole(c, &ctx[1], true, GREY);
    }
}

/// Fig. 4.10: the demonstrations, and their projections with the model in
/// each frame.
fn model_figure(
    model: &TpGmm,
    contexts: &[Vec<Transform>],
    paths: &[Vec<[f64; 3]>],
) -> Result<Figure> {
    let mut all = Chart::new("demonstrations in their contexts")
        .labels("x", "y")
        .equal_aspect();
    for (i, (ctx, p)) in contexts.iter().zip(paths).enumerate() {
        all.thin_line(p.iter().map(|r| (r[1], r[2])).collect(), palette(i));
        draw_hole(&mut all, &ctx[0], false, palette(i));
        draw_hole(&mut all, &ctx[1], true, palette(i));
    }
    let mut panels: Vec<Panel> = vec![all.into()];
    let task = model.task();
    for (f, name) in ["start", "goal"].iter().enumerate() {
        let mut c = Chart::new(&format!("seen from the {name} frame, with the model"))
            .labels("x", "y")
            .equal_aspect();
        for (i, (ctx, p)) in contexts.iter().zip(paths).enumerate() {
            let frame = task.frame(&ctx[f])?;
            let local = p
                .iter()
                .map(|row| {
                    let y = frame.inverse_apply(row)?;
                    Ok((y[1], y[2]))
                })
                .collect::<Result<Vec<_>>>()?;
            c.thin_line(local, palette(i));
        }
        draw_gmm(&mut c, model.frame_model(f), (1, 2), BLACK);
        draw_hole(
            &mut c,
            &Transform::identity(Group::Rigid, 2)?,
            f == 1,
            BLACK,
        );
        panels.push(c.into());
    }
    Ok(Figure::grid(panels, 3))
}

/// Fig. 4.11 (synthesis) or Fig. 4.12 (inference) at every σ.
fn rings_figure(
    rings: &[Vec<Case>],
    contexts: &[Vec<Transform>],
    paths: &[Vec<[f64; 3]>],
    inference: bool,
) -> Figure {
    let panels: Vec<Panel> = rings
        .iter()
        .zip(SIGMAS)
        .map(|(cases, sigma)| {
            let title = if inference {
                format!("inference, contexts at {sigma}σ (inferred holes coloured)")
            } else {
                format!("synthesis, contexts at {sigma}σ")
            };
            let mut c = Chart::new(&title).labels("x", "y").equal_aspect();
            draw_demonstrations(&mut c, contexts, paths);
            for (i, case) in cases.iter().enumerate() {
                let colour = palette(i);
                c.line(mean_path(&case.synthesis, (0, 1)), colour, None);
                if inference {
                    draw_hole(&mut c, &case.truth[0], false, BLACK);
                    draw_hole(&mut c, &case.truth[1], true, BLACK);
                    draw_hole(&mut c, &case.inferred[0], false, colour);
                    draw_hole(&mut c, &case.inferred[1], true, colour);
                } else {
                    draw_hole(&mut c, &case.truth[0], false, colour);
                    draw_hole(&mut c, &case.truth[1], true, colour);
                }
            }
            c.into()
        })
        .collect();
    Figure::grid(panels, 3)
}

/// Fig. 4.13: the inference errors and the synthesis's axis deviation versus σ.
fn error_figure(levels: &[Level]) -> Figure {
    let series = |f: &dyn Fn(&Level) -> f64| -> Vec<(f64, f64)> {
        levels.iter().map(|l| (l.sigma, f(l))).collect()
    };
    let mut inf = Chart::new("context inference error versus σ").labels("σ", "error");
    inf.line(
        series(&|l| l.translation_error),
        palette(0),
        Some("translation (classic)"),
    )
    .line(
        series(&|l| l.joint_translation_error),
        palette(1),
        Some("translation (joint model)"),
    )
    .line(series(&|l| l.angle_error), palette(2), Some("angle (rad)"));
    let mut syn =
        Chart::new("synthesis: distance from the hole axes").labels("σ", "largest distance");
    syn.line(series(&|l| l.axis_deviation), palette(0), Some("plain"))
        .line(
            series(&|l| l.constrained_axis_deviation),
            palette(1),
            Some("with constraints (§6.2.1)"),
        );
    for chart in [&mut inf, &mut syn] {
        let pts = levels.iter().map(|l| (l.sigma, 0.0)).collect();
        chart.points(pts, GREY, None);
    }
    Figure::grid(vec![inf.into(), syn.into()], 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demonstrations_leave_and_enter_the_holes_along_their_axes() {
        let task = planar_task().unwrap();
        let (_, contexts, paths) = demonstrations(&task, 6, 101, 7).unwrap();
        for (ctx, path) in contexts.iter().zip(&paths) {
            for row in path {
                let (s, x) = (row[0], &row[1..]);
                // On the start axis, moving out, over the first straight part;
                // on the goal axis, moving in, over the last (noise 0.01).
                if s <= STRAIGHT_PHASE {
                    let [along, across] = in_frame(&ctx[0], x);
                    assert!(across.abs() < 0.05, "s = {s}: {x:?}");
                    assert!((along - STRAIGHT * s / STRAIGHT_PHASE).abs() < 0.05);
                }
                if s >= 1.0 - STRAIGHT_PHASE {
                    let [along, across] = in_frame(&ctx[1], x);
                    assert!(across.abs() < 0.05, "s = {s}: {x:?}");
                    assert!((along + STRAIGHT * (1.0 - s) / STRAIGHT_PHASE).abs() < 0.05);
                }
            }
            // Continuous where the straight parts meet the transit: no step
            // between samples is far longer than the typical one.
            let steps: Vec<f64> = path
                .windows(2)
                .map(|w| ((w[1][1] - w[0][1]).powi(2) + (w[1][2] - w[0][2]).powi(2)).sqrt())
                .collect();
            let mean = steps.iter().sum::<f64>() / steps.len() as f64;
            assert!(steps.iter().all(|&d| d < 3.0 * mean), "{steps:?}");
        }
    }
}

//! The two-frame peg-in-hole task of thesis §4.4.2: a context distribution
//! over the demonstrated contexts, synthesis and inference for contexts on
//! the 1σ, 2σ and 3σ contours, inference from spatial data only.

use crate::common::*;
use riepbd_manifold_core::ManifoldExt;
use riepbd_sphere::Sphere;
use riepbd_tpgmm::*;

fn context_manifold() -> riepbd_manifold_core::SharedManifold {
    let s1 = Sphere::new(1).unwrap().shared();
    prod(vec![s1.clone(), r(2), s1, r(2)])
}

fn context_error(truth: &[Transform], got: &[Transform]) -> (f64, f64) {
    truth
        .iter()
        .zip(got)
        .map(|(t, g)| rigid_error(t, g))
        .fold((0.0, 0.0), |(a, v), (da, dv)| {
            (f64::max(a, da), f64::max(v, dv))
        })
}

#[test]
fn inference_error_grows_with_the_sigma_distance_of_the_context() {
    let task = planar_task();
    let (demos, contexts) = reaching_demos(&task, 8, 80);
    // The classic TP-GMM (independent frames): the joint model of Alg. 4.1
    // also learns how the demonstrated contexts correlate the frames, which
    // biases the inference of a context outside them (reported below).
    let classic = FitOptions::new(6).kind(ModelKind::Classic);
    let (model, _) = TpGmm::fit(&task, &demos, &classic).unwrap();
    let (joint, _) = TpGmm::fit(&task, &demos, &FitOptions::new(6)).unwrap();
    let dist = ContextDistribution::fit(context_manifold(), &contexts, 1e-4).unwrap();
    // The demonstrated contexts lie within a few σ of their mean.
    for c in &contexts {
        assert!(dist.sigma_distance(c).unwrap() < 3.5);
    }
    let mean = dist.mean().unwrap();
    assert!(dist.sigma_distance(&mean).unwrap() < 1e-6);
    let grid: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
    let mut mean_errors = Vec::new();
    for sigma in [1.0, 2.0, 3.0] {
        let ring = dist.contour(sigma, 6).unwrap();
        let mut errs = Vec::new();
        let mut joint_errs = Vec::new();
        for truth in &ring {
            // On the contour.
            assert!((dist.sigma_distance(truth).unwrap() - sigma).abs() < 1e-6);
            assert_eq!(dist.needs_demonstration(truth, 2.5).unwrap(), sigma > 2.5);
            let frames: Vec<Frame> = truth.iter().map(|t| task.frame(t).unwrap()).collect();
            let traj = model
                .synthesize(&frames, &grid, &SynthesisOptions::default())
                .unwrap();
            let spatial: Vec<f64> = traj
                .steps
                .iter()
                .flat_map(|g| [g.mean()[0], g.mean()[1]])
                .collect();
            // The thesis's procedure: spatial data only, from the mean
            // context, λ = 0.1 for the first three steps.
            let opts = InferenceOptions::new(Group::Rigid)
                .observed(Some(vec![1]))
                .lambda(0.1)
                .regularized_steps(3)
                .starts(Starts::Given(vec![mean.clone()]));
            let got = infer(&model, &spatial, &opts).unwrap();
            errs.push(context_error(truth, &got.transforms));
            let j = infer(&joint, &spatial, &opts).unwrap();
            joint_errs.push(context_error(truth, &j.transforms).1);
        }
        let ma = errs.iter().map(|e| e.0).sum::<f64>() / errs.len() as f64;
        let mv = errs.iter().map(|e| e.1).sum::<f64>() / errs.len() as f64;
        let mj = joint_errs.iter().sum::<f64>() / joint_errs.len() as f64;
        eprintln!(
            "σ = {sigma}: mean angle error {ma:.3} rad, mean translation error {mv:.3} \
             (joint model: {mj:.3})"
        );
        mean_errors.push((ma, mv));
    }
    // Small at 1σ (the hole spacing is about 8 units), and larger further out.
    assert!(
        mean_errors[0].0 < 0.15 && mean_errors[0].1 < 0.5,
        "{mean_errors:?}"
    );
    assert!(
        mean_errors[0].1 < mean_errors[1].1 && mean_errors[1].1 < mean_errors[2].1,
        "{mean_errors:?}"
    );
}

#[test]
fn a_context_manifold_that_does_not_match_the_frames_is_an_error() {
    let task = planar_task();
    let (_, contexts) = reaching_demos(&task, 3, 20);
    let e = ContextDistribution::fit(prod(vec![r(2), r(2)]), &contexts, 1e-4).unwrap_err();
    assert!(e.to_string().contains("S^1 × R^2 × S^1 × R^2"), "{e}");
}

/// The largest distance of the motion from the hole axes: from the start
/// frame's x axis over the first 15 % of the motion and from the goal frame's
/// over the last 15 % (the border crossings of thesis Fig. 4.11c).
fn axis_deviation(ctx: &[Transform], traj: &[riepbd_stats::Gaussian]) -> f64 {
    let n = traj.len();
    let window = n * 15 / 100;
    let lateral = |t: &Transform, x: &[f64]| {
        let q = t.linear();
        let v = t.translation_part();
        let (dx, dy) = (x[0] - v[0], x[1] - v[1]);
        // y coordinate in the frame: second row of Qᵀ.
        (q[1] * dx + q[3] * dy).abs()
    };
    let start = traj[..window]
        .iter()
        .map(|g| lateral(&ctx[0], g.mean()))
        .fold(0.0, f64::max);
    let end = traj[n - window..]
        .iter()
        .map(|g| lateral(&ctx[1], g.mean()))
        .fold(0.0, f64::max);
    start.max(end)
}

#[test]
fn discrete_constraints_keep_the_motion_on_the_hole_axes_at_3_sigma() {
    let task = planar_task();
    let (demos, contexts) = reaching_demos(&task, 8, 80);
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(6)).unwrap();
    let dist = ContextDistribution::fit(context_manifold(), &contexts, 1e-4).unwrap();
    let grid: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
    let constrained = SynthesisOptions::default().constraints(Some(Constraints::new(1e-2, 0.5)));
    let (mut plain_dev, mut hard_dev) = (0.0f64, 0.0f64);
    for ctx in dist.contour(3.0, 6).unwrap() {
        let frames: Vec<Frame> = ctx.iter().map(|t| task.frame(t).unwrap()).collect();
        let plain = model
            .synthesize(&frames, &grid, &SynthesisOptions::default())
            .unwrap();
        let hard = model.synthesize(&frames, &grid, &constrained).unwrap();
        plain_dev = plain_dev.max(axis_deviation(&ctx, &plain.steps));
        hard_dev = hard_dev.max(axis_deviation(&ctx, &hard.steps));
    }
    eprintln!(
        "3σ contexts: largest distance from the hole axes {plain_dev:.3} without, {hard_dev:.3} with constraints"
    );
    assert!(hard_dev < 0.5 * plain_dev, "{hard_dev} vs {plain_dev}");
    // Bad thresholds are refused.
    let bad = SynthesisOptions::default().constraints(Some(Constraints::new(1.0, 0.5)));
    let f: Vec<Frame> = contexts[0].iter().map(|t| task.frame(t).unwrap()).collect();
    assert!(model.synthesizer(&f, &bad).is_err());
}

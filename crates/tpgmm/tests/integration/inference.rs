//! Context inference: the M-step gradient against finite differences, and
//! recovery of known contexts.

use crate::common::*;
use rand::RngExt;
use rand::rngs::StdRng;
use riepbd_manifold_core::rotation;
use riepbd_tpgmm::inference::testing::objective_and_gradient;
use riepbd_tpgmm::*;

fn planar_model(frames: usize) -> (TaskSpace, TpGmm) {
    let task = planar_task();
    let demos: Vec<Demonstration> = (0..5)
        .map(|i| {
            let mut g = rng(i);
            let ctx: Vec<Transform> = (0..frames)
                .map(|p| Transform::se2(0.3 * (i + p as u64) as f64, [i as f64, p as f64]).unwrap())
                .collect();
            let n = 80;
            let mut pts = Vec::new();
            for k in 0..n {
                let s = k as f64 / (n - 1) as f64;
                let local = [
                    8.0 * s - 4.0 + 0.05 * normal(&mut g),
                    2.0 * (std::f64::consts::TAU * s).sin() + 0.05 * normal(&mut g),
                ];
                let x = ctx[0].apply(&local);
                pts.extend([s, x[0], x[1]]);
            }
            Demonstration::new(pts, ctx.iter().map(|t| task.frame(t).unwrap()).collect())
        })
        .collect();
    let (m, _) = TpGmm::fit(&task, &demos, &FitOptions::new(5)).unwrap();
    (task, m)
}

fn check_gradient(
    model: &TpGmm,
    data: &[f64],
    opts: &InferenceOptions,
    theta: &[Transform],
    seed: u64,
) {
    let k = model.len();
    let n = data.len() / data.len().div_ceil(1).max(1);
    let _ = n;
    let width: usize = match &opts.observed {
        None => model.task().manifold().ambient_dim(),
        Some(parts) => parts
            .iter()
            .map(|&i| model.task().product().part(i).unwrap().ambient_dim())
            .sum(),
    };
    let samples = data.len() / width;
    let mut g = rng(seed);
    let gamma: Vec<f64> = (0..samples * k).map(|_| g.random::<f64>()).collect();
    let (_, grad) = objective_and_gradient(model, data, opts, theta, &gamma).unwrap();
    let gp = opts.group.params(theta[0].dim());
    let h = 1e-5;
    let mut worst = 0.0f64;
    let scale = grad.iter().map(|v| v.abs()).fold(1.0, f64::max);
    for j in 0..grad.len() {
        let step = |s: f64| -> Vec<Transform> {
            theta
                .iter()
                .enumerate()
                .map(|(p, t)| {
                    let mut d = vec![0.0; gp];
                    if j / gp == p {
                        d[j % gp] = s;
                    }
                    t.retract(&d).unwrap()
                })
                .collect()
        };
        let (fp, _) = objective_and_gradient(model, data, opts, &step(h), &gamma).unwrap();
        let (fm, _) = objective_and_gradient(model, data, opts, &step(-h), &gamma).unwrap();
        let fd = (fp - fm) / (2.0 * h);
        worst = worst.max((fd - grad[j]).abs() / scale);
    }
    assert!(
        worst < 1e-6,
        "{:?}: gradient vs central differences {worst:e}",
        opts.group
    );
}

#[test]
fn m_step_gradient_matches_finite_differences() {
    let (task, model) = planar_model(2);
    let truth = [
        Transform::se2(0.4, [1.0, -2.0]).unwrap(),
        Transform::se2(-0.2, [0.5, 1.0]).unwrap(),
    ];
    let ctx: Vec<Frame> = truth.iter().map(|t| task.frame(t).unwrap()).collect();
    let grid: Vec<f64> = (0..60).map(|i| i as f64 / 59.0).collect();
    let data = synthesised_motion(&model, &ctx, &grid);
    // Away from the optimum, so the gradient is not zero.
    let theta = [
        Transform::se2(0.1, [0.3, -1.0]).unwrap(),
        Transform::se2(0.3, [0.0, 0.2]).unwrap(),
    ];
    check_gradient(
        &model,
        &data,
        &InferenceOptions::new(Group::Rigid),
        &theta,
        1,
    );
    let aff: Vec<Transform> = theta
        .iter()
        .map(|t| {
            Transform::affine(
                &[
                    1.1 * t.linear()[0],
                    t.linear()[1],
                    t.linear()[2],
                    0.9 * t.linear()[3],
                ],
                t.translation_part(),
            )
            .unwrap()
        })
        .collect();
    check_gradient(
        &model,
        &data,
        &InferenceOptions::new(Group::Affine),
        &aff,
        2,
    );
    let tr = [
        Transform::translation(&[0.3, -1.0]).unwrap(),
        Transform::translation(&[0.1, 0.4]).unwrap(),
    ];
    check_gradient(
        &model,
        &data,
        &InferenceOptions::new(Group::Translation),
        &tr,
        3,
    );
    let sim: Vec<Transform> = theta
        .iter()
        .zip([1.3, 0.8])
        .map(|(t, k)| Transform::similarity(k, t.linear(), t.translation_part()).unwrap())
        .collect();
    check_gradient(
        &model,
        &data,
        &InferenceOptions::new(Group::Similarity),
        &sim,
        7,
    );
    // Spatial data only (no time).
    let spatial: Vec<f64> = data.chunks_exact(3).flat_map(|r| [r[1], r[2]]).collect();
    let opts = InferenceOptions::new(Group::Rigid).observed(Some(vec![1]));
    check_gradient(&model, &spatial, &opts, &theta, 4);
}

#[test]
fn m_step_gradient_matches_finite_differences_with_orientations() {
    let task = bimanual_task();
    let m = task.manifold();
    let mut g = rng(9);
    // Demonstrations: a smooth bimanual motion, one frame.
    let demos: Vec<Demonstration> = (0..4)
        .map(|i| {
            let place = Transform::se3(
                &rotation::quat_exp(&[0.1 * i as f64, 0.2, 0.0]),
                [0.2 * i as f64, 0.0, 0.1],
            )
            .unwrap();
            let f = task.frame(&place).unwrap();
            let mut pts = Vec::new();
            for k in 0..50 {
                let s = k as f64 / 49.0;
                pts.push(s);
                pts.extend([s, (2.0 * s).sin(), 0.3 + 0.01 * normal(&mut g)]);
                pts.extend(rotation::quat_exp(&[0.5 * s, 0.01 * normal(&mut g), 0.1]));
                pts.extend([0.5, -s, s * s + 0.01 * normal(&mut g)]);
                pts.extend(rotation::quat_exp(&[
                    0.0,
                    -0.4 * s,
                    0.2 * s + 0.01 * normal(&mut g),
                ]));
            }
            let mut moved = vec![0.0; pts.len()];
            f.apply_batch(&pts, &mut moved).unwrap();
            Demonstration::new(moved, vec![f])
        })
        .collect();
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(3)).unwrap();
    let mut data = Vec::new();
    for _ in 0..30 {
        data.extend(riepbd_manifold_core::ManifoldExt::sample_point(&**m, &mut g).unwrap());
    }
    // Keep the sampled times inside [0, 1] and the points near the motion.
    let d0 = &demos[1].points;
    let amb = m.ambient_dim();
    data.clear();
    for k in (0..50).step_by(2) {
        data.extend_from_slice(&d0[k * amb..(k + 1) * amb]);
    }
    let theta = [Transform::se3(&rotation::quat_exp(&[0.2, -0.1, 0.3]), [0.1, 0.2, -0.1]).unwrap()];
    check_gradient(
        &model,
        &data,
        &InferenceOptions::new(Group::Rigid),
        &theta,
        5,
    );
    let q = rotation::mat3_mul(
        &rotation::quat_to_matrix(&rotation::quat_exp(&[0.2, -0.1, 0.3])),
        &[1.2, 0.1, 0.0, 0.0, 0.9, 0.0, 0.05, 0.0, 1.1],
    );
    let aff = [Transform::affine(&q, &[0.1, 0.2, -0.1]).unwrap()];
    check_gradient(
        &model,
        &data,
        &InferenceOptions::new(Group::Affine),
        &aff,
        6,
    );
    let r = rotation::quat_to_matrix(&rotation::quat_exp(&[0.2, -0.1, 0.3]));
    let sim = [Transform::similarity(1.2, &r, &[0.1, 0.2, -0.1]).unwrap()];
    check_gradient(
        &model,
        &data,
        &InferenceOptions::new(Group::Similarity),
        &sim,
        8,
    );
}

#[test]
fn inference_recovers_a_similarity_context() {
    let (task, model) = planar_model(1);
    let (s, theta, v): (f64, f64, [f64; 2]) = (1.6, 0.5, [2.0, -1.5]);
    let (sn, cs) = theta.sin_cos();
    let truth = Transform::similarity(s, &[cs, -sn, sn, cs], &v).unwrap();
    assert_eq!(truth.group(), Group::Similarity);
    let ctx = [task.frame(&truth).unwrap()];
    let grid: Vec<f64> = (0..80).map(|i| i as f64 / 79.0).collect();
    let data = synthesised_motion(&model, &ctx, &grid);
    let opts = InferenceOptions::new(Group::Similarity);
    let got = infer(&model, &data, &opts).unwrap();
    let at_truth = infer(
        &model,
        &data,
        &opts
            .clone()
            .starts(Starts::Given(vec![vec![truth.clone()]]))
            .max_iter(1),
    )
    .unwrap();
    // The maximum of the likelihood, at least as likely as the truth, and
    // near it: not at it, since the mean motion is not a sample and the
    // volume term −N m ln det Q pulls a scale up (0.2 % here).
    assert!(got.converged);
    assert!(got.log_likelihood >= at_truth.log_likelihood - 1e-9);
    let t = &got.transforms[0];
    let q = t.linear();
    let scale = (q[0] * q[3] - q[1] * q[2]).sqrt();
    assert!((scale - s).abs() < 0.01 * s, "scale {scale}");
    assert!((t.angle() - theta).abs() < 0.01, "angle {}", t.angle());
    let b = t.translation_part();
    assert!(
        (b[0] - v[0]).abs() < 0.05 && (b[1] - v[1]).abs() < 0.05,
        "{b:?}"
    );
    assert!(got.uncertainty[0].identifiable);
    // A rigid search cannot scale: it fits the data less well.
    let rigid = infer(&model, &data, &InferenceOptions::new(Group::Rigid)).unwrap();
    assert!(rigid.log_likelihood < got.log_likelihood - 0.1);
    // Sim(n) checks its elements: a shear is not a similarity.
    assert!(
        Transform::affine(&[1.0, 0.3, 0.0, 1.0], &v)
            .unwrap()
            .in_group(Group::Similarity)
            .is_err()
    );
    assert!(Transform::similarity(-1.0, &[1.0, 0.0, 0.0, 1.0], &v).is_err());
}

#[test]
fn inference_recovers_a_two_frame_rigid_context_from_the_synthesised_motion() {
    let task = planar_task();
    let (demos, contexts) = reaching_demos(&task, 6, 80);
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(6)).unwrap();
    let truth = [
        Transform::se2(0.2, [0.3, -0.2]).unwrap(),
        Transform::se2(-0.3, [8.5, 2.0]).unwrap(),
    ];
    let ctx: Vec<Frame> = truth.iter().map(|t| task.frame(t).unwrap()).collect();
    let grid: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
    let data = synthesised_motion(&model, &ctx, &grid);
    // The average log-likelihood per sample at a context, without EM.
    let at = |theta: &[Transform]| {
        let o = InferenceOptions::new(Group::Rigid)
            .starts(Starts::Given(vec![theta.to_vec()]))
            .max_iter(0);
        infer(&model, &data, &o).unwrap().log_likelihood
    };
    let at_truth = at(&truth);
    // Plain maximum likelihood from 8 rotations and the time-aligned start.
    let got = infer(&model, &data, &InferenceOptions::new(Group::Rigid)).unwrap();
    assert!(got.converged);
    assert!(got.log_likelihood > at_truth);
    assert!((at(&got.transforms) - got.log_likelihood).abs() < 1e-12);
    // A maximum: no rotation or translation of either frame by a little
    // is more likely.
    for p in 0..2 {
        for j in 0..3 {
            for step in [-0.02, 0.02] {
                let mut theta = got.transforms.clone();
                let mut delta = [0.0; 3];
                delta[j] = step;
                theta[p] = theta[p].retract(&delta).unwrap();
                assert!(
                    at(&theta) < got.log_likelihood,
                    "frame {p}, coordinate {j}, {step}"
                );
            }
        }
    }
    // The model's own mean motion at the truth is not at the likelihood's
    // maximum: (4.13) multiplies the frames' densities, which rewards frames
    // whose views agree, so with six demonstrations the two frames trade
    // rotation between them (about 0.3 rad in frame 0, 0.1 rad in frame 1,
    // 1.2 nats per sample more likely than the truth). The translations
    // stay where the motion is anchored.
    for (t, g) in truth.iter().zip(&got.transforms) {
        let (_, dv) = rigid_error(t, g);
        assert!(dv < 0.4, "translation off by {dv}");
    }
    // From a single poor start (the first demonstration's context), the
    // E-step regularisation (4.15) leads EM to a likelihood at least that of
    // the truth (thesis Fig. 4.2).
    let single = |lambda: f64| {
        let o = InferenceOptions::new(Group::Rigid)
            .starts(Starts::Given(vec![contexts[0].clone()]))
            .lambda(lambda)
            .regularized_steps(3);
        infer(&model, &data, &o).unwrap().log_likelihood
    };
    let (plain, regularised) = (single(0.0), single(1.0));
    eprintln!(
        "single start: λ = 0 → {plain:.3}, λ = 1 → {regularised:.3}, truth {:.3}",
        at_truth
    );
    assert!(regularised >= at_truth);
}

#[test]
fn bad_inference_input_is_an_error() {
    let (_, model) = planar_model(1);
    let e = infer(&model, &[0.0, 1.0], &InferenceOptions::new(Group::Rigid)).unwrap_err();
    assert!(e.to_string().contains("rows of 3"), "{e}");
    let e = infer(
        &model,
        &[0.0, 1.0, f64::NAN],
        &InferenceOptions::new(Group::Rigid),
    )
    .unwrap_err();
    assert!(e.to_string().contains("sample 0"), "{e}");
    let opts = InferenceOptions::new(Group::Rigid).starts(Starts::Given(vec![vec![
        Transform::identity(Group::Affine, 2).unwrap(),
    ]]));
    let e = infer(&model, &[0.0, 1.0, 2.0], &opts).unwrap_err();
    assert!(e.to_string().contains("start 0"), "{e}");
    let opts = InferenceOptions::new(Group::Rigid).lambda(-1.0);
    assert!(infer(&model, &[0.0, 1.0, 2.0], &opts).is_err());
}

#[test]
fn merging_and_pruning_starts_keep_the_best_start() {
    let task = planar_task();
    let (demos, _) = reaching_demos(&task, 6, 80);
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(6)).unwrap();
    let truth = [
        Transform::se2(0.6, [1.3, -0.2]).unwrap(),
        Transform::se2(-0.1, [7.5, 3.0]).unwrap(),
    ];
    let ctx: Vec<Frame> = truth.iter().map(|t| task.frame(t).unwrap()).collect();
    let grid: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
    let data = synthesised_motion(&model, &ctx, &grid);
    let fast = infer(&model, &data, &InferenceOptions::new(Group::Rigid)).unwrap();
    let full = infer(
        &model,
        &data,
        &InferenceOptions::new(Group::Rigid).prune_gap(f64::INFINITY),
    )
    .unwrap();
    assert!((fast.log_likelihood - full.log_likelihood).abs() < 1e-6);
    for (a, b) in fast.transforms.iter().zip(&full.transforms) {
        let (da, dv) = rigid_error(a, b);
        assert!(da < 1e-4 && dv < 1e-3, "{da} {dv}");
    }
    let bad = InferenceOptions::new(Group::Rigid).prune_gap(0.0);
    assert!(infer(&model, &data, &bad).is_err());
}

/// One Gaussian on (t, x, y) and a one-component model fitted to samples of
/// it in four translated frames.
fn one_gaussian_model() -> (TaskSpace, riepbd_stats::Gaussian, TpGmm) {
    let task = planar_task();
    let m = task.manifold().clone();
    let cov = [0.04, 0.01, -0.02, 0.01, 0.09, 0.03, -0.02, 0.03, 0.16];
    let g = riepbd_stats::Gaussian::new(m.clone(), vec![0.5, 1.0, -1.0], cov.to_vec()).unwrap();
    let demos: Vec<Demonstration> = (0..4)
        .map(|i| {
            let place = Transform::translation(&[i as f64, -(i as f64)]).unwrap();
            let frame = task.frame(&place).unwrap();
            let local = g.sample(&mut rng(50 + i), 200).unwrap();
            let mut pts = vec![0.0; local.len()];
            frame.apply_batch(&local, &mut pts).unwrap();
            Demonstration::new(pts, vec![frame])
        })
        .collect();
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(1)).unwrap();
    (task, g, model)
}

#[test]
fn standard_errors_of_a_translation_are_the_closed_form_and_a_flat_frame_is_reported() {
    // For translations the Gauss–Newton matrix is exact, N (Σ⁻¹)_xx, so the
    // standard errors are √(diag Σ_{x|t} / N).
    let (task, g, model) = one_gaussian_model();
    let truth = Transform::translation(&[2.0, 3.0]).unwrap();
    let n = 150;
    let local = g.sample(&mut rng(60), n).unwrap();
    let mut data = vec![0.0; local.len()];
    task.frame(&truth)
        .unwrap()
        .apply_batch(&local, &mut data)
        .unwrap();
    let got = infer(&model, &data, &InferenceOptions::new(Group::Translation)).unwrap();
    let s = model.stacked().components()[0].cov();
    // Σ_{x|t} = Σ_xx − Σ_xt Σ_tt⁻¹ Σ_tx.
    let cond = |a: usize, b: usize| s[a * 3 + b] - s[a * 3] * s[b] / s[0];
    let want = [
        (cond(1, 1) / n as f64).sqrt(),
        (cond(2, 2) / n as f64).sqrt(),
    ];
    let u = &got.uncertainty[0];
    assert!(u.identifiable);
    for (e, w) in u.standard_errors.iter().zip(want) {
        assert!(
            (e - w).abs() <= 1e-9 * w,
            "{:?} against {want:?}",
            u.standard_errors
        );
    }
    // The error itself is of that size.
    let b = got.transforms[0].translation_part();
    assert!(
        (b[0] - 2.0).abs() < 5.0 * want[0] && (b[1] - 3.0).abs() < 5.0 * want[1],
        "{b:?}"
    );
    // Observing time alone says nothing about the frame.
    let times: Vec<f64> = data.chunks_exact(3).map(|r| r[0]).collect();
    let blind = InferenceOptions::new(Group::Translation).observed(Some(vec![0]));
    let got = infer(&model, &times, &blind).unwrap();
    assert!(!got.uncertainty[0].identifiable);
    assert!(
        got.uncertainty[0]
            .standard_errors
            .iter()
            .all(|e| e.is_infinite())
    );
}

/// A motion that leaves frame `a` along a bump in a's coordinates and
/// arrives at frame `b` along a bump in b's, following a alone for the first
/// quarter and b alone for the last, blended by a smoothstep between.
fn leave_and_arrive(
    a: &Transform,
    b: &Transform,
    n: usize,
    noise: f64,
    g: &mut StdRng,
) -> Vec<f64> {
    let bump = |s: f64| 12.0 * (1.5 * std::f64::consts::PI * s).sin();
    blended(
        [a, b],
        n,
        noise,
        g,
        |s| [40.0 * s, bump(s)],
        |s| [-40.0 * (1.0 - s), bump(1.0 - s)],
        |s| smoothstep((s - 0.25) / 0.5),
    )
}

#[test]
fn far_apart_frames_are_found_from_the_time_aligned_start_and_a_constant_frame_is_left_out() {
    let task = planar_task();
    let mut g = rng(7);
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * g.random::<f64>();
    let mut context = || {
        [
            Transform::se2(
                uniform(-1.0, 1.0),
                [uniform(-40.0, 0.0), uniform(-40.0, 0.0)],
            )
            .unwrap(),
            Transform::se2(
                uniform(-1.0, 1.0),
                [uniform(30.0, 70.0), uniform(30.0, 70.0)],
            )
            .unwrap(),
        ]
    };
    let contexts: Vec<_> = (0..9).map(|_| context()).collect();
    // A third frame at the same pose in every demonstration.
    let fixed = Transform::se2(0.4, [15.0, 20.0]).unwrap();
    let mut g = rng(8);
    let demos: Vec<Demonstration> = contexts[..8]
        .iter()
        .map(|[a, b]| {
            let pts = leave_and_arrive(a, b, 100, 0.05, &mut g);
            let frames = [a, b, &fixed].map(|t| task.frame(t).unwrap()).to_vec();
            Demonstration::new(pts, frames)
        })
        .collect();
    let opts = FitOptions::new(6).kind(ModelKind::Classic);
    let (model, report) = TpGmm::fit(&task, &demos, &opts).unwrap();
    assert_eq!(report.constant_frames, [2]);
    assert_eq!(model.constant_frames(), [(2, task.frame(&fixed).unwrap())]);
    let model: TpGmm = serde_json::from_str(&serde_json::to_string(&model).unwrap()).unwrap();
    assert_eq!(model.constant_frames(), [(2, task.frame(&fixed).unwrap())]);
    // A held-out placement, about 100 units across: each frame within 0.5 %
    // of that and 1.5°, the constant frame reported where it was.
    let [a, b] = &contexts[8];
    let data: Vec<f64> = leave_and_arrive(a, b, 100, 0.05, &mut g);
    let got = infer(&model, &data, &InferenceOptions::new(Group::Rigid)).unwrap();
    assert!(got.converged);
    for (t, found) in [a, b].iter().zip(&got.transforms) {
        let (da, dv) = rigid_error(t, found);
        assert!(da.abs() < 0.026 && dv < 0.5, "{da} rad, {dv} units");
    }
    assert_eq!(got.constant, [2]);
    assert_eq!(got.frames[2], task.frame(&fixed).unwrap());
    let (da, dv) = rigid_error(&fixed, &got.transforms[2]);
    assert!(da.abs() < 1e-12 && dv < 1e-12);
    assert!(!got.uncertainty[2].identifiable);
    assert!(got.uncertainty[..2].iter().all(|u| u.identifiable));
    // The thesis's single identity start ends far from it.
    let thesis = infer(
        &model,
        &data,
        &InferenceOptions::new(Group::Rigid).starts(Starts::Identity),
    )
    .unwrap();
    assert!(thesis.log_likelihood < got.log_likelihood - 1.0);
}

#[test]
fn robust_standard_errors_follow_the_spread_of_the_estimates_when_noise_is_correlated() {
    // Observations drawn from the model's own Gaussian, independently or as
    // an AR(1) series with lag-one correlation ρ = 0.8 and the same marginal:
    // the estimate of a translation then spreads √((1 + ρ)/(1 − ρ)) = 3 times
    // more, which the information-based errors miss and the robust ones see.
    let (_, g, model) = one_gaussian_model();
    let mean = g.mean().to_vec();
    let opts = InferenceOptions::new(Group::Translation);
    let n = 400;
    let run = |rho: f64, seed: u64| {
        let iid = g.sample(&mut rng(seed), n).unwrap();
        let mut data = Vec::with_capacity(iid.len());
        let mut prev = iid[..3].to_vec();
        for z in iid.chunks_exact(3) {
            for c in 0..3 {
                let d = rho * (prev[c] - mean[c]) + (1.0 - rho * rho).sqrt() * (z[c] - mean[c]);
                prev[c] = mean[c] + d;
            }
            data.extend(&prev);
        }
        let got = infer(&model, &data, &opts).unwrap();
        let u = &got.uncertainty[0];
        (
            got.transforms[0].translation_part()[0],
            u.standard_errors[0],
            u.robust_standard_errors[0],
        )
    };
    for (rho, inflation) in [(0.0, 1.0), (0.8, 3.0)] {
        let runs: Vec<(f64, f64, f64)> = (0..150).map(|r| run(rho, 1000 + r)).collect();
        let m = runs.iter().map(|r| r.0).sum::<f64>() / runs.len() as f64;
        let spread =
            (runs.iter().map(|r| (r.0 - m).powi(2)).sum::<f64>() / (runs.len() - 1) as f64).sqrt();
        let info = runs.iter().map(|r| r.1).sum::<f64>() / runs.len() as f64;
        let robust = runs.iter().map(|r| r.2).sum::<f64>() / runs.len() as f64;
        // The spread of 150 estimates is known to about 6 %; the robust
        // errors of 400 correlated samples are biased low by a few %.
        assert!(
            (spread / info - inflation).abs() < 0.2 * inflation,
            "ρ {rho}: spread {spread}, information {info}"
        );
        assert!(
            (robust / spread - 1.0).abs() < 0.2,
            "ρ {rho}: robust {robust}, spread {spread}"
        );
    }
}

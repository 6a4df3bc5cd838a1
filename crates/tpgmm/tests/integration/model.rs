//! Frames, modeling and synthesis against closed forms and invariants.

use crate::common::*;
use riepbd_manifold_core::ManifoldExt;
use riepbd_manifold_core::rotation;
use riepbd_stats::{Gaussian, Gmr, GmrOptions};
use riepbd_tpgmm::*;

/// A planar demonstration of a template curve, placed by `t`, with noise.
fn planar_demo(task: &TaskSpace, place: &Transform, seed: u64, n: usize) -> Demonstration {
    let mut g = rng(seed);
    let mut pts = Vec::with_capacity(3 * n);
    for i in 0..n {
        let s = i as f64 / (n - 1) as f64;
        let local = [
            10.0 * s - 5.0 + 0.05 * normal(&mut g),
            3.0 * (std::f64::consts::TAU * s).sin() + 0.05 * normal(&mut g),
        ];
        let x = place.apply(&local);
        pts.extend([s, x[0], x[1]]);
    }
    Demonstration::new(pts, vec![task.frame(place).unwrap()])
}

#[test]
fn frames_on_euclidean_parts_are_affine_maps_and_invert() {
    let task = planar_task();
    let t = Transform::affine(&[1.2, -0.3, 0.4, 0.9], &[2.0, -1.0]).unwrap();
    let f = task.frame_with_time(&t, 2.0, 0.5).unwrap();
    let x = [0.3, 1.5, -2.0];
    let y = f.apply(&x).unwrap();
    let expected = [
        2.0 * 0.3 + 0.5,
        1.2 * 1.5 - 0.3 * -2.0 + 2.0,
        0.4 * 1.5 + 0.9 * -2.0 - 1.0,
    ];
    assert_close(&y, &expected, 1e-12, "Ψ(x) = A x + b");
    assert_close(&f.inverse_apply(&y).unwrap(), &x, 1e-12, "Ψ⁻¹ Ψ = id");
    let det = 2.0 * (1.2 * 0.9 + 0.3 * 0.4);
    assert!((f.log_abs_det() - f64::ln(det)).abs() < 1e-12);
}

#[test]
fn frames_rotate_orientations_by_the_closest_rotation() {
    let task = bimanual_task();
    let q = rotation::quat_exp(&[0.2, -0.4, 0.3]);
    let r = rotation::quat_to_matrix(&q);
    // A stretched rotation: its closest rotation is r.
    let s = [1.5, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0, 1.1];
    let qs = rotation::mat3_mul(&r, &s);
    let t = Transform::affine(&qs, &[0.1, 0.2, 0.3]).unwrap();
    let f = task.frame(&t).unwrap();
    let m = task.manifold();
    let mut rng = rng(3);
    let x = m.sample_point(&mut rng).unwrap();
    let y = f.apply(&x).unwrap();
    // Orientation parts: Ψ_S³(Q) ∗ q.
    for (pr, _) in [(4..8, 0), (11..15, 1)] {
        let xq: [f64; 4] = x[pr.clone()].try_into().unwrap();
        let mut want = rotation::quat_mul(&q, &xq);
        if want[0] * y[pr.start] < 0.0 {
            want.iter_mut().for_each(|v| *v = -*v);
        }
        assert_close(&y[pr], &want, 1e-12, "orientation rotated by Ψ(Q)");
    }
    // Positions: Q x + v.
    let p: Vec<f64> = t.apply(&x[1..4]);
    assert_close(&y[1..4], &p, 1e-12, "position");
    let back = f.inverse_apply(&y).unwrap();
    assert!(m.dist(&back, &x).unwrap() < 1e-12);
}

#[test]
fn bad_transforms_and_frames_are_errors() {
    let task = planar_task();
    assert!(matches!(
        Transform::affine(&[1.0, 2.0, 2.0, 4.0], &[0.0, 0.0]),
        Err(TpGmmError::Singular { .. })
    ));
    assert!(matches!(
        Transform::rotation(&[1.0, 0.0, 0.0, -1.0]),
        Err(TpGmmError::NotARotation { .. })
    ));
    assert!(matches!(
        Transform::rigid(&[1.0, 0.1, 0.0, 1.0], &[0.0, 0.0]),
        Err(TpGmmError::NotARotation { .. })
    ));
    assert!(matches!(
        Frame::new(task.manifold().clone(), vec![0.0; 9], vec![0.0; 3]),
        Err(TpGmmError::Singular { .. })
    ));
    let t3 = Transform::translation(&[1.0, 2.0, 3.0]).unwrap();
    assert!(matches!(task.frame(&t3), Err(TpGmmError::Mismatch { .. })));
    // A translation of 10⁶ numbers (a 2 MB context file) is refused by its
    // dimension before the n² identity is built (it used to abort).
    let e = Transform::translation(&vec![0.0; 1_000_000]).unwrap_err();
    assert!(
        e.to_string().contains("transform dimension") && e.to_string().contains("1000000"),
        "{e}"
    );
    // Roles that do not fit the parts.
    let e = TaskSpace::new(prod(vec![r(2), r(2)]), vec![Role::Time, Role::Position]).unwrap_err();
    assert!(e.to_string().contains("time must be R^1"), "{e}");
    let e = TaskSpace::new(prod(vec![r(1), quat()]), vec![Role::Time, Role::Position]).unwrap_err();
    assert!(e.to_string().contains("Euclidean"), "{e}");
}

#[test]
fn regress_then_contextualise_equals_contextualise_then_regress_on_rn() {
    let task = planar_task();
    let demos: Vec<Demonstration> = (0..4)
        .map(|i| planar_demo(&task, &Transform::identity(Group::Rigid, 2).unwrap(), i, 60))
        .collect();
    let (model, report) = TpGmm::fit(&task, &demos, &FitOptions::new(4)).unwrap();
    assert!(report.em.converged);
    let place = Transform::affine(&[0.8, -0.5, 0.6, 1.1], &[3.0, -2.0]).unwrap();
    let frame = task.frame(&place).unwrap();
    let syn = model
        .synthesizer(std::slice::from_ref(&frame), &SynthesisOptions::default())
        .unwrap();
    let local = Gmr::new(model.frame_model(0), &[0], GmrOptions::default()).unwrap();
    let q = place.linear();
    for t in [0.05, 0.3, 0.62, 0.97] {
        let global = syn.predict(&[t]).unwrap();
        let l = local.predict(&[t]).unwrap();
        let mu = place.apply(l.mean());
        let s = l.cov();
        // Q Σ Qᵀ
        let mut cov = [0.0; 4];
        for i in 0..2 {
            for j in 0..2 {
                cov[2 * i + j] = (0..2)
                    .flat_map(|a| (0..2).map(move |b| (a, b)))
                    .map(|(a, b)| q[2 * i + a] * s[2 * a + b] * q[2 * j + b])
                    .sum();
            }
        }
        assert_close(global.mean(), &mu, 1e-9, "mean");
        assert_close(global.cov(), &cov, 1e-9, "covariance");
    }
}

#[test]
fn two_frame_synthesis_on_rn_is_the_information_fusion_of_the_frame_views() {
    let task = planar_task();
    let demos: Vec<Demonstration> = (0..5)
        .map(|i| {
            let a = Transform::se2(0.3 * i as f64, [i as f64, -1.0]).unwrap();
            let b = Transform::se2(-0.2 * i as f64, [4.0, 2.0 * i as f64]).unwrap();
            let mut d = planar_demo(&task, &a, 10 + i, 50);
            d.frames = DemoFrames::Constant(vec![task.frame(&a).unwrap(), task.frame(&b).unwrap()]);
            d
        })
        .collect();
    for kind in [ModelKind::Joint, ModelKind::Classic] {
        let opts = FitOptions::new(3).kind(kind);
        let (model, _) = TpGmm::fit(&task, &demos, &opts).unwrap();
        let ctx = [
            task.frame(&Transform::se2(0.5, [1.0, 1.0]).unwrap())
                .unwrap(),
            task.frame(&Transform::se2(-0.4, [3.0, 0.0]).unwrap())
                .unwrap(),
        ];
        let syn = model
            .synthesizer(&ctx, &SynthesisOptions::default())
            .unwrap();
        for t in [0.1, 0.5, 0.9] {
            let views = syn.views(&[t]).unwrap();
            let fused = syn.predict(&[t]).unwrap();
            // Λ = Σ Λ_p, μ = Λ⁻¹ Σ Λ_p μ_p.
            let lam: Vec<Vec<f64>> = views.iter().map(Gaussian::precision).collect();
            let l: Vec<f64> = (0..4).map(|i| lam[0][i] + lam[1][i]).collect();
            let det = l[0] * l[3] - l[1] * l[2];
            let cov = [l[3] / det, -l[1] / det, -l[2] / det, l[0] / det];
            let mut eta = [0.0; 2];
            for (lp, v) in lam.iter().zip(&views) {
                for i in 0..2 {
                    eta[i] += lp[2 * i] * v.mean()[0] + lp[2 * i + 1] * v.mean()[1];
                }
            }
            let mu = [
                cov[0] * eta[0] + cov[1] * eta[1],
                cov[2] * eta[0] + cov[3] * eta[1],
            ];
            assert_close(fused.mean(), &mu, 1e-9, "fused mean");
            assert_close(fused.cov(), &cov, 1e-9, "fused covariance");
        }
    }
}

#[test]
fn serde_round_trip_of_a_bimanual_two_frame_model() {
    let task = bimanual_task();
    let demos = bimanual_demos(&task, 4, 40);
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(3)).unwrap();
    let json = serde_json::to_string(&model).unwrap();
    let back: TpGmm = serde_json::from_str(&json).unwrap();
    assert_eq!(serde_json::to_string(&back).unwrap(), json);
    let ctx = bimanual_context(&task);
    let grid: Vec<f64> = (0..5).map(|i| 0.1 + 0.2 * i as f64).collect();
    let a = model
        .synthesize(&ctx, &grid, &SynthesisOptions::default())
        .unwrap();
    let b = back
        .synthesize(&ctx, &grid, &SynthesisOptions::default())
        .unwrap();
    for (x, y) in a.steps.iter().zip(&b.steps) {
        assert_eq!(x.mean(), y.mean());
        assert_eq!(x.cov(), y.cov());
    }
    assert_eq!(a.steps[0].manifold().label(), "R^3 × Quat × R^3 × Quat");
    // A future format version is refused with a message.
    let bumped = json.replacen("\"format_version\":1", "\"format_version\":99", 1);
    let err = serde_json::from_str::<TpGmm>(&bumped)
        .unwrap_err()
        .to_string();
    assert!(err.contains("format_version 99"), "{err}");
    // A time range that does not match the task's time parts, or is not an
    // interval, is refused on loading instead of failing in synthesis.
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    let ranges = value["time_range"].clone();
    assert_eq!(ranges.as_array().map(Vec::len), Some(1), "{ranges}");
    for (bad, needle) in [
        (serde_json::json!([]), "0 ranges for 1 time part"),
        (
            serde_json::json!([[0.0, 1.0], [0.0, 1.0]]),
            "2 ranges for 1 time part",
        ),
        (serde_json::json!([[1.0, 0.0]]), "range 0 is [1, 0]"),
    ] {
        let mut edited = value.clone();
        edited["time_range"] = bad;
        let err = serde_json::from_value::<TpGmm>(edited)
            .unwrap_err()
            .to_string();
        assert!(err.contains("time range") && err.contains(needle), "{err}");
    }
}

#[test]
fn bad_demonstrations_are_errors_naming_them() {
    let task = planar_task();
    let id = Transform::identity(Group::Rigid, 2).unwrap();
    let mut demos: Vec<Demonstration> = (0..3).map(|i| planar_demo(&task, &id, i, 20)).collect();
    // A second demonstration with two frames.
    let mut two = demos[1].clone();
    two.frames = DemoFrames::Constant(vec![task.frame(&id).unwrap(), task.frame(&id).unwrap()]);
    let e = TpGmm::fit(&task, &[demos[0].clone(), two], &FitOptions::new(2)).unwrap_err();
    assert!(e.to_string().contains("demonstration 1"), "{e}");
    // A frame on another manifold.
    let other = TaskSpace::new(prod(vec![r(1), r(3)]), vec![Role::Time, Role::Position]).unwrap();
    let f3 = other
        .frame(&Transform::identity(Group::Rigid, 3).unwrap())
        .unwrap();
    demos[2].frames = DemoFrames::Constant(vec![f3]);
    let e = TpGmm::fit(&task, &demos, &FitOptions::new(2)).unwrap_err();
    assert!(e.to_string().contains("frame 0 of demonstration 2"), "{e}");
    // A ragged point list.
    demos[2] = planar_demo(&task, &id, 2, 20);
    demos[2].points.pop();
    let e = TpGmm::fit(&task, &demos, &FitOptions::new(2)).unwrap_err();
    assert!(e.to_string().contains("demonstration 2"), "{e}");
    // A frame that moves time cannot be used for modeling.
    demos[2] = planar_demo(&task, &id, 2, 20);
    demos[2].frames = DemoFrames::Constant(vec![task.frame_with_time(&id, 2.0, 0.0).unwrap()]);
    let e = TpGmm::fit(&task, &demos, &FitOptions::new(2)).unwrap_err();
    assert!(e.to_string().contains("time"), "{e}");
}

#[test]
fn synthesis_outside_the_modelled_time_range_warns() {
    let task = planar_task();
    let id = Transform::identity(Group::Rigid, 2).unwrap();
    let demos: Vec<Demonstration> = (0..3).map(|i| planar_demo(&task, &id, i, 30)).collect();
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(3)).unwrap();
    let f = [task.frame(&id).unwrap()];
    let traj = model
        .synthesize(&f, &[0.5, 1.2, -0.1], &SynthesisOptions::default())
        .unwrap();
    assert_eq!(traj.steps.len(), 3);
    let steps: Vec<usize> = traj.warnings.iter().map(|w| w.step).collect();
    assert_eq!(steps, vec![1, 2]);
    assert_eq!(traj.warnings[0].range, [0.0, 1.0]);
    // A doubled time factor stretches the range.
    let slow = [task.frame_with_time(&id, 2.0, 0.0).unwrap()];
    let traj = model
        .synthesize(&slow, &[1.5], &SynthesisOptions::default())
        .unwrap();
    assert!(traj.warnings.is_empty());
    // Frames of the wrong count.
    let e = model
        .synthesizer(&[], &SynthesisOptions::default())
        .unwrap_err();
    assert!(e.to_string().contains("0 frames"), "{e}");
}

#[test]
fn invariance_report_finds_the_frame_each_phase_follows() {
    // Start near frame a, end near frame b (a two-frame reaching task): early
    // components are invariant in a, late ones in b.
    let task = planar_task();
    let (demos, _) = reaching_demos(&task, 6, 60);
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(4)).unwrap();
    let inv = model.invariance();
    let best = inv.most_invariant_frame();
    // Components sorted by time (K-bins keeps the time order).
    assert_eq!(best.first(), Some(&0), "{:?}", inv.variance);
    assert_eq!(best.last(), Some(&1), "{:?}", inv.variance);
}

#[test]
fn shrinkage_removes_the_correlations_of_each_view() {
    let task = planar_task();
    let id = Transform::identity(Group::Rigid, 2).unwrap();
    let demos: Vec<Demonstration> = (0..3).map(|i| planar_demo(&task, &id, i, 40)).collect();
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(3)).unwrap();
    let f = [task
        .frame(&Transform::se2(0.7, [0.0, 0.0]).unwrap())
        .unwrap()];
    let plain = model.synthesizer(&f, &SynthesisOptions::default()).unwrap();
    let opts = SynthesisOptions::default().shrinkage(1.0);
    let shrunk = model.synthesizer(&f, &opts).unwrap();
    let a = plain.predict(&[0.4]).unwrap();
    let b = shrunk.predict(&[0.4]).unwrap();
    assert!(a.cov()[1].abs() > 1e-6, "the rotated view is correlated");
    assert_eq!(b.cov()[1], 0.0);
    assert_eq!(b.cov()[0], a.cov()[0]);
    let m = a.manifold();
    assert!(
        m.dist(a.mean(), b.mean()).unwrap() < 1e-12,
        "one frame: the mean is kept"
    );
}

#[test]
fn frames_that_never_move_are_reported_constant() {
    let task = planar_task();
    let moving = |i: u64| Transform::translation(&[i as f64, 2.0 * i as f64]).unwrap();
    let fixed = Transform::translation(&[3.0, -1.0]).unwrap();
    let demo = |i: u64, frames: Vec<Frame>| {
        let mut d = planar_demo(&task, &moving(i), 10 + i, 30);
        d.frames = DemoFrames::Constant(frames);
        d
    };
    let f = |t: &Transform| task.frame(t).unwrap();
    let demos: Vec<Demonstration> = (0..3)
        .map(|i| demo(i, vec![f(&moving(i)), f(&fixed)]))
        .collect();
    assert_eq!(constant_frames(&demos), [1]);
    let (_, report) = TpGmm::fit(&task, &demos, &FitOptions::new(2)).unwrap();
    assert_eq!(report.constant_frames, [1]);
    // A frame that moves in one sample of one demonstration is not constant.
    let mut per_sample = demos.clone();
    let n = per_sample[2].points.len() / 3;
    let mut frames = vec![vec![f(&moving(2)), f(&fixed)]; n];
    frames[n - 1][1] = f(&Transform::translation(&[3.0, -1.0 + 1e-6]).unwrap());
    per_sample[2].frames = DemoFrames::PerSample(frames);
    assert!(constant_frames(&per_sample).is_empty());
    // One demonstration says nothing about constancy.
    assert!(constant_frames(&demos[..1]).is_empty());
}

#[test]
fn a_transform_moves_between_the_groups_it_belongs_to() {
    let rigid = Transform::se2(0.4, [1.0, 2.0]).unwrap();
    let affine = rigid.in_group(Group::Affine).unwrap();
    assert_eq!(affine.group(), Group::Affine);
    assert_eq!(
        (affine.linear(), affine.translation_part()),
        (rigid.linear(), rigid.translation_part())
    );
    assert!(
        rigid.in_group(Group::Translation).is_err(),
        "a rotation is not a translation"
    );
    assert!(
        rigid.in_group(Group::Rotation).is_err(),
        "SO(2) has no translation"
    );
    let shift = Transform::translation(&[3.0, -1.0]).unwrap();
    assert_eq!(
        shift.in_group(Group::Rigid).unwrap().apply(&[1.0, 1.0]),
        [4.0, 0.0]
    );
    let scale = Transform::affine(&[2.0, 0.0, 0.0, 2.0], &[0.0, 0.0]).unwrap();
    assert_eq!(
        scale
            .in_group(Group::UniformScale)
            .unwrap()
            .apply(&[1.0, 0.5]),
        [2.0, 1.0]
    );
    let shear = Transform::affine(&[2.0, 0.1, 0.0, 2.0], &[0.0, 0.0]).unwrap();
    assert!(shear.in_group(Group::UniformScale).is_err());
    assert!(shear.in_group(Group::Rigid).is_err());
}

#[test]
fn groups_are_named_as_the_command_line_names_them() {
    let cases = [
        ("t2", Group::Translation, 2),
        ("t3", Group::Translation, 3),
        ("s2", Group::UniformScale, 2),
        ("se3", Group::Rigid, 3),
        ("sim2", Group::Similarity, 2),
        ("aff3", Group::Affine, 3),
    ];
    for (name, group, n) in cases {
        assert_eq!(Group::named(name), Some((group, n)), "{name}");
    }
    for bad in ["", "se", "se4", "rot2", "2", "SE2"] {
        assert_eq!(Group::named(bad), None, "{bad}");
    }
}

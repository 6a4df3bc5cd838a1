//! The handwriting experiments of thesis §4.4.1 with riepbd-tpgmm on the real
//! letters data set (`../shared/data/letters`, 20 letters, the first 10
//! demonstrations of (t, x, y)): synthesis under the contexts of Table 4.4,
//! context inference and classification. The data are not part of the
//! repository; without them the tests are ignored.

use crate::common::*;
use crate::data_dir;
use rand::RngExt;
use riepbd_tpgmm::*;

const K: usize = 6;
const TRAIN: usize = 8;

struct Letter {
    name: &'static str,
    model: TpGmm,
    demos: Vec<Vec<[f64; 3]>>,
    /// Diagonal of the bounding box of the training demonstrations.
    size: f64,
}

fn fit_letters() -> Vec<Letter> {
    let dir = data_dir(riepbd_testkit::letters_dir());
    let task = planar_task();
    let id = task
        .frame(&Transform::identity(Group::Rigid, 2).unwrap())
        .unwrap();
    LETTERS
        .iter()
        .map(|&name| {
            // The first 10 demonstrations: 8 to fit, 2 held out.
            let mut demos = letter(&dir, name);
            assert!(demos.len() >= 10, "{name}: at least 10 demonstrations");
            demos.truncate(10);
            let train: Vec<Demonstration> = demos[..TRAIN]
                .iter()
                .map(|d| {
                    Demonstration::new(d.iter().flatten().copied().collect(), vec![id.clone()])
                })
                .collect();
            let (model, report) = TpGmm::fit(&task, &train, &FitOptions::new(K)).unwrap();
            assert!(report.em.converged, "{name}: EM converged");
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for d in &demos[..TRAIN] {
                for r in d {
                    for a in 0..2 {
                        lo[a] = lo[a].min(r[1 + a]);
                        hi[a] = hi[a].max(r[1 + a]);
                    }
                }
            }
            let size = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt();
            Letter {
                name,
                model,
                demos,
                size,
            }
        })
        .collect()
}

/// The contexts H1–H4 of Table 4.4: rigid (θ, v) and affine (θ, v, s).
fn table_4_4(affine: bool) -> Vec<Transform> {
    use std::f64::consts::PI;
    let rows = [
        (PI / 5.0, [-10.0, 10.0], [0.3, 0.3]),
        (-PI / 5.0, [-10.0, -10.0], [1.3, 1.3]),
        (PI / 2.0, [10.0, 10.0], [0.3, 1.3]),
        (-PI / 2.0, [10.0, -10.0], [1.3, 0.3]),
    ];
    rows.iter()
        .map(|&(theta, v, s)| {
            let (sn, c) = f64::sin_cos(theta);
            if affine {
                // R(θ) diag(s)
                Transform::affine(&[c * s[0], -sn * s[1], sn * s[0], c * s[1]], &v).unwrap()
            } else {
                Transform::se2(theta, v).unwrap()
            }
        })
        .collect()
}

fn grid(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 / (n - 1) as f64).collect()
}

fn synthesise(l: &Letter, t: &Transform, times: &[f64]) -> Vec<[f64; 2]> {
    let task = l.model.task();
    let f = [task.frame(t).unwrap()];
    l.model
        .synthesize(&f, times, &SynthesisOptions::default())
        .unwrap()
        .steps
        .iter()
        .map(|g| [g.mean()[0], g.mean()[1]])
        .collect()
}

#[test]
#[cfg_attr(
    not(shared_letters),
    ignore = "needs ../shared/data/letters (set RIEPBD_SHARED)"
)]
fn synthesis_under_table_4_4_reproduces_the_transformed_demonstrations() {
    let letters = fit_letters();
    let times = grid(200);
    let mut worst: f64 = 0.0;
    for l in &letters {
        // The mean training demonstration (all are resampled on one time grid).
        let n = l.demos[0].len();
        let mean: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let s = l.demos[..TRAIN]
                    .iter()
                    .fold([0.0; 2], |acc, d| [acc[0] + d[i][1], acc[1] + d[i][2]]);
                [s[0] / TRAIN as f64, s[1] / TRAIN as f64]
            })
            .collect();
        let t_demo: Vec<f64> = l.demos[0].iter().map(|r| r[0]).collect();
        for affine in [false, true] {
            for (h, t) in table_4_4(affine).iter().enumerate() {
                let syn = synthesise(l, t, &t_demo);
                // Error relative to the letter's size after the same transform.
                let scale = if affine {
                    t.log_abs_det().exp().sqrt()
                } else {
                    1.0
                };
                let err = syn
                    .iter()
                    .zip(&mean)
                    .map(|(s, m)| {
                        let want = t.apply(m);
                        ((s[0] - want[0]).powi(2) + (s[1] - want[1]).powi(2)).sqrt()
                    })
                    .sum::<f64>()
                    / n as f64
                    / (scale * l.size);
                worst = worst.max(err);
                assert!(
                    err < 0.05,
                    "{}: H{} ({}) mean error {:.3} of the letter size",
                    l.name,
                    h + 1,
                    if affine { "affine" } else { "rigid" },
                    err
                );
            }
        }
    }
    let _ = times;
    eprintln!(
        "synthesis H1–H4: worst mean error {:.2} % of the letter size",
        100.0 * worst
    );
}

/// A random rigid motion: angle within ±60°, translation within ±8 units.
fn random_motion(g: &mut rand::rngs::StdRng) -> Transform {
    let theta = (g.random::<f64>() * 2.0 - 1.0) * std::f64::consts::PI / 3.0;
    let v = [
        (g.random::<f64>() * 2.0 - 1.0) * 8.0,
        (g.random::<f64>() * 2.0 - 1.0) * 8.0,
    ];
    Transform::se2(theta, v).unwrap()
}

fn moved(points: &[[f64; 3]], t: &Transform) -> Vec<f64> {
    points
        .iter()
        .flat_map(|r| {
            let x = t.apply(&[r[1], r[2]]);
            [r[0], x[0], x[1]]
        })
        .collect()
}

#[test]
#[cfg_attr(
    not(shared_letters),
    ignore = "needs ../shared/data/letters (set RIEPBD_SHARED)"
)]
fn inference_recovers_random_rigid_motions_of_every_letter() {
    let letters = fit_letters();
    let mut g = rng(2026);
    let times = grid(200);
    let (mut ok, mut thesis_ok, mut thesis_hmm_ok) = (0, 0, 0);
    let (mut partial_ok, mut partial_hmm_ok) = (0, 0);
    let (mut worst_a, mut worst_v): (f64, f64) = (0.0, 0.0);
    let mut held_out = Vec::new();
    for l in &letters {
        let truth = random_motion(&mut g);
        // The thesis's input: the model's own synthesised motion, moved.
        let own: Vec<[f64; 3]> = times
            .iter()
            .zip(synthesise(
                l,
                &Transform::identity(Group::Rigid, 2).unwrap(),
                &times,
            ))
            .map(|(t, x)| [*t, x[0], x[1]])
            .collect();
        let data = moved(&own, &truth);
        let got = infer(&l.model, &data, &InferenceOptions::new(Group::Rigid)).unwrap();
        let (da, dv) = rigid_error(&truth, &got.transforms[0]);
        worst_a = worst_a.max(da);
        worst_v = worst_v.max(dv / l.size);
        if da < 0.05 && dv < 0.02 * l.size {
            ok += 1;
        } else {
            eprintln!(
                "{}: angle error {da:.3} rad, translation error {:.1} %",
                l.name,
                100.0 * dv / l.size
            );
        }
        let thesis = infer(
            &l.model,
            &data,
            &InferenceOptions::thesis(Group::Rigid, 10.0, 3),
        )
        .unwrap();
        let (ta, tv) = rigid_error(&truth, &thesis.transforms[0]);
        if ta < 0.05 && tv < 0.02 * l.size {
            thesis_ok += 1;
        }
        let mut thesis_hmm = InferenceOptions::thesis(Group::Rigid, 10.0, 3);
        thesis_hmm.hmm = true;
        let r = infer(&l.model, &data, &thesis_hmm).unwrap();
        let (ta, tv) = rigid_error(&truth, &r.transforms[0]);
        if ta < 0.05 && tv < 0.02 * l.size {
            thesis_hmm_ok += 1;
        }
        // Partially observed and untimed: positions of the first 60 %.
        let partial: Vec<f64> = data
            .chunks_exact(3)
            .take(120)
            .flat_map(|r| [r[1], r[2]])
            .collect();
        for (hmm, count) in [(false, &mut partial_ok), (true, &mut partial_hmm_ok)] {
            let mut o = InferenceOptions::new(Group::Rigid);
            o.observed = Some(vec![1]);
            o.hmm = hmm;
            let r = infer(&l.model, &partial, &o).unwrap();
            let (pa, pv) = rigid_error(&truth, &r.transforms[0]);
            if pa < 0.05 && pv < 0.02 * l.size {
                *count += 1;
            }
        }
        // The held-out demonstrations, moved likewise.
        for d in &l.demos[TRAIN..] {
            let got = infer(
                &l.model,
                &moved(d, &truth),
                &InferenceOptions::new(Group::Rigid),
            )
            .unwrap();
            let (a, v) = rigid_error(&truth, &got.transforms[0]);
            held_out.push((a, v / l.size));
        }
    }
    let n = held_out.len() as f64;
    let mean_a = held_out.iter().map(|e| e.0).sum::<f64>() / n;
    let mean_v = held_out.iter().map(|e| e.1).sum::<f64>() / n;
    let max_a = held_out.iter().map(|e| e.0).fold(0.0, f64::max);
    let max_v = held_out.iter().map(|e| e.1).fold(0.0, f64::max);
    eprintln!(
        "inference of the model's own motion: {ok}/20 (8 starts; worst {worst_a:.4} rad, {:.2} %), \
         thesis procedure (identity start, λ = 10 for 3 steps): {thesis_ok}/20, with the HMM \
         {thesis_hmm_ok}/20; first 60 % without time: {partial_ok}/20, with the HMM {partial_hmm_ok}/20; \
         held-out demos: mean {mean_a:.3} rad / {:.1} %, worst {max_a:.3} rad / {:.1} %",
        100.0 * worst_v,
        100.0 * mean_v,
        100.0 * max_v
    );
    assert_eq!(ok, 20, "every letter's context recovered");
    // Reported, not asserted: on this data the state order does not change
    // the success rates much (see the closing note of the tpgmm issue).
    let _ = (thesis_hmm_ok, partial_ok, partial_hmm_ok);
}

#[test]
#[cfg_attr(
    not(shared_letters),
    ignore = "needs ../shared/data/letters (set RIEPBD_SHARED)"
)]
fn rigidly_moved_held_out_demonstrations_are_classified() {
    let letters = fit_letters();
    let library: Vec<&TpGmm> = letters.iter().map(|l| &l.model).collect();
    let mut g = rng(7);
    let mut correct = 0;
    let mut total = 0;
    let mut margins = Vec::new();
    for (i, l) in letters.iter().enumerate() {
        for d in &l.demos[TRAIN..] {
            let truth = random_motion(&mut g);
            let r = recognize(
                &library,
                &moved(d, &truth),
                &InferenceOptions::new(Group::Rigid),
                f64::NEG_INFINITY,
            )
            .unwrap();
            total += 1;
            if r.best == i {
                correct += 1;
                let mut ll = r.log_likelihoods.clone();
                ll.sort_by(|a, b| b.total_cmp(a));
                margins.push(ll[0] - ll[1]);
            } else {
                eprintln!("{} classified as {}", l.name, letters[r.best].name);
            }
        }
    }
    let min_margin = margins.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!(
        "classification: {correct}/{total}; smallest log-likelihood margin {min_margin:.2} per sample"
    );
    assert_eq!(correct, total);
}

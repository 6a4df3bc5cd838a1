//! The state order as an HMM: forward–backward against enumeration, and the
//! order estimated from demonstrations.

use crate::common::*;
use riepbd_tpgmm::*;

#[test]
fn forward_backward_equals_enumeration_of_all_state_sequences() {
    let order = StateOrder {
        initial: vec![0.6, 0.3, 0.1],
        transitions: vec![0.7, 0.2, 0.1, 0.1, 0.8, 0.1, 0.3, 0.3, 0.4],
    };
    let (k, n) = (3, 5);
    let log_b: Vec<f64> = (0..n * k)
        .map(|i| -((i * 7 % 11) as f64) * 0.9 - 300.0)
        .collect();
    // Enumerate every sequence.
    let mut total = 0.0;
    let mut marg = vec![0.0; n * k];
    for code in 0..k.pow(n as u32) {
        let seq: Vec<usize> = (0..n).map(|t| code / k.pow(t as u32) % k).collect();
        let mut p = order.initial[seq[0]] * (log_b[seq[0]] + 300.0).exp();
        for t in 1..n {
            p *= order.transitions[seq[t - 1] * k + seq[t]] * (log_b[t * k + seq[t]] + 300.0).exp();
        }
        total += p;
        for t in 0..n {
            marg[t * k + seq[t]] += p;
        }
    }
    let mut post = log_b.clone();
    let ll = order.posteriors(&mut post);
    let want_ll = total.ln() - 300.0 * n as f64;
    assert!((ll - want_ll).abs() < 1e-10, "{ll} vs {want_ll}");
    let want: Vec<f64> = marg.iter().map(|m| m / total).collect();
    assert_close(&post, &want, 1e-12, "posteriors");
}

#[test]
fn the_estimated_order_of_a_timed_skill_is_left_to_right() {
    let task = planar_task();
    let (demos, _) = reaching_demos(&task, 5, 80);
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(5)).unwrap();
    let o = model.state_order();
    let k = o.len();
    // Components in the order of their mean time: hardly any way back, and
    // the earliest state starts.
    let mut by_time: Vec<usize> = (0..k).collect();
    let t_of = |c: usize| model.frame_model(0).components()[c].mean()[0];
    by_time.sort_by(|&a, &b| t_of(a).total_cmp(&t_of(b)));
    for i in 0..k {
        let a: Vec<f64> = by_time
            .iter()
            .map(|&j| o.transitions[by_time[i] * k + j])
            .collect();
        assert!((a.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // Neighbouring components overlap a little in time, so going back
        // has a small probability; going on is far more likely.
        let back: f64 = a[..i].iter().sum();
        assert!(back < 0.05, "A[{i}] = {a:?}");
        // And a state is mostly left for a later one, except the last.
        if i + 1 < k {
            let on: f64 = a[i + 1..].iter().sum();
            assert!(on > 5.0 * back, "A[{i}] = {a:?}");
        }
    }
    assert!(o.initial[by_time[0]] > 0.99, "{:?}", o.initial);
    // Serde keeps it.
    let back: TpGmm = serde_json::from_str(&serde_json::to_string(&model).unwrap()).unwrap();
    assert_eq!(back.state_order(), o);
}

#[test]
fn hmm_inference_from_an_untimed_partial_motion() {
    // A single-frame skill (an S-shaped stroke) seen only as positions over
    // its first 60 %: the state order tells where along the skill the
    // samples are.
    let task = planar_task();
    let demos: Vec<Demonstration> = (0..5)
        .map(|i| {
            let mut g = rng(70 + i);
            let n = 100;
            let pts: Vec<f64> = (0..n)
                .flat_map(|k| {
                    let s = k as f64 / (n - 1) as f64;
                    [
                        s,
                        8.0 * s - 4.0 + 0.05 * normal(&mut g),
                        2.5 * (std::f64::consts::TAU * s).sin()
                            + 3.0 * s * s
                            + 0.05 * normal(&mut g),
                    ]
                })
                .collect();
            let id = Transform::identity(Group::Rigid, 2).unwrap();
            Demonstration::new(pts, vec![task.frame(&id).unwrap()])
        })
        .collect();
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(6)).unwrap();
    let truth = Transform::se2(0.9, [3.0, -2.0]).unwrap();
    let grid: Vec<f64> = (0..60).map(|i| i as f64 / 99.0).collect();
    let traj = model
        .synthesize(
            &[task.frame(&truth).unwrap()],
            &grid,
            &SynthesisOptions::default(),
        )
        .unwrap();
    let data: Vec<f64> = traj
        .steps
        .iter()
        .flat_map(|g| [g.mean()[0], g.mean()[1]])
        .collect();
    let run = |hmm: bool| {
        let opts = InferenceOptions::new(Group::Rigid)
            .observed(Some(vec![1]))
            .hmm(hmm);
        let got = infer(&model, &data, &opts).unwrap();
        let t = &got.transforms[0];
        let dv = ((t.translation_part()[0] - 3.0).powi(2)
            + (t.translation_part()[1] + 2.0).powi(2))
        .sqrt();
        ((t.angle() - 0.9).abs(), dv)
    };
    let (with, without) = (run(true), run(false));
    eprintln!("untimed 60 %: with HMM {with:?}, without {without:?} (angle, translation errors)");
    assert!(with.0 < 0.05 && with.1 < 0.2, "with the HMM: {with:?}");
}

//! Benchmarks of the budgets: synthesis of a 200-step bimanual
//! trajectory with two frames, context inference on a 200-sample letter
//! (SE(2), all starts), and recognition among 20 letters.
//!
//! The letter benchmarks read `../shared/data/letters` (found by
//! `riepbd_testkit::letters_dir`: `RIEPBD_SHARED`, `RIEPBD_LETTERS`, or the
//! `shared` folder beside the workspace); without it they say that they skip,
//! and where they looked.

use criterion::{Criterion, criterion_group, criterion_main};

#[path = "../tests/integration/common/mod.rs"]
mod common;
use riepbd_tpgmm::*;

/// The first 8 demonstrations of a letter as (t, x, y) rows.
fn letter(dir: &std::path::Path, name: &str) -> Vec<Vec<f64>> {
    common::letter(dir, name)
        .into_iter()
        .take(8)
        .map(|d| d.into_iter().flatten().collect())
        .collect()
}

fn letter_model(dir: &std::path::Path, name: &str) -> TpGmm {
    let task = common::planar_task();
    let id = task
        .frame(&Transform::identity(Group::Rigid, 2).unwrap())
        .unwrap();
    let demos: Vec<Demonstration> = letter(dir, name)
        .into_iter()
        .map(|d| Demonstration::new(d, vec![id.clone()]))
        .collect();
    TpGmm::fit(&task, &demos, &FitOptions::new(6)).unwrap().0
}

fn bench_synthesis(c: &mut Criterion) {
    let task = common::bimanual_task();
    let demos = common::bimanual_demos(&task, 4, 100);
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(6)).unwrap();
    let ctx = common::bimanual_context(&task);
    let grid: Vec<f64> = (0..200).map(|i| i as f64 / 199.0).collect();
    let opts = SynthesisOptions::default();
    let mut g = c.benchmark_group("synthesis");
    g.bench_function("200 steps, P = 2, R1x(R3xQuat)^2, K = 6", |b| {
        b.iter(|| model.synthesize(&ctx, &grid, &opts).unwrap());
    });
    let syn = model.synthesizer(&ctx, &opts).unwrap();
    g.bench_function("one step (contextualised)", |b| {
        b.iter(|| syn.predict(&[0.37]).unwrap())
    });
    g.finish();
}

fn bench_inference(c: &mut Criterion) {
    let dir = match riepbd_testkit::letters_dir() {
        Ok(dir) => dir,
        Err(missing) => {
            eprintln!("the inference benchmarks skip: {missing}");
            return;
        }
    };
    let models: Vec<TpGmm> = common::LETTERS
        .iter()
        .map(|n| letter_model(&dir, n))
        .collect();
    let task = common::planar_task();
    let times: Vec<f64> = (0..200).map(|i| i as f64 / 199.0).collect();
    let truth = task
        .frame(&Transform::se2(0.7, [4.0, -3.0]).unwrap())
        .unwrap();
    let traj = models[0]
        .synthesize(&[truth], &times, &SynthesisOptions::default())
        .unwrap();
    let data: Vec<f64> = times
        .iter()
        .zip(&traj.steps)
        .flat_map(|(t, g)| [*t, g.mean()[0], g.mean()[1]])
        .collect();
    let opts = InferenceOptions::new(Group::Rigid);
    let mut g = c.benchmark_group("inference");
    g.sample_size(20);
    g.bench_function(
        "SE(2), letter G, 200 samples, grid and aligned starts",
        |b| {
            b.iter(|| infer(&models[0], &data, &opts).unwrap());
        },
    );
    let library: Vec<&TpGmm> = models.iter().collect();
    g.sample_size(10);
    g.bench_function("recognition among 20 letters", |b| {
        b.iter(|| recognize(&library, &data, &opts, f64::NEG_INFINITY).unwrap());
    });
    g.finish();
}

criterion_group!(benches, bench_synthesis, bench_inference);
criterion_main!(benches);

//! Benchmarks of the budgets: synthesis of a 200-step bimanual
//! trajectory with two frames, context inference on a 200-sample letter
//! (SE(2), all starts), and recognition among 20 letters.
//!
//! The letter benchmarks read `../shared/data/letters` (or `RIEPBD_LETTERS`)
//! and are skipped when it is absent.

use std::path::PathBuf;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use riepbd_euclidean::Euclidean;
use riepbd_manifold_core::rotation;
use riepbd_manifold_core::{ManifoldExt, Product, SharedManifold};
use riepbd_quaternion::Quaternion;
use riepbd_tpgmm::*;

fn r(n: usize) -> SharedManifold {
    Euclidean::new(n).unwrap().shared()
}

fn letters_dir() -> Option<PathBuf> {
    [
        std::env::var_os("RIEPBD_LETTERS").map(PathBuf::from),
        Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/letters")),
    ]
    .into_iter()
    .flatten()
    .find(|p| p.join("G.csv").is_file())
}

/// The first 8 demonstrations of a letter as (t, x, y) rows.
fn letter(dir: &std::path::Path, name: &str) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
    let mut demos: Vec<Vec<f64>> = vec![Vec::new(); 8];
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
        if let Some(d) = demos.get_mut(v[0] as usize) {
            d.extend(&v[1..]);
        }
    }
    demos
}

fn planar() -> TaskSpace {
    TaskSpace::new(
        Arc::new(Product::new(vec![r(1), r(2)]).unwrap()),
        vec![Role::Time, Role::Position],
    )
    .unwrap()
}

fn letter_model(dir: &std::path::Path, name: &str) -> TpGmm {
    let task = planar();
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
    let q = Quaternion.shared();
    let task = TaskSpace::new(
        Arc::new(Product::new(vec![r(1), r(3), q.clone(), r(3), q]).unwrap()),
        vec![
            Role::Time,
            Role::Position,
            Role::Orientation,
            Role::Position,
            Role::Orientation,
        ],
    )
    .unwrap();
    let demos: Vec<Demonstration> = (0..4)
        .map(|i| {
            let f = |s: f64| i as f64 * s;
            let a = Transform::se3(
                &rotation::quat_exp(&[0.1 * f(1.0), 0.0, 0.2]),
                [0.1 * f(1.0), 0.0, 0.5],
            )
            .unwrap();
            let b = Transform::se3(
                &rotation::quat_exp(&[0.0, -0.15 * f(1.0), 0.1]),
                [1.0, 0.2 * f(1.0), 0.0],
            )
            .unwrap();
            let frames = vec![task.frame(&a).unwrap(), task.frame(&b).unwrap()];
            let mut pts = Vec::new();
            for k in 0..100 {
                let s = k as f64 / 99.0;
                let wob = 0.01 * ((k * 7 + i * 3) as f64).sin();
                pts.push(s);
                pts.extend([s + wob, (2.0 * s).sin(), 0.3 - wob]);
                pts.extend(rotation::quat_exp(&[0.5 * s, wob, 0.1]));
                pts.extend([0.5 + wob, -s, s * s]);
                pts.extend(rotation::quat_exp(&[wob, -0.4 * s, 0.2 * s]));
            }
            let mut moved = vec![0.0; pts.len()];
            frames[0].apply_batch(&pts, &mut moved).unwrap();
            Demonstration::new(moved, frames)
        })
        .collect();
    let (model, _) = TpGmm::fit(&task, &demos, &FitOptions::new(6)).unwrap();
    let ctx = [
        task.frame(
            &Transform::se3(&rotation::quat_exp(&[0.1, 0.2, 0.0]), [0.2, 0.1, 0.4]).unwrap(),
        )
        .unwrap(),
        task.frame(
            &Transform::se3(&rotation::quat_exp(&[0.0, -0.2, 0.1]), [1.1, 0.3, 0.0]).unwrap(),
        )
        .unwrap(),
    ];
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
    let Some(dir) = letters_dir() else {
        eprintln!("letters data not found; inference benchmarks skipped");
        return;
    };
    let names = [
        "G", "H", "I", "J", "K", "L", "M", "N", "O", "P", "Q", "R", "S", "T", "U", "V", "W", "X",
        "Y", "Z",
    ];
    let models: Vec<TpGmm> = names.iter().map(|n| letter_model(&dir, n)).collect();
    let task = planar();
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
    g.bench_function("SE(2), letter G, 200 samples, 8 starts", |b| {
        b.iter(|| infer(&models[0], &data, &opts).unwrap());
    });
    let library: Vec<&TpGmm> = models.iter().collect();
    g.sample_size(10);
    g.bench_function("recognition among 20 letters", |b| {
        b.iter(|| recognize(&library, &data, &opts, f64::NEG_INFINITY).unwrap());
    });
    g.finish();
}

criterion_group!(benches, bench_synthesis, bench_inference);
criterion_main!(benches);

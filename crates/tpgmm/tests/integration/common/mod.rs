//! Helpers shared by the tpgmm integration tests, its benchmarks and the
//! letter tests of `crates/conformance` (which include this file by path).
#![allow(dead_code, unreachable_pub, unused_imports)]

use rand::RngExt;
use rand::rngs::StdRng;
pub use riepbd_testkit::{assert_close, prod, quat, r, rng};
use riepbd_tpgmm::{Role, TaskSpace};

/// R¹ × R²: time and a planar position.
pub fn planar_task() -> TaskSpace {
    TaskSpace::new(prod(vec![r(1), r(2)]), vec![Role::Time, Role::Position]).unwrap()
}

/// R¹ × (R³ × Quat)²: time and two poses.
pub fn bimanual_task() -> TaskSpace {
    TaskSpace::new(
        prod(vec![r(1), r(3), quat(), r(3), quat()]),
        vec![
            Role::Time,
            Role::Position,
            Role::Orientation,
            Role::Position,
            Role::Orientation,
        ],
    )
    .unwrap()
}

pub fn normal(rng: &mut StdRng) -> f64 {
    // Box–Muller from two uniforms.
    let u: f64 = rng.random::<f64>().max(1e-300);
    let v: f64 = rng.random();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// One letter of the shared handwriting data (in the folder that
/// `riepbd_testkit::letters_dir` finds): per demonstration the rows
/// (t, x, y). For the letter benchmarks and the letter tests of
/// `crates/conformance`, which include this file.
pub fn letter(dir: &std::path::Path, name: &str) -> Vec<Vec<[f64; 3]>> {
    let text = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
    let mut demos: Vec<Vec<[f64; 3]>> = Vec::new();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
        let d = v[0] as usize;
        if demos.len() <= d {
            demos.resize(d + 1, Vec::new());
        }
        demos[d].push([v[1], v[2], v[3]]);
    }
    demos
}

/// The letters of the shared data set, G to Z.
pub const LETTERS: [&str; 20] = [
    "G", "H", "I", "J", "K", "L", "M", "N", "O", "P", "Q", "R", "S", "T", "U", "V", "W", "X", "Y",
    "Z",
];

/// The smoothstep 3x² − 2x³ of x clamped to [0, 1].
pub fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// A two-frame planar motion over s ∈ [0, 1]: `along_a(s)` placed by frame a
/// blended with `along_b(s)` placed by frame b, with weight `to_b(s)` on b,
/// plus Gaussian position noise; rows (s, x, y).
pub fn blended(
    [a, b]: [&riepbd_tpgmm::Transform; 2],
    n: usize,
    noise: f64,
    g: &mut StdRng,
    along_a: impl Fn(f64) -> [f64; 2],
    along_b: impl Fn(f64) -> [f64; 2],
    to_b: impl Fn(f64) -> f64,
) -> Vec<f64> {
    let mut pts = Vec::with_capacity(3 * n);
    for k in 0..n {
        let s = k as f64 / (n - 1) as f64;
        let (pa, pb, w) = (a.apply(&along_a(s)), b.apply(&along_b(s)), to_b(s));
        pts.push(s);
        for c in 0..2 {
            pts.push((1.0 - w) * pa[c] + w * pb[c] + noise * normal(g));
        }
    }
    pts
}

/// A two-frame planar reaching motion (a peg-in-hole like task, thesis
/// §4.4.2): it leaves frame a along a's x axis and enters frame b along b's
/// x axis, with a smooth blend between; `noise` is the position noise.
pub fn reach(
    a: &riepbd_tpgmm::Transform,
    b: &riepbd_tpgmm::Transform,
    n: usize,
    noise: f64,
    g: &mut StdRng,
) -> Vec<f64> {
    blended(
        [a, b],
        n,
        noise,
        g,
        |s| [3.0 * s, 0.0],
        |s| [-3.0 * (1.0 - s), 0.0],
        smoothstep,
    )
}

/// Demonstrations of [`reach`] in `count` contexts: frame a turns and moves a
/// little, frame b more.
pub fn reaching_demos(
    task: &TaskSpace,
    count: u64,
    n: usize,
) -> (
    Vec<riepbd_tpgmm::Demonstration>,
    Vec<Vec<riepbd_tpgmm::Transform>>,
) {
    use riepbd_tpgmm::{Demonstration, Transform};
    let mut demos = Vec::new();
    let mut contexts = Vec::new();
    for i in 0..count {
        let mut g = rng(40 + i);
        let u = i as f64 / (count.max(2) - 1) as f64 - 0.5;
        let a = Transform::se2(0.6 * u + 0.1 * normal(&mut g), [u, 0.3 * normal(&mut g)]).unwrap();
        let b = Transform::se2(
            -0.8 * u + 0.1 * normal(&mut g),
            [8.0 + normal(&mut g), 3.0 - 4.0 * u],
        )
        .unwrap();
        let pts = reach(&a, &b, n, 0.01, &mut g);
        demos.push(Demonstration::new(
            pts,
            vec![task.frame(&a).unwrap(), task.frame(&b).unwrap()],
        ));
        contexts.push(vec![a, b]);
    }
    (demos, contexts)
}

/// The angle (wrapped to [−π, π]) and translation distance between two planar transforms.
pub fn rigid_error(truth: &riepbd_tpgmm::Transform, got: &riepbd_tpgmm::Transform) -> (f64, f64) {
    use std::f64::consts::{PI, TAU};
    let da = (truth.angle() - got.angle() + PI).rem_euclid(TAU) - PI;
    let dv = truth
        .translation_part()
        .iter()
        .zip(got.translation_part())
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    (da.abs(), dv)
}

/// The synthesised mean motion of a planar model in `frames` over `grid`,
/// as rows (t, x, y).
pub fn synthesised_motion(
    model: &riepbd_tpgmm::TpGmm,
    frames: &[riepbd_tpgmm::Frame],
    grid: &[f64],
) -> Vec<f64> {
    let traj = model
        .synthesize(frames, grid, &riepbd_tpgmm::SynthesisOptions::default())
        .unwrap();
    grid.iter()
        .zip(&traj.steps)
        .flat_map(|(t, g)| [*t, g.mean()[0], g.mean()[1]])
        .collect()
}

/// Demonstrations on R¹ × (R³ × Quat)² for two frames.
pub fn bimanual_demos(task: &TaskSpace, count: u64, n: usize) -> Vec<riepbd_tpgmm::Demonstration> {
    (0..count)
        .map(|i| {
            let mut g = rng(100 + i);
            let fa = riepbd_tpgmm::Transform::se3(
                &riepbd_manifold_core::rotation::quat_exp(&[0.1 * i as f64, 0.0, 0.2]),
                [0.1 * i as f64, 0.0, 0.5],
            )
            .unwrap();
            let fb = riepbd_tpgmm::Transform::se3(
                &riepbd_manifold_core::rotation::quat_exp(&[0.0, -0.15 * i as f64, 0.1]),
                [1.0, 0.2 * i as f64, 0.0],
            )
            .unwrap();
            let frames = vec![task.frame(&fa).unwrap(), task.frame(&fb).unwrap()];
            let mut pts = Vec::new();
            for k in 0..n {
                let s = k as f64 / (n - 1) as f64;
                let noise = |g: &mut rand::rngs::StdRng| 0.01 * normal(g);
                let q1 = riepbd_manifold_core::rotation::quat_exp(&[0.5 * s, noise(&mut g), 0.1]);
                let q2 =
                    riepbd_manifold_core::rotation::quat_exp(&[noise(&mut g), -0.4 * s, 0.2 * s]);
                pts.push(s);
                pts.extend([s + noise(&mut g), (2.0 * s).sin(), 0.3]);
                pts.extend(q1);
                pts.extend([0.5, -s + noise(&mut g), s * s]);
                pts.extend(q2);
            }
            // Move the demonstration into frame a's placement so that both frames see variation.
            let fa_frame = &frames[0];
            let mut moved = vec![0.0; pts.len()];
            fa_frame.apply_batch(&pts, &mut moved).unwrap();
            riepbd_tpgmm::Demonstration::new(moved, frames)
        })
        .collect()
}

/// A new two-frame context for the bimanual task.
pub fn bimanual_context(task: &TaskSpace) -> Vec<riepbd_tpgmm::Frame> {
    use riepbd_manifold_core::rotation::quat_exp;
    use riepbd_tpgmm::Transform;
    vec![
        task.frame(&Transform::se3(&quat_exp(&[0.1, 0.2, 0.0]), [0.2, 0.1, 0.4]).unwrap())
            .unwrap(),
        task.frame(&Transform::se3(&quat_exp(&[0.0, -0.2, 0.1]), [1.1, 0.3, 0.0]).unwrap())
            .unwrap(),
    ]
}

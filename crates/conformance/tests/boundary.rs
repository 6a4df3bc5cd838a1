//! The library boundary under bad input: random valid inputs to the public
//! entry points of stats, tpgmm, control and kinematics are spoiled one way
//! at a time (a wrong length, a NaN or an infinity, a point off its
//! manifold, K larger than N, a singular or non-symmetric matrix) and every
//! call must return an error. A panic fails the property as well, so this
//! also checks that no bad input panics on its way to the error.

use std::sync::Arc;

use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use riepbd_control::faer::Mat;
use riepbd_control::{RiccatiOptions, care, dare};
use riepbd_kinematics::ik::{self, IkOptions, IkTarget};
use riepbd_kinematics::{Pose, robots};
use riepbd_manifold_core::{Kind, Manifold, ManifoldExt, SharedManifold, spec};
use riepbd_stats::{EmOptions, Gaussian, Gmm, Gmr, GmrOptions, Init, KMeansOptions, Par};
use riepbd_tpgmm::{
    Demonstration, FitOptions, Frame, Group, InferenceOptions, InitMethod, Role, SynthesisOptions,
    TaskSpace, TpGmm, infer,
};

// The plugins register their spec tokens by being linked.
use riepbd_euclidean as _;
use riepbd_quaternion as _;
use riepbd_spd as _;
use riepbd_sphere as _;

/// One way of spoiling an input.
#[derive(Debug, Clone, Copy)]
enum Spoil {
    /// One number more or fewer.
    Length(bool),
    /// A NaN, +∞ or −∞ at a position (taken modulo the length).
    NonFinite(usize, u8),
    /// A point moved off its manifold: a sphere or quaternion point scaled
    /// by 1.5, an SPD matrix negated; flat parts get a NaN instead.
    OffManifold(usize),
}

fn spoil() -> impl Strategy<Value = Spoil> {
    prop_oneof![
        any::<bool>().prop_map(Spoil::Length),
        (any::<usize>(), 0u8..3).prop_map(|(i, k)| Spoil::NonFinite(i, k)),
        any::<usize>().prop_map(Spoil::OffManifold),
    ]
}

fn non_finite(kind: u8) -> f64 {
    [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][kind as usize % 3]
}

/// Applies `s` to the rows of `data` (points of `m`, `width` numbers each).
fn spoil_points(m: &dyn Manifold, data: &mut Vec<f64>, s: Spoil) {
    let a = m.ambient_dim();
    match s {
        Spoil::Length(longer) => {
            if longer {
                data.push(0.5);
            } else {
                data.pop();
            }
        }
        Spoil::NonFinite(i, k) => {
            let n = data.len();
            data[i % n] = non_finite(k);
        }
        Spoil::OffManifold(i) => {
            let row = i % (data.len() / a);
            let point = &mut data[row * a..(row + 1) * a];
            move_off(m, point);
        }
    }
}

/// Moves a point of `m` off it: its last curved part (a sphere or
/// quaternion point scaled by 1.5, an SPD matrix negated), or a NaN in its
/// first coordinate when it is flat.
fn move_off(m: &dyn Manifold, point: &mut [f64]) {
    if let Some(p) = m.as_product() {
        let curved = (0..p.len())
            .rev()
            .find(|&i| !matches!(p.parts()[i].kind(), Some(Kind::Euclidean(_))));
        match curved {
            Some(i) => move_off(&*p.parts()[i], &mut point[p.point_range(i)]),
            None => point[0] = f64::NAN,
        }
        return;
    }
    match m.kind() {
        Some(Kind::Spd(_)) => point.iter_mut().for_each(|v| *v = -*v),
        Some(Kind::Sphere(_) | Kind::UnitQuaternion) => point.iter_mut().for_each(|v| *v *= 1.5),
        _ => point[0] = f64::NAN,
    }
}

/// The manifolds the statistics are driven on.
fn manifold() -> impl Strategy<Value = SharedManifold> {
    prop_oneof![
        Just("R2"),
        Just("S2"),
        Just("Quat"),
        Just("SPD2"),
        Just("R1*R3*Quat"),
        Just("R1*S2"),
    ]
    .prop_map(|s| spec::parse(s).unwrap())
}

/// `n` random points of `m`, near its origin (so EM would succeed on them).
fn points(m: &dyn Manifold, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    let origin = m.origin();
    let mut out = Vec::with_capacity(n * m.ambient_dim());
    for _ in 0..n {
        let v: Vec<f64> = {
            let mut v = vec![0.0; m.dim()];
            m.random_tangent(&origin, &mut rng, &mut v).unwrap();
            v.iter().map(|x| 0.3 * x).collect()
        };
        out.extend(m.exp(&origin, &v).unwrap());
    }
    out
}

fn em_options() -> EmOptions {
    EmOptions::new().max_iter(5)
}

fn one_gaussian(m: &SharedManifold) -> Gaussian {
    let d = m.dim();
    let mut cov = vec![0.0; d * d];
    (0..d).for_each(|i| cov[i * d + i] = 0.1);
    Gaussian::new(m.clone(), m.origin(), cov).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn fitting_spoiled_data_is_an_error(m in manifold(), s in spoil(), seed in any::<u64>()) {
        let mut data = points(&*m, 12, seed);
        prop_assert!(riepbd_stats::fit(m.clone(), &data, 2, Init::KMeans(KMeansOptions::new()), &em_options()).is_ok());
        spoil_points(&*m, &mut data, s);
        let kmeans = riepbd_stats::fit(m.clone(), &data, 2, Init::KMeans(KMeansOptions::new()), &em_options());
        prop_assert!(kmeans.is_err(), "{s:?} accepted on {}", m.label());
        let gmm = Gmm::new(vec![1.0], vec![one_gaussian(&m)]).unwrap();
        prop_assert!(gmm.log_likelihood(&data, Par::Rayon).is_err(), "{s:?} scored");
        prop_assert!(gmm.responsibilities(&data, Par::Seq).is_err(), "{s:?} responsibilities");
        prop_assert!(riepbd_stats::em(&data, &gmm, &em_options()).is_err(), "{s:?} EM");
    }

    #[test]
    fn more_components_than_points_is_an_error(m in manifold(), n in 1usize..6, seed in any::<u64>()) {
        let data = points(&*m, n, seed);
        for k in [0, n + 1, n + 7] {
            let r = riepbd_stats::fit(m.clone(), &data, k, Init::KMeans(KMeansOptions::new()), &em_options());
            prop_assert!(r.is_err(), "K = {k} on N = {n}");
        }
        let labels = vec![0.0; n];
        prop_assert!(riepbd_stats::fit(m.clone(), &data, n + 1, Init::KBins(&labels), &em_options()).is_err());
        prop_assert!(riepbd_stats::fit(m.clone(), &data, 1, Init::KBins(&labels[1..]), &em_options()).is_err());
    }

    #[test]
    fn spoiled_gaussian_parameters_are_errors(m in manifold(), s in spoil(), which in 0u8..4) {
        let d = m.dim();
        let good = one_gaussian(&m);
        let mut mean = good.mean().to_vec();
        let mut cov = good.cov().to_vec();
        match which {
            0 => spoil_points(&*m, &mut mean, s),
            1 => {
                if let Spoil::NonFinite(i, k) = s {
                    cov[i % (d * d)] = non_finite(k);
                } else {
                    cov.pop();
                }
            }
            // Not positive definite, or not symmetric.
            2 => cov[0] = -1.0,
            _ => {
                if d > 1 {
                    cov[1] = 0.05;
                } else {
                    cov[0] = 0.0;
                }
            }
        }
        prop_assert!(Gaussian::new(m.clone(), mean, cov).is_err(), "{which} {s:?} on {}", m.label());
        prop_assert!(Gmm::new(vec![-0.5, 1.5], vec![good.clone(), good.clone()]).is_err());
        prop_assert!(Gmm::new(vec![f64::NAN], vec![good.clone()]).is_err());
        prop_assert!(Gmm::new(vec![0.5, 0.5], vec![good]).is_err());
    }

    #[test]
    fn regression_refuses_bad_parts_and_queries(s in spoil(), seed in any::<u64>()) {
        let m = spec::parse("R1*R3*Quat").unwrap();
        let data = points(&*m, 40, seed);
        let (gmm, _) = riepbd_stats::fit(m.clone(), &data, 2, Init::KMeans(KMeansOptions::new()), &em_options()).unwrap();
        for parts in [&[3][..], &[0, 0], &[0, 1, 2], &[]] {
            prop_assert!(Gmr::new(&gmm, parts, GmrOptions::default()).is_err(), "parts {parts:?}");
        }
        let gmr = Gmr::new(&gmm, &[0, 2], GmrOptions::default()).unwrap();
        let input = gmr.input_manifold().clone();
        let mut query = points(&*input, 3, seed ^ 1);
        prop_assert!(gmr.predict_batch(&query).is_ok());
        spoil_points(&*input, &mut query, s);
        prop_assert!(gmr.predict_batch(&query).is_err(), "{s:?} predicted");
        let mut one = points(&*input, 1, seed ^ 2);
        spoil_points(&*input, &mut one, s);
        prop_assert!(gmr.predict(&one).is_err(), "{s:?} predicted alone");
    }

    #[test]
    fn task_parameterized_models_refuse_bad_demonstrations(s in spoil(), seed in any::<u64>(), which in 0u8..4) {
        let m = spec::parse("R1*R2").unwrap();
        let task = TaskSpace::new(m.clone(), vec![Role::Time, Role::Position]).unwrap();
        let demo = |points: Vec<f64>| Demonstration::new(points, vec![Frame::identity(m.clone())]);
        let demos: Vec<Demonstration> = (0..3).map(|d| demo(points(&*m, 10, seed + d))).collect();
        let opts = FitOptions::new(2).init(InitMethod::KMeans(KMeansOptions::new())).em(em_options());
        let (model, _) = TpGmm::fit(&task, &demos, &opts).unwrap();
        let mut bad = demos.clone();
        match which {
            0 => {
                let mut p = points(&*m, 10, seed);
                spoil_points(&*m, &mut p, s);
                bad[1] = demo(p);
            }
            // Another number of frames in one demonstration.
            1 => bad[2] = Demonstration::new(points(&*m, 10, seed), vec![Frame::identity(m.clone()); 2]),
            // No samples, or no demonstration at all.
            2 => bad[0] = demo(Vec::new()),
            _ => bad.clear(),
        }
        prop_assert!(TpGmm::fit(&task, &bad, &opts).is_err(), "{which} {s:?}");
        prop_assert!(TpGmm::fit(&task, &demos, &FitOptions::new(31).em(em_options())).is_err(), "K > N");
        prop_assert!(TaskSpace::new(m.clone(), vec![Role::Time]).is_err());
        // Frames: a singular or non-finite linear part, a wrong size.
        let d = m.ambient_dim();
        let mut a = vec![0.0; d * d];
        (0..d).for_each(|i| a[i * d + i] = 1.0);
        let b = m.origin();
        let mut singular = a.clone();
        singular[d * d - 1] = 0.0;
        prop_assert!(Frame::new(m.clone(), singular, b.clone()).is_err());
        let mut nan = a.clone();
        nan[1] = f64::NAN;
        prop_assert!(Frame::new(m.clone(), nan, b.clone()).is_err());
        prop_assert!(Frame::new(m.clone(), a.clone(), b[..1].to_vec()).is_err());
        // Synthesis with another number of frames, or a NaN time.
        let frame = Frame::new(m.clone(), a, b).unwrap();
        let synth_opts = SynthesisOptions::default();
        prop_assert!(model.synthesizer(&[frame.clone(), frame.clone()], &synth_opts).is_err());
        let synth = model.synthesizer(&[frame], &synth_opts).unwrap();
        prop_assert!(synth.trajectory(&[0.5, f64::NAN]).is_err());
        // Inference on a spoiled trajectory.
        let mut traj = points(&*m, 10, seed ^ 7);
        spoil_points(&*m, &mut traj, s);
        prop_assert!(infer(&model, &traj, &InferenceOptions::new(Group::Rigid)).is_err(), "{s:?} inferred");
    }

    #[test]
    fn riccati_solvers_refuse_bad_matrices(n in 1usize..5, which in 0u8..5, at in any::<usize>(), kind in 0u8..3) {
        // A Jordan block of eigenvalue 1 (unstable in continuous and in
        // discrete time) driven at its last state: controllable, so both
        // solvers succeed; then one defect.
        let a = Mat::<f64>::from_fn(n, n, |i, j| if j == i || j == i + 1 { 1.0 } else { 0.0 });
        let b = Mat::<f64>::from_fn(n, 1, |i, _| if i + 1 == n { 1.0 } else { 0.0 });
        let q = Mat::<f64>::identity(n, n);
        let r = Mat::<f64>::identity(1, 1);
        let opts = RiccatiOptions::default();
        prop_assert!(care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).is_ok());
        prop_assert!(dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).is_ok());
        let (mut a2, mut q2, mut r2) = (a.clone(), q.clone(), r.clone());
        let mut b2 = b.clone();
        match which {
            0 => a2[(at % n, (at / n) % n)] = non_finite(kind),
            1 => b2 = Mat::<f64>::zeros(n + 1, 1),
            2 => if n > 1 { q2[(0, 1)] = 0.5 } else { q2[(0, 0)] = -1.0 },
            3 => r2[(0, 0)] = [-1.0, 0.0, f64::NAN][kind as usize % 3],
            _ => b2 = Mat::<f64>::zeros(n, 1),
        }
        let c = care(a2.as_ref(), b2.as_ref(), q2.as_ref(), r2.as_ref(), &opts);
        prop_assert!(c.is_err(), "CARE accepted defect {which}");
        let d = dare(a2.as_ref(), b2.as_ref(), q2.as_ref(), r2.as_ref(), &opts);
        prop_assert!(d.is_err(), "DARE accepted defect {which}");
    }

    #[test]
    fn kinematics_refuses_bad_configurations(which in 0u8..3, at in any::<usize>(), kind in 0u8..3) {
        let chain = robots::chain("wam").unwrap();
        let n = chain.dof();
        let mut q = vec![0.1; n];
        match which {
            0 => q.push(0.0),
            1 => { q.pop(); }
            _ => q[at % n] = non_finite(kind),
        }
        prop_assert!(chain.fk(&q).is_err());
        prop_assert!(chain.jacobian(&q).is_err());
        prop_assert!(chain.gravity_torques(&q).is_err());
        let home = vec![0.1; n];
        let mut pose = Pose::from_transform(&chain.fk(&home).unwrap());
        pose.position[at % 3] = non_finite(kind);
        let target = IkTarget::new(pose);
        prop_assert!(ik::solve_best(&chain, &target, &home, &IkOptions::new()).is_err());
        prop_assert!(ik::solve_best(&chain, &IkTarget::new(Pose::from_transform(&chain.fk(&home).unwrap())), &q, &IkOptions::new()).is_err());
    }
}

#[test]
fn a_product_with_a_mismatched_task_is_refused() {
    // A frame on another manifold than the task space's.
    let m: SharedManifold = spec::parse("R1*R2").unwrap();
    let other: SharedManifold = Arc::new(riepbd_euclidean::Euclidean::new(3).unwrap());
    let task = TaskSpace::new(m.clone(), vec![Role::Time, Role::Position]).unwrap();
    let demos = vec![Demonstration::new(
        points(&*m, 10, 1),
        vec![Frame::identity(other)],
    )];
    assert!(TpGmm::fit(&task, &demos, &FitOptions::new(1)).is_err());
}

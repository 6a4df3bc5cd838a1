//! Covariance-weighted inverse kinematics on the three robots.

mod common;

use common::{max_abs_diff, rng, serial_chains};
use riepbd_kinematics::ik::{self, IkOptions, IkTarget, RestPosture};
use riepbd_kinematics::{KinematicsError, Pose, robots};
use riepbd_manifold_core::InputError;

#[test]
fn converges_from_random_reachable_targets_on_every_robot() {
    let mut g = rng(30);
    let options = IkOptions::default();
    for (name, chain) in serial_chains() {
        let (mut iterations, mut restarts) = (0, 0);
        let trials = 25;
        for _ in 0..trials {
            let q_target = chain.random_configuration(&mut g);
            let target = chain.pose(&q_target).unwrap();
            let start = vec![0.0; chain.dof()];
            let sol = ik::solve(&chain, &IkTarget::new(target), &start, &options)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(sol.converged && sol.weighted_error <= 1e-9);
            let reached = chain.pose(&sol.q).unwrap();
            assert!(max_abs_diff(&reached.position, &target.position) < 1e-9);
            assert!(target.log(&reached)[3..].iter().all(|b| b.abs() < 1e-9));
            for (q, l) in sol.q.iter().zip(chain.limits()) {
                assert!(*q >= l.lower && *q <= l.upper);
            }
            iterations += sol.iterations;
            restarts += sol.restarts;
        }
        println!(
            "{name}: {:.1} iterations and {:.2} restarts per target",
            iterations as f64 / trials as f64,
            restarts as f64 / trials as f64
        );
    }
}

#[test]
fn precision_decides_which_directions_are_matched() {
    // An unreachable target (3 m away): with a high precision on z and a low
    // one on x, y (orientation free), z is matched and x, y give way.
    let wam = robots::chain("wam").unwrap();
    let target = Pose {
        position: [2.0, 1.5, 1.0],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
    let mut w = [0.0; 36];
    w[0] = 1e-2;
    w[7] = 1e-2;
    w[14] = 1e4;
    let t = IkTarget::with_precision(target, &w).unwrap();
    let sol = ik::solve_best(&wam, &t, &[0.0; 7], &IkOptions::new().restarts(2)).unwrap();
    assert!(!sol.converged);
    let e = sol.error;
    // At the weighted optimum the z error is about the precision ratio 1e-6
    // times the others.
    assert!(
        e[2].abs() < 1e-4 && e[2].abs() < 1e-3 * e[0].abs().max(e[1].abs()),
        "{e:?}"
    );
    assert!(e[0].abs() > 0.5 || e[1].abs() > 0.5, "{e:?}");
    assert!(matches!(
        ik::solve(&wam, &t, &[0.0; 7], &IkOptions::new().restarts(0)),
        Err(KinematicsError::IkNotConverged { .. })
    ));
    // Orientation-only precision on a reachable target: only the orientation is matched.
    let q_target = [0.3, 0.5, -0.2, 1.0, 0.4, -0.3, 0.6];
    let target = wam.pose(&q_target).unwrap();
    let mut w = [0.0; 36];
    for i in 3..6 {
        w[7 * i] = 1.0;
    }
    let sol = ik::solve(
        &wam,
        &IkTarget::with_precision(target, &w).unwrap(),
        &[0.0; 7],
        &IkOptions::default(),
    )
    .unwrap();
    assert!(sol.error[3..].iter().all(|b| b.abs() < 1e-9));
}

#[test]
fn covariance_targets_equal_precision_targets() {
    let pose = Pose {
        position: [0.4, 0.1, 0.8],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
    let mut sigma = [0.0; 36];
    for i in 0..6 {
        sigma[7 * i] = 0.01 * (i + 1) as f64;
    }
    sigma[1] = 0.002;
    sigma[6] = 0.002;
    let t = IkTarget::with_covariance(pose, &sigma).unwrap();
    // W Σ = I.
    let w = t.precision();
    for i in 0..6 {
        for j in 0..6 {
            let p: f64 = (0..6).map(|k| w[6 * i + k] * sigma[6 * k + j]).sum();
            assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
        }
    }
    let mut bad = sigma;
    bad[0] = -1.0;
    assert!(matches!(
        IkTarget::with_covariance(pose, &bad),
        Err(KinematicsError::InvalidWeight { .. })
    ));
    let mut asym = [0.0; 36];
    asym[1] = 1.0;
    assert!(matches!(
        IkTarget::with_precision(pose, &asym),
        Err(KinematicsError::InvalidWeight { .. })
    ));
    assert!(matches!(
        IkTarget::with_precision(pose, &[1.0; 5]),
        Err(KinematicsError::Input(InputError::Shape { .. }))
    ));
}

#[test]
fn null_space_objective_moves_toward_the_rest_posture_without_losing_the_task() {
    let wam = robots::chain("wam").unwrap();
    let mut g = rng(31);
    let mut closer = 0;
    let trials = 10;
    for _ in 0..trials {
        let q_target = wam.random_configuration(&mut g);
        let target = IkTarget::new(wam.pose(&q_target).unwrap());
        let rest: Vec<f64> =
            wam.clamp_to_limits(&q_target.iter().map(|q| q + 0.3).collect::<Vec<_>>());
        let plain = ik::solve(&wam, &target, &[0.0; 7], &IkOptions::default()).unwrap();
        // From the plain solution the objective can only move along the
        // self-motion manifold, toward the rest posture.
        let with_rest = ik::solve(
            &wam,
            &target,
            &plain.q,
            &IkOptions::new()
                .rest_posture(Some(RestPosture::new(rest.clone(), 0.5)))
                .max_iterations(300),
        )
        .unwrap();
        assert!(with_rest.weighted_error <= 1e-9);
        let dist = |q: &[f64]| {
            q.iter()
                .zip(&rest)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        // Never farther; strictly closer unless the joints left free of
        // their limits have no self-motion left.
        assert!(dist(&with_rest.q) <= dist(&plain.q) + 1e-9);
        if dist(&with_rest.q) < dist(&plain.q) - 1e-6 {
            closer += 1;
        }
    }
    assert!(
        closer >= trials - 2,
        "closer to the rest posture in {closer} of {trials}"
    );
}

#[test]
fn bad_options_are_errors() {
    let wam = robots::chain("wam").unwrap();
    let t = IkTarget::new(wam.pose(&[0.0; 7]).unwrap());
    let o = IkOptions::new().tolerance(-1.0);
    assert!(matches!(
        ik::solve(&wam, &t, &[0.0; 7], &o),
        Err(KinematicsError::Input(InputError::InvalidParameter {
            name: "IkOptions::tolerance",
            ..
        }))
    ));
    // The same refusal where the options are written.
    let err = IkOptions::new().tolerance(-1.0).check().unwrap_err();
    assert_eq!(
        err.to_string(),
        "IkOptions::tolerance = -1 is invalid: must be positive and finite"
    );
    assert!(matches!(
        IkOptions::new()
            .rest_posture(Some(RestPosture::new(vec![0.0; 7], 1.5)))
            .check(),
        Err(KinematicsError::Input(InputError::InvalidParameter {
            name: "IkOptions::rest_posture.gain",
            ..
        }))
    ));
    assert!(IkOptions::new().max_step(0.1).check().is_ok());
    let o = IkOptions::new().rest_posture(Some(RestPosture::new(vec![0.0; 3], 0.5)));
    assert!(matches!(
        ik::solve(&wam, &t, &[0.0; 7], &o),
        Err(KinematicsError::Input(InputError::Shape {
            expected: 7,
            got: 3,
            ..
        }))
    ));
    assert!(matches!(
        ik::solve(&wam, &t, &[f64::NAN; 7], &IkOptions::default()),
        Err(KinematicsError::Input(InputError::NonFinite { .. }))
    ));
}

#[test]
fn bimanual_ik_with_a_coupled_precision() {
    let both = robots::multi_chain("baxter/bimanual").unwrap();
    let left = robots::chain("baxter/left").unwrap();
    let right = robots::chain("baxter/right").unwrap();
    let mut g = rng(32);
    // A coupled SPD precision: W = B Bᵀ + 0.1 I with a dense B.
    let m = 12;
    let b: Vec<f64> = (0..m * m)
        .map(|k| ((k * 7919) % 13) as f64 / 13.0 - 0.5)
        .collect();
    let mut w = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..m {
            w[m * i + j] = (0..m).map(|k| b[m * i + k] * b[m * j + k]).sum::<f64>()
                + if i == j { 0.1 } else { 0.0 };
        }
    }
    for _ in 0..5 {
        let q: Vec<f64> = left
            .random_configuration(&mut g)
            .into_iter()
            .chain(right.random_configuration(&mut g))
            .collect();
        let poses = both.poses(&q).unwrap();
        let target = IkTarget::multi_with_precision(poses.clone(), &w).unwrap();
        let sol = ik::solve_multi(&both, &target, &[0.0; 14], &IkOptions::default()).unwrap();
        let reached = both.poses(&sol.q).unwrap();
        for (t, r) in poses.iter().zip(&reached) {
            assert!(t.log(r).iter().all(|e| e.abs() < 1e-9));
        }
        assert_eq!(sol.error.len(), 12);
    }
    let one = IkTarget::new(left.pose(&[0.0; 7]).unwrap());
    assert!(matches!(
        ik::solve_multi(&both, &one, &[0.0; 14], &IkOptions::default()),
        Err(KinematicsError::Input(InputError::Shape { .. }))
    ));
    assert!(matches!(
        IkTarget::multi_with_precision(vec![one.poses()[0]; 2], &[1.0; 36]),
        Err(KinematicsError::Input(InputError::Shape { .. }))
    ));
}

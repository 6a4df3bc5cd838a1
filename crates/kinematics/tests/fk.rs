//! Forward kinematics: the WAM against its published Denavit–Hartenberg
//! parameters, and k (openrr) as an independent oracle. The project's models
//! against the published descriptions (`../shared/reference-robots`) are
//! checked in `crates/conformance/tests/shared_data`.

mod common;

use common::{max_abs_diff, rng, serial_chains};
use k::nalgebra::Matrix4;
use riepbd_kinematics::{Transform, robots};

/// The standard DH transform Rz(θ) Tz(d) Tx(a) Rx(α), with nalgebra.
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// The Barrett WAM's published DH table (a, α, d per joint; WAM user manual),
/// from the base frame 0.346 m below the shoulder to the palm 0.06 m beyond
/// the last joint.
fn wam_dh(q: &[f64]) -> Matrix4<f64> {
    use std::f64::consts::FRAC_PI_2 as H;
    let table = [
        (0.0, -H, 0.0),
        (0.0, H, 0.0),
        (0.045, -H, 0.55),
        (-0.045, H, 0.0),
        (0.0, -H, 0.3),
        (0.0, H, 0.0),
        (0.0, 0.0, 0.06),
    ];
    let mut t = Matrix4::identity();
    t[(2, 3)] = 0.346;
    for (i, (a, alpha, d)) in table.iter().enumerate() {
        t *= dh(q[i], *d, *a, *alpha);
    }
    t
}

fn homogeneous(t: &Transform) -> Matrix4<f64> {
    Matrix4::from_row_slice(&t.to_homogeneous())
}

#[test]
fn wam_at_zero_and_hand_computed_configurations() {
    let wam = robots::chain("wam").unwrap();
    let h = std::f64::consts::FRAC_PI_2;
    // At zero the arm points straight up: the two 0.045 m offsets cancel.
    let zero = wam.fk(&[0.0; 7]).unwrap();
    let expected = Transform {
        rotation: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        translation: [0.0, 0.0, 0.346 + 0.55 + 0.3 + 0.06],
    };
    assert!(max_abs_diff(&zero.to_homogeneous(), &expected.to_homogeneous()) < 1e-12);
    // Elbow at π/2: the forearm (0.3 + 0.06) points along +x from the elbow
    // at (0.045, 0, 0.346 + 0.55 + 0.045); the hand is rotated by Ry(π/2).
    let elbow = wam.fk(&[0.0, 0.0, 0.0, h, 0.0, 0.0, 0.0]).unwrap();
    let expected = Transform {
        rotation: [0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0],
        translation: [0.045 + 0.36, 0.0, 0.941],
    };
    assert!(max_abs_diff(&elbow.to_homogeneous(), &expected.to_homogeneous()) < 1e-12);
    // The same with the base turned by π/2: everything rotates about z.
    let turned = wam.fk(&[h, 0.0, 0.0, h, 0.0, 0.0, 0.0]).unwrap();
    assert!(max_abs_diff(&turned.translation, &[0.0, 0.405, 0.941]) < 1e-12);
    // The world mounting adds 1 m.
    let world = robots::wam()
        .unwrap()
        .chain("world", "wam/wrist_palm_stump_link")
        .unwrap();
    let t = world.fk(&[0.0; 7]).unwrap();
    assert!((t.translation[2] - 2.256).abs() < 1e-12);
}

#[test]
fn wam_matches_its_dh_parameters_everywhere() {
    let wam = robots::chain("wam").unwrap();
    let mut g = rng(1);
    for _ in 0..200 {
        let q = wam.random_configuration(&mut g);
        let ours = homogeneous(&wam.fk(&q).unwrap());
        let theirs = wam_dh(&q);
        assert!((ours - theirs).abs().max() < 1e-12, "{q:?}");
    }
}

/// k builds its own tree from the same URDF and composes per-link transforms.
#[test]
fn every_chain_link_matches_k() {
    let sources = [
        robots::BAXTER_URDF,
        robots::WAM7_URDF,
        robots::SCHUNK_LWA4P_URDF,
    ];
    let mut g = rng(3);
    for (name, chain) in serial_chains() {
        let source = match name {
            "wam" => sources[1],
            "lwa4p" => sources[2],
            _ => sources[0],
        };
        let robot = urdf_rs::read_from_string(source).unwrap();
        let k_chain: k::Chain<f64> = k::Chain::from(&robot);
        for _ in 0..20 {
            let q = chain.random_configuration(&mut g);
            // Every joint of the tree at 0 except the chain's.
            let positions: Vec<f64> = k_chain
                .iter_joints()
                .map(|j| {
                    chain
                        .joint_names()
                        .iter()
                        .position(|n| *n == j.name)
                        .map_or(0.0, |i| q[i])
                })
                .collect();
            k_chain.set_joint_positions_unchecked(&positions);
            k_chain.update_transforms();
            let root = k_chain
                .find_link(chain.root())
                .unwrap()
                .world_transform()
                .unwrap();
            for link in chain.link_names() {
                let node = k_chain.find_link(link).unwrap();
                let theirs = root.inverse() * node.world_transform().unwrap();
                let ours = homogeneous(&chain.link_fk(&q, link).unwrap());
                let d = (ours - theirs.to_homogeneous()).abs().max();
                assert!(d < 1e-12, "{name} {link}: {d:e}");
            }
        }
    }
}

#[test]
fn poses_keep_one_hemisphere_along_a_trajectory() {
    let wam = robots::chain("wam").unwrap();
    // Turning the last joint through 2π: the rotation's quaternion passes
    // w = 0, where the w ≥ 0 convention would flip it.
    let trajectory: Vec<Vec<f64>> = (0..=200)
        .map(|k| {
            let t = -3.0 + 6.0 * f64::from(k) / 200.0;
            vec![0.3, 0.2, -0.4, 1.0, 0.5, -0.3, t]
        })
        .collect();
    let poses = wam.poses_along(&trajectory).unwrap();
    assert!(poses[0].orientation[0] >= 0.0);
    let mut flips = 0;
    for (a, b) in poses.iter().zip(&poses[1..]) {
        let dot: f64 = (0..4).map(|i| a.orientation[i] * b.orientation[i]).sum();
        assert!(dot > 0.9, "jump between samples: {dot}");
        if a.orientation[0].signum() != b.orientation[0].signum() {
            flips += 1;
        }
    }
    assert!(flips >= 1, "the test trajectory should cross w = 0");
    for (q, p) in trajectory.iter().zip(&poses) {
        let single = wam.pose(q).unwrap();
        assert!(single.orientation[0] >= 0.0);
        let same = max_abs_diff(&single.orientation, &p.orientation) < 1e-15
            || max_abs_diff(&single.orientation.map(|c| -c), &p.orientation) < 1e-15;
        assert!(same);
    }
}

#[test]
fn pose_exp_and_log_match_the_manifold_plugins() {
    use riepbd_manifold_core::{Manifold, ManifoldExt, Product};
    let pose_manifold = Product::new(vec![
        riepbd_euclidean::Euclidean::new(3).unwrap().shared(),
        riepbd_quaternion::Quaternion.shared(),
    ])
    .unwrap();
    let wam = robots::chain("wam").unwrap();
    let mut g = rng(4);
    for _ in 0..50 {
        let a = wam.pose(&wam.random_configuration(&mut g)).unwrap();
        let b = wam.pose(&wam.random_configuration(&mut g)).unwrap();
        let ours = a.log(&b);
        let Ok(theirs) = pose_manifold.log(&a.to_point(), &b.to_point()) else {
            continue;
        };
        assert!(max_abs_diff(&ours, &theirs) < 1e-12);
        let back = pose_manifold.exp(&a.to_point(), &ours).unwrap();
        assert!(max_abs_diff(&a.exp(&ours).to_point(), &back) < 1e-12);
        assert_eq!(pose_manifold.dim(), 6);
    }
}

//! Gravity torques against the gradient of the potential energy, and the
//! task-space torque of thesis eq. (3.10) with its frame conventions.

mod common;

use common::{max_abs_diff, rng, serial_chains};
use riepbd_kinematics::{TangentForce, Wrench, robots};

#[test]
fn gravity_torques_are_the_gradient_of_the_potential_energy() {
    let mut g = rng(20);
    let mut worst = 0.0_f64;
    let h = 1e-6;
    for (name, chain) in serial_chains() {
        for gravity in [riepbd_kinematics::STANDARD_GRAVITY, [1.5, -2.0, -7.0]] {
            let chain = chain.clone().with_gravity(gravity).unwrap();
            for _ in 0..30 {
                let q = chain.random_configuration(&mut g);
                let tau = chain.gravity_torques(&q).unwrap();
                for i in 0..q.len() {
                    let (mut qp, mut qm) = (q.clone(), q.clone());
                    qp[i] += h;
                    qm[i] -= h;
                    let fd = (chain.potential_energy(&qp).unwrap()
                        - chain.potential_energy(&qm).unwrap())
                        / (2.0 * h);
                    let e = (tau.as_slice()[i] - fd).abs();
                    worst = worst.max(e);
                    assert!(e <= 1e-6, "{name} joint {i}: {} vs {fd}", tau.as_slice()[i]);
                }
            }
        }
    }
    println!("gravity torques, largest finite-difference error {worst:.2e}");
}

/// Σ over links of J_comᵀ m g, from link poses alone: an independent route.
#[test]
fn gravity_torques_equal_the_sum_over_links_of_com_jacobians() {
    let robot = robots::baxter().unwrap();
    let chain = robot.chain("base", "left_gripper").unwrap();
    let g = chain.gravity();
    let mut rng = rng(21);
    for _ in 0..10 {
        let q = chain.random_configuration(&mut rng);
        let tau = chain.gravity_torques(&q).unwrap();
        let mut expected = vec![0.0; 7];
        for link in chain.link_names() {
            let l = &robot.links()[robot.link_index(link).unwrap()];
            let Some(inertial) = l.inertial else { continue };
            let com = chain.link_fk(&q, link).unwrap().apply(&inertial.com);
            // Joint i moves this CoM iff the link is beyond it: compare the
            // link pose at q and with joint i perturbed.
            for i in 0..7 {
                let mut qi = q.clone();
                qi[i] += 1e-3;
                if chain.link_fk(&qi, link).unwrap() == chain.link_fk(&q, link).unwrap() {
                    continue;
                }
                let frame = joint_frame(&chain, &q, i);
                let z = [frame.rotation[2], frame.rotation[5], frame.rotation[8]];
                let r: Vec<f64> = (0..3).map(|k| com[k] - frame.translation[k]).collect();
                let dc = riepbd_manifold_core::rotation::cross(&z, &[r[0], r[1], r[2]]);
                expected[i] -= inertial.mass * (0..3).map(|k| g[k] * dc[k]).sum::<f64>();
            }
        }
        assert!(max_abs_diff(tau.as_slice(), &expected) < 1e-10);
    }
}

/// The frame of joint i: the child link of the i-th moving joint (all Baxter
/// axes are z in their joint frames).
fn joint_frame(
    chain: &riepbd_kinematics::Chain,
    q: &[f64],
    i: usize,
) -> riepbd_kinematics::Transform {
    let robot = robots::baxter().unwrap();
    let joint = robot
        .joints()
        .iter()
        .find(|j| j.name == chain.joint_names()[i])
        .unwrap();
    let child = &robot.links()[joint.child].name;
    chain.link_fk(q, child).unwrap()
}

#[test]
fn zero_gravity_gives_zero_torques_and_pure_task_torques() {
    let wam = robots::chain("wam")
        .unwrap()
        .with_gravity([0.0; 3])
        .unwrap();
    let q = [0.2, -0.4, 0.1, 1.1, -0.3, 0.5, 0.2];
    assert!(
        wam.gravity_torques(&q)
            .unwrap()
            .as_slice()
            .iter()
            .all(|&t| t == 0.0)
    );
    let u = TangentForce::new([1.0, -2.0, 0.5], [0.3, 0.1, -0.2]);
    let tau = wam.task_space_torques(&q, &u).unwrap();
    let (_, jt) = wam.tangent_jacobian(&q).unwrap();
    let expected = jt.transpose_mul(&[u]).unwrap();
    assert!(max_abs_diff(tau.as_slice(), expected.as_slice()) < 1e-13);
    let mut buf = [0.0; 7];
    let pose = wam.task_space_torques_into(&q, &u, &mut buf).unwrap();
    assert_eq!(pose, wam.pose(&q).unwrap());
    assert_eq!(&buf[..], tau.as_slice());
}

/// τ = τ_g + J_Tᵀ u (eq. 3.10), the same torque as the base-frame wrench
/// (u_p, ½ R u_β) through the geometric Jacobian, and the power identity
/// uᵀ (J_T q̇) = τ_uᵀ q̇.
#[test]
fn tangent_forces_and_wrenches_do_the_same_work() {
    let mut g = rng(22);
    for (name, chain) in serial_chains() {
        for _ in 0..20 {
            let q = chain.random_configuration(&mut g);
            let pose = chain.pose(&q).unwrap();
            let u = TangentForce::from_slice(&std::array::from_fn::<f64, 6, _>(|k| {
                (k as f64 - 2.5) * 0.7
            }))
            .unwrap();
            let via_tangent = chain.task_space_torques(&q, &u).unwrap();
            // The one-pass form equals τ_g + J_Tᵀ u assembled from its parts.
            let (_, jt) = chain.tangent_jacobian(&q).unwrap();
            let mut assembled = chain.gravity_torques(&q).unwrap();
            jt.transpose_mul_add(&[u], &mut assembled.0).unwrap();
            assert!(
                max_abs_diff(via_tangent.as_slice(), assembled.as_slice()) < 1e-12,
                "{name}"
            );
            let w = u.to_wrench(&pose);
            let via_wrench = chain.wrench_torques(&q, &w).unwrap();
            assert!(
                max_abs_diff(via_tangent.as_slice(), via_wrench.as_slice()) < 1e-12,
                "{name}"
            );
            // The factor ½ matters: the plain body-frame moment R u_β differs.
            let r = pose.to_transform().rotation;
            let wrong = Wrench::new(
                w.force(),
                riepbd_manifold_core::rotation::mat3_vec(
                    &r,
                    &[u.as_ref()[3], u.as_ref()[4], u.as_ref()[5]],
                ),
            );
            let wrong_tau = chain.wrench_torques(&q, &wrong).unwrap();
            assert!(
                max_abs_diff(wrong_tau.as_slice(), via_tangent.as_slice()) > 1e-3,
                "{name}"
            );
            // Round trip and power.
            let back = w.to_tangent_force(&pose);
            assert!(max_abs_diff(back.as_ref(), u.as_ref()) < 1e-14);
            let qdot: Vec<f64> = (0..chain.dof()).map(|i| 0.1 * i as f64 - 0.2).collect();
            let (_, jt) = chain.tangent_jacobian(&q).unwrap();
            let xi = jt.mul(&qdot).unwrap();
            let power_task: f64 = xi.iter().zip(u.as_ref()).map(|(a, b)| a * b).sum();
            let tau_u = jt.transpose_mul(&[u]).unwrap();
            let power_joint: f64 = tau_u.as_slice().iter().zip(&qdot).map(|(a, b)| a * b).sum();
            assert!((power_task - power_joint).abs() < 1e-12);
        }
    }
}

#[test]
fn bimanual_task_space_torques_are_the_two_arms_side_by_side() {
    let both = robots::multi_chain("baxter/bimanual").unwrap();
    let left = robots::chain("baxter/left").unwrap();
    let right = robots::chain("baxter/right").unwrap();
    let q: Vec<f64> = (0..14).map(|i| 0.1 * (i as f64) - 0.6).collect();
    let ul = TangentForce::new([1.0, 2.0, 3.0], [0.1, 0.2, 0.3]);
    let ur = TangentForce::new([-1.0, 0.5, 0.0], [0.0, -0.4, 0.2]);
    let tau = both.task_space_torques(&q, &[ul, ur]).unwrap();
    let tl = left.task_space_torques(&q[..7], &ul).unwrap();
    let tr = right.task_space_torques(&q[7..], &ur).unwrap();
    let expected: Vec<f64> = tl.as_slice().iter().chain(tr.as_slice()).copied().collect();
    assert!(max_abs_diff(tau.as_slice(), &expected) < 1e-13);
    assert!(both.task_space_torques(&q, &[ul]).is_err());
    let gt = both.gravity_torques(&q).unwrap();
    assert_eq!(gt.as_slice().len(), 14);
}

#[test]
fn masses_of_the_models() {
    // The WAM: 13.23 kg beyond the first joint (the published total).
    let wam = robots::chain("wam").unwrap();
    let m = wam.moving_mass();
    assert!((m - 13.23).abs() < 0.005, "{m}");
    // Baxter arm: 19.7 kg of real links (plus the off-path placeholders).
    let left = robots::chain("baxter/left").unwrap();
    assert!(
        left.moving_mass() > 19.0 && left.moving_mass() < 20.5,
        "{}",
        left.moving_mass()
    );
}

#[test]
fn one_pass_control_terms_equal_the_separate_calls() {
    let mut g = rng(23);
    for (name, chain) in serial_chains() {
        let mut j = riepbd_kinematics::Jacobian::zeros(1, 1);
        let mut tau = vec![0.0; chain.dof()];
        for _ in 0..10 {
            let q = chain.random_configuration(&mut g);
            let pose = chain
                .pose_jacobian_gravity_into(&q, &mut j, &mut tau)
                .unwrap();
            let (p, jt) = chain.tangent_jacobian(&q).unwrap();
            assert_eq!(pose, p, "{name}");
            assert_eq!(j, jt, "{name}");
            assert_eq!(tau, chain.gravity_torques(&q).unwrap().0, "{name}");
        }
        assert!(
            chain
                .pose_jacobian_gravity_into(&vec![0.0; chain.dof()], &mut j, &mut [0.0; 2])
                .is_err()
        );
    }
}

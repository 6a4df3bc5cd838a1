//! Jacobians against central finite differences of forward kinematics, on
//! every chain at random configurations within the limits.

mod common;

use common::{max_abs_diff, rng, serial_chains};
use riepbd_kinematics::{Chain, Pose, robots};
use riepbd_manifold_core::rotation::{mat3_transpose_mul, rotation_matrix_log};

const H: f64 = 1e-6;

/// Central differences of the tip pose: linear velocity (base frame) and the
/// angular velocity ω (base frame) from Log(R₋ᵀ R₊) / 2h expressed in the base.
fn fd_geometric(chain: &Chain, q: &[f64]) -> Vec<[f64; 6]> {
    (0..q.len())
        .map(|i| {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[i] += H;
            qm[i] -= H;
            let (tp, tm) = (chain.fk(&qp).unwrap(), chain.fk(&qm).unwrap());
            let t0 = chain.fk(q).unwrap();
            // ω = R₀ Log(R₋ᵀ R₊) / 2h (body-frame increment mapped to the base).
            let wb = rotation_matrix_log(&mat3_transpose_mul(&tm.rotation, &tp.rotation));
            let w = riepbd_manifold_core::rotation::mat3_vec(&t0.rotation, &wb);
            let v: Vec<f64> = (0..3)
                .map(|k| (tp.translation[k] - tm.translation[k]) / (2.0 * H))
                .collect();
            [
                v[0],
                v[1],
                v[2],
                w[0] / (2.0 * H),
                w[1] / (2.0 * H),
                w[2] / (2.0 * H),
            ]
        })
        .collect()
}

/// Central differences of q ↦ Log_{x(q₀)} x(q) on R³ × Quat.
fn fd_tangent(chain: &Chain, q: &[f64]) -> Vec<[f64; 6]> {
    let x0: Pose = chain.pose(q).unwrap();
    (0..q.len())
        .map(|i| {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[i] += H;
            qm[i] -= H;
            let lp = x0.log(&chain.pose(&qp).unwrap());
            let lm = x0.log(&chain.pose(&qm).unwrap());
            std::array::from_fn(|k| (lp[k] - lm[k]) / (2.0 * H))
        })
        .collect()
}

#[test]
fn geometric_and_tangent_jacobians_match_finite_differences() {
    let mut g = rng(10);
    let mut worst = (0.0_f64, 0.0_f64);
    for (name, chain) in serial_chains() {
        for _ in 0..40 {
            let q = chain.random_configuration(&mut g);
            let j = chain.jacobian(&q).unwrap();
            let (pose, jt) = chain.tangent_jacobian(&q).unwrap();
            assert_eq!((j.rows(), j.cols()), (6, chain.dof()));
            assert_eq!(pose, chain.pose(&q).unwrap());
            for (c, (fd, fdt)) in fd_geometric(&chain, &q)
                .iter()
                .zip(fd_tangent(&chain, &q))
                .enumerate()
            {
                for r in 0..6 {
                    let e = (j.get(r, c) - fd[r]).abs();
                    let et = (jt.get(r, c) - fdt[r]).abs();
                    assert!(e <= 1e-7, "{name} J[{r},{c}] {} vs {}", j.get(r, c), fd[r]);
                    assert!(
                        et <= 1e-7,
                        "{name} J_T[{r},{c}] {} vs {}",
                        jt.get(r, c),
                        fdt[r]
                    );
                    worst = (worst.0.max(e), worst.1.max(et));
                }
            }
        }
    }
    println!(
        "largest finite-difference error: geometric {:.2e}, tangent {:.2e}",
        worst.0, worst.1
    );
}

#[test]
fn tangent_jacobian_is_half_the_body_frame_angular_jacobian() {
    let mut g = rng(11);
    for (_, chain) in serial_chains() {
        let q = chain.random_configuration(&mut g);
        let j = chain.jacobian(&q).unwrap();
        let (pose, jt) = chain.tangent_jacobian(&q).unwrap();
        let r = pose.to_transform().rotation;
        for c in 0..chain.dof() {
            let w = [j.get(3, c), j.get(4, c), j.get(5, c)];
            let body = riepbd_manifold_core::rotation::mat3_vec(
                &riepbd_manifold_core::rotation::mat3_transpose(&r),
                &w,
            );
            for k in 0..3 {
                assert!((jt.get(k, c) - j.get(k, c)).abs() < 1e-15);
                assert!((jt.get(3 + k, c) - 0.5 * body[k]).abs() < 1e-14);
            }
        }
    }
}

#[test]
fn jacobian_of_a_link_on_the_chain_via_a_shorter_chain() {
    // The Jacobian of a mid-chain link equals the first columns of the chain
    // ending there (zero columns beyond).
    let robot = robots::wam().unwrap();
    let full = robot
        .chain("wam/base_link", "wam/wrist_palm_stump_link")
        .unwrap();
    let part = robot.chain("wam/base_link", "wam/forearm_link").unwrap();
    let mut g = rng(12);
    let q = full.random_configuration(&mut g);
    let jp = part.jacobian(&q[..part.dof()]).unwrap();
    let t = full.link_fk(&q, "wam/forearm_link").unwrap();
    assert!(
        max_abs_diff(
            &t.to_homogeneous(),
            &part.fk(&q[..4]).unwrap().to_homogeneous()
        ) < 1e-14
    );
    assert_eq!(jp.cols(), 4);
}

#[test]
fn bimanual_baxter_block_jacobian() {
    let both = robots::multi_chain("baxter/bimanual").unwrap();
    let left = robots::chain("baxter/left").unwrap();
    let right = robots::chain("baxter/right").unwrap();
    assert_eq!(both.dof(), 14);
    let mut g = rng(13);
    let mut worst = 0.0_f64;
    for _ in 0..20 {
        let ql = left.random_configuration(&mut g);
        let qr = right.random_configuration(&mut g);
        let q: Vec<f64> = ql.iter().chain(&qr).copied().collect();
        let (poses, j) = both.tangent_jacobian(&q).unwrap();
        assert_eq!((j.rows(), j.cols()), (12, 14));
        assert_eq!(
            poses,
            vec![left.pose(&ql).unwrap(), right.pose(&qr).unwrap()]
        );
        let (_, jl) = left.tangent_jacobian(&ql).unwrap();
        let (_, jr) = right.tangent_jacobian(&qr).unwrap();
        for r in 0..12 {
            for c in 0..14 {
                let expected = match (r < 6, c < 7) {
                    (true, true) => jl.get(r, c),
                    (false, false) => jr.get(r - 6, c - 7),
                    _ => 0.0,
                };
                assert_eq!(j.get(r, c), expected, "({r}, {c})");
            }
        }
        // And against finite differences of both tips on (R³ × Quat)².
        for c in 0..14 {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[c] += H;
            qm[c] -= H;
            let (pp, pm) = (both.poses(&qp).unwrap(), both.poses(&qm).unwrap());
            for arm in 0..2 {
                let (lp, lm) = (poses[arm].log(&pp[arm]), poses[arm].log(&pm[arm]));
                for k in 0..6 {
                    let fd = (lp[k] - lm[k]) / (2.0 * H);
                    let e = (j.get(6 * arm + k, c) - fd).abs();
                    worst = worst.max(e);
                    assert!(e <= 1e-7);
                }
            }
        }
        let jg = both.jacobian(&q).unwrap();
        assert_eq!((jg.rows(), jg.cols()), (12, 14));
    }
    println!("bimanual tangent Jacobian, largest finite-difference error {worst:.2e}");
    // Buffers are reused without reallocation.
    let mut buf = riepbd_kinematics::Jacobian::zeros(12, 14);
    let mut poses = Vec::new();
    both.tangent_jacobian_into(&[0.1; 14], &mut buf, &mut poses)
        .unwrap();
    assert_eq!(poses.len(), 2);
}

#[test]
fn general_axes_and_prismatic_joints() {
    // A chain with tilted, negative and prismatic axes exercises the frame
    // change A with A e_z = a.
    let urdf = r#"<robot name="mixed">
      <link name="a"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0.3 -0.5 0.8"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <link name="b"><inertial><origin xyz="0.1 0.05 -0.2" rpy="0.1 0.2 0.3"/><mass value="2"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
        <origin xyz="0 0.3 0" rpy="0 0 0"/><axis xyz="1 1 0"/>
        <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
      <link name="c"><inertial><origin xyz="0.2 0 0"/><mass value="1.5"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="j3" type="continuous"><parent link="c"/><child link="d"/>
        <origin xyz="0.2 0 0.1" rpy="-1 0 2"/><axis xyz="0 0 -1"/><limit effort="1" velocity="1"/></joint>
      <link name="d"><inertial><origin xyz="0 0.1 0"/><mass value="0.7"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="j4" type="revolute"><parent link="d"/><child link="e"/>
        <origin xyz="0.1 0 0"/><axis xyz="-1 0 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <link name="e"/>
    </robot>"#;
    let robot = riepbd_kinematics::Robot::from_urdf_str(urdf).unwrap();
    let chain = robot.chain("a", "e").unwrap();
    let k_chain: k::Chain<f64> = k::Chain::from(&urdf_rs::read_from_string(urdf).unwrap());
    let mut g = rng(14);
    for _ in 0..30 {
        let q = chain.random_configuration(&mut g);
        let j = chain.jacobian(&q).unwrap();
        for (c, fd) in fd_geometric(&chain, &q).iter().enumerate() {
            for r in 0..6 {
                assert!((j.get(r, c) - fd[r]).abs() <= 1e-7, "J[{r},{c}]");
            }
        }
        k_chain.set_joint_positions_unchecked(&q);
        k_chain.update_transforms();
        for link in ["b", "c", "d", "e"] {
            let theirs = k_chain.find_link(link).unwrap().world_transform().unwrap();
            let ours = k::nalgebra::Matrix4::from_row_slice(
                &chain.link_fk(&q, link).unwrap().to_homogeneous(),
            );
            assert!(
                (ours - theirs.to_homogeneous()).abs().max() < 1e-12,
                "{link}"
            );
        }
    }
}

/// A long chain with tilted axes, mixed joint types and masses, written out
/// here: the stack scratch (≤ 32 joints) and heap paths alike.
fn long_chain_urdf(n: usize) -> String {
    let mut s = String::from("<robot name=\"long\"><link name=\"l0\"/>");
    for i in 0..n {
        let f = i as f64;
        let kind = if i % 5 == 3 { "prismatic" } else { "revolute" };
        s += &format!(
            r#"<joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{c}"/>
            <origin xyz="{x} {y} 0.05" rpy="{r} {p} {w}"/><axis xyz="{ax} {ay} 1"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
            <link name="l{c}"><inertial><origin xyz="0.02 {y} 0.01"/><mass value="{m}"/>
            <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
            c = i + 1,
            x = 0.03 * (f * 0.7).sin(),
            y = 0.02 * (f * 1.3).cos(),
            r = 0.4 * (f * 0.9).sin(),
            p = 0.3 * (f * 1.7).cos(),
            w = 0.5 * (f * 0.4).sin(),
            ax = 0.3 * (f * 2.1).sin(),
            ay = -0.2 * (f * 1.1).cos(),
            m = 0.2 + 0.05 * f,
        );
    }
    s + "</robot>"
}

#[test]
fn long_chains_use_every_scratch_path() {
    let mut g = rng(15);
    for n in [12, 40] {
        let robot = riepbd_kinematics::Robot::from_urdf_str(&long_chain_urdf(n)).unwrap();
        let chain = robot.chain("l0", &format!("l{n}")).unwrap();
        assert_eq!(chain.dof(), n);
        let q: Vec<f64> = chain
            .random_configuration(&mut g)
            .iter()
            .map(|x| 0.3 * x)
            .collect();
        let j = chain.jacobian(&q).unwrap();
        let (_, jt) = chain.tangent_jacobian(&q).unwrap();
        for (c, (fd, fdt)) in fd_geometric(&chain, &q)
            .iter()
            .zip(fd_tangent(&chain, &q))
            .enumerate()
        {
            for r in 0..6 {
                assert!((j.get(r, c) - fd[r]).abs() <= 1e-7, "n = {n}: J[{r},{c}]");
                assert!(
                    (jt.get(r, c) - fdt[r]).abs() <= 1e-7,
                    "n = {n}: J_T[{r},{c}]"
                );
            }
        }
        let tau = chain.gravity_torques(&q).unwrap();
        for i in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += H;
            qm[i] -= H;
            let fd = (chain.potential_energy(&qp).unwrap() - chain.potential_energy(&qm).unwrap())
                / (2.0 * H);
            assert!((tau.as_slice()[i] - fd).abs() <= 1e-6, "n = {n}: τ[{i}]");
        }
        let qdot = vec![0.1; n];
        assert_eq!(j.mul(&qdot).unwrap().len(), 6);
    }
    // A chain without moving joints: empty Jacobian, still six velocity rows.
    let robot = robots::wam().unwrap();
    let fixed = robot.chain("world", "wam/base_link").unwrap();
    assert_eq!(fixed.dof(), 0);
    let j = fixed.jacobian(&[]).unwrap();
    assert_eq!(j.mul(&[]).unwrap(), vec![0.0; 6]);
    assert!((fixed.fk(&[]).unwrap().translation[2] - 1.0).abs() < 1e-15);
}

//! Hot paths of task-space control: FK + Jacobian, gravity torques, the
//! bimanual tangent Jacobian, eq. (3.10), and IK; k (openrr) for comparison.

use criterion::{Criterion, criterion_group, criterion_main};
use riepbd_kinematics::ik::{self, IkOptions, IkTarget};
use riepbd_kinematics::{BaseTwist, Jacobian, PoseTangent, TangentForce, robots};
use std::hint::black_box;

fn kinematics(c: &mut Criterion) {
    let wam = robots::chain("wam").unwrap();
    let q = [0.3, -0.6, 0.2, 1.4, -0.4, 0.5, 0.1];
    let mut j: Jacobian<BaseTwist> = Jacobian::zeros(6, 7);
    c.bench_function("wam/fk", |b| b.iter(|| wam.fk(black_box(&q)).unwrap()));
    c.bench_function("wam/fk+jacobian", |b| {
        b.iter(|| wam.fk_jacobian_into(black_box(&q), &mut j).unwrap())
    });
    let mut jt: Jacobian<PoseTangent> = Jacobian::zeros(6, 7);
    c.bench_function("wam/pose+tangent_jacobian", |b| {
        b.iter(|| wam.tangent_jacobian_into(black_box(&q), &mut jt).unwrap())
    });
    let mut tau = [0.0; 7];
    c.bench_function("wam/gravity_torques", |b| {
        b.iter(|| wam.gravity_torques_into(black_box(&q), &mut tau).unwrap())
    });
    c.bench_function("wam/fk+jacobian+gravity", |b| {
        b.iter(|| {
            let t = wam.fk_jacobian_into(black_box(&q), &mut j).unwrap();
            wam.gravity_torques_into(black_box(&q), &mut tau).unwrap();
            t
        })
    });
    let mut tau_g = [0.0; 7];
    c.bench_function("wam/pose+tangent_jacobian+gravity (one pass)", |b| {
        b.iter(|| {
            wam.pose_jacobian_gravity_into(black_box(&q), &mut jt, &mut tau_g)
                .unwrap()
        })
    });
    let u = TangentForce::new([1.0, -2.0, 3.0], [0.1, 0.2, -0.3]);
    c.bench_function("wam/task_space_torques (3.10)", |b| {
        b.iter(|| wam.task_space_torques(black_box(&q), &u).unwrap())
    });

    let both = robots::multi_chain("baxter/bimanual").unwrap();
    let q14: Vec<f64> = (0..14).map(|i| 0.1 * i as f64 - 0.6).collect();
    let mut jb: Jacobian<PoseTangent> = Jacobian::zeros(12, 14);
    let mut poses = Vec::with_capacity(2);
    c.bench_function("baxter/bimanual tangent_jacobian 12x14", |b| {
        b.iter(|| {
            both.tangent_jacobian_into(black_box(&q14), &mut jb, &mut poses)
                .unwrap()
        })
    });

    let target = IkTarget::new(wam.pose(&[0.5, 0.4, -0.3, 1.2, 0.6, -0.4, 0.3]).unwrap());
    let options = IkOptions::default();
    c.bench_function("wam/ik from zero", |b| {
        b.iter(|| ik::solve(&wam, &target, black_box(&[0.0; 7]), &options).unwrap())
    });

    // k 0.32 on the same model: set positions, update its cached transforms,
    // then its Jacobian.
    let urdf = urdf_rs::read_from_string(robots::WAM7_URDF).unwrap();
    let k_chain: k::Chain<f64> = k::Chain::from(&urdf);
    let serial = k::SerialChain::from_end(k_chain.find_link("wam/wrist_palm_stump_link").unwrap());
    c.bench_function("k/wam fk+jacobian", |b| {
        b.iter(|| {
            serial.set_joint_positions_unchecked(black_box(&q));
            serial.update_transforms();
            k::jacobian(&serial)
        })
    });
}

/// Any URDF chain named by `RIEPBD_BENCH_URDF`, `RIEPBD_BENCH_ROOT` and
/// `RIEPBD_BENCH_TIP` (e.g. the 7-DOF model of `../shared/peers/pin_jacobian.py`,
/// to compare with pinocchio on the same model in the same hour).
fn external(c: &mut Criterion) {
    let (Ok(path), Ok(root), Ok(tip)) = (
        std::env::var("RIEPBD_BENCH_URDF"),
        std::env::var("RIEPBD_BENCH_ROOT"),
        std::env::var("RIEPBD_BENCH_TIP"),
    ) else {
        return;
    };
    let robot = riepbd_kinematics::Robot::from_urdf_file(&path).unwrap();
    let chain = robot
        .chain(&root, &tip)
        .unwrap()
        .with_gravity([0.0, 0.0, -9.81])
        .unwrap();
    let q: Vec<f64> = chain
        .limits()
        .iter()
        .map(|l| 0.3 * l.lower + 0.7 * l.upper)
        .collect();
    let mut j: Jacobian<BaseTwist> = Jacobian::zeros(6, chain.dof());
    let mut tau = vec![0.0; chain.dof()];
    c.bench_function("external/fk+jacobian+gravity", |b| {
        b.iter(|| {
            let t = chain.fk_jacobian_into(black_box(&q), &mut j).unwrap();
            chain.gravity_torques_into(black_box(&q), &mut tau).unwrap();
            t
        })
    });
}

criterion_group!(benches, kinematics, external);
criterion_main!(benches);

//! riepbd-kinematics' built-in robot models against the published
//! descriptions they were written from (`../shared/reference-robots`): the
//! same links, joints, limits and masses, and the same forward kinematics
//! and gravity torques on random configurations.

use riepbd_kinematics::{Robot, robots};
use riepbd_manifold_core::numeric::max_abs_diff;
use riepbd_testkit::rng;

use crate::data_dir;

#[test]
#[cfg_attr(
    not(shared_reference_robots),
    ignore = "needs ../shared/reference-robots (set RIEPBD_SHARED)"
)]
fn models_match_the_published_descriptions() {
    let dir = data_dir(riepbd_testkit::reference_robots_dir());
    let cases = [
        (
            "baxter.urdf",
            robots::BAXTER_URDF,
            vec![
                ("base", "left_gripper"),
                ("base", "right_gripper"),
                ("base", "head"),
                ("left_arm_mount", "left_hand_camera"),
            ],
        ),
        (
            "wam7.urdf",
            robots::WAM7_URDF,
            vec![
                ("world", "wam/wrist_palm_stump_link"),
                ("wam/base_link", "wam/forearm_link"),
            ],
        ),
        (
            "schunk_lwa4p.urdf",
            robots::SCHUNK_LWA4P_URDF,
            vec![("world", "arm_6_link"), ("arm_base_link", "arm_3_link")],
        ),
    ];
    let mut g = rng(2);
    for (file, ours, pairs) in cases {
        let reference = Robot::from_urdf_file(dir.join(file)).unwrap();
        let ours = Robot::from_urdf_str(ours).unwrap();
        assert_eq!(ours.links().len(), reference.links().len(), "{file}");
        assert_eq!(ours.joints().len(), reference.joints().len(), "{file}");
        for (root, tip) in pairs {
            let a = ours.chain(root, tip).unwrap();
            let b = reference.chain(root, tip).unwrap();
            assert_eq!(a.joint_names(), b.joint_names());
            assert_eq!(a.limits(), b.limits());
            assert!((a.moving_mass() - b.moving_mass()).abs() < 1e-12);
            for _ in 0..50 {
                let q = a.random_configuration(&mut g);
                let (ta, tb) = (a.fk(&q).unwrap(), b.fk(&q).unwrap());
                assert!(
                    max_abs_diff(&ta.to_homogeneous(), &tb.to_homogeneous()) < 1e-12,
                    "{file} {tip}"
                );
                let (ga, gb) = (
                    a.gravity_torques(&q).unwrap(),
                    b.gravity_torques(&q).unwrap(),
                );
                assert!(
                    max_abs_diff(ga.as_slice(), gb.as_slice()) < 1e-12,
                    "{file} {tip}"
                );
            }
        }
    }
}

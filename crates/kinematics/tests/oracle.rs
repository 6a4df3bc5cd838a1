//! The project's models against pinocchio 4.1.0 (an independent rigid-body
//! library: its own URDF parser, FK, frame Jacobian and RNEA gravity), from
//! the numbers `tests/data/pinocchio_oracle.py` wrote.

mod common;

use common::max_abs_diff;
use riepbd_kinematics::{Robot, robots};
use serde_json::Value;

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn fk_jacobian_and_gravity_match_pinocchio() {
    let oracle: Value = serde_json::from_str(include_str!("data/pinocchio_oracle.json")).unwrap();
    let g = numbers(&oracle["gravity"]);
    let mut worst = [0.0_f64; 3];
    for case in oracle["cases"].as_array().unwrap() {
        let source = match case["file"].as_str().unwrap() {
            "baxter.urdf" => robots::BAXTER_URDF,
            "wam7.urdf" => robots::WAM7_URDF,
            _ => robots::SCHUNK_LWA4P_URDF,
        };
        let robot = Robot::from_urdf_str(source).unwrap();
        let chain = robot
            .chain(
                case["root"].as_str().unwrap(),
                case["tip"].as_str().unwrap(),
            )
            .unwrap()
            .with_gravity([g[0], g[1], g[2]])
            .unwrap();
        let joints: Vec<String> = case["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap().to_string())
            .collect();
        assert_eq!(chain.joint_names(), &joints[..]);
        for s in case["samples"].as_array().unwrap() {
            let q = numbers(&s["q"]);
            let t = chain.fk(&q).unwrap();
            let fk_err = max_abs_diff(&t.translation, &numbers(&s["translation"])).max(
                max_abs_diff(&t.rotation, &numbers(&s["rotation_row_major"])),
            );
            let j = chain.jacobian(&q).unwrap();
            let j_err = max_abs_diff(j.as_row_major(), &numbers(&s["jacobian_row_major"]));
            let tau = chain.gravity_torques(&q).unwrap();
            let g_err = max_abs_diff(tau.as_slice(), &numbers(&s["gravity"]));
            assert!(fk_err < 1e-12, "{}: FK {fk_err:e}", chain.tip());
            assert!(j_err < 1e-12, "{}: Jacobian {j_err:e}", chain.tip());
            assert!(g_err < 1e-10, "{}: gravity {g_err:e}", chain.tip());
            worst = [
                worst[0].max(fk_err),
                worst[1].max(j_err),
                worst[2].max(g_err),
            ];
        }
    }
    println!(
        "against pinocchio: FK {:.1e}, Jacobian {:.1e}, gravity {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

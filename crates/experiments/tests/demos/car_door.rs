//! The car-door demo (thesis §B.1.3): the BIC curve and its minimum, the IK
//! tracking of the GMR trajectory and the joint velocities before and after
//! re-timing, recomputed from the stored joint trajectory.

use crate::support::{QuickRun, floats, metric, run_quick};
use riepbd_kinematics::robots;

#[test]
fn car_door_selects_k_by_bic_tracks_the_pose_and_respects_velocity_limits() {
    let QuickRun {
        report,
        json,
        dir: folder,
        ..
    } = run_quick("car-door");
    let m = |name: &str| metric(&report, name);
    let d = &json["details"];

    // the chosen K is the minimum of the BIC curve, and not at its ends
    let ks = floats(&d["bic_curve"]["k"]);
    let bic = floats(&d["bic_curve"]["bic"]);
    let (imin, _) = bic
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    assert_eq!(ks[imin], m("chosen_k"));
    assert!(
        imin > 0 && imin + 1 < ks.len(),
        "BIC minimum at K = {}",
        ks[imin]
    );

    // the weighted IK reaches every GMR pose
    assert_eq!(d["ik"]["all_converged"], serde_json::Value::Bool(true));
    assert!(
        m("ik_position_error") < 1e-3,
        "{} mm",
        m("ik_position_error")
    );
    assert!(m("ik_orientation_error") < 1e-3);

    // joint velocities from the stored trajectory, by central differences on
    // the re-timed clock: within the URDF limits; on the demonstrated 1 s
    // clock they were not
    let q: Vec<Vec<f64>> = d["joint_trajectory"]
        .as_array()
        .unwrap()
        .iter()
        .map(floats)
        .collect();
    let times = floats(&d["retimed_times"]);
    let chain = robots::chain("lwa4p").unwrap();
    let limits: Vec<f64> = chain.limits().iter().map(|l| l.velocity).collect();
    assert_eq!(floats(&d["velocity_limits"]), limits);
    let central = |clock: &[f64]| {
        (1..q.len() - 1)
            .flat_map(|k| {
                let dt = clock[k + 1] - clock[k - 1];
                (0..limits.len()).map(move |i| (i, k, dt))
            })
            .map(|(i, k, dt)| ((q[k + 1][i] - q[k - 1][i]) / dt).abs() / limits[i])
            .fold(0.0, f64::max)
    };
    let n = q.len();
    let demonstrated: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    assert!(central(&times) <= 1.0 + 1e-12, "{}", central(&times));
    assert!(central(&demonstrated) > 1.0, "{}", central(&demonstrated));
    assert!(m("max_velocity_ratio_before") > 1.0);
    assert!(m("max_velocity_ratio_after") <= 1.0 + 1e-12);
    assert!(m("retimed_duration") > 1.0);
    assert!((times[n - 1] - m("retimed_duration")).abs() < 1e-12);
    // continuity: no branch switch of the IK between neighbouring samples
    for w in q.windows(2) {
        let jump = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(jump < 0.1, "joint jump {jump}");
    }
    for fig in ["bic", "model", "reproduction", "joint-velocities"] {
        assert!(folder.join(format!("{fig}.svg")).is_file(), "{fig}");
    }
    std::fs::remove_dir_all(folder.parent().unwrap()).unwrap();
}

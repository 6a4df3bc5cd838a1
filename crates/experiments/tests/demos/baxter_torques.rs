//! The baxter-torques demo: the skill is tracked, IK follows it and the
//! torques of eq. (3.10) respect Baxter's effort limits.

use crate::support::{QuickRun, metric, run_quick};

#[test]
fn baxter_follows_the_skill_within_its_effort_limits() {
    let QuickRun {
        report, dir, json, ..
    } = run_quick("baxter-torques");
    assert!(dir.join("baxter-torques.svg").is_file());
    // The tracking LQR pulls the hands from 3 cm off onto the GMR means.
    let settled = metric(&report, "tracking_position_rms_settled");
    assert!(settled < 0.03, "settled RMS {settled}");
    assert!(metric(&report, "tracking_orientation_max") < 0.5);
    // IK reaches the simulated hand poses.
    assert!(metric(&report, "ik_position_error_max") < 1e-4);
    // Eq. (3.10) within the URDF limits, and holding two arms up needs
    // torque (gravity is part of τ).
    let ratio = metric(&report, "effort_ratio_max");
    assert!(ratio > 0.0 && ratio < 1.0, "effort ratio {ratio}");
    assert!(metric(&report, "peak_torque") > 1.0);
    let limits = json["details"]["effort_limits"].as_array().unwrap();
    assert_eq!(limits.len(), 14);
    let torques = json["details"]["torques"]["tau"].as_array().unwrap();
    assert!(!torques.is_empty());
    assert!(torques.iter().all(|r| r.as_array().unwrap().len() == 14));
}

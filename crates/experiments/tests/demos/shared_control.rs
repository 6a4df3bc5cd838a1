//! The shared-control demo (thesis ch. 5): authority inside and outside the
//! task area, the SSC level of automation far from the cap against its closed
//! form, and the alignment with and without assistance.

use crate::support::{QuickRun, metric, run_quick};

#[test]
fn shared_control_gives_authority_in_the_task_area_and_aligns_the_tool() {
    let QuickRun {
        report,
        json,
        dir: folder,
        ..
    } = run_quick("shared-control");
    let m = |name: &str| metric(&report, name);
    // the assistance governs inside the manipulation zone and gives way outside
    assert!(
        m("ssc_authority_inside") > 0.7,
        "{}",
        m("ssc_authority_inside")
    );
    assert!(
        m("hsc_authority_inside") > 0.6,
        "{}",
        m("hsc_authority_inside")
    );
    assert!(m("ssc_authority_outside") < 0.15);
    assert!(m("hsc_authority_outside") < 0.15);
    assert!(m("ssc_authority_inside") > 5.0 * m("ssc_authority_outside"));
    assert!(m("hsc_authority_inside") > 5.0 * m("hsc_authority_outside"));
    // far from the cap only the variant answers: W_A = (Λ_A + Λ_H)⁻¹ Λ_A with
    // Σ_A = 10 I and Σ_H = diag(0.5, 0.5, 0.001)
    let closed = [0.5, 0.5, 0.001]
        .iter()
        .map(|s: &f64| s / (s + 10.0))
        .sum::<f64>()
        / 3.0;
    assert!(
        (m("ssc_level_far") - closed).abs() < 1e-6,
        "{}",
        m("ssc_level_far")
    );
    // assistance corrects the operator's 7–11° tilt while grasping
    assert!(m("tilt_manual") > 6.0 && m("tilt_manual") < 12.0);
    assert!(m("tilt_ssc") < 0.15 * m("tilt_manual"), "{}", m("tilt_ssc"));
    assert!(m("tilt_hsc") < 0.3 * m("tilt_manual"), "{}", m("tilt_hsc"));

    let details = &json["details"];
    // this module's loop and the library's teleoperation agree
    assert!(
        details["max_authority_mismatch_with_library"]
            .as_f64()
            .unwrap()
            < 1e-9
    );
    // SSC leaves the unlocking axis to the operator in proportion to
    // Σ_A,zz / (Σ_A,zz + Σ_H,zz)
    let share = details["ssc_operator_share_unlock_axis"].as_f64().unwrap();
    for t in details["trials"].as_array().unwrap() {
        let executed = t["unlock_ssc_deg"].as_f64().unwrap();
        let commanded = t["unlock_manual_deg"].as_f64().unwrap();
        assert!(commanded < -5.0, "{commanded}");
        assert!(
            (executed / commanded - share).abs() < 0.15,
            "SSC executes {executed}° of {commanded}°, share {share}"
        );
    }
    assert_eq!(
        json["metrics"].as_array().unwrap().len(),
        report.metrics.len()
    );
    for fig in ["authority.svg", "trajectories.svg"] {
        assert!(folder.join(fig).is_file(), "{fig}");
    }
    std::fs::remove_dir_all(folder.parent().unwrap()).unwrap();
}

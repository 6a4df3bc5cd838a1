//! The synergy-lqr demo against the thesis's claims for §3.4 (Figs. 3.4–3.5)
//! and the sampled linear system.

use crate::support::{QuickRun, metric, run_quick};

#[test]
fn synergies_spectra_step_response_and_torques() {
    let QuickRun {
        report, dir, json, ..
    } = run_quick("synergy-lqr");
    for stem in ["correlations", "spectra", "step-response"] {
        assert!(dir.join(format!("{stem}.svg")).is_file(), "{stem}.svg");
    }
    // Fig. 3.5: a planar translation has two synergies; the coupled
    // translation/rotation has one Riemannian synergy but more Euclidean ones.
    assert_eq!(metric(&report, "translation_riemannian_synergies"), 2.0);
    assert_eq!(metric(&report, "coupled_riemannian_synergies"), 1.0);
    assert!(
        metric(&report, "coupled_euclidean_synergies")
            > metric(&report, "coupled_riemannian_synergies")
    );
    // The circular motion of ii) needs more than one linear synergy.
    assert!(metric(&report, "rotation_riemannian_synergies") >= 2.0);
    let spectra = &json["details"]["coupled_spectra"];
    assert_eq!(spectra["riemannian"].as_array().unwrap().len(), 12);
    assert_eq!(spectra["euclidean"].as_array().unwrap().len(), 14);

    // Fig. 3.4: the manifold closed loop follows the sampled linear system
    // (3.2) and settles.
    assert!(metric(&report, "step_manifold_vs_linear") < 1e-3);
    assert!(metric(&report, "step_final_error") < 0.05);
    assert!(metric(&report, "step_settling_time") < 0.5);
    // Eq. (3.10) on the WAMs: IK follows the hands and the torques stay
    // within the URDF effort limits.
    assert!(metric(&report, "wam_ik_error") < 1e-4);
    let ratio = metric(&report, "wam_effort_ratio");
    assert!(ratio > 0.0 && ratio < 1.0, "effort ratio {ratio}");
}

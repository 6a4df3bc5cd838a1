//! The bimanual-pouring demo against the thesis's claims for §2.6 (Fig. 2.16).

use crate::support::{QuickRun, metric, run_quick};

#[test]
fn pouring_cross_validation_matches_the_thesis_statistics() {
    let QuickRun {
        report, dir, json, ..
    } = run_quick("bimanual-pouring");
    assert!(dir.join("pouring.svg").is_file());
    // Quick runs every 11th of the C(12, 8) = 495 splits.
    assert_eq!(metric(&report, "cv_splits"), 45.0);
    let splits = json["details"]["cv_splits"].as_array().unwrap();
    assert_eq!(splits.len(), 45);
    assert!(
        splits
            .iter()
            .all(|s| s["train"].as_array().unwrap().len() == 8)
    );
    let locations = json["details"]["cv_locations"].as_array().unwrap();
    assert_eq!(
        locations.len(),
        12,
        "2 demonstrations at each of 6 locations"
    );

    let median = metric(&report, "cv_median_rotation_error");
    let oracle = metric(&report, "oracle_rotation_error");
    // No predictor beats the orientation noise; the thesis reports a median
    // of about 0.15 rad.
    assert!(median > oracle, "median {median} vs noise floor {oracle}");
    assert!((0.08..0.3).contains(&median), "median {median}");
    assert!(metric(&report, "cv_iqr_rotation_error") < median);
    // Its outliers come from workspace areas the training set never saw.
    assert!(
        metric(&report, "cv_median_unseen_location") > metric(&report, "cv_median_seen_locations")
    );
    assert!(metric(&report, "cv_max_rotation_error") > 1.5 * median);
    // The correlation matrix is a correlation matrix.
    let corr: Vec<f64> = json["details"]["model_correlation"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(corr.len(), 144);
    assert!((0..12).all(|i| (corr[i * 13] - 1.0).abs() < 1e-9));
    assert!(corr.iter().all(|c| c.abs() <= 1.0 + 1e-9));
}

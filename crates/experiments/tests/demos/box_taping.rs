//! The box-taping demo (thesis §B.2) in a quick run: reproduction on a
//! demonstrated and an unseen box with the affine box frame of eq. B.2.

use crate::support::{QuickRun, run_quick};

#[test]
fn the_tape_follows_the_seam_on_seen_and_unseen_boxes() {
    let QuickRun {
        metrics: m, json, ..
    } = run_quick("box-taping");
    // The boxes are 0.16–0.40 m; the tape stays within a centimetre of the
    // seam and the edges on both (Fig. B.14).
    assert!(
        m["tape_path_error_seen"] < 0.01,
        "{}",
        m["tape_path_error_seen"]
    );
    assert!(
        m["tape_path_error_unseen"] < 0.01,
        "{}",
        m["tape_path_error_unseen"]
    );
    assert!(m["tape_endpoint_error_seen"] < 0.03);
    assert!(m["tape_endpoint_error_unseen"] < 0.03);
    let r = json["details"]["reproductions"].as_array().unwrap();
    assert_eq!(r.len(), 2);
}

//! The pick-and-place demo (thesis §B.1.3) in a quick run: the spurious z
//! dip of the Gaussian product and its removal by shrinkage (eq. B.1).

use crate::support::{QuickRun, run_quick};

#[test]
fn shrinkage_removes_the_spurious_z_dip() {
    let QuickRun {
        report, metrics: m, ..
    } = run_quick("pick-and-place");
    let (plain, shrunk) = (m["z_dip_plain"], m["z_dip_shrunk"]);
    // Without shrinkage the product leaves the interval of the frame views
    // in z by a visible amount (Fig. B.10a) …
    assert!(plain > 0.002, "{plain}");
    // … which λ = 0.2 damps (Fig. B.11a; here by a third to a half, not
    // to nothing).
    assert!(shrunk < plain, "{shrunk} vs {plain}");
    assert_eq!(report.figures.len(), 3);
}

//! The letters demo (thesis §4.4.1) in a quick run: synthesis under Table
//! 4.4, context inference and classification, and the errors on bad data.
//! Its run on the shared real letters is in `crates/conformance/tests/shared_data`.

use crate::support::{QuickRun, fresh_dir, quick, run_quick};
use riepbd_experiments::{ExperimentError, run_demo};

#[test]
fn synthesis_inference_and_classification_reproduce() {
    let QuickRun {
        metrics: m, json, ..
    } = run_quick("letters");
    for kind in ["rigid", "affine"] {
        for h in 1..=4 {
            let e = m[&format!("synthesis_error_{kind}_h{h}")];
            // GMR reproduces the transformed letter (Fig. 4.5): within 5 %
            // of its size, the bound of the tpgmm tests on the real letters.
            assert!(e < 0.05, "{kind} H{h}: {e}");
        }
    }
    // Contextualisation commutes with GMR for affine maps of R^n: synthesis
    // in T is T(synthesis in I) to rounding.
    assert!(m["synthesis_equivariance_error"] < 1e-9);
    // Maximum likelihood from 8 rotations recovers every rigid context.
    assert_eq!(m["inference_success_multistart"], 1.0);
    // The thesis's single identity start does not always (§4.4.1: 3 of 6
    // letters fully); it is never better than eight starts.
    assert!(m["inference_success_thesis"] <= m["inference_success_multistart"]);
    // Classification of moved held-out demonstrations: all correct (Fig. 4.8).
    assert_eq!(m["classification_accuracy"], 1.0);
    let confusion = json["details"]["classification_confusion"]
        .as_array()
        .unwrap();
    assert_eq!(confusion.len(), 3, "three letters in a quick run");
}

#[test]
fn bad_letter_files_are_errors_naming_the_file() {
    let dir = fresh_dir("letters-bad");
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    let mut opts = quick(&dir);
    opts.data = Some(data.clone());
    // An empty folder.
    let e = run_demo("letters", &opts).unwrap_err();
    assert!(matches!(e, ExperimentError::Data(_)), "{e}");
    assert!(e.to_string().contains("no letter files"), "{e}");
    // A field that is not a number: file, line and column.
    let bad = data.join("A.csv");
    std::fs::write(&bad, "demo,t,x,y\n0,0.0,1.0,2.0\n0,0.1,abc,2.0\n").unwrap();
    let e = run_demo("letters", &opts).unwrap_err().to_string();
    assert!(e.contains("A.csv:3:3") && e.contains("abc"), "{e}");
    // A missing column.
    std::fs::write(&bad, "demo,t,x\n0,0.0,1.0\n").unwrap();
    let e = run_demo("letters", &opts).unwrap_err().to_string();
    assert!(e.contains("A.csv") && e.contains("`y`"), "{e}");
    // Time that does not increase.
    std::fs::write(&bad, "demo,t,x,y\n0,0.0,1.0,2.0\n0,0.0,1.5,2.0\n").unwrap();
    let e = run_demo("letters", &opts).unwrap_err();
    assert!(matches!(e, ExperimentError::Data(_)), "{e}");
    assert!(e.to_string().contains("A.csv:3"), "{e}");
    // Too few demonstrations.
    let rows: String = (0..20)
        .map(|i| format!("0,{},{i},1\n", f64::from(i) / 20.0))
        .collect();
    std::fs::write(&bad, format!("demo,t,x,y\n{rows}")).unwrap();
    let e = run_demo("letters", &opts).unwrap_err();
    assert!(matches!(e, ExperimentError::Data(_)), "{e}");
    assert!(e.to_string().contains("A.csv"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

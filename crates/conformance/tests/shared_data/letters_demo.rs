//! The letters demo of riepbd-experiments (thesis §4.4.1) in a quick run on
//! the shared real letters instead of its embedded synthetic ones.

use riepbd_experiments::{Options, run_demo};

use crate::data_dir;

#[test]
#[cfg_attr(
    not(shared_letters),
    ignore = "needs ../shared/data/letters (set RIEPBD_SHARED)"
)]
fn the_letters_demo_reproduces_on_the_shared_data_set() {
    let data = data_dir(riepbd_testkit::letters_dir());
    let out =
        std::env::temp_dir().join(format!("riepbd-conformance-letters-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let mut opts = Options::quick(&out);
    opts.progress = false;
    opts.verbose = false;
    opts.data = Some(data);
    let report = run_demo("letters", &opts).unwrap();
    let m = |name: &str| {
        report
            .metrics
            .iter()
            .find(|x| x.name == name)
            .map(|x| x.value)
            .unwrap_or_else(|| panic!("metric {name} reported"))
    };
    assert!(m("synthesis_error_affine_h1") < 0.05);
    assert_eq!(m("inference_success_multistart"), 1.0);
    assert_eq!(m("classification_accuracy"), 1.0);
    std::fs::remove_dir_all(&out).unwrap();
}

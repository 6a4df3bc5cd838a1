//! Runs a demo quickly into a fresh temporary folder and reads its report.
#![allow(dead_code, unreachable_pub)]

use std::path::PathBuf;

use riepbd_experiments::{Options, Report, run_demo};

/// A quick, silent run of `name`: its report, its folder and the parsed
/// report.json (checked to list the same metrics and every figure on disk).
pub fn run_quick(name: &str) -> (Report, PathBuf, serde_json::Value) {
    let out = std::env::temp_dir().join(format!("riepbd-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let opts = Options {
        quick: true,
        progress: false,
        verbose: false,
        ..Options::quick(&out)
    };
    let report = run_demo(name, &opts).expect("the demo runs");
    let dir = out.join(name);
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json exists");
    let json: serde_json::Value = serde_json::from_str(&text).expect("report.json parses");
    let metrics = json["metrics"].as_array().expect("metrics array");
    assert_eq!(metrics.len(), report.metrics.len());
    for figure in &report.figures {
        assert!(dir.join(figure).is_file(), "figure {figure} written");
    }
    (report, dir, json)
}

/// The value of metric `name`.
pub fn metric(report: &Report, name: &str) -> f64 {
    report
        .metrics
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("metric {name} reported"))
        .value
}

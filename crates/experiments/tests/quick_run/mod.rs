//! Runs a demo quickly into a fresh temporary folder (shared by the demo tests).
#![allow(dead_code, unreachable_pub)]

use std::path::PathBuf;

use riepbd_experiments::{Options, Report, run_demo};

/// A quick run of demo `name`: its report, the parsed report.json and its folder.
pub fn run_quick(name: &str) -> (Report, serde_json::Value, PathBuf) {
    let dir = std::env::temp_dir().join(format!("riepbd-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = Options {
        quick: true,
        progress: false,
        verbose: false,
        ..Options::quick(&dir)
    };
    let report = run_demo(name, &opts).unwrap();
    let folder = dir.join(name);
    let text = std::fs::read_to_string(folder.join("report.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        json["metrics"].as_array().unwrap().len(),
        report.metrics.len()
    );
    (report, json, folder)
}

/// The value of the headline metric `name`.
pub fn metric(report: &Report, name: &str) -> f64 {
    report
        .metrics
        .iter()
        .find(|x| x.name == name)
        .unwrap_or_else(|| panic!("metric {name}"))
        .value
}

/// A JSON array of numbers.
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

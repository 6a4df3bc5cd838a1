//! Running a TP-GMM demo in a quick run into a fresh folder and reading
//! back what it wrote (shared by the letters, peg-in-hole, pick-and-place
//! and box-taping tests).
#![allow(dead_code, unreachable_pub)]

use std::collections::HashMap;
use std::path::PathBuf;

use riepbd_experiments::{Options, Report, run_demo};

/// A fresh, empty folder for demo `name`.
pub fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("riepbd-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Quick options writing into `dir`, silent.
pub fn quick(dir: &std::path::Path) -> Options {
    Options {
        quick: true,
        progress: false,
        verbose: false,
        ..Options::quick(dir)
    }
}

/// Runs demo `name` quick, checks that its figures and report.json were
/// written and that the report parses with its metrics, and returns the
/// report, the metrics by name and the parsed report.json.
pub fn run_quick(name: &str) -> (Report, HashMap<String, f64>, serde_json::Value) {
    let dir = fresh_dir(name);
    let report = run_demo(name, &quick(&dir)).unwrap();
    let out = dir.join(name);
    assert!(!report.figures.is_empty(), "{name} draws figures");
    for f in &report.figures {
        let text = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(text.starts_with("<svg"), "{f} is an SVG");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let metrics: HashMap<String, f64> = json["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["name"].as_str().unwrap().to_string(),
                m["value"].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect();
    assert_eq!(
        metrics.len(),
        report.metrics.len(),
        "report.json lists every metric"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    (report, metrics, json)
}

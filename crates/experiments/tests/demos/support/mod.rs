//! Shared by the demo tests: a quick, silent run of a demo into a fresh
//! folder, with what it wrote read back and checked.
#![allow(dead_code, unreachable_pub)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use riepbd_experiments::{Options, Report, run_demo};

/// A fresh, empty folder for `name`.
pub fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("riepbd-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Quick options writing into `dir`, without progress bars or printing.
pub fn quick(dir: &Path) -> Options {
    Options::quick(dir).progress(false).verbose(false)
}

/// What a quick run produced.
pub struct QuickRun {
    /// The report returned.
    pub report: Report,
    /// report.json as written.
    pub json: serde_json::Value,
    /// The metrics of report.json by name.
    pub metrics: HashMap<String, f64>,
    /// The demo's folder (figures and report.json).
    pub dir: PathBuf,
}

/// Runs demo `name` quick and checks that every figure is an SVG file on
/// disk and that report.json parses and lists every metric.
pub fn run_quick(name: &str) -> QuickRun {
    let out = fresh_dir(name);
    let report = run_demo(name, &quick(&out)).expect("the demo runs");
    let dir = out.join(name);
    assert!(!report.figures.is_empty(), "{name} draws figures");
    for f in &report.figures {
        let text = std::fs::read_to_string(dir.join(f)).expect("the figure is written");
        assert!(text.starts_with("<svg"), "{f} is an SVG");
    }
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json exists");
    let json: serde_json::Value = serde_json::from_str(&text).expect("report.json parses");
    let metrics: HashMap<String, f64> = json["metrics"]
        .as_array()
        .expect("a metrics array")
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
    QuickRun {
        report,
        json,
        metrics,
        dir,
    }
}

/// The value of metric `name` of `report`.
pub fn metric(report: &Report, name: &str) -> f64 {
    report
        .metrics
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("metric {name} reported"))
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

//! What an experiment reports: headline metrics, figures and details, written
//! as `report.json` beside the figures.

use serde::Serialize;

/// One headline number of an experiment.
#[derive(Debug, Clone, Serialize)]
pub struct Metric {
    /// Short machine-friendly name, e.g. `median_rotation_error`.
    pub name: String,
    /// The value.
    pub value: f64,
    /// Its unit (`rad`, `m`, `%`, `s`, `` for a plain number).
    pub unit: String,
    /// One sentence saying what was measured.
    pub description: String,
}

/// The `report.json` of one run of one experiment.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The demo's name.
    pub demo: String,
    /// What the demo reruns (thesis section or figure).
    pub summary: String,
    /// Whether this was a `--quick` run.
    pub quick: bool,
    /// The seed of the synthetic data.
    pub seed: u64,
    /// Wall-clock seconds the run took.
    pub seconds: f64,
    /// Headline metrics, in the order they were measured.
    pub metrics: Vec<Metric>,
    /// Files of the figures written, relative to the report.
    pub figures: Vec<String>,
    /// Further numbers (tables, per-case results), free-form.
    pub details: serde_json::Map<String, serde_json::Value>,
}

impl Report {
    /// The metric called `name`, if measured.
    #[must_use]
    pub fn metric(&self, name: &str) -> Option<&Metric> {
        self.metrics.iter().find(|m| m.name == name)
    }
}

//! `riepbd manifolds`: the registry of this build, each entry loaded from JSON.

use anyhow::{Context, Result};
use riepbd::manifold::Manifold;

pub(crate) fn run() -> Result<()> {
    println!(
        "{:<12} {:<22} {:>4} {:>7}  wire form",
        "name", "label", "dim", "ambient"
    );
    for (name, json) in riepbd::builtin_manifolds() {
        let m: Box<dyn Manifold> = serde_json::from_str(&json)
            .with_context(|| format!("the built-in manifold `{name}` does not load from {json}"))?;
        println!(
            "{name:<12} {:<22} {:>4} {:>7}  {json}",
            m.label(),
            m.dim(),
            m.ambient_dim()
        );
    }
    Ok(())
}

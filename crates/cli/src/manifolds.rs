//! `riepbd manifolds`: the manifolds this program links, by their spec tokens,
//! each built, serialised and loaded back from its JSON wire form.

use anyhow::{Context, Result};
use riepbd::manifold::{Manifold, spec};

pub(crate) fn run() -> Result<()> {
    println!(
        "{:<7} {:<8} {:<16} {:>4} {:>7}  wire form / about",
        "token", "example", "label", "dim", "ambient"
    );
    for token in spec::tokens() {
        let example = token.example();
        let m = spec::parse(&example)?;
        let json = serde_json::to_string(&*m)
            .with_context(|| format!("`{example}` does not serialise"))?;
        let back: Box<dyn Manifold> = serde_json::from_str(&json)
            .with_context(|| format!("`{example}` does not load back from {json}"))?;
        anyhow::ensure!(
            *back == *m,
            "`{example}` loads back from {json} as another manifold"
        );
        println!(
            "{:<7} {example:<8} {:<16} {:>4} {:>7}  {json}  ({})",
            token.display_name(),
            m.label(),
            m.dim(),
            m.ambient_dim(),
            token.about()
        );
    }
    Ok(())
}

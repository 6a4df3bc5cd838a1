//! `riepbd inspect MODEL.json`: a readable summary of a model file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;
use riepbd::stats::Gmm;

use riepbd::io::model_file::{Model, ModelFile};

#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// A model written by `riepbd fit` or `riepbd tp fit`.
    model: PathBuf,
}

fn numbers(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", parts.join(", "))
}

/// Priors, means and standard deviations (square roots of the covariance
/// diagonal, in tangent coordinates) of each component.
fn components(out: &mut String, gmm: &Gmm, indent: &str) {
    let d = gmm.manifold().dim();
    for (k, (prior, g)) in gmm.priors().iter().zip(gmm.components()).enumerate() {
        let sd: Vec<f64> = (0..d).map(|i| g.cov()[i * d + i].sqrt()).collect();
        let _ = writeln!(
            out,
            "{indent}component {k}: prior {prior:.4}\n{indent}  mean {}\n{indent}  std  {}",
            numbers(g.mean()),
            numbers(&sd)
        );
    }
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let file = ModelFile::read(&args.model)?;
    print!("{}", summary(&file, &args.model));
    Ok(())
}

/// The summary of `file`, read from `path`.
pub(crate) fn summary(file: &ModelFile, path: &Path) -> String {
    let mut out = String::new();
    let f = &file.fit;
    let _ = writeln!(out, "{}", path.display());
    match &file.model {
        Model::Gmm(gmm) => {
            let m = gmm.manifold();
            let _ = writeln!(
                out,
                "GMM on {} (spec {}, dim {}, {} numbers per point)\ncolumns: {}",
                m.label(),
                file.spec,
                m.dim(),
                m.ambient_dim(),
                file.columns.join(",")
            );
            let _ = writeln!(
                out,
                "K = {}, {} free parameters",
                gmm.len(),
                gmm.parameter_count()
            );
            write_fit(&mut out, f);
            components(&mut out, gmm, "");
        }
        Model::TpGmm(model) => {
            let task = model.task();
            let roles: Vec<String> = task
                .product()
                .parts()
                .iter()
                .zip(task.roles())
                .map(|(p, r)| format!("{} ({})", p.label(), r.name()))
                .collect();
            let _ = writeln!(
                out,
                "TP-GMM ({:?}) on {} (spec {})\nparts: {}\ncolumns: {}",
                model.kind(),
                task.manifold().label(),
                file.spec,
                roles.join(", "),
                file.columns.join(",")
            );
            let _ = writeln!(
                out,
                "K = {}, P = {} frame(s)",
                model.len(),
                model.frame_count()
            );
            write_fit(&mut out, f);
            let inv = model.invariance();
            let most = inv.most_invariant_frame();
            let _ = writeln!(
                out,
                "invariance (generalised variance of the frame-moved parts; small = the frame matters):"
            );
            for (k, v) in inv.variance.iter().enumerate() {
                let _ = writeln!(out, "  component {k}: {} -> frame {}", numbers(v), most[k]);
            }
            for p in 0..model.frame_count() {
                let _ = writeln!(out, "frame {p}:");
                components(&mut out, model.frame_model(p), "  ");
            }
        }
    }
    out
}

fn write_fit(out: &mut String, f: &riepbd::io::model_file::FitSummary) {
    let _ = writeln!(
        out,
        "fitted on {} ({} demonstrations, {} samples): average log-likelihood {:.4}, BIC {:.1}, {} EM iterations, converged {}",
        f.data, f.demonstrations, f.samples, f.log_likelihood, f.bic, f.iterations, f.converged
    );
}

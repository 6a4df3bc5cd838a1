//! `riepbd demo <name>|all`: the thesis experiments of
//! [`riepbd_experiments`].

use std::path::PathBuf;

use anyhow::{Context, Result};
use riepbd_experiments::{self as experiments, DEMOS, Options};

#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The experiment, or `all` for every one in thesis order; `list` names them.
    name: String,
    /// Folder the figures and reports are written into (one sub-folder per demo).
    #[arg(long, default_value = "riepbd-demos")]
    out: PathBuf,
    /// CI-sized runs (fewer samples, folds and restarts).
    #[arg(long)]
    quick: bool,
    /// Real data for demos that take it (a folder of letter CSVs for `letters`).
    #[arg(long)]
    data: Option<PathBuf>,
    /// Seed of the synthetic data.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Also write PNG figures (needs a TrueType font, see RIEPBD_FONT).
    #[arg(long)]
    png: bool,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    if args.name == "list" {
        for d in DEMOS {
            println!("{:<18} {}", d.name, d.summary);
        }
        return Ok(());
    }
    let opts = if args.quick {
        Options::quick(&args.out)
    } else {
        Options::new(&args.out)
    }
    .data(args.data.clone())
    .seed(args.seed)
    .png(args.png)
    .progress(true)
    .verbose(true);
    let names: Vec<&str> = if args.name == "all" {
        DEMOS.iter().map(|d| d.name).collect()
    } else {
        vec![experiments::find(&args.name)?.name]
    };
    let started = std::time::Instant::now();
    for name in &names {
        let report =
            experiments::run_demo(name, &opts).with_context(|| format!("demo `{name}` failed"))?;
        println!(
            "{name}: {} figures and report.json in {} ({:.1} s)",
            report.figures.len(),
            opts.out.join(name).display(),
            report.seconds
        );
    }
    if names.len() > 1 {
        println!(
            "{} demos in {:.1} s",
            names.len(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

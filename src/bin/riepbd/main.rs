//! The `riepbd` command line.

use anyhow::Result;
use clap::{Parser, Subcommand};

mod demo;
mod manifolds;

/// Programming by demonstration on Riemannian manifolds.
#[derive(Debug, Parser)]
#[command(name = "riepbd", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the geometry demo on the embedded pouring demonstrations.
    Demo,
    /// List the manifolds this build registers and check each loads from JSON.
    Manifolds,
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Demo => demo::run(),
        Command::Manifolds => manifolds::run(),
    }
}

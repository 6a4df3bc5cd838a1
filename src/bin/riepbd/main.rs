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
    /// Run a thesis experiment (or `all`) on embedded, seeded synthetic data;
    /// writes SVG figures and report.json into DIR/<name>/.
    Demo(demo::Args),
    /// List the manifolds this build registers and check each loads from JSON.
    Manifolds,
}

fn main() -> std::process::ExitCode {
    let result = match Cli::parse().command {
        Command::Demo(args) => demo::run(&args),
        Command::Manifolds => manifolds::run(),
    };
    report(result)
}

/// Prints an error with its chain of causes and turns it into the exit code.
fn report(result: Result<()>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}

#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

use anyhow::Result;
use clap::{Parser, Subcommand};

mod demo;
mod gmm;
mod inspect;
mod located;
mod manifolds;
mod progress;
mod tp;

/// Rows read, computed and written at a time by the commands that stream
/// (`regress`, `tp synth`): their memory does not grow with the file.
const STREAM_CHUNK: usize = 8192;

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
    /// Fit a Riemannian GMM to a CSV file of demonstrations (EM, Alg. 2.1).
    Fit(gmm::FitArgs),
    /// Gaussian mixture regression from some parts of a GMM to the others.
    Regress(gmm::RegressArgs),
    /// Task-parameterized GMMs: fit, synth, infer, classify.
    #[command(subcommand)]
    Tp(tp::TpCommand),
    /// A readable summary of a model file.
    Inspect(inspect::Args),
    /// List the manifolds this build registers and check each loads from JSON.
    Manifolds,
}

/// Runs one invocation of the command line: `args` as from
/// [`std::env::args_os`], the program name first. Prints the outputs and any
/// error (with its causes) and returns the exit code: 0 on success, 2 for a
/// usage error, 1 for any other error.
pub fn run<I, T>(args: I) -> std::process::ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with exit code 0, usage errors to
            // stderr with exit code 2.
            let _ = e.print();
            return std::process::ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let result = match cli.command {
        Command::Demo(args) => demo::run(&args),
        Command::Fit(args) => gmm::fit(&args),
        Command::Regress(args) => gmm::regress(&args),
        Command::Tp(cmd) => tp::run(&cmd),
        Command::Inspect(args) => inspect::run(&args),
        Command::Manifolds => manifolds::run(),
    };
    report(result)
}

/// The summary `riepbd inspect` prints of a model file, from the file's
/// text, read and checked as every command reads a model file (format
/// version, model, spec and columns); `name` names the file in errors.
///
/// # Errors
/// What any command would report for that file.
pub fn inspect_model_text(text: &str, name: &std::path::Path) -> Result<String> {
    let file = riepbd::io::ModelFile::from_text(text, name)?;
    Ok(inspect::summary(&file, name))
}

/// Prints an error with its chain of causes and turns it into the exit code.
fn report(result: Result<()>) -> std::process::ExitCode {
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // Errors that name their cause in their own message (most of
            // ours do) would otherwise print it twice.
            let mut shown = e.to_string();
            eprintln!("error: {shown}");
            for cause in e.chain().skip(1) {
                let text = cause.to_string();
                if !shown.contains(&text) {
                    eprintln!("  caused by: {text}");
                    shown = text;
                }
            }
            std::process::ExitCode::FAILURE
        }
    }
}

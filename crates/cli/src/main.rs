//! The `riepbd` command line.

fn main() -> std::process::ExitCode {
    riepbd_cli::run(std::env::args_os())
}

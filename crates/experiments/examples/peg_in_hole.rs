//! The two-frame peg-in-hole experiment of thesis §4.4.2 (synthesis and inference at 1, 2, 3σ).
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("peg-in-hole")
}

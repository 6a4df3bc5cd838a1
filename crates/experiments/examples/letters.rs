//! The written-letters experiment of thesis §4.4.1 (modeling, synthesis, inference, classification).
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("letters")
}

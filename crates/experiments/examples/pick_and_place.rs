//! The pick-and-place experiment of thesis §B.1 (orientations in two frames, covariance shrinkage).
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("pick-and-place")
}

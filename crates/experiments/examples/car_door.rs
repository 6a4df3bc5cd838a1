//! The car-door task (thesis §B.1.3): BIC model selection, GMR in a new door pose, weighted IK on the Schunk LWA4P and re-timing.
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("car-door")
}

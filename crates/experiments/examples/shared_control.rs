//! Shared control (thesis ch. 5): SSC and HSC of the collimator-cap task in a simulated teleoperation.
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("shared-control")
}

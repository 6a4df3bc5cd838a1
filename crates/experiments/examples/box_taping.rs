//! The box-taping experiment of thesis §B.2 (affine box frame, reproduction on a seen and an unseen box).
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("box-taping")
}

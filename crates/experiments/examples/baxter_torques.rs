//! Thesis eq. (3.10) on Baxter: a bimanual GMR skill, tracking LQR, IK and joint torques.
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("baxter-torques")
}

//! Thesis §2.6 (Figs. 2.15–2.16): bimanual pouring with one Riemannian Gaussian and its cross-validation.
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("bimanual-pouring")
}

//! Thesis §3.4 (Figs. 3.3–3.5): bimanual synergies, their spectra and the Riemannian LQR on two WAMs.
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("synergy-lqr")
}

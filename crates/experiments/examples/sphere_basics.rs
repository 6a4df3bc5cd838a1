//! Thesis §2.1/§2.5/§2.7 (Figs. 2.2, 2.11, 2.17): means, products and conditioning on spheres.
fn main() -> std::process::ExitCode {
    riepbd_experiments::example_main("sphere-basics")
}

#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

mod baxter_torques;
mod bimanual_pouring;
mod box_taping;
mod car_door;
mod error;
mod letters;
mod motion_profiles;
mod peg_in_hole;
mod pick_and_place;
pub mod plot;
mod report;
mod shared_control;
mod sphere_basics;
mod synergy_lqr;
mod task_torques;
mod tp_common;

pub use error::{ExperimentError, Result};
pub use report::{Metric, Report};

/// How to run a demo: [`Options::new`] or [`Options::quick`], then a setter
/// per field (`quick` is set by the constructor).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Options {
    /// The folder the demo writes `<name>/` into.
    pub out: PathBuf,
    /// Small sizes (fewer samples, folds and restarts), for CI.
    pub quick: bool,
    /// Real data to use instead of the embedded synthetic data, where the
    /// demo takes any (e.g. a folder of letter CSVs for `letters`).
    pub data: Option<PathBuf>,
    /// Seed of the synthetic data.
    pub seed: u64,
    /// Also write PNG figures (when a font is available).
    pub png: bool,
    /// Show progress bars (only ever on a terminal).
    pub progress: bool,
    /// Print the headline metrics.
    pub verbose: bool,
}

impl Options {
    /// Full-size runs into `out`, seed 7, SVG only, progress and metrics shown.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Options {
            out: out.into(),
            quick: false,
            data: None,
            seed: 7,
            png: false,
            progress: true,
            verbose: true,
        }
    }

    /// As [`new`](Self::new), with the CI-sized runs.
    pub fn quick(out: impl Into<PathBuf>) -> Self {
        Options {
            quick: true,
            ..Self::new(out)
        }
    }
}

riepbd_manifold_core::option_setters!(setters Options {
    out: PathBuf,
    data: Option<PathBuf>,
    seed: u64,
    png: bool,
    progress: bool,
    verbose: bool,
});

/// The `main` of the root package's example for demo `name`: runs it with
/// the command-line flags `--quick`, `--out DIR` (default `target/demos`),
/// `--data PATH`, `--seed S` and `--png`, and reports an error on stderr with
/// a failing exit code.
#[must_use]
pub fn example_main(name: &str) -> std::process::ExitCode {
    let mut opts = Options::new("target/demos");
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |flag: &str| args.next().ok_or_else(|| format!("{flag} needs a value"));
        let parsed = match arg.as_str() {
            "--quick" => {
                opts.quick = true;
                Ok(())
            }
            "--png" => {
                opts.png = true;
                Ok(())
            }
            "--out" => value("--out").map(|v| opts.out = v.into()),
            "--data" => value("--data").map(|v| opts.data = Some(v.into())),
            "--seed" => value("--seed").and_then(|v| {
                v.parse()
                    .map(|s| opts.seed = s)
                    .map_err(|_| format!("--seed `{v}` is not a non-negative integer"))
            }),
            other => Err(format!(
                "unknown argument `{other}` (flags: --quick, --out DIR, --data PATH, --seed S, --png)"
            )),
        };
        if let Err(e) = parsed {
            eprintln!("error: {e}");
            return std::process::ExitCode::from(2);
        }
    }
    match run_demo(name, &opts) {
        Ok(report) => {
            println!(
                "{} figures and report.json in {}",
                report.figures.len(),
                opts.out.join(name).display()
            );
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// A registered demo.
#[derive(Debug, Clone, Copy)]
pub struct Demo {
    /// Its name on the command line, e.g. `bimanual-pouring`.
    pub name: &'static str,
    /// What it reruns, with the thesis section.
    pub summary: &'static str,
    run: fn(&mut Run) -> Result<()>,
}

/// Every demo, in the order of the thesis.
pub const DEMOS: &[Demo] = &[
    Demo {
        name: "sphere-basics",
        summary: "Riemannian vs Euclidean means on S^1/S^2, Gaussian product and conditioning with and without parallel transport, pose midpoints under q → −q (§2.1, §2.5, §2.7; Figs. 2.2, 2.11, 2.17)",
        run: sphere_basics::run,
    },
    Demo {
        name: "bimanual-pouring",
        summary: "one Riemannian Gaussian on (R^3 x Quat)^2 for bimanual pouring, conditioning P(qR | xR, qL, xL) and the 495-split cross-validation (§2.6, Figs. 2.15-2.16)",
        run: bimanual_pouring::run,
    },
    Demo {
        name: "synergy-lqr",
        summary: "three bimanual synergies on (R^3 x Quat)^2: correlations, Riemannian vs Euclidean eigen-spectra, 500 Hz Riemannian LQR step response and WAM joint torques (§3.3-3.4, Figs. 3.3-3.5)",
        run: synergy_lqr::run,
    },
    Demo {
        name: "letters",
        summary: "Written letters: single-frame TP-GMM modeling, synthesis under Table 4.4, context inference and classification (§4.4.1)",
        run: letters::run,
    },
    Demo {
        name: "peg-in-hole",
        summary: "Peg in hole: two-frame synthesis and inference for contexts 1, 2 and 3σ from the demonstrated ones (§4.4.2)",
        run: peg_in_hole::run,
    },
    Demo {
        name: "pick-and-place",
        summary: "Pick and place on R × (R^3 × Quat)^2 × R: synthesis without and with covariance shrinkage λ = 0.2 (§B.1)",
        run: pick_and_place::run,
    },
    Demo {
        name: "box-taping",
        summary: "Box taping: an affine box frame and a rigid pick-up frame, reproduction on a seen and an unseen box (§B.2)",
        run: box_taping::run,
    },
    Demo {
        name: "shared-control",
        summary: "Collimator cap: SSC and HSC with the variant prior in a simulated teleoperation, authority inside/outside the task area (§5.3-5.4)",
        run: shared_control::run,
    },
    Demo {
        name: "baxter-torques",
        summary: "a time-driven bimanual skill (GMM/GMR on R x (R^3 x Quat)^2) tracked by the Riemannian tracking LQR and turned into Baxter joint torques by IK and eq. (3.10) (§3.3-3.5)",
        run: baxter_torques::run,
    },
    Demo {
        name: "car-door",
        summary: "Car door: K by BIC, GMR in a new door pose, covariance-weighted IK on the Schunk LWA4P, re-timing to the joint velocity limits (§B.1.3)",
        run: car_door::run,
    },
];

/// The demo called `name`.
///
/// # Errors
/// [`ExperimentError::UnknownDemo`] listing the known names.
pub fn find(name: &str) -> Result<&'static Demo> {
    DEMOS
        .iter()
        .find(|d| d.name == name)
        .ok_or_else(|| ExperimentError::UnknownDemo {
            name: name.to_string(),
            known: DEMOS.iter().map(|d| d.name).collect::<Vec<_>>().join(", "),
        })
}

/// Runs the demo called `name` and writes its figures and report.
///
/// # Errors
/// An unknown name, or what the demo fails with; the report is written only
/// when the demo succeeds.
pub fn run_demo(name: &str, opts: &Options) -> Result<Report> {
    let demo = find(name)?;
    let dir = opts.out.join(demo.name);
    std::fs::create_dir_all(&dir).map_err(|source| riepbd_io::IoError::File {
        path: dir.clone(),
        source,
    })?;
    let mut run = Run {
        opts: opts.clone(),
        dir,
        started: Instant::now(),
        report: Report {
            demo: demo.name.to_string(),
            summary: demo.summary.to_string(),
            quick: opts.quick,
            seed: opts.seed,
            seconds: 0.0,
            metrics: Vec::new(),
            figures: Vec::new(),
            details: serde_json::Map::new(),
        },
    };
    (demo.run)(&mut run)?;
    run.report.seconds = run.started.elapsed().as_secs_f64();
    riepbd_io::write_json(run.dir.join("report.json"), &run.report)?;
    Ok(run.report)
}

/// One run of a demo: its options, its output folder and its growing report.
#[derive(Debug)]
pub struct Run {
    opts: Options,
    dir: PathBuf,
    started: Instant,
    report: Report,
}

impl Run {
    /// The options of this run.
    #[must_use]
    pub fn options(&self) -> &Options {
        &self.opts
    }

    /// Whether this is a `--quick` run.
    #[must_use]
    pub fn quick(&self) -> bool {
        self.opts.quick
    }

    /// The seed of the synthetic data.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.opts.seed
    }

    /// `full` for a full run, `quick` for a quick one.
    #[must_use]
    pub fn size(&self, full: usize, quick: usize) -> usize {
        if self.opts.quick { quick } else { full }
    }

    /// The folder this run writes into.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Records (and prints) a headline metric.
    pub fn metric(&mut self, name: &str, value: f64, unit: &str, description: &str) {
        if self.opts.verbose {
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            println!(
                "{}: {name} = {value:.4}{unit}  ({description})",
                self.report.demo
            );
        }
        self.report.metrics.push(Metric {
            name: name.to_string(),
            value,
            unit: unit.to_string(),
            description: description.to_string(),
        });
    }

    /// Records a free-form detail in the report.
    ///
    /// # Panics
    /// Never for the plain data types the demos store (serialisation to a
    /// JSON value cannot fail for them).
    pub fn detail(&mut self, key: &str, value: impl Serialize) {
        let value = serde_json::to_value(value).expect("report details are plain data");
        self.report.details.insert(key.to_string(), value);
    }

    /// Draws `figure` as `<name>.svg` (and `<name>.png` with `--png` when a
    /// font is available) and lists it in the report.
    ///
    /// # Errors
    /// [`ExperimentError::Plot`] when the backend fails.
    pub fn figure(&mut self, name: &str, figure: &plot::Figure) -> Result<()> {
        let svg = format!("{name}.svg");
        figure.save_svg(&self.dir.join(&svg))?;
        self.report.figures.push(svg);
        if self.opts.png && plot::fonts_available() {
            let png = format!("{name}.png");
            figure.save_png(&self.dir.join(&png))?;
            self.report.figures.push(png);
        }
        Ok(())
    }

    /// A progress bar over `len` steps, drawn only on a terminal and only
    /// when progress is asked for.
    #[must_use]
    pub fn progress(&self, len: u64, message: &str) -> ProgressBar {
        use std::io::IsTerminal;
        if !self.opts.progress || !std::io::stderr().is_terminal() {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(len);
        if let Ok(style) =
            ProgressStyle::with_template("{prefix} {msg} [{bar:30}] {pos}/{len} {elapsed}")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(self.report.demo.clone());
        bar.set_message(message.to_string());
        bar
    }

    /// The report so far.
    #[must_use]
    pub fn report(&self) -> &Report {
        &self.report
    }
}

//! `riepbd tp fit|synth|infer|classify`: task-parameterized GMMs (thesis
//! ch. 4) from CSV demonstrations and JSON frames.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use riepbd::io::{
    ContextFile, FrameSpec, FramesFile, Table, refuse_input_as_output, write_csv_rows,
};
use riepbd::manifold::{Product, SharedManifold};
use riepbd::tpgmm::{
    Demonstration, FitOptions, Frame, Group, InferenceOptions, InitMethod, ModelKind, Role, Starts,
    SynthesisOptions, TaskSpace, TpGmm, infer, recognize,
};

use crate::gmm::{DataArgs, InitArg, part_columns};
use crate::progress::{Progress, em_status};
use riepbd::io::model_file::{Model, ModelFile};

#[derive(Debug, clap::Subcommand)]
pub(crate) enum TpCommand {
    /// Fit a TP-GMM to demonstrations seen from their frames (Alg. 4.1).
    Fit(FitArgs),
    /// Synthesise a trajectory in a new context (Alg. 4.2).
    Synth(SynthArgs),
    /// Infer the context (frames) in which a trajectory was made (§4.3.4).
    Infer(InferArgs),
    /// Say which of several TP-GMMs produced a trajectory (§4.4.1).
    Classify(ClassifyArgs),
}

pub(crate) fn run(cmd: &TpCommand) -> Result<()> {
    match cmd {
        TpCommand::Fit(a) => fit(a),
        TpCommand::Synth(a) => synth(a),
        TpCommand::Infer(a) => infer_cmd(a),
        TpCommand::Classify(a) => classify(a),
    }
}

/// The role of each part, named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum RoleArg {
    Time,
    Position,
    Orientation,
    Extra,
}

/// Joint (Alg. 4.1) or classic TP-GMM.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum KindArg {
    Joint,
    Classic,
}

#[derive(Debug, clap::Args)]
pub(crate) struct FitArgs {
    #[command(flatten)]
    data: DataArgs,
    /// Frames of every demonstration (JSON); without it, one identity frame.
    #[arg(long)]
    frames: Option<PathBuf>,
    /// Role of each part, comma separated (default: an R1 first part is
    /// time, R2/R3 are positions, Quat orientations, the rest extras).
    #[arg(long, value_enum, value_delimiter = ',')]
    roles: Option<Vec<RoleArg>>,
    /// Joint model (one EM on the stacked views) or Calinon's classic TP-GMM.
    #[arg(long, value_enum, default_value = "joint")]
    kind: KindArg,
    /// The model file to write (JSON).
    #[arg(long)]
    out: PathBuf,
}

fn fit(args: &FitArgs) -> Result<()> {
    let a = &args.data;
    let mut inputs = vec![a.data.as_path()];
    inputs.extend(args.frames.as_deref());
    refuse_input_as_output(&args.out, &inputs)?;
    let m = a.manifold()?;
    let roles = match &args.roles {
        Some(r) => r
            .iter()
            .map(|r| match r {
                RoleArg::Time => Role::Time,
                RoleArg::Position => Role::Position,
                RoleArg::Orientation => Role::Orientation,
                RoleArg::Extra => Role::Extra,
            })
            .collect(),
        None => TaskSpace::default_roles(&*m),
    };
    let task =
        TaskSpace::new(m.clone(), roles).with_context(|| format!("the task space {}", a.spec))?;
    let demos = a.demonstrations(&*m)?;
    let ids: Vec<&str> = demos.demos.iter().map(|d| d.id.as_str()).collect();
    let frames: Vec<Vec<Frame>> = match &args.frames {
        Some(path) => {
            let file = FramesFile::read(path)?;
            file.for_demos(&ids)?
                .into_iter()
                .zip(&ids)
                .map(|(specs, id)| {
                    specs
                        .iter()
                        .enumerate()
                        .map(|(p, s)| {
                            s.frame(&task).with_context(|| {
                                format!("{}: frame {p} of demonstration `{id}`", path.display())
                            })
                        })
                        .collect::<Result<Vec<_>>>()
                })
                .collect::<Result<_>>()?
        }
        None => vec![vec![Frame::identity(m.clone())]; ids.len()],
    };
    let demonstrations: Vec<Demonstration> = demos
        .demos
        .iter()
        .zip(frames)
        .map(|(d, f)| Demonstration::new(d.points.clone(), f))
        .collect();
    let opts = FitOptions::new(a.k)
        .kind(match args.kind {
            KindArg::Joint => ModelKind::Joint,
            KindArg::Classic => ModelKind::Classic,
        })
        .init(match a.init {
            InitArg::Kbins => InitMethod::KBins,
            InitArg::Kmeans => InitMethod::KMeans(a.kmeans()),
        })
        .em(a.em()?);
    let progress = Progress::start("tp fit");
    let fitted = TpGmm::fit_with_progress(&task, &demonstrations, &opts, &mut |p| {
        progress.set(|| em_status(p));
    })
    .map_err(|e| crate::located::in_demonstrations(e.into(), &demos));
    drop(progress);
    let (model, report) = fitted.with_context(|| {
        format!(
            "fitting a TP-GMM with {} components to {}",
            a.k,
            a.data.display()
        )
    })?;
    let frames = model.frame_count();
    let mut file = ModelFile::fitted(
        &a.spec,
        &a.data.display().to_string(),
        demos.columns.clone(),
        demos.demos.len(),
        report.samples,
        &report.em,
        a.reg,
        Model::TpGmm(Box::new(model)),
    );
    file.fit.constant_frames = report.constant_frames.clone();
    let ll = file.fit.log_likelihood;
    file.write(&args.out)?;
    let frames_file = args.frames.as_deref().unwrap_or(&a.data);
    for w in file.fit.warnings(frames_file) {
        eprintln!("warning: {w}");
    }
    println!(
        "TP-GMM with K = {} and {frames} frame(s) on {} ({} demonstrations, {} stacked samples): \
         average log-likelihood {ll:.4}, {} EM iterations{}{}; written to {}",
        a.k,
        m.label(),
        ids.len(),
        report.samples,
        report.em.iterations,
        if report.em.converged {
            ""
        } else {
            " (NOT converged: raise --max-iter)"
        },
        file.fit.runs_note(),
        args.out.display()
    );
    Ok(())
}

#[derive(Debug, clap::Args)]
pub(crate) struct SynthArgs {
    /// A TP-GMM written by `riepbd tp fit`.
    #[arg(long)]
    model: PathBuf,
    /// The new context: `{"frames": [...]}` with one frame per model frame.
    #[arg(long)]
    frames: PathBuf,
    /// Time queries start:stop:count, e.g. 0:1:200 (count at most 10⁶).
    #[arg(long, default_value = "0:1:200")]
    grid: String,
    /// λ of the covariance shrinkage (B.1) of each frame's prediction.
    #[arg(long, default_value_t = 0.0)]
    shrinkage: f64,
    /// CSV to write: time, the model's other columns (the mean), then
    /// cov_0_0… of the output tangent space.
    #[arg(long)]
    out: PathBuf,
}

/// The most time queries one `tp synth` takes (the rows are written as they
/// are computed, so this bounds the run time and the output's size, about
/// 10⁶ × the row width × 20 bytes, not the memory).
pub(crate) const MAX_GRID_POINTS: usize = 1_000_000;

/// `count` evenly spaced times from `start` to `stop`.
#[derive(Debug, Clone, Copy)]
struct Grid {
    start: f64,
    stop: f64,
    count: usize,
}

impl Grid {
    /// Parses `start:stop:count`, with 1 ≤ count ≤ [`MAX_GRID_POINTS`].
    fn parse(grid: &str) -> Result<Self> {
        let fields: Vec<&str> = grid.split(':').collect();
        let bad = || format!("--grid `{grid}`: expected start:stop:count, e.g. 0:1:200");
        let [start, stop, count] = fields.as_slice() else {
            bail!(bad());
        };
        let start: f64 = start.trim().parse().with_context(bad)?;
        let stop: f64 = stop.trim().parse().with_context(bad)?;
        let count: usize = count.trim().parse().with_context(bad)?;
        if !(start.is_finite() && stop.is_finite()) || count == 0 {
            bail!("{}: finite bounds and a count of at least 1", bad());
        }
        if count > MAX_GRID_POINTS {
            bail!("--grid `{grid}`: {count} time queries, at most {MAX_GRID_POINTS} are supported");
        }
        Ok(Grid { start, stop, count })
    }

    /// Time `i`.
    fn at(&self, i: usize) -> f64 {
        if self.count == 1 {
            self.start
        } else {
            self.start + (self.stop - self.start) * i as f64 / (self.count - 1) as f64
        }
    }
}

/// The frames of a context file, one per model frame.
fn context_specs(model: &TpGmm, path: &std::path::Path) -> Result<Vec<FrameSpec>> {
    let ctx = ContextFile::read(path)?;
    if ctx.frames.len() != model.frame_count() {
        bail!(
            "{}: {} frames, but the model has {}",
            path.display(),
            ctx.frames.len(),
            model.frame_count()
        );
    }
    Ok(ctx.frames)
}

/// The frames of a context file on the model's task space.
fn context_frames(model: &TpGmm, path: &std::path::Path) -> Result<Vec<Frame>> {
    context_specs(model, path)?
        .iter()
        .enumerate()
        .map(|(p, s)| {
            s.frame(model.task())
                .with_context(|| format!("{}: frames[{p}]", path.display()))
        })
        .collect()
}

fn synth(args: &SynthArgs) -> Result<()> {
    refuse_input_as_output(&args.out, &[&args.model, &args.frames])?;
    let file = ModelFile::read(&args.model)?;
    let model = file.tpgmm(&args.model)?;
    let time = model.task().parts_with(Role::Time);
    if time.len() != 1 {
        bail!(
            "{}: synthesis along a time grid needs exactly one time part, the model has {}",
            args.model.display(),
            time.len()
        );
    }
    let frames = context_frames(model, &args.frames)?;
    let grid = Grid::parse(&args.grid)?;
    let opts = SynthesisOptions::default().shrinkage(args.shrinkage);
    let synth = model
        .synthesizer(&frames, &opts)
        .context("contextualising the model")?;
    let product = model.task().product();
    let outputs: Vec<usize> = (0..product.len()).filter(|i| !time.contains(i)).collect();
    let mut header = part_columns(product, &file.columns, &time);
    header.extend(part_columns(product, &file.columns, &outputs));
    let d = synth.output_manifold().dim();
    header.extend((0..d).flat_map(|i| (0..d).map(move |j| format!("cov_{i}_{j}"))));
    // Outside the modelled time range: how many, and the first.
    let (mut outside, mut first_outside) = (0, None);
    // The steps are computed and written a chunk at a time.
    let progress = Progress::start("tp synth");
    write_csv_rows(&args.out, &header, |out| {
        let mut row = Vec::with_capacity(header.len());
        for first in (0..grid.count).step_by(crate::STREAM_CHUNK) {
            progress.set(|| format!("{first} of {} steps", grid.count));
            let times: Vec<f64> = (first..grid.count.min(first + crate::STREAM_CHUNK))
                .map(|i| grid.at(i))
                .collect();
            let traj = synth
                .trajectory(&times)
                .with_context(|| format!("synthesis from time query {first} on"))?;
            outside += traj.warnings.len();
            if first_outside.is_none() {
                first_outside = traj.warnings.first().cloned();
            }
            for (g, &t) in traj.steps.iter().zip(&times) {
                row.clear();
                row.push(t);
                row.extend_from_slice(g.mean());
                row.extend_from_slice(g.cov());
                out.push(&row)?;
            }
        }
        Ok::<(), anyhow::Error>(())
    })?;
    drop(progress);
    if let Some(w) = first_outside {
        eprintln!(
            "warning: {outside} of {} queries lie outside the modelled time range [{}, {}] (first: {})",
            grid.count, w.range[0], w.range[1], w.value
        );
    }
    println!(
        "{} steps of {} written to {}",
        grid.count,
        synth.output_manifold().label(),
        args.out.display()
    );
    Ok(())
}

/// The initial contexts of inference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum StartsArg {
    Grid,
    Identity,
}

/// The context group, acting on R² or R³.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum GroupArg {
    /// Translations of the plane, x ↦ x + v.
    #[value(name = "t2")]
    T2,
    /// Translations of space.
    #[value(name = "t3")]
    T3,
    /// Uniform scalings of the plane about the origin, x ↦ s x.
    #[value(name = "s2")]
    S2,
    /// Uniform scalings of space about the origin.
    #[value(name = "s3")]
    S3,
    /// Rigid motions of the plane, x ↦ R x + v.
    Se2,
    /// Rigid motions of space.
    Se3,
    /// Similarities of the plane, x ↦ s R x + v (rigid motions and a size).
    #[value(name = "sim2")]
    Sim2,
    /// Similarities of space.
    #[value(name = "sim3")]
    Sim3,
    /// Affine maps of the plane, x ↦ Q x + v.
    Aff2,
    /// Affine maps of space.
    Aff3,
}

#[derive(Debug, clap::Args)]
struct InferenceArgs {
    /// CSV of the trajectory; columns are found by the model's names, and
    /// parts whose columns are all absent (e.g. time) are left unobserved.
    #[arg(long)]
    data: PathBuf,
    /// The group the context is searched in.
    #[arg(long, value_enum)]
    group: GroupArg,
    /// λ of the E-step regularisation (4.15) for the first --reg-steps
    /// iterations (the thesis's procedure; with `--starts identity` also its
    /// single start).
    #[arg(long)]
    lambda: Option<f64>,
    /// Where the search starts: 8 rotations, each with the translation that
    /// puts the model's mean position on the data's (one start for
    /// translations), and, with time observed, every frame aligned with its
    /// own view of the model at the observed times; or the identity context
    /// alone (the thesis).
    #[arg(long, value_enum, default_value = "grid")]
    starts: StartsArg,
    /// A context file (as `tp synth --frames` reads, or a previous `tp
    /// infer` output) to start the search from instead.
    #[arg(long)]
    start: Option<PathBuf>,
    /// Iterations that use λ.
    #[arg(long = "reg-steps", default_value_t = 5)]
    reg_steps: usize,
    /// Use the model's state order as an HMM in the E-step.
    #[arg(long)]
    hmm: bool,
}

#[derive(Debug, clap::Args)]
pub(crate) struct InferArgs {
    /// A TP-GMM written by `riepbd tp fit`.
    #[arg(long)]
    model: PathBuf,
    #[command(flatten)]
    inference: InferenceArgs,
}

impl InferenceArgs {
    /// The observed parts of the model found in the data, and their points.
    fn observed(
        &self,
        model: &TpGmm,
        columns: &[String],
        spec: &str,
    ) -> Result<(Vec<usize>, Vec<f64>)> {
        let table = Table::read(&self.data)?;
        let product = model.task().product();
        let mut parts = Vec::new();
        for i in 0..product.len() {
            let names = part_columns(product, columns, &[i]);
            let present = names.iter().filter(|n| table.has_column(n)).count();
            if present == names.len() {
                parts.push(i);
            } else if present > 0 {
                let missing: Vec<&str> = names
                    .iter()
                    .filter(|n| !table.has_column(n))
                    .map(String::as_str)
                    .collect();
                bail!(
                    "{}: part {i} ({}) of {spec} is only partly present: missing {}",
                    self.data.display(),
                    product.parts()[i].label(),
                    missing.join(",")
                );
            }
        }
        if parts.is_empty() {
            bail!(
                "{}: none of the model's columns ({}) is in the header",
                self.data.display(),
                columns.join(",")
            );
        }
        let observed: SharedManifold = if parts.len() == 1 {
            product.parts()[parts[0]].clone()
        } else {
            Arc::new(Product::new(
                parts.iter().map(|&i| product.parts()[i].clone()).collect(),
            )?)
        };
        let cols = table.select(Some(&part_columns(product, columns, &parts)), &[])?;
        let points = table.points(&*observed, &cols)?;
        Ok((parts, points))
    }

    fn options(&self, model: &TpGmm, observed: Vec<usize>) -> Result<InferenceOptions> {
        let name = clap::ValueEnum::to_possible_value(&self.group).expect("every group has a name");
        let (group, n) = Group::named(name.get_name()).expect("the names of Group::named");
        let spatial = model.task().spatial_dim();
        if n != spatial {
            bail!("--group acts on R^{n}, but the model's positions are {spatial}-D");
        }
        let mut opts = InferenceOptions::new(group);
        if let Some(l) = self.lambda {
            opts = opts.lambda(l).regularized_steps(self.reg_steps);
        }
        if self.starts == StartsArg::Identity {
            opts = opts.starts(Starts::Identity);
        }
        if let Some(path) = &self.start {
            let start = context_specs(model, path)?
                .iter()
                .enumerate()
                .map(|(p, f)| match f {
                    FrameSpec::Transform { transform, .. } => transform
                        .in_group(group)
                        .with_context(|| format!("{}: frames[{p}] as a start", path.display())),
                    FrameSpec::Raw { .. } => bail!(
                        "{}: frames[{p}] is raw task parameters; a start needs a transform \
                         (se2, se3, aff2, aff3 or translation)",
                        path.display()
                    ),
                })
                .collect::<Result<Vec<_>>>()?;
            opts = opts.starts(Starts::Given(vec![start]));
        }
        opts.observed = Some(observed);
        opts.hmm = self.hmm;
        Ok(opts)
    }
}

fn infer_cmd(args: &InferArgs) -> Result<()> {
    let file = ModelFile::read(&args.model)?;
    let model = file.tpgmm(&args.model)?;
    let (parts, points) = args.inference.observed(model, &file.columns, &file.spec)?;
    let opts = args.inference.options(model, parts)?;
    let progress = Progress::start("tp infer");
    progress.set(|| format!("context inference in {:?}", args.inference.group));
    let result = infer(model, &points, &opts).context("context inference");
    drop(progress);
    let result = result?;
    if !result.log_likelihood.is_finite() {
        bail!(
            "{}: context inference ended with log-likelihood {} (a sample far outside the model, \
             or an overflow); no context is reported",
            args.inference.data.display(),
            result.log_likelihood
        );
    }
    if !result.converged {
        eprintln!(
            "warning: context inference did not converge in {} iterations (log-likelihood {:.4} \
             per sample); the context printed is the most likely one found",
            result.iterations, result.log_likelihood
        );
    }
    for &p in &result.constant {
        eprintln!(
            "warning: frame {p} was the same in every demonstration the model was fitted to: it is \
             left out of the inference and reported where it was in the demonstrations"
        );
    }
    for (p, u) in result.uncertainty.iter().enumerate() {
        if !u.identifiable && !result.constant.contains(&p) {
            eprintln!(
                "warning: frame {p}'s context is not identifiable from {}: the likelihood is flat \
                 or nearly so along it (standard errors {:?}), so the context printed for it is \
                 arbitrary",
                args.inference.data.display(),
                u.standard_errors
            );
        }
    }
    let json = FrameSpec::inference_json(&result);
    print_json(&json, "context inference")
}

#[derive(Debug, clap::Args)]
pub(crate) struct ClassifyArgs {
    /// The candidate TP-GMMs (one per class; the label is the file stem).
    #[arg(long, num_args = 1.., required = true)]
    models: Vec<PathBuf>,
    #[command(flatten)]
    inference: InferenceArgs,
    /// The result is reliable when the best average log-likelihood per
    /// sample is at least this (default: the best model's training
    /// average minus --tolerance).
    #[arg(long = "min-log-likelihood", value_parser = finite)]
    min_log_likelihood: Option<f64>,
    /// Nats per sample below the training average still called reliable.
    #[arg(long, default_value_t = 2.0, value_parser = finite)]
    tolerance: f64,
}

fn classify(args: &ClassifyArgs) -> Result<()> {
    let mut files = Vec::with_capacity(args.models.len());
    let mut labels: Vec<String> = Vec::with_capacity(args.models.len());
    for path in &args.models {
        let file = ModelFile::read(path)?;
        file.tpgmm(path)?;
        let label = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if labels.contains(&label) {
            bail!("two models have the file stem `{label}`; the label must be unique");
        }
        if let Some(first) = files.first() {
            let first: &ModelFile = first;
            if first.spec != file.spec || first.columns != file.columns {
                bail!(
                    "{} is on {} with columns {}, but {} is on {} with columns {}: classification compares models of one task space",
                    path.display(),
                    file.spec,
                    file.columns.join(","),
                    args.models[0].display(),
                    first.spec,
                    first.columns.join(",")
                );
            }
        }
        labels.push(label);
        files.push(file);
    }
    let models: Vec<&TpGmm> = files
        .iter()
        .zip(&args.models)
        .map(|(f, p)| f.tpgmm(p).map_err(anyhow::Error::from))
        .collect::<Result<_>>()?;
    let (parts, points) = args
        .inference
        .observed(models[0], &files[0].columns, &files[0].spec)?;
    let opts = args.inference.options(models[0], parts)?;
    let progress = Progress::start("tp classify");
    progress.set(|| format!("context inference under {} models", models.len()));
    let r = recognize(&models, &points, &opts, f64::NEG_INFINITY).context("recognition");
    drop(progress);
    let r = r?;
    let threshold = args
        .min_log_likelihood
        .unwrap_or(files[r.best].fit.log_likelihood - args.tolerance);
    let best_ll = r.log_likelihoods[r.best];
    let lls: BTreeMap<&str, f64> = labels
        .iter()
        .map(String::as_str)
        .zip(r.log_likelihoods.iter().copied())
        .collect();
    let json = serde_json::json!({
        "label": labels[r.best],
        "log_likelihoods": lls,
        "reliable": best_ll >= threshold,
        "threshold": threshold,
    });
    print_json(&json, "recognition")
}

/// Prints a JSON result on one line, refusing a NaN or an infinity in it
/// (which JSON would show as `null`): `what` names the result.
fn print_json(value: &serde_json::Value, what: &str) -> Result<()> {
    let text = riepbd::io::to_json(value, false)
        .map_err(|e| anyhow::anyhow!("{what}: {e}; nothing is printed"))?;
    println!("{text}");
    Ok(())
}

/// A finite number, for the thresholds whose NaN or infinity would make
/// every comparison meaningless (refused as a usage error, exit code 2).
fn finite(arg: &str) -> std::result::Result<f64, String> {
    match arg.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(x) => Err(format!("`{arg}` is {x}, a finite number is needed")),
        Err(e) => Err(format!("`{arg}` is not a number: {e}")),
    }
}
